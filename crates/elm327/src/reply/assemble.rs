//! A whole reply (every line up to the `>` prompt) assembled into one message per ECU
//! response: ISO 15765-2 PCI decoding for CAN lines that show it, the headers-off
//! multi-frame form, J1850 / K-line header and check byte (ELM327 data sheet, "Multiline
//! responses", "CAN messages and headers"; ISO 15765-2 §9.6; ISO 14230-2 §4.6).

use heapless::Vec;

use super::data::{DataError, DataLine, Header, LineFormat, parse_data_line, raw_bytes};
use super::lines;
use super::status::{AdapterError, Line, classify};
use crate::protocol::{Family, Protocol};

/// The most messages one reply is assembled into (ECUs on CAN, messages on K-line).
pub const MAX_MESSAGES: usize = 16;
/// The longest message kept (J1979 replies are far shorter than ISO-TP's 4095 limit).
pub const MAX_MESSAGE: usize = 512;

/// How the adapter prints replies: what the host set up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplyFormat {
    /// The bus protocol in use.
    pub protocol: Protocol,
    /// `AT H1`.
    pub headers: bool,
    /// `AT CAF1` (the default): PCI bytes hidden with headers off.
    pub caf: bool,
    /// `AT D1`: DLC digit after CAN IDs.
    pub dlc: bool,
}

/// One assembled response message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    /// Who sent it, when headers are on.
    pub source: Option<Header>,
    /// The service data (e.g. `41 00 BE 3F A8 13`), PCI and check bytes removed.
    pub data: Vec<u8, MAX_MESSAGE>,
}

/// Why a reply could not be read as data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyError {
    /// The adapter printed an error message.
    Adapter(AdapterError),
    /// A line is not a data line.
    Line(DataError),
    /// No data line at all.
    Empty,
    /// More than [`MAX_MESSAGES`] messages.
    TooManyMessages,
    /// A message longer than [`MAX_MESSAGE`], or longer than its length announced.
    MessageTooLong,
    /// An ISO-TP PCI byte that is not single, first or consecutive frame, or a length the
    /// frame does not hold.
    BadPci,
    /// A consecutive frame or segment out of sequence, or without a first frame.
    Sequence,
    /// A multi-frame message ended before its announced length.
    Incomplete,
    /// A K-line checksum or J1850 CRC that does not match.
    Checksum,
}

impl core::fmt::Display for ReplyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReplyError::Adapter(e) => write!(f, "the adapter answered {}", e.text()),
            ReplyError::Line(e) => write!(f, "{e}"),
            ReplyError::Empty => f.write_str("the reply holds no data line"),
            ReplyError::TooManyMessages => f.write_str("the reply holds more than 16 messages"),
            ReplyError::MessageTooLong => {
                f.write_str("a message is longer than announced (or than 512 bytes)")
            }
            ReplyError::BadPci => f.write_str(
                "a CAN frame's ISO 15765-2 PCI byte is not single, first or consecutive frame",
            ),
            ReplyError::Sequence => {
                f.write_str("an ISO 15765-2 consecutive frame is out of sequence")
            }
            ReplyError::Incomplete => {
                f.write_str("a multi-frame message ended before its announced length")
            }
            ReplyError::Checksum => f.write_str(
                "a K-line checksum (ISO 9141-2 / ISO 14230-4) or J1850 CRC does not match",
            ),
        }
    }
}

impl From<DataError> for ReplyError {
    fn from(e: DataError) -> Self {
        ReplyError::Line(e)
    }
}

/// An assembled reply: one [`Message`] per response.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Response {
    /// Messages in the order their first line arrived.
    pub messages: Vec<Message, MAX_MESSAGES>,
}

impl Response {
    /// Drops a message that repeats an earlier one byte for byte from the same named sender
    /// (some ECUs send their answer twice); messages without a header are all kept, since two
    /// ECUs may answer the same bytes.
    pub fn drop_repeats(&mut self) {
        let mut i = 0;
        while i < self.messages.len() {
            let m = &self.messages[i];
            let repeat = m.source.is_some()
                && self.messages[..i]
                    .iter()
                    .any(|k| k.source == m.source && k.data == m.data);
            if repeat {
                self.messages.remove(i);
            } else {
                i += 1;
            }
        }
    }
}

struct Open {
    slot: usize,
    expected: usize,
    next_seq: u8,
}

/// ISO 9141-2 / ISO 14230-4 checksum: the sum of all bytes modulo 256.
pub fn sum_check(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b))
}

/// SAE J1850 CRC-8 (polynomial 0x1D, initial 0xFF, inverted result).
pub fn j1850_crc(bytes: &[u8]) -> u8 {
    let mut crc = 0xFFu8;
    for b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x1D
            } else {
                crc << 1
            };
        }
    }
    !crc
}

struct Builder {
    resp: Response,
    open: Vec<Open, MAX_MESSAGES>,
}

impl Builder {
    fn new_message(&mut self, source: Option<Header>, data: &[u8]) -> Result<usize, ReplyError> {
        let mut m = Message {
            source,
            data: Vec::new(),
        };
        m.data
            .extend_from_slice(data)
            .map_err(|_| ReplyError::MessageTooLong)?;
        self.resp
            .messages
            .push(m)
            .map_err(|_| ReplyError::TooManyMessages)?;
        Ok(self.resp.messages.len() - 1)
    }

    fn open(&mut self, slot: usize, expected: usize) -> Result<(), ReplyError> {
        if expected > MAX_MESSAGE {
            return Err(ReplyError::MessageTooLong);
        }
        self.open
            .push(Open {
                slot,
                expected,
                next_seq: 1,
            })
            .map_err(|_| ReplyError::TooManyMessages)
    }

    /// Continue the open message of `source` (headers on) or the latest one (headers off).
    fn continue_with(
        &mut self,
        source: Option<Header>,
        seq: u8,
        bytes: &[u8],
    ) -> Result<(), ReplyError> {
        let pos = match source {
            Some(_) => self
                .open
                .iter()
                .rposition(|o| self.resp.messages[o.slot].source == source),
            None => self.open.len().checked_sub(1),
        }
        .ok_or(ReplyError::Sequence)?;
        let o = &mut self.open[pos];
        if seq != o.next_seq & 0x0F {
            return Err(ReplyError::Sequence);
        }
        o.next_seq = o.next_seq.wrapping_add(1);
        let msg = &mut self.resp.messages[o.slot].data;
        let take = bytes.len().min(o.expected.saturating_sub(msg.len()));
        msg.extend_from_slice(&bytes[..take])
            .map_err(|_| ReplyError::MessageTooLong)?;
        if msg.len() >= o.expected {
            self.open.remove(pos);
        }
        Ok(())
    }

    fn can_frame(&mut self, source: Option<Header>, b: &[u8]) -> Result<(), ReplyError> {
        let pci = *b.first().ok_or(ReplyError::BadPci)?;
        match pci >> 4 {
            0 => {
                let len = (pci & 0x0F) as usize;
                if len == 0 || b.len() < 1 + len {
                    return Err(ReplyError::BadPci);
                }
                self.new_message(source, &b[1..1 + len]).map(|_| ())
            }
            1 => {
                if b.len() < 2 {
                    return Err(ReplyError::BadPci);
                }
                let len = ((pci & 0x0F) as usize) << 8 | b[1] as usize;
                if len < 7 {
                    return Err(ReplyError::BadPci);
                }
                let first = &b[2..b.len().min(2 + len)];
                let slot = self.new_message(source, first)?;
                self.open(slot, len)
            }
            2 => self.continue_with(source, pci & 0x0F, &b[1..]),
            _ => Err(ReplyError::BadPci),
        }
    }
}

/// Assemble every line of `reply` (echo already removed) into messages.
///
/// Status lines (`SEARCHING...`, `BUS INIT: ...OK`) are skipped; an error message makes the
/// whole reply that error.
pub fn parse_response(reply: &[u8], fmt: &ReplyFormat) -> Result<Response, ReplyError> {
    let family = fmt.protocol.family();
    let line_fmt = LineFormat {
        family,
        headers: fmt.headers,
        dlc: fmt.dlc,
    };
    if let Some(e) = super::status::wrapped_error(reply) {
        return Err(ReplyError::Adapter(e));
    }
    let pci_visible = family != Family::NonCan && (fmt.headers || !fmt.caf);
    let mut b = Builder {
        resp: Response::default(),
        open: Vec::new(),
    };
    for line in lines(reply) {
        let text = match classify(line) {
            Line::Searching | Line::BusInit | Line::BusInitOk | Line::Ok => continue,
            Line::Error(e) => return Err(ReplyError::Adapter(e)),
            Line::Other(t) => t,
        };
        match parse_data_line(text, &line_fmt)? {
            DataLine::Frame {
                header,
                bytes,
                check,
            } => {
                if pci_visible {
                    b.can_frame(header, &bytes)?;
                    continue;
                }
                if let Some(check) = check {
                    let raw = raw_bytes(text)?;
                    let body = &raw[..raw.len() - 1];
                    let want = match fmt.protocol {
                        Protocol::J1850Pwm | Protocol::J1850Vpw => j1850_crc(body),
                        _ => sum_check(body),
                    };
                    if want != check {
                        return Err(ReplyError::Checksum);
                    }
                }
                b.new_message(header, &bytes)?;
            }
            DataLine::Length(len) => {
                let slot = b.new_message(None, &[])?;
                b.open(slot, len as usize)?;
                if let Some(o) = b.open.last_mut() {
                    o.next_seq = 0;
                }
            }
            DataLine::Segment { index, bytes } => b.continue_with(None, index, &bytes)?,
        }
    }
    if !b.open.is_empty() {
        return Err(ReplyError::Incomplete);
    }
    if b.resp.messages.is_empty() {
        return Err(ReplyError::Empty);
    }
    Ok(b.resp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_wire::CanId;

    fn fmt(protocol: Protocol, headers: bool, caf: bool) -> ReplyFormat {
        ReplyFormat {
            protocol,
            headers,
            caf,
            dlc: false,
        }
    }

    const VIN: &[u8] = b"\x49\x02\x011D4GP00R55B123456";

    #[test]
    fn headers_off_multiframe_vin() {
        let reply =
            b"014\r0: 49 02 01 31 44 34\r1: 47 50 30 30 52 35 35\r2: 42 31 32 33 34 35 36\r\r";
        let r = parse_response(reply, &fmt(Protocol::Can11_500, false, true)).unwrap();
        assert_eq!(r.messages.len(), 1);
        assert_eq!(&r.messages[0].data[..], VIN);
    }

    #[test]
    fn headers_on_two_ecus_interleaved() {
        let reply = b"7E8 10 14 49 02 01 31 44 34\r7E9 03 41 00 00\r7E8 21 47 50 30 30 52 35 35\r7E8 22 42 31 32 33 34 35 36\r";
        let r = parse_response(reply, &fmt(Protocol::Can11_500, true, true)).unwrap();
        assert_eq!(r.messages.len(), 2);
        assert_eq!(&r.messages[0].data[..], VIN);
        assert_eq!(
            r.messages[1].source,
            Some(Header::Can(CanId::Standard(0x7E9)))
        );
        assert_eq!(&r.messages[1].data[..], &[0x41, 0x00, 0x00]);
    }

    #[test]
    fn caf_off_shows_pci_and_padding() {
        let reply = b"06 41 00 BE 3F A8 13 00\r";
        let r = parse_response(reply, &fmt(Protocol::Can11_500, false, false)).unwrap();
        assert_eq!(
            &r.messages[0].data[..],
            &[0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13]
        );
    }

    #[test]
    fn kline_checksum_checked() {
        let good = b"48 6B 10 41 00 BE 3F A8 13 BC\r";
        let p = fmt(Protocol::Iso9141, true, true);
        let sum = sum_check(&[0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13]);
        assert_eq!(sum, 0xBC);
        assert_eq!(parse_response(good, &p).unwrap().messages.len(), 1);
        assert_eq!(
            parse_response(b"48 6B 10 41 00 BE 3F A8 13 BD\r", &p),
            Err(ReplyError::Checksum)
        );
    }

    #[test]
    fn errors_and_incomplete() {
        let p = fmt(Protocol::Can11_500, false, true);
        assert_eq!(
            parse_response(b"SEARCHING...\rUNABLE TO CONNECT\r", &p),
            Err(ReplyError::Adapter(AdapterError::UnableToConnect))
        );
        assert_eq!(
            parse_response(b"014\r0: 49 02 01 31 44 34\r", &p),
            Err(ReplyError::Incomplete)
        );
        assert_eq!(
            parse_response(b"014\r1: 49 02 01 31 44 34\r", &p),
            Err(ReplyError::Sequence)
        );
        assert_eq!(parse_response(b"\r\r", &p), Err(ReplyError::Empty));
    }
}
