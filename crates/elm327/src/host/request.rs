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

/// The command line for `req` (without CR): hex digits, the expected-response-count digit
/// for service 01 when the suffix works, or nothing (a bare CR) when `req` repeats
/// `previous` and the repeat works.
pub fn command_for(
    session: &Session,
    req: &[u8],
    previous: Option<&[u8]>,
) -> Result<Vec<u8, MAX_COMMAND>, RequestError> {
    if req.is_empty() || req.len() > MAX_REQUEST {
        return Err(RequestError::BadLength);
    }
    let mut out = Vec::new();
    if session.caps.repeat && previous == Some(req) {
        return Ok(out);
    }
    for b in req {
        // 7 bytes × 2 digits + 1 fits MAX_COMMAND.
        let _ = out.extend_from_slice(&byte_digits(*b));
    }
    if let Some(n) = expected_count(session, req) {
        let _ = out.push(crate::hex::nibble(n));
    }
    Ok(out)
}

/// The response count to append for `req`, if the suffix is in use: service 01 (current
/// data, single-frame answers) to the ECUs that answered `01 00`.
pub fn expected_count(session: &Session, req: &[u8]) -> Option<u8> {
    (session.caps.count_suffix && req.first() == Some(&0x01) && (1..=15).contains(&session.ecus))
        .then_some(session.ecus)
}
