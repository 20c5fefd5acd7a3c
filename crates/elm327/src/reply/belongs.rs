//! Whether a reply can be the answer to the command just sent, from what the ELM327 data
//! sheet says each command prints ("AT Command Descriptions"; "Talking to the Vehicle":
//! an OBD request is answered by data lines or a status message).
//!
//! An adapter can be one reply ahead of its host: a stray `>` (a clone's second prompt after
//! `STOPPED`, one after a supply glitch, a Bluetooth LE bridge repeating a notification)
//! completes the host's exchange with an empty reply, and the real reply then answers the
//! next command. These checks find such replies so that the host drops them and reads on
//! to the next prompt; they are cheap and err on the side of "it fits" (a reply of an
//! unknown shape is accepted).

use super::status::{AdapterError, Line, classify};
use super::values::find_identity;

/// What the data sheet says an AT command prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtAnswer {
    /// `OK` (a setting: `AT E0`, `AT SP h`, `AT SH xyz`, ...).
    Ok,
    /// A value that is never `OK` nor data (`AT I`, `AT @1`, `AT RV`, `AT DP`).
    Text,
    /// A value written in hex digits (`AT DPN` "A6", `AT RD`, `AT KW` "1:8F 2:6B").
    HexValue,
    /// Anything (a reset's banner or `OK`, bus monitors and dumps, inits that talk to the bus).
    Any,
}

/// The answer kind of the AT command `cmd` (the text after `AT`, spaces and case ignored);
/// `None` when `cmd` is not an AT command.
pub fn at_answer(cmd: &[u8]) -> Option<AtAnswer> {
    let mut body = [0u8; 8];
    let mut n = 0;
    let mut it = cmd.iter().filter(|b| !b.is_ascii_whitespace());
    let a = it.next()?;
    let t = it.next()?;
    if !a.eq_ignore_ascii_case(&b'A') || !t.eq_ignore_ascii_case(&b'T') {
        return None;
    }
    for b in it {
        if n == body.len() {
            break;
        }
        body[n] = b.to_ascii_uppercase();
        n += 1;
    }
    let body = &body[..n];
    let starts = |p: &[u8]| body.starts_with(p);
    Some(if body == b"DPN" || body == b"RD" || body == b"KW" {
        AtAnswer::HexValue
    } else if body == b"I"
        || starts(b"@")
        || body == b"RV"
        || body == b"DP"
        || body == b"CS"
        || body == b"IGN"
        || body == b"PPS"
    {
        AtAnswer::Text
    } else if body == b"Z"
        || body == b"WS"
        || body == b"D"
        || starts(b"M")
        || body == b"BD"
        || body == b"SI"
        || body == b"FI"
        || body == b"RTR"
        || starts(b"DM")
        || starts(b"BRD")
        || starts(b"BRT")
        || body.is_empty()
    {
        AtAnswer::Any
    } else {
        AtAnswer::Ok
    })
}

/// True when `line` is what a vehicle request gives: a data line (hex digits, spaces, the
/// `n:` of a multi-frame line) or a bus status message (`SEARCHING...`, `BUS INIT: ...`,
/// `NO DATA`, `CAN ERROR`, `STOPPED`, ...); `?`, `LV RESET` and `OK` are not.
pub fn is_vehicle_line(line: &[u8]) -> bool {
    match classify(line) {
        Line::Searching | Line::BusInit | Line::BusInitOk => true,
        Line::Error(AdapterError::Unknown | AdapterError::LvReset) => false,
        Line::Error(_) => true,
        Line::Ok => false,
        Line::Other(l) => {
            l.iter().filter(|b| b.is_ascii_hexdigit()).count() >= 2
                && l.iter()
                    .all(|b| b.is_ascii_hexdigit() || *b == b' ' || *b == b':')
        }
    }
}

/// True when `reply` (the lines before the prompt, echo removed) can answer the command
/// `cmd`. Every command prints something, so an empty reply never fits; `?`, `LV RESET` and
/// an identity banner fit any command (the caller handles them). An AT command that sets
/// something fits only a reply that is not all vehicle lines; one that reads a value fits
/// neither a bare `OK` nor (unless the value is hex) vehicle lines. An OBD request line
/// fits any non-empty reply here (the host compares the service and PID itself).
pub fn fits_command(cmd: &[u8], reply: &[u8]) -> bool {
    let mut lines = super::lines(reply).peekable();
    if lines.peek().is_none() {
        return false;
    }
    if super::lines(reply).any(|l| {
        matches!(
            classify(l),
            Line::Error(AdapterError::Unknown | AdapterError::LvReset)
        )
    }) || find_identity(reply).is_some()
    {
        return true;
    }
    let all = |f: &dyn Fn(&[u8]) -> bool| super::lines(reply).all(f);
    match at_answer(cmd) {
        None | Some(AtAnswer::Any) => true,
        Some(AtAnswer::Ok) => !all(&is_vehicle_line),
        Some(AtAnswer::Text) => !all(&|l| classify(l) == Line::Ok) && !all(&is_vehicle_line),
        Some(AtAnswer::HexValue) => {
            !all(&|l| classify(l) == Line::Ok)
                && !super::lines(reply)
                    .any(|l| matches!(classify(l), Line::Error(_) | Line::Searching))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_sorted_by_what_they_print() {
        assert_eq!(at_answer(b"ATE0"), Some(AtAnswer::Ok));
        assert_eq!(at_answer(b"at sp 0"), Some(AtAnswer::Ok));
        assert_eq!(at_answer(b"ATSH7E0"), Some(AtAnswer::Ok));
        assert_eq!(at_answer(b"ATST19"), Some(AtAnswer::Ok));
        assert_eq!(at_answer(b"ATDPN"), Some(AtAnswer::HexValue));
        assert_eq!(at_answer(b"ATDP"), Some(AtAnswer::Text));
        assert_eq!(at_answer(b"ATRV"), Some(AtAnswer::Text));
        assert_eq!(at_answer(b"AT@1"), Some(AtAnswer::Text));
        assert_eq!(at_answer(b"ATZ"), Some(AtAnswer::Any));
        assert_eq!(at_answer(b"ATMA"), Some(AtAnswer::Any));
        assert_eq!(at_answer(b"0100"), None);
        assert_eq!(at_answer(b""), None);
    }

    #[test]
    fn an_empty_reply_fits_no_command() {
        for cmd in [&b"ATE0"[..], b"ATI", b"ATZ", b"0100", b""] {
            assert!(!fits_command(cmd, b""), "{cmd:?}");
            assert!(!fits_command(cmd, b"\r\r"), "{cmd:?}");
        }
    }

    #[test]
    fn a_vehicle_reply_does_not_answer_a_setting_or_a_text_value() {
        for reply in [
            &b"41 0C 1A F8\r\r"[..],
            b"7E803410D32\r",
            b"NO DATA\r",
            b"SEARCHING...\rUNABLE TO CONNECT\r",
            b"STOPPED\r",
            b"0: 49 02 01 31 44 34\r1: 47 50 30 30 52 35 35\r",
        ] {
            assert!(!fits_command(b"ATH1", reply), "{reply:?}");
            assert!(!fits_command(b"ATRV", reply), "{reply:?}");
            assert!(fits_command(b"010C", reply), "{reply:?}");
        }
        assert!(!fits_command(b"ATDPN", b"NO DATA\r"));
    }

    #[test]
    fn a_late_ok_does_not_answer_a_value_command() {
        assert!(!fits_command(b"ATI", b"OK\r"));
        assert!(!fits_command(b"ATRV", b"OK\r"));
        assert!(!fits_command(b"ATDPN", b"OK\r"));
        assert!(fits_command(b"ATE0", b"OK\r"));
    }

    #[test]
    fn the_own_answers_fit() {
        assert!(fits_command(b"ATDPN", b"A6\r"));
        assert!(fits_command(b"ATDPN", b"3\r"));
        assert!(fits_command(b"ATRV", b"12.6V\r"));
        assert!(fits_command(b"ATI", b"ELM327 v1.5\r"));
        assert!(fits_command(b"ATDP", b"AUTO, ISO 15765-4 (CAN 11/500)\r"));
        assert!(fits_command(b"ATZ", b"\r\rELM327 v2.1\r"));
        assert!(fits_command(b"ATSP0", b"OK\r"));
        // Refused, or the adapter reset: the caller handles those.
        assert!(fits_command(b"ATRV", b"?\r"));
        assert!(fits_command(b"ATE0", b"LV RESET\r"));
        assert!(fits_command(b"ATH1", b"ELM327 v1.5\r"));
        // An odd answer that is no vehicle line is taken.
        assert!(fits_command(b"ATAT1", b"ERROR\r"));
    }
}
