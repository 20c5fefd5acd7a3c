//! Negative response codes of ISO 14229-1 Annex A.1 (shared in most part with ISO 14230-3),
//! in words; the typed code itself is obd-service's `Nrc`, which keeps unknown codes.

pub use obd_service::nrc::{NegativeResponse, Nrc};

/// requestCorrectlyReceived-ResponsePending (ISO 14229-1 A.1): the ECU will answer later,
/// within P2*server.
pub const RESPONSE_PENDING: u8 = 0x78;

/// The decoded negative response of `msg`, if it is a whole `7F SID NRC` message.
pub fn negative(msg: &[u8]) -> Option<NegativeResponse> {
    obd_service::nrc::negative_response(msg)
}

/// The ISO 14229-1 Annex A.1 name of a negative response code, in words.
pub const fn text(code: u8) -> &'static str {
    match code {
        0x10 => "general reject",
        0x11 => "service not supported",
        0x12 => "sub-function not supported",
        0x13 => "incorrect message length or invalid format",
        0x14 => "response too long",
        0x21 => "busy, repeat request",
        0x22 => "conditions not correct",
        0x24 => "request sequence error",
        0x25 => "no response from sub-net component",
        0x26 => "failure prevents execution of requested action",
        0x31 => "request out of range",
        0x33 => "security access denied",
        0x35 => "invalid key",
        0x36 => "exceeded number of attempts",
        0x37 => "required time delay not expired",
        0x70 => "upload/download not accepted",
        0x71 => "transfer data suspended",
        0x72 => "general programming failure",
        0x73 => "wrong block sequence counter",
        0x78 => "response pending",
        0x7E => "sub-function not supported in active session",
        0x7F => "service not supported in active session",
        0x81 => "rpm too high",
        0x82 => "rpm too low",
        0x83 => "engine is running",
        0x84 => "engine is not running",
        0x88 => "vehicle speed too high",
        0x8D => "engine run time too low",
        0x92 => "voltage too high",
        0x93 => "voltage too low",
        0x38..=0x4F => "reserved by extended data link security",
        0xF0..=0xFE => "vehicle-manufacturer specific condition not correct",
        _ => "unknown negative response code",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_have_words() {
        assert_eq!(text(0x31), "request out of range");
        assert_eq!(text(0x11), "service not supported");
        assert_eq!(text(0x12), "sub-function not supported");
        assert_eq!(text(0x78), "response pending");
        assert_eq!(text(0x00), "unknown negative response code");
        let n = negative(&[0x7F, 0x22, 0x31]).unwrap();
        assert_eq!((n.sid, n.nrc), (0x22, Nrc::RequestOutOfRange));
        assert!(negative(&[0x7F, 0x22]).is_none());
    }
}
