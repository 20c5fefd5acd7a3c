//! One line an ELM327 prints on protocol A (SAE J1939) with headers on (`AT H1`), read back
//! into the CAN frame it shows (ELM327 data sheet, "Using J1939": the priority as one
//! digit, the two data page bits as one digit followed by PF and PS, the source address,
//! then the data bytes, e.g. `6 0FECA 00 00 FF 00 00 00 00 FF FF`; with `AT S0` the same
//! digits without spaces). Every byte may be garbage: each way a line can be wrong is a
//! [`LineError`], nothing panics.

use obd_j1939::id::J1939Id;
use obd_wire::CanFrame;

use crate::hex::digit_value;

/// Hex digits before the data: priority (1), data page and PF / PS (5), source (2).
pub const HEADER_DIGITS: usize = 8;
/// The longest line read (header, 8 data bytes, spaces, a DLC digit): longer is garbage.
pub const MAX_LINE: usize = 64;

/// Why a line is not a J1939 frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineError {
    /// No digits at all.
    Empty,
    /// A character that is neither a hex digit nor a space.
    NotHex {
        /// Its position in the line.
        at: usize,
    },
    /// Fewer than the eight header digits (a cut line).
    Truncated {
        /// The digits there were.
        digits: usize,
    },
    /// The priority digit is over 7 (SAE J1939-21 §5.2.1: three bits).
    Priority(u8),
    /// The data page digit is over 3 (two bits: EDP and DP, SAE J1939-21 §5.2.2-§5.2.3).
    DataPage(u8),
    /// An odd number of data digits: the last byte was cut.
    OddData,
    /// More than 8 data bytes: not one classic CAN frame.
    TooLong {
        /// The data bytes there were.
        bytes: usize,
    },
}

impl core::fmt::Display for LineError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LineError::Empty => f.write_str("an empty J1939 line"),
            LineError::NotHex { at } => write!(f, "a J1939 line with a non-hex character at {at}"),
            LineError::Truncated { digits } => {
                write!(f, "a J1939 line cut in its header ({digits} of 8 digits)")
            }
            LineError::Priority(p) => write!(f, "a J1939 priority of {p} (0-7)"),
            LineError::DataPage(p) => write!(f, "a J1939 data page digit of {p} (0-3)"),
            LineError::OddData => f.write_str("a J1939 line whose last data byte is cut"),
            LineError::TooLong { bytes } => write!(f, "a J1939 line with {bytes} data bytes"),
        }
    }
}

/// The frame one headers-on J1939 line shows.
pub fn parse_line(line: &[u8]) -> Result<CanFrame, LineError> {
    let mut digits = [0u8; MAX_LINE];
    let mut n = 0;
    for (at, c) in line.iter().enumerate() {
        match *c {
            b' ' | b'\t' | b'\r' | b'\n' => continue,
            c => {
                let v = digit_value(c).ok_or(LineError::NotHex { at })?;
                if n == MAX_LINE {
                    return Err(LineError::TooLong {
                        bytes: (n - HEADER_DIGITS) / 2,
                    });
                }
                digits[n] = v;
                n += 1;
            }
        }
    }
    if n == 0 {
        return Err(LineError::Empty);
    }
    if n < HEADER_DIGITS {
        return Err(LineError::Truncated { digits: n });
    }
    let d = &digits[..n];
    let byte = |i: usize| d[i] << 4 | d[i + 1];
    if d[0] > 7 {
        return Err(LineError::Priority(d[0]));
    }
    if d[1] > 3 {
        return Err(LineError::DataPage(d[1]));
    }
    let data_digits = &d[HEADER_DIGITS..];
    if data_digits.len() % 2 == 1 {
        return Err(LineError::OddData);
    }
    let len = data_digits.len() / 2;
    if len > 8 {
        return Err(LineError::TooLong { bytes: len });
    }
    let id = J1939Id {
        priority: d[0],
        edp: d[1] & 2 != 0,
        dp: d[1] & 1 != 0,
        pf: byte(2),
        ps: byte(4),
        sa: byte(6),
    };
    let mut data = [0u8; 8];
    for (k, slot) in data[..len].iter_mut().enumerate() {
        *slot = byte(HEADER_DIGITS + 2 * k);
    }
    Ok(id.frame(&data[..len]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_j1939::Pgn;
    use obd_j1939::id::split;

    #[test]
    fn the_data_sheet_example() {
        let f = parse_line(b"6 0FECA 00 00 FF 00 00 00 00 FF FF").unwrap();
        let (id, data) = split(&f).unwrap();
        assert_eq!((id.priority, id.pgn(), id.sa), (6, Pgn::DM1, 0));
        assert_eq!(data, &[0, 0xFF, 0, 0, 0, 0, 0xFF, 0xFF]);
        // Spaces off: the same frame.
        assert_eq!(parse_line(b"60FECA0000FF00000000FFFF"), Ok(f));
    }

    #[test]
    fn transport_frames_keep_their_destination() {
        let f = parse_line(b"7 0EBF9 00 01 44 FF 6E 00 00 01 BE").unwrap();
        let (id, data) = split(&f).unwrap();
        assert_eq!((id.pgn(), id.destination(), id.sa), (Pgn::TP_DT, 0xF9, 0));
        assert_eq!(data[0], 1);
        let f = parse_line(b"3 1F004 17").unwrap();
        let (id, data) = split(&f).unwrap();
        assert!(id.dp && !id.edp && data.is_empty());
    }

    #[test]
    fn garbage_is_typed() {
        assert_eq!(parse_line(b""), Err(LineError::Empty));
        assert_eq!(parse_line(b"   "), Err(LineError::Empty));
        assert_eq!(
            parse_line(b"6 0FE"),
            Err(LineError::Truncated { digits: 4 })
        );
        assert_eq!(parse_line(b"6 0FECA 00 0"), Err(LineError::OddData));
        assert_eq!(parse_line(b"8 0FECA 00"), Err(LineError::Priority(8)));
        assert_eq!(parse_line(b"6 4FECA 00"), Err(LineError::DataPage(4)));
        assert_eq!(
            parse_line(b"6 0FECA 00 ZZ"),
            Err(LineError::NotHex { at: 11 })
        );
        assert_eq!(
            parse_line(b"6 0FECA 00 00 11 22 33 44 55 66 77 88"),
            Err(LineError::TooLong { bytes: 9 })
        );
        assert!(matches!(
            parse_line(&[b'1'; 200]),
            Err(LineError::TooLong { .. })
        ));
        assert_eq!(parse_line(b"NO DATA"), Err(LineError::NotHex { at: 0 }));
    }
}
