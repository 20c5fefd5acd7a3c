//! Building OBD request command lines with the session's speed-ups (ELM327 data sheet,
//! "OBD commands": hex bytes, optional response-count digit, bare CR repeats).

use heapless::Vec;

use super::exchange::MAX_COMMAND;
use super::session::Session;
use crate::hex::byte_digits;

/// The most request bytes one ELM327 line carries (a single CAN frame holds 7).
pub const MAX_REQUEST: usize = 7;

/// Why a request cannot be sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RequestError {
    /// Empty, or longer than [`MAX_REQUEST`] bytes.
    BadLength,
}

/// The command line for `req` (without CR): hex digits, plus the expected-response-count
/// digit for service 01 when the suffix works; empty (a bare CR) when that line equals
/// `previous`, the last request line sent, and the repeat works. `learned` is how many ECUs
/// answered this request last time, if known (else the count that answered `01 00`).
pub fn command_for(
    session: &Session,
    req: &[u8],
    previous: Option<&[u8]>,
    learned: Option<u8>,
) -> Result<Vec<u8, MAX_COMMAND>, RequestError> {
    if req.is_empty() || req.len() > MAX_REQUEST {
        return Err(RequestError::BadLength);
    }
    let mut out: Vec<u8, MAX_COMMAND> = Vec::new();
    for b in req {
        // 7 bytes × 2 digits + 1 fits MAX_COMMAND.
        let _ = out.extend_from_slice(&byte_digits(*b));
    }
    if let Some(n) = expected_count(session, req, learned) {
        let _ = out.push(crate::hex::nibble(n));
    }
    if session.caps.repeat && previous == Some(&out[..]) {
        out.clear();
    }
    Ok(out)
}

/// The response count to append for `req`, if the suffix is in use: service 01 (current
/// data), `learned` replies or else the ECUs that answered `01 00`; after several PIDs only
/// where the adapter takes the digit there too.
pub fn expected_count(session: &Session, req: &[u8], learned: Option<u8>) -> Option<u8> {
    let n = learned.unwrap_or(session.ecus);
    let caps = session.caps;
    let multi = req.len() > 2;
    (caps.count_suffix
        && (!multi || caps.count_suffix_multi)
        && req.first() == Some(&0x01)
        && (1..=15).contains(&n))
    .then_some(n)
}
