//! Which replies answer which request (SAE J1979 response rules), for the driver.

use std::vec::Vec;

use crate::reply::parse_response;

/// True when the reply lines `text` hold a "response pending" `7F sid 78` (spaces and
/// headers allowed; a K-line line's check byte may follow).
pub(super) fn shows_response_pending(text: &[u8], sid: u8) -> bool {
    let want = [
        b'7',
        b'F',
        hex_digit(sid >> 4),
        hex_digit(sid & 0xF),
        b'7',
        b'8',
    ];
    text.split(|b| *b == b'\r' || *b == b'\n').any(|line| {
        let digits: Vec<u8> = line
            .iter()
            .filter(|b| !b.is_ascii_whitespace())
            .map(|b| b.to_ascii_uppercase())
            .collect();
        digits.windows(want.len()).any(|w| w == want)
    })
}

fn hex_digit(n: u8) -> u8 {
    b"0123456789ABCDEF"[(n & 0xF) as usize]
}

/// True when the reply text `reply` can answer `req`: it is no list of messages of which
/// none [`answers`] it (a late reply to another request or for another PID). Error messages
/// and replies that do not parse are left to the caller.
pub(super) fn answers_some(req: &[u8], reply: &[u8], fmt: &crate::reply::ReplyFormat) -> bool {
    match parse_response(reply, fmt) {
        Ok(r) => r.messages.is_empty() || r.messages.iter().any(|m| answers(req, &m.data)),
        Err(_) => true,
    }
}

/// True when `msg` answers `req` (SAE J1979: response SID = request SID + 0x40 and the
/// PID / InfoType / MID / TID echoed, or a negative response `7F SID NRC`), false for a
/// late answer to an earlier request. A service 01 request may name up to six PIDs (ISO
/// 15765-4 / J1979 §6.1 on CAN); each ECU answers with the ones it supports, so its reply may
/// start with any of them.
pub fn answers(req: &[u8], msg: &[u8]) -> bool {
    let (Some(&sid), Some(&rsid)) = (req.first(), msg.first()) else {
        return false;
    };
    if rsid == 0x7F {
        return msg.get(1) == Some(&sid);
    }
    if rsid != sid.wrapping_add(0x40) {
        return false;
    }
    match (sid, req.get(1)) {
        (0x01, Some(_)) => msg.get(1).is_some_and(|pid| req[1..].contains(pid)),
        (0x02 | 0x05 | 0x06 | 0x08 | 0x09, Some(pid)) => msg.get(1) == Some(pid),
        _ => true,
    }
}

#[cfg(test)]
mod answers_tests {
    use super::answers;

    #[test]
    fn multi_pid_replies_may_start_with_any_requested_pid() {
        let req = [0x01, 0x0C, 0x0D, 0x05];
        assert!(answers(&req, &[0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x00]));
        // The transmission ECU supports only vehicle speed: its reply starts with 0D.
        assert!(answers(&req, &[0x41, 0x0D, 0x00]));
        assert!(
            !answers(&req, &[0x41, 0x42, 0x36, 0xB0]),
            "late answer to 01 42"
        );
        assert!(answers(&[0x09, 0x02], &[0x49, 0x02, 0x01]));
        assert!(!answers(&[0x09, 0x02], &[0x49, 0x04, 0x01]));
        assert!(answers(&[0x01, 0x0C], &[0x7F, 0x01, 0x12]));
    }
}
