//! The ELM327's settings state (ELM327 data sheet, "AT command descriptions"; defaults as
//! after `AT Z` / `AT D`).

use heapless::Vec;
use obd_wire::Duration;

use crate::at::{AddressFilter, HeaderBytes};
use crate::protocol::Protocol;

/// The default `AT ST` value: 0x32 × 4 ms = 200 ms.
pub const DEFAULT_TIMEOUT: u8 = 0x32;
/// The `AT CP` default: 18 (ISO 15765-4 29-bit OBD identifiers start 18).
pub const DEFAULT_CAN_PRIORITY: u8 = 0x18;
/// The `AT BRT` default: 0F × 5 ms = 75 ms (ELM327 data sheet, "BRT hh").
pub const DEFAULT_BAUD_TIMEOUT: u8 = 0x0F;

/// Every setting the AT commands change.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Settings {
    /// `E`: echo received characters (default on).
    pub echo: bool,
    /// `L`: send LF after every CR (default off here; on the ELM327 it is a pin's level).
    pub linefeeds: bool,
    /// `S`: spaces between bytes (default on).
    pub spaces: bool,
    /// `H`: show headers (default off).
    pub headers: bool,
    /// `D`: show the CAN DLC (default off).
    pub dlc: bool,
    /// `CAF`: CAN auto formatting (default on).
    pub caf: bool,
    /// `CFC`: CAN flow control (default on).
    pub cfc: bool,
    /// `AL` / `NL`: allow long messages (default off).
    pub allow_long: bool,
    /// `R`: wait for responses (default on).
    pub responses: bool,
    /// `M`: memory (kept for `AT M1` users; nothing persists across power cycles).
    pub memory: bool,
    /// `SP` / `TP`: the chosen protocol, `None` = 0 (search).
    pub protocol: Option<Protocol>,
    /// `SP A...`: search when the chosen protocol does not answer.
    pub auto: bool,
    /// `ST`: the response timeout in units of 4 ms.
    pub timeout: u8,
    /// `BRT`: the `AT BRD` handshake's timeout in units of 5 ms (00: 256 units).
    pub baud_timeout: u8,
    /// `AT0` / `AT1` / `AT2`: adaptive timing mode (default 1).
    pub adaptive: u8,
    /// `SH`: the request header, `None` = the protocol's default.
    pub header: Option<HeaderBytes>,
    /// `CP`: the priority bits of a 29-bit header given with 6 `SH` digits (default 18).
    pub can_priority: u8,
    /// `CRA`: receive filter, `None` = the J1979 response addresses.
    pub receive_filter: Option<AddressFilter>,
    /// `FC SH`: flow control header for `FC SM 1`.
    pub fc_header: Option<HeaderBytes>,
    /// `FC SD`: flow control data for `FC SM 1` / `FC SM 2`.
    pub fc_data: Vec<u8, 5>,
    /// `FC SM`: flow control mode 0 (automatic), 1 (user header and data), 2 (user data).
    pub fc_mode: u8,
    /// `JE` / `JS`: J1939 ELM data format, a typed three-byte PGN request sent reversed
    /// (default on).
    pub j1939_elm_format: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            echo: true,
            linefeeds: false,
            spaces: true,
            headers: false,
            dlc: false,
            caf: true,
            cfc: true,
            allow_long: false,
            responses: true,
            memory: false,
            protocol: None,
            auto: true,
            timeout: DEFAULT_TIMEOUT,
            baud_timeout: DEFAULT_BAUD_TIMEOUT,
            adaptive: 1,
            header: None,
            can_priority: DEFAULT_CAN_PRIORITY,
            receive_filter: None,
            fc_header: None,
            fc_data: Vec::new(),
            fc_mode: 0,
            j1939_elm_format: true,
        }
    }
}

impl Settings {
    /// The `AT BRT` timeout as a duration (hh × 5 ms; 00 counts as 256).
    pub fn baud_timeout(&self) -> Duration {
        let units = if self.baud_timeout == 0 {
            256
        } else {
            u64::from(self.baud_timeout)
        };
        Duration::from_millis(units * 5)
    }

    /// The `AT ST` timeout as a duration (hh × 4 ms; 0 means the default).
    pub fn response_timeout(&self) -> Duration {
        let units = if self.timeout == 0 {
            DEFAULT_TIMEOUT
        } else {
            self.timeout
        };
        Duration::from_millis(4 * units as u64)
    }
}
