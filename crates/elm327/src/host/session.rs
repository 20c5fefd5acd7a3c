//! What the host learned about the adapter and the vehicle during init.

use heapless::String;
use obd_wire::Duration;

use crate::protocol::Protocol;
use crate::reply::ReplyFormat;

/// Speed-ups detected as working, each with its fallback (off).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Capabilities {
    /// The expected-response-count suffix (`01 0C 1`): the adapter returns as soon as that
    /// many responses arrived instead of waiting for its timeout.
    pub count_suffix: bool,
    /// The count digit is also taken after several PIDs (`01 0C 0D 2`); some clones and
    /// emulators answer `?` there although they take it after one PID.
    pub count_suffix_multi: bool,
    /// Several PIDs in one service 01 request (CAN only, SAE J1979 §6.1: up to 6).
    pub multi_pid: bool,
    /// A bare CR repeats the last command.
    pub repeat: bool,
    /// Adaptive timing mode set and accepted (`AT AT0/1/2`); 0 if refused or not set.
    pub adaptive: u8,
    /// The tuned `AT ST` value accepted, if any.
    pub timeout: Option<u8>,
}

/// Clone behaviours seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Quirks {
    /// Commands are echoed although `AT E0` was answered `OK`.
    pub echo_despite_e0: bool,
    /// `AT S0` refused: replies carry spaces.
    pub spaces_forced: bool,
    /// `AT H1` refused: replies carry no headers.
    pub no_headers: bool,
    /// `AT DPN` refused: the protocol came from `AT DP` or the `AT TP` loop.
    pub no_dpn: bool,
    /// `AT WS` (warm start) not answered with the identity: `AT Z` was used.
    pub no_warm_start: bool,
    /// Setup commands answered `?` (counted).
    pub refused: u8,
}

/// An initialised adapter session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Session {
    /// The identity line (`ELM327 v1.5`).
    pub identity: String<32>,
    /// The vehicle's protocol.
    pub protocol: Protocol,
    /// Headers are on (`AT H1` accepted).
    pub headers: bool,
    /// ECUs that answered `01 00`.
    pub ecus: u8,
    /// Time from sending a request to its reply, when it could be measured (count suffix).
    pub latency: Option<Duration>,
    /// Speed-ups in use.
    pub caps: Capabilities,
    /// Clone behaviours seen.
    pub quirks: Quirks,
}

impl Session {
    /// How replies are printed in this session.
    pub fn reply_format(&self) -> ReplyFormat {
        ReplyFormat {
            protocol: self.protocol,
            headers: self.headers,
            caf: true,
            dlc: false,
        }
    }
}
