//! One data line of an ELM327 reply, read according to the headers / DLC / protocol settings
//! (ELM327 data sheet, "Interpreting trouble codes", "Multiline responses", "CAN messages and
//! headers", "AT CAF").

use heapless::Vec;
use nom::{
    IResult, Parser,
    bytes::complete::{tag, take_while, take_while_m_n},
    combinator::{all_consuming, map},
    sequence::{preceded, terminated},
};
use obd_wire::CanId;

use crate::hex::{digit_value, is_hex};
use crate::protocol::Family;

/// The most data bytes one reply line may carry (a CAN frame has 8, a J1850 / KWP message at
/// most 12 with header and check byte; clones that print reassembled lines need more).
pub const MAX_LINE_BYTES: usize = 64;

/// How the adapter was set up to print lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineFormat {
    /// Which framing the bus protocol uses.
    pub family: Family,
    /// `AT H1`: headers (CAN ID or the 3 K-line / J1850 header bytes) shown.
    pub headers: bool,
    /// `AT D1`: with headers on, the CAN DLC digit follows the CAN ID.
    pub dlc: bool,
}

/// The header that starts a line printed with `AT H1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Header {
    /// A CAN identifier (11-bit as 3 hex digits, 29-bit as 4 bytes).
    Can(CanId),
    /// J1850 / ISO 9141-2 / ISO 14230-4 header bytes: priority or format byte, target, source.
    NonCan {
        /// Priority / format byte (ISO 14230-4 puts the length in its low 6 bits).
        format: u8,
        /// Target address (0x6B for OBD responses, 0xF1 for KWP's tester).
        target: u8,
        /// Source address: the answering ECU.
        source: u8,
    },
}

/// One data line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DataLine {
    /// A frame or message: optional header, the bytes after it, and for non-CAN lines with
    /// headers the trailing check byte (checksum or CRC).
    Frame {
        /// The header when `AT H1` is on.
        header: Option<Header>,
        /// Data bytes (on CAN with headers on or `CAF0` the PCI bytes are included).
        bytes: Vec<u8, MAX_LINE_BYTES>,
        /// The check byte the adapter shows last on non-CAN lines with headers on.
        check: Option<u8>,
    },
    /// `014`: headers-off CAN multi-frame reply, the message length in bytes (12-bit hex).
    Length(u16),
    /// `0: 49 02 01 ...`: one segment of a headers-off CAN multi-frame reply.
    Segment {
        /// The segment index digit (0-F, wraps).
        index: u8,
        /// The segment's bytes.
        bytes: Vec<u8, MAX_LINE_BYTES>,
    },
}

/// Why a data line could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataError {
    /// A character that is neither a hex digit nor a space.
    NotHex,
    /// An odd number of hex digits where whole bytes were expected.
    OddDigits,
    /// More than [`MAX_LINE_BYTES`] bytes.
    TooLong,
    /// Fewer digits than the header needs, or no data after it.
    Short,
}

impl core::fmt::Display for DataError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            DataError::NotHex => "a reply line holds characters that are not hex digits",
            DataError::OddDigits => "a reply line has an odd number of hex digits (half a byte)",
            DataError::TooLong => "a reply line is longer than any OBD frame",
            DataError::Short => "a reply line is shorter than its header",
        })
    }
}

type Res<'a, T> = IResult<&'a [u8], T>;

fn spaces(i: &[u8]) -> Res<'_, &[u8]> {
    take_while(|c| c == b' ').parse(i)
}

/// The `n:` prefix of a multi-frame segment line.
fn segment_prefix(i: &[u8]) -> Res<'_, u8> {
    map(
        terminated(
            take_while_m_n(1, 1, is_hex),
            preceded(spaces, tag(&b":"[..])),
        ),
        |d: &[u8]| digit_value(d[0]).unwrap_or(0),
    )
    .parse(i)
}

/// The hex digits of a line with the spaces removed (`AT S0` and `AT S1` read alike).
fn digits(i: &[u8]) -> Result<Vec<u8, { 2 * MAX_LINE_BYTES + 8 }>, DataError> {
    let (_, body) = all_consuming(take_while(|c: u8| is_hex(c) || c == b' '))
        .parse(i)
        .map_err(|_: nom::Err<nom::error::Error<&[u8]>>| DataError::NotHex)?;
    let mut out = Vec::new();
    for c in body.iter().filter(|c| **c != b' ') {
        out.push(digit_value(*c).unwrap_or(0))
            .map_err(|_| DataError::TooLong)?;
    }
    Ok(out)
}

fn bytes_of(d: &[u8]) -> Result<Vec<u8, MAX_LINE_BYTES>, DataError> {
    if d.len() % 2 != 0 {
        return Err(DataError::OddDigits);
    }
    let mut out = Vec::new();
    for pair in d.chunks(2) {
        out.push(pair[0] << 4 | pair[1])
            .map_err(|_| DataError::TooLong)?;
    }
    Ok(out)
}

fn value_of(d: &[u8]) -> u32 {
    d.iter().fold(0u32, |acc, x| acc << 4 | *x as u32)
}

/// Read one (trimmed) data line (ELM327 data sheet, "CAN messages and headers").
pub fn parse_data_line(line: &[u8], fmt: &LineFormat) -> Result<DataLine, DataError> {
    if let Ok((rest, index)) = segment_prefix(line) {
        let d = digits(rest)?;
        return Ok(DataLine::Segment {
            index,
            bytes: bytes_of(&d)?,
        });
    }
    let d = digits(line)?;
    if d.is_empty() {
        return Err(DataError::Short);
    }
    let is_can = fmt.family != Family::NonCan;
    if is_can && !fmt.headers && d.len() == 3 {
        return Ok(DataLine::Length(value_of(&d) as u16));
    }
    if !fmt.headers {
        return Ok(DataLine::Frame {
            header: None,
            bytes: bytes_of(&d)?,
            check: None,
        });
    }
    match fmt.family {
        Family::Can11 | Family::Can29 => {
            let id_digits = if fmt.family == Family::Can11 { 3 } else { 8 };
            let dlc_digits = usize::from(fmt.dlc);
            if d.len() < id_digits + dlc_digits {
                return Err(DataError::Short);
            }
            let raw = value_of(&d[..id_digits]);
            let id = if fmt.family == Family::Can11 {
                CanId::standard(raw as u16)
            } else {
                CanId::extended(raw)
            }
            .ok_or(DataError::Short)?;
            let bytes = bytes_of(&d[id_digits + dlc_digits..])?;
            if bytes.is_empty() {
                return Err(DataError::Short);
            }
            Ok(DataLine::Frame {
                header: Some(Header::Can(id)),
                bytes,
                check: None,
            })
        }
        Family::NonCan => {
            let all = bytes_of(&d)?;
            if all.len() < 5 {
                return Err(DataError::Short);
            }
            let (format, target, source) = (all[0], all[1], all[2]);
            // ISO 14230-4: a format byte with length bits 0 is followed by a length byte.
            let start = if format & 0x80 != 0 && format & 0x3F == 0 {
                4
            } else {
                3
            };
            if all.len() < start + 1 {
                return Err(DataError::Short);
            }
            // ISO 14230-2 §4.1: a format byte with bit 7 set (physical or functional address
            // mode) carries the data length in its low 6 bits (or, when they are 0, in the
            // length byte). A line exactly that long has no check byte: some clones print
            // KWP frames with headers but leave the checksum out.
            let announced = (format & 0x80 != 0).then(|| {
                if format & 0x3F != 0 {
                    (format & 0x3F) as usize
                } else {
                    all[3] as usize
                }
            });
            let checked = announced != Some(all.len() - start);
            if checked && all.len() < start + 2 {
                return Err(DataError::Short);
            }
            let end = if checked { all.len() - 1 } else { all.len() };
            let mut bytes = Vec::new();
            bytes
                .extend_from_slice(&all[start..end])
                .map_err(|_| DataError::TooLong)?;
            Ok(DataLine::Frame {
                header: Some(Header::NonCan {
                    format,
                    target,
                    source,
                }),
                bytes,
                check: if checked { all.last().copied() } else { None },
            })
        }
    }
}

/// Every hex byte of a non-CAN line with headers, check byte included, for verification.
pub fn raw_bytes(line: &[u8]) -> Result<Vec<u8, MAX_LINE_BYTES>, DataError> {
    bytes_of(&digits(line)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAN11_H: LineFormat = LineFormat {
        family: Family::Can11,
        headers: true,
        dlc: false,
    };

    #[test]
    fn can11_with_and_without_spaces() {
        for line in [&b"7E8 06 41 00 BE 3F A8 13"[..], b"7E8064100BE3FA813"] {
            let DataLine::Frame { header, bytes, .. } = parse_data_line(line, &CAN11_H).unwrap()
            else {
                panic!("not a frame")
            };
            assert_eq!(header, Some(Header::Can(CanId::Standard(0x7E8))));
            assert_eq!(&bytes[..], &[0x06, 0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13]);
        }
    }

    #[test]
    fn can29_and_dlc() {
        let fmt = LineFormat {
            family: Family::Can29,
            headers: true,
            dlc: true,
        };
        let DataLine::Frame { header, bytes, .. } =
            parse_data_line(b"18 DA F1 10 8 03 41 0D 32 AA AA AA AA", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!(header, Some(Header::Can(CanId::Extended(0x18DA_F110))));
        assert_eq!(bytes[..4], [0x03, 0x41, 0x0D, 0x32]);
    }

    #[test]
    fn kline_header_and_checksum() {
        let fmt = LineFormat {
            family: Family::NonCan,
            headers: true,
            dlc: false,
        };
        let DataLine::Frame {
            header,
            bytes,
            check,
        } = parse_data_line(b"48 6B 10 41 00 BE 3F A8 13 BC", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!(
            header,
            Some(Header::NonCan {
                format: 0x48,
                target: 0x6B,
                source: 0x10
            })
        );
        assert_eq!(&bytes[..], &[0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13]);
        assert_eq!(check, Some(0xBC));
    }

    #[test]
    fn kwp_frame_without_check_byte_is_read_by_its_length() {
        let fmt = LineFormat {
            family: Family::NonCan,
            headers: true,
            dlc: false,
        };
        // Format byte 0x83: three data bytes follow the addresses, and nothing else.
        let DataLine::Frame { bytes, check, .. } =
            parse_data_line(b"83 F1 10 41 0D 32", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!((&bytes[..], check), (&[0x41, 0x0D, 0x32][..], None));
        // The same frame with its checksum keeps it.
        let DataLine::Frame { bytes, check, .. } =
            parse_data_line(b"83 F1 10 41 0D 32 04", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!((&bytes[..], check), (&[0x41, 0x0D, 0x32][..], Some(0x04)));
        // ISO 9141-2 headers (48 6B ..) carry no length: the last byte is the checksum.
        let DataLine::Frame { check, .. } = parse_data_line(b"48 6B 10 41 0D 32 43", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!(check, Some(0x43));
    }

    #[test]
    fn multiframe_headers_off_forms() {
        let fmt = LineFormat {
            family: Family::Can11,
            headers: false,
            dlc: false,
        };
        assert_eq!(parse_data_line(b"014", &fmt), Ok(DataLine::Length(0x14)));
        let DataLine::Segment { index, bytes } =
            parse_data_line(b"1: 47 50 30 30 52 35 35", &fmt).unwrap()
        else {
            panic!()
        };
        assert_eq!((index, bytes.len()), (1, 7));
        assert_eq!(
            parse_data_line(b"2:4750", &fmt)
                .map(|l| matches!(l, DataLine::Segment { index: 2, .. })),
            Ok(true)
        );
    }

    #[test]
    fn garbage_is_typed() {
        assert_eq!(parse_data_line(b"41 0G", &CAN11_H), Err(DataError::NotHex));
        assert_eq!(
            parse_data_line(b"7E8 0", &CAN11_H),
            Err(DataError::OddDigits)
        );
        assert_eq!(parse_data_line(b"7E", &CAN11_H), Err(DataError::Short));
    }
}
