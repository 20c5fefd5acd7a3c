//! The K-line frame grammar shared by tester and ECU: the ISO 9141-2 §6 three-byte header
//! (which ISO 14230-2 §4.1 calls the CARB exception mode, format bits `01`) and the
//! ISO 14230-2 §4.1 format-byte header, followed by data and an 8-bit sum checksum.

use crate::checksum::checksum;

/// Largest data field ISO 14230-2 §4.1 allows (separate length byte): 255 bytes.
pub const MAX_DATA: usize = 255;
/// Largest data field of an ISO 9141-2 §6 / SAE J1979 §5.2 frame: 7 bytes.
pub const MAX_ISO9141_DATA: usize = 7;
/// Largest data length the ISO 14230-2 §4.1 format byte itself can carry: 63 bytes.
pub const MAX_FORMAT_LEN: usize = 63;
/// Largest encoded frame: format, target, source, length, 255 data bytes, checksum.
pub const MAX_FRAME: usize = 4 + MAX_DATA + 1;

/// ISO 9141-2 §6 / SAE J1979 §5.2.1: request header byte 1 (priority / type).
pub const ISO9141_REQUEST_PRIORITY: u8 = 0x68;
/// ISO 9141-2 §6 / SAE J1979 §5.2.1: request header byte 2 (functional target).
pub const ISO9141_REQUEST_TARGET: u8 = 0x6A;
/// ISO 9141-2 §6 / SAE J1979 §5.2.1: response header byte 1.
pub const ISO9141_RESPONSE_PRIORITY: u8 = 0x48;
/// ISO 9141-2 §6 / SAE J1979 §5.2.1: response header byte 2.
pub const ISO9141_RESPONSE_TARGET: u8 = 0x6B;
/// SAE J1979 §5.2.1 / ISO 14230-4 §5.2: the external test equipment's address.
pub const TESTER_ADDRESS: u8 = 0xF1;
/// ISO 14230-4 §5.2: the functional address of all OBD ECUs (also the 5-baud address
/// of ISO 9141-2 §5.2.2).
pub const OBD_FUNCTIONAL_ADDRESS: u8 = 0x33;

/// The address mode bits A1 A0 of the ISO 14230-2 §4.1.1 format byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KwpAddressing {
    /// `00`: no address bytes in the header.
    None,
    /// `10`: physical addressing, with target and source bytes.
    Physical {
        /// Target address.
        target: u8,
        /// Source address.
        source: u8,
    },
    /// `11`: functional addressing, with target and source bytes.
    Functional {
        /// Target (functional) address.
        target: u8,
        /// Source address.
        source: u8,
    },
}

/// A frame header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Header {
    /// ISO 9141-2 §6 three-byte header (ISO 14230-2 §4.1.1 format bits `01`, CARB mode):
    /// priority/type, target, source. The data length is not encoded: the frame ends
    /// when the line goes quiet for longer than P1 max.
    Iso9141 {
        /// Byte 1: `0x68` for a request, `0x48` for a response.
        priority: u8,
        /// Byte 2: `0x6A` for a request, `0x6B` for a response.
        target: u8,
        /// Byte 3: `0xF1` (tester) or the responding ECU's address.
        source: u8,
    },
    /// ISO 14230-2 §4.1 format-byte header.
    Kwp {
        /// Address mode and addresses.
        addressing: KwpAddressing,
        /// Whether the length travels in a separate length byte (format length bits 0)
        /// rather than in the format byte.
        length_byte: bool,
    },
}

impl Header {
    /// The ISO 9141-2 §6 / SAE J1979 §5.2.1 request header `68 6A F1`.
    pub const ISO9141_REQUEST: Header = Header::Iso9141 {
        priority: ISO9141_REQUEST_PRIORITY,
        target: ISO9141_REQUEST_TARGET,
        source: TESTER_ADDRESS,
    };

    /// The ISO 14230-4 §5.2 functional request header `Cx 33 F1`.
    pub const KWP_REQUEST: Header = Header::Kwp {
        addressing: KwpAddressing::Functional {
            target: OBD_FUNCTIONAL_ADDRESS,
            source: TESTER_ADDRESS,
        },
        length_byte: false,
    };

    /// The ISO 9141-2 §6 response header `48 6B src`.
    pub const fn iso9141_response(source: u8) -> Header {
        Header::Iso9141 {
            priority: ISO9141_RESPONSE_PRIORITY,
            target: ISO9141_RESPONSE_TARGET,
            source,
        }
    }

    /// The ISO 14230-4 §5.2 response header `8x F1 src` (physical, to the tester).
    pub const fn kwp_response(source: u8) -> Header {
        Header::Kwp {
            addressing: KwpAddressing::Physical {
                target: TESTER_ADDRESS,
                source,
            },
            length_byte: false,
        }
    }

    /// The source address, if the header carries one.
    pub const fn source(&self) -> Option<u8> {
        match *self {
            Header::Iso9141 { source, .. } => Some(source),
            Header::Kwp {
                addressing:
                    KwpAddressing::Physical { source, .. } | KwpAddressing::Functional { source, .. },
                ..
            } => Some(source),
            Header::Kwp { .. } => None,
        }
    }

    /// The target address, if the header carries one.
    pub const fn target(&self) -> Option<u8> {
        match *self {
            Header::Iso9141 { target, .. } => Some(target),
            Header::Kwp {
                addressing:
                    KwpAddressing::Physical { target, .. } | KwpAddressing::Functional { target, .. },
                ..
            } => Some(target),
            Header::Kwp { .. } => None,
        }
    }
}

/// Why bytes are not a valid frame, or a frame cannot be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// No bytes at all.
    Empty,
    /// Fewer bytes than the header requires (ISO 14230-2 §4.1: header, data, checksum).
    Truncated {
        /// Bytes the header says the frame has (at least).
        needed: usize,
        /// Bytes received.
        got: usize,
    },
    /// More bytes than the format/length byte declares (ISO 14230-2 §4.1.2).
    BadLength {
        /// Frame length the header declares.
        declared: usize,
        /// Bytes received.
        got: usize,
    },
    /// The data field is empty (ISO 14230-2 §4.1.2: length 0 with a length byte of 0,
    /// or an ISO 9141-2 frame with a header and checksum only).
    NoData,
    /// More data than the header form carries (7 for ISO 9141-2 §6, 255 for ISO 14230).
    TooLong {
        /// Data bytes given.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The last byte is not the 8-bit sum of the others (ISO 9141-2 §6 / ISO 14230-2 §4.3).
    BadChecksum {
        /// Sum computed over the frame.
        computed: u8,
        /// Checksum byte received.
        received: u8,
    },
    /// The output buffer is smaller than the encoded frame.
    BufferTooSmall {
        /// Bytes the frame needs.
        needed: usize,
    },
}

/// A decoded frame borrowing its data from the received bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The header.
    pub header: Header,
    /// The data field (service identifier first), without header and checksum.
    pub data: &'a [u8],
}

/// What the first bytes of a frame say about its total length (ISO 14230-2 §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameLength {
    /// More bytes are needed to know.
    Unknown,
    /// The whole frame, checksum included, is this many bytes.
    Known(usize),
    /// An ISO 9141-2 header: the frame ends at the first gap longer than P1 max, and has
    /// at most this many bytes.
    UntilGap {
        /// The longest frame the header form allows.
        max: usize,
    },
}

/// Header length and declared data length from the first bytes of a frame, ISO 14230-2
/// §4.1.1 (format byte A1 A0 L5..L0, optional target, source and length bytes).
pub fn frame_length(prefix: &[u8]) -> FrameLength {
    let Some(&fmt) = prefix.first() else {
        return FrameLength::Unknown;
    };
    let mode = fmt >> 6;
    if mode == 0b01 {
        return FrameLength::UntilGap {
            max: 3 + MAX_ISO9141_DATA + 1,
        };
    }
    let addr_len = if mode == 0b00 { 0 } else { 2 };
    let len = (fmt & 0x3F) as usize;
    if len != 0 {
        return FrameLength::Known(1 + addr_len + len + 1);
    }
    match prefix.get(1 + addr_len) {
        Some(&l) => FrameLength::Known(1 + addr_len + 1 + l as usize + 1),
        None => FrameLength::Unknown,
    }
}

/// Decodes one complete frame, ISO 9141-2 §6 / ISO 14230-2 §4. `bytes` is exactly one
/// frame, checksum included.
pub fn decode(bytes: &[u8]) -> Result<Frame<'_>, FrameError> {
    let (&fmt, _) = bytes.split_first().ok_or(FrameError::Empty)?;
    let mode = fmt >> 6;
    let (header, data_start, data_len) = if mode == 0b01 {
        if bytes.len() < 4 {
            return Err(FrameError::Truncated {
                needed: 5,
                got: bytes.len(),
            });
        }
        let data_len = bytes.len() - 4;
        if data_len == 0 {
            return Err(FrameError::NoData);
        }
        if data_len > MAX_ISO9141_DATA {
            return Err(FrameError::TooLong {
                len: data_len,
                max: MAX_ISO9141_DATA,
            });
        }
        let header = Header::Iso9141 {
            priority: bytes[0],
            target: bytes[1],
            source: bytes[2],
        };
        (header, 3, data_len)
    } else {
        let addr_len = if mode == 0b00 { 0 } else { 2 };
        let in_fmt = (fmt & 0x3F) as usize;
        let length_byte = in_fmt == 0;
        let hdr_len = 1 + addr_len + usize::from(length_byte);
        if bytes.len() < hdr_len {
            return Err(FrameError::Truncated {
                needed: hdr_len + 2,
                got: bytes.len(),
            });
        }
        let data_len = if length_byte {
            bytes[hdr_len - 1] as usize
        } else {
            in_fmt
        };
        if data_len == 0 {
            return Err(FrameError::NoData);
        }
        let total = hdr_len + data_len + 1;
        if bytes.len() < total {
            return Err(FrameError::Truncated {
                needed: total,
                got: bytes.len(),
            });
        }
        if bytes.len() > total {
            return Err(FrameError::BadLength {
                declared: total,
                got: bytes.len(),
            });
        }
        let addressing = match mode {
            0b00 => KwpAddressing::None,
            0b10 => KwpAddressing::Physical {
                target: bytes[1],
                source: bytes[2],
            },
            _ => KwpAddressing::Functional {
                target: bytes[1],
                source: bytes[2],
            },
        };
        (
            Header::Kwp {
                addressing,
                length_byte,
            },
            hdr_len,
            data_len,
        )
    };
    let (body, cs) = bytes.split_at(bytes.len() - 1);
    let computed = checksum(body);
    if computed != cs[0] {
        return Err(FrameError::BadChecksum {
            computed,
            received: cs[0],
        });
    }
    Ok(Frame {
        header,
        data: &bytes[data_start..data_start + data_len],
    })
}

impl Frame<'_> {
    /// Encodes the frame into `out` and returns its length, ISO 9141-2 §6 /
    /// ISO 14230-2 §4. A KWP header without `length_byte` still uses a length byte when
    /// the data exceeds the 63 bytes the format byte can carry.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, FrameError> {
        let n = self.data.len();
        if n == 0 {
            return Err(FrameError::NoData);
        }
        let mut hdr = [0u8; 4];
        let hdr_len = match self.header {
            Header::Iso9141 {
                priority,
                target,
                source,
            } => {
                if n > MAX_ISO9141_DATA {
                    return Err(FrameError::TooLong {
                        len: n,
                        max: MAX_ISO9141_DATA,
                    });
                }
                hdr[..3].copy_from_slice(&[priority, target, source]);
                3
            }
            Header::Kwp {
                addressing,
                length_byte,
            } => {
                if n > MAX_DATA {
                    return Err(FrameError::TooLong {
                        len: n,
                        max: MAX_DATA,
                    });
                }
                let use_len_byte = length_byte || n > MAX_FORMAT_LEN;
                let len_bits = if use_len_byte { 0 } else { n as u8 };
                let mut i = 1;
                hdr[0] = match addressing {
                    KwpAddressing::None => len_bits,
                    KwpAddressing::Physical { target, source } => {
                        hdr[1] = target;
                        hdr[2] = source;
                        i = 3;
                        0x80 | len_bits
                    }
                    KwpAddressing::Functional { target, source } => {
                        hdr[1] = target;
                        hdr[2] = source;
                        i = 3;
                        0xC0 | len_bits
                    }
                };
                if use_len_byte {
                    hdr[i] = n as u8;
                    i += 1;
                }
                i
            }
        };
        let total = hdr_len + n + 1;
        if out.len() < total {
            return Err(FrameError::BufferTooSmall { needed: total });
        }
        out[..hdr_len].copy_from_slice(&hdr[..hdr_len]);
        out[hdr_len..hdr_len + n].copy_from_slice(self.data);
        out[total - 1] = checksum(&out[..total - 1]);
        Ok(total)
    }

    /// Encodes the frame into a bounded vector (see [`Frame::encode`]).
    pub fn to_vec(&self) -> Result<heapless::Vec<u8, MAX_FRAME>, FrameError> {
        let mut buf = [0u8; MAX_FRAME];
        let n = self.encode(&mut buf)?;
        let mut v = heapless::Vec::new();
        // `n <= MAX_FRAME` by construction, so this cannot fail.
        let _ = v.extend_from_slice(&buf[..n]);
        Ok(v)
    }
}
