//! Status and error lines of an ELM327 reply (ELM327 data sheet, "Messages and errors").

use nom::{
    IResult, Parser,
    branch::alt,
    bytes::complete::{tag, take_while_m_n},
    combinator::{eof, map, value},
    sequence::terminated,
};

use crate::hex::{digit_value, is_hex};

/// Every error message an ELM327 (or STN11xx / clone) prints in place of data, as a typed
/// value (ELM327 data sheet, "Messages and errors").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AdapterError {
    /// `?`: the command was not understood (or the line was too long).
    Unknown,
    /// `NO DATA`: nothing answered within the timeout.
    NoData,
    /// `UNABLE TO CONNECT`: no protocol found (or the set one did not answer).
    UnableToConnect,
    /// `BUS INIT: ...ERROR`: the K-line initialisation failed.
    BusInitError,
    /// `CAN ERROR`: the CAN controller could not send or receive (wiring, bit rate).
    CanError,
    /// `BUFFER FULL`: the adapter's receive buffer overflowed (serial link too slow).
    BufferFull,
    /// `BUS BUSY`: too much activity to insert a message.
    BusBusy,
    /// `BUS ERROR`: a generic bus fault (short, wrong voltage).
    BusError,
    /// `DATA ERROR`: a reply with a bad checksum or framing.
    DataError,
    /// `<DATA ERROR`: the line before it has an error (shown after the data).
    DataErrorMarked,
    /// `<RX ERROR`: the line before it was received with a CAN error.
    RxError,
    /// `FB ERROR`: the feedback of the transmitted signal did not match (wiring).
    FbError,
    /// `ACT ALERT`: no activity, the adapter is about to enter low-power mode.
    ActAlert,
    /// `LV RESET`: the supply voltage fell low and the adapter reset itself.
    LvReset,
    /// `ERRxx`: an internal error with its two hex digit code.
    Internal(u8),
    /// `STOPPED`: an operation was interrupted by a received character.
    Stopped,
}

impl AdapterError {
    /// The exact text the adapter prints, without the `ERRxx` code digits.
    pub const fn text(self) -> &'static str {
        match self {
            AdapterError::Unknown => "?",
            AdapterError::NoData => "NO DATA",
            AdapterError::UnableToConnect => "UNABLE TO CONNECT",
            AdapterError::BusInitError => "BUS INIT: ...ERROR",
            AdapterError::CanError => "CAN ERROR",
            AdapterError::BufferFull => "BUFFER FULL",
            AdapterError::BusBusy => "BUS BUSY",
            AdapterError::BusError => "BUS ERROR",
            AdapterError::DataError => "DATA ERROR",
            AdapterError::DataErrorMarked => "<DATA ERROR",
            AdapterError::RxError => "<RX ERROR",
            AdapterError::FbError => "FB ERROR",
            AdapterError::ActAlert => "ACT ALERT",
            AdapterError::LvReset => "LV RESET",
            AdapterError::Internal(_) => "ERR",
            AdapterError::Stopped => "STOPPED",
        }
    }

    /// True when the adapter has reset itself and must be initialised again.
    pub const fn needs_reinit(self) -> bool {
        matches!(self, AdapterError::LvReset)
    }
}

/// What one (trimmed, non-empty) reply line is, before any data interpretation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Line<'a> {
    /// `OK`.
    Ok,
    /// `SEARCHING...` (protocol search in progress; informational).
    Searching,
    /// `BUS INIT: ...` without a verdict yet (informational).
    BusInit,
    /// `BUS INIT: ...OK` (informational).
    BusInitOk,
    /// One of the error messages.
    Error(AdapterError),
    /// Anything else: data, identity, voltage, protocol number or a description.
    Other(&'a [u8]),
}

type Res<'a, T> = IResult<&'a [u8], T>;

fn internal_error(i: &[u8]) -> Res<'_, AdapterError> {
    map(
        (tag(&b"ERR"[..]), take_while_m_n(2, 2, is_hex)),
        |(_, d): (&[u8], &[u8])| {
            let hi = digit_value(d[0]).unwrap_or(0);
            let lo = digit_value(d[1]).unwrap_or(0);
            AdapterError::Internal(hi << 4 | lo)
        },
    )
    .parse(i)
}

fn error_message(i: &[u8]) -> Res<'_, AdapterError> {
    use AdapterError as E;
    alt((
        value(E::Unknown, tag(&b"?"[..])),
        value(E::NoData, tag(&b"NO DATA"[..])),
        value(E::UnableToConnect, tag(&b"UNABLE TO CONNECT"[..])),
        value(E::CanError, tag(&b"CAN ERROR"[..])),
        value(E::BufferFull, tag(&b"BUFFER FULL"[..])),
        value(E::BusBusy, tag(&b"BUS BUSY"[..])),
        value(E::BusError, tag(&b"BUS ERROR"[..])),
        value(E::DataError, tag(&b"DATA ERROR"[..])),
        value(E::DataErrorMarked, tag(&b"<DATA ERROR"[..])),
        value(E::RxError, tag(&b"<RX ERROR"[..])),
        value(E::FbError, tag(&b"FB ERROR"[..])),
        value(E::ActAlert, tag(&b"ACT ALERT"[..])),
        value(E::LvReset, tag(&b"LV RESET"[..])),
        value(E::Stopped, tag(&b"STOPPED"[..])),
        internal_error,
    ))
    .parse(i)
}

fn whole_error(i: &[u8]) -> Res<'_, AdapterError> {
    terminated(error_message, eof).parse(i)
}

/// An error message printed without its spaces (`NODATA`, `UNABLETOCONNECT`: clones with
/// `AT S0` remove the spaces from every line, words included).
fn squeezed_error(line: &[u8]) -> Option<AdapterError> {
    use AdapterError as E;
    const WORDS: [(&[u8], AdapterError); 8] = [
        (b"NODATA", E::NoData),
        (b"UNABLETOCONNECT", E::UnableToConnect),
        (b"CANERROR", E::CanError),
        (b"BUFFERFULL", E::BufferFull),
        (b"BUSBUSY", E::BusBusy),
        (b"BUSERROR", E::BusError),
        (b"DATAERROR", E::DataError),
        (b"BUSINIT:...ERROR", E::BusInitError),
    ];
    let mut buf = [0u8; 24];
    let mut n = 0;
    for &c in line.iter().filter(|c| **c != b' ') {
        *buf.get_mut(n)? = c;
        n += 1;
    }
    WORDS.iter().find(|(w, _)| *w == &buf[..n]).map(|(_, e)| *e)
}

/// Trim ASCII spaces and control characters from both ends of a line.
pub fn trim(line: &[u8]) -> &[u8] {
    let start = line.iter().position(|c| *c > b' ').unwrap_or(line.len());
    let end = line
        .iter()
        .rposition(|c| *c > b' ')
        .map_or(start, |p| p + 1);
    &line[start..end]
}

fn strip<'a>(line: &'a [u8], prefix: &[u8]) -> Option<&'a [u8]> {
    line.strip_prefix(prefix).map(trim)
}

/// Classify one reply line (ELM327 data sheet, "Messages and errors").
///
/// Clones sometimes print a status and the verdict on one line (`SEARCHING...UNABLE TO
/// CONNECT`); the verdict wins. A data line followed by `<DATA ERROR` or `<RX ERROR` is
/// that error.
pub fn classify(line: &[u8]) -> Line<'_> {
    let line = trim(line);
    if let Some(rest) = strip(line, b"SEARCHING...") {
        return if rest.is_empty() {
            Line::Searching
        } else {
            classify(rest)
        };
    }
    if let Some(rest) = strip(line, b"BUS INIT:") {
        let rest = trim(rest.strip_prefix(b"...").unwrap_or(rest));
        return match rest {
            b"" => Line::BusInit,
            b"OK" => Line::BusInitOk,
            b"ERROR" => Line::Error(AdapterError::BusInitError),
            other => classify(other),
        };
    }
    if line == b"OK" {
        return Line::Ok;
    }
    if let Ok((_, e)) = whole_error(line) {
        return Line::Error(e);
    }
    if let Some(e) = squeezed_error(line) {
        return Line::Error(e);
    }
    for marker in [&b"<DATA ERROR"[..], &b"<RX ERROR"[..]] {
        if line.ends_with(marker) {
            return Line::Error(if marker[1] == b'D' {
                AdapterError::DataErrorMarked
            } else {
                AdapterError::RxError
            });
        }
    }
    Line::Other(line)
}

/// An error message an adapter cut into several lines (`BUS`, `INIT:`, `...ERROR`, one word
/// a line, as some non-ELM firmware prints it): the message the lines of `reply` make when
/// joined with spaces, if they make one (ELM327 data sheet, "Messages"). `None` when a line
/// is data or the lines are no message together; `SEARCHING...` lines are left out.
pub fn wrapped_error(reply: &[u8]) -> Option<AdapterError> {
    let mut joined: heapless::Vec<u8, 64> = heapless::Vec::new();
    let mut parts = 0;
    for l in super::lines(reply) {
        match classify(l) {
            Line::Searching => continue,
            Line::Other(t) if !t.iter().all(|b| b.is_ascii_hexdigit() || *b == b' ') => {}
            _ => return None,
        }
        if parts > 0 {
            joined.push(b' ').ok()?;
        }
        joined.extend_from_slice(l).ok()?;
        parts += 1;
    }
    if parts < 2 {
        return None;
    }
    match classify(&joined) {
        Line::Error(e) => Some(e),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_cut_into_lines_is_read_whole() {
        assert_eq!(
            wrapped_error(b"BUS\rINIT:\r...ERROR\r"),
            Some(AdapterError::BusInitError)
        );
        assert_eq!(
            wrapped_error(b"SEARCHING...\rUNABLE TO\rCONNECT\r"),
            Some(AdapterError::UnableToConnect)
        );
        assert_eq!(
            wrapped_error(b"NO DATA\r"),
            None,
            "one line: classify reads it"
        );
        assert_eq!(wrapped_error(b"41 0C 1A F8\rDATA\r"), None);
        assert_eq!(wrapped_error(b"ELM327\rv1.5\r"), None);
    }

    #[test]
    fn every_error_string_is_typed() {
        use AdapterError as E;
        let cases: [(&[u8], E); 16] = [
            (b"?", E::Unknown),
            (b"NO DATA", E::NoData),
            (b"UNABLE TO CONNECT", E::UnableToConnect),
            (b"BUS INIT: ...ERROR", E::BusInitError),
            (b"CAN ERROR", E::CanError),
            (b"BUFFER FULL", E::BufferFull),
            (b"BUS BUSY", E::BusBusy),
            (b"BUS ERROR", E::BusError),
            (b"DATA ERROR", E::DataError),
            (b"<DATA ERROR", E::DataErrorMarked),
            (b"<RX ERROR", E::RxError),
            (b"FB ERROR", E::FbError),
            (b"ACT ALERT", E::ActAlert),
            (b"LV RESET", E::LvReset),
            (b"ERR94", E::Internal(0x94)),
            (b"STOPPED", E::Stopped),
        ];
        for (text, want) in cases {
            assert_eq!(classify(text), Line::Error(want), "{:?}", text);
        }
    }

    #[test]
    fn statuses_and_combined_lines() {
        assert_eq!(classify(b"SEARCHING..."), Line::Searching);
        assert_eq!(classify(b"BUS INIT: ..."), Line::BusInit);
        assert_eq!(classify(b"BUS INIT: ...OK"), Line::BusInitOk);
        assert_eq!(
            classify(b"SEARCHING...UNABLE TO CONNECT"),
            Line::Error(AdapterError::UnableToConnect)
        );
        assert_eq!(classify(b" OK \r"), Line::Ok);
        assert_eq!(
            classify(b"41 00 BE 3F <DATA ERROR"),
            Line::Error(AdapterError::DataErrorMarked)
        );
        assert_eq!(classify(b"NO DATAX"), Line::Other(b"NO DATAX"));
        assert_eq!(
            classify(b"SEARCHING...UNABLETOCONNECT"),
            Line::Error(AdapterError::UnableToConnect)
        );
        assert_eq!(classify(b"NODATA"), Line::Error(AdapterError::NoData));
        assert_eq!(classify(b"ERR9"), Line::Other(b"ERR9"));
    }
}
