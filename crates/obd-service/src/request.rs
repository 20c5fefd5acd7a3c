//! Request builders for services 01-0A (ISO 15031-5 §6, request message definitions).
//!
//! Every builder returns the J1979 bytes only (service ID first); the transport adds the
//! network layer. A request is at most 7 bytes, the single-frame limit on every OBD bus.

use crate::dtc_list::DtcKind;
use crate::sid;

/// A J1979 request: at most 7 bytes.
pub type Request = heapless::Vec<u8, 7>;

/// Most PIDs one service 01 request may carry (ISO 15031-5 §6.2.2.1, CAN only).
pub const MAX_PIDS_PER_REQUEST: usize = 6;

/// Why a request could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum RequestError {
    /// No parameter given.
    Empty,
    /// More than [`MAX_PIDS_PER_REQUEST`] parameters.
    TooMany(usize),
}

impl core::fmt::Display for RequestError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RequestError::Empty => f.write_str("no PID given"),
            RequestError::TooMany(n) => {
                write!(f, "{n} PIDs in one request, at most {MAX_PIDS_PER_REQUEST}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for RequestError {}

fn build(bytes: &[u8]) -> Request {
    let mut r = Request::new();
    // Callers pass at most 7 bytes.
    let _ = r.extend_from_slice(&bytes[..bytes.len().min(7)]);
    r
}

fn with_params(service: u8, params: &[u8]) -> Result<Request, RequestError> {
    if params.is_empty() {
        return Err(RequestError::Empty);
    }
    if params.len() > MAX_PIDS_PER_REQUEST {
        return Err(RequestError::TooMany(params.len()));
    }
    let mut r = build(&[service]);
    let _ = r.extend_from_slice(params);
    Ok(r)
}

/// Service 01 with one to six PIDs (`01 0C 0D`). Several PIDs in one request are allowed on
/// ISO 15765-4 only; on K-line send one PID per request.
pub fn current_data(pids: &[u8]) -> Result<Request, RequestError> {
    with_params(sid::CURRENT_DATA, pids)
}

/// Service 02 for one PID of freeze frame `frame` (`02 PID FRAME`); frame 0 is the one
/// every ECU must store.
pub fn freeze_frame(pid: u8, frame: u8) -> Request {
    build(&[sid::FREEZE_FRAME, pid, frame])
}

/// Service 03, 07 or 0A: read stored, pending or permanent DTCs (one byte, no parameter).
pub fn dtcs(kind: DtcKind) -> Request {
    build(&[kind.service()])
}

/// Service 04: clear emission-related diagnostic information.
///
/// This erases stored and pending DTCs, freeze frames, Mode 06 results and resets every
/// readiness monitor. The caller must have confirmed with the user (and told them to switch
/// the engine off, ISO 15031-5 §6.5: ECUs may refuse with NRC 0x22 while it runs);
/// the std client enforces it with `ClearConfirmation`.
pub fn clear_dtcs() -> Request {
    build(&[sid::CLEAR_DTCS])
}

/// Service 05: one oxygen sensor monitoring test (`05 TID O2S`), ISO 9141-2 / ISO 14230-4
/// only (on CAN these results are in service 06).
pub fn o2_monitoring(tid: u8, sensor: u8) -> Request {
    build(&[sid::O2_MONITORING, tid, sensor])
}

/// Service 06 for one OBDMID (CAN) or TID (K-line): `06 MID`.
pub fn on_board_monitoring(id: u8) -> Request {
    build(&[sid::ON_BOARD_MONITORING, id])
}

/// Service 06 asking several supported-MID ranges at once (`06 00 20 40`, CAN only).
pub fn on_board_monitoring_ranges(ranges: &[u8]) -> Result<Request, RequestError> {
    with_params(sid::ON_BOARD_MONITORING, ranges)
}

/// Service 08: request control of an on-board system, test or component (`08 TID data`).
///
/// Service 08 makes the vehicle *do* something (e.g. TID 01 seals the evaporative system
/// for a leak test). obdkit is read-only by default: a tool must only send this when the
/// user names the test explicitly. `data` is the TID's data record (up to 5 bytes, usually
/// all zero); longer input is cut.
pub fn control(tid: u8, data: &[u8]) -> Request {
    let mut r = build(&[sid::CONTROL, tid]);
    let _ = r.extend_from_slice(&data[..data.len().min(5)]);
    r
}

/// Service 09 for one InfoType (`09 02` = VIN).
pub fn vehicle_info(info_type: u8) -> Request {
    build(&[sid::VEHICLE_INFO, info_type])
}

/// The request for supported-parameter range `base` (0x00, 0x20, ..., 0xE0) of a service
/// that has them: 01 / 06 / 09 `SID base`, 02 `02 base FRAME` (frame 0), 05 `05 base 00`.
pub fn supported(service: u8, base: u8) -> Request {
    match service {
        sid::FREEZE_FRAME => freeze_frame(base, 0),
        sid::O2_MONITORING => o2_monitoring(base, 0),
        s => build(&[s, base]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_requests() {
        assert_eq!(current_data(&[0x0C]).unwrap().as_slice(), &[0x01, 0x0C]);
        assert_eq!(
            current_data(&[1, 2, 3, 4, 5, 6]).unwrap().as_slice(),
            &[1, 1, 2, 3, 4, 5, 6]
        );
        assert_eq!(
            current_data(&[1, 2, 3, 4, 5, 6, 7]),
            Err(RequestError::TooMany(7))
        );
        assert_eq!(current_data(&[]), Err(RequestError::Empty));
        assert_eq!(freeze_frame(0x02, 0).as_slice(), &[0x02, 0x02, 0x00]);
        assert_eq!(dtcs(DtcKind::Permanent).as_slice(), &[0x0A]);
        assert_eq!(clear_dtcs().as_slice(), &[0x04]);
        assert_eq!(o2_monitoring(0x01, 0x01).as_slice(), &[0x05, 0x01, 0x01]);
        assert_eq!(on_board_monitoring(0xA2).as_slice(), &[0x06, 0xA2]);
        assert_eq!(
            control(0x01, &[0; 9]).as_slice(),
            &[0x08, 0x01, 0, 0, 0, 0, 0]
        );
        assert_eq!(vehicle_info(0x02).as_slice(), &[0x09, 0x02]);
        assert_eq!(supported(0x02, 0x20).as_slice(), &[0x02, 0x20, 0x00]);
        assert_eq!(supported(0x09, 0x00).as_slice(), &[0x09, 0x00]);
    }
}
