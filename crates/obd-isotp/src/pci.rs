//! The N_PCI wire format: single, first, consecutive and flow control frames
//! (ISO 15765-2 §9.6, Tables 9-20), as a checked view ([`Frame`]) and a parsed [`Repr`].

use crate::stmin::StMin;

/// Largest FF_DL the 12-bit field carries; larger messages use the 32-bit escape
/// (ISO 15765-2 §9.6.3.1).
pub const FF_DL_12BIT_MAX: u32 = 4095;

/// Why a CAN frame's data is not a valid N_PDU (ISO 15765-2 §9.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PciError {
    /// The frame has no data bytes, so no N_PCI.
    Empty,
    /// The N_PCI type nibble is reserved (`0x4..=0xF`, ISO 15765-2 Table 9).
    UnknownType(u8),
    /// The frame is shorter than its N_PCI type needs.
    Truncated {
        /// Bytes the header (and for FF, the whole frame) needs.
        needed: usize,
        /// Bytes present.
        got: usize,
    },
    /// SF_DL is zero, larger than the frame carries, or uses the wrong form for the
    /// frame's CAN_DL (ISO 15765-2 §9.6.2.1, Table 11).
    InvalidSingleFrameLength(u32),
    /// FF_DL is smaller than the minimum for the frame's CAN_DL, or an escape FF_DL
    /// would have fitted the 12-bit field (ISO 15765-2 §9.6.3.1, Table 14).
    InvalidFirstFrameLength(u32),
    /// The flow status nibble is reserved (`0x3..=0xF`, ISO 15765-2 §9.6.5.1, Table 18).
    InvalidFlowStatus(u8),
    /// The output buffer is too small for [`Repr::emit`].
    BufferTooSmall,
    /// The [`Repr`] cannot be encoded (empty or oversized SF, SN above 15, FF too short).
    InvalidRepr,
}

/// The four N_PCI types (ISO 15765-2 Table 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PciType {
    /// Single frame, `0x0`.
    SingleFrame,
    /// First frame, `0x1`.
    FirstFrame,
    /// Consecutive frame, `0x2`.
    ConsecutiveFrame,
    /// Flow control, `0x3`.
    FlowControl,
}

impl PciType {
    /// The type of the high nibble `nibble` (ISO 15765-2 Table 9).
    pub const fn from_nibble(nibble: u8) -> Result<PciType, PciError> {
        match nibble {
            0 => Ok(PciType::SingleFrame),
            1 => Ok(PciType::FirstFrame),
            2 => Ok(PciType::ConsecutiveFrame),
            3 => Ok(PciType::FlowControl),
            n => Err(PciError::UnknownType(n)),
        }
    }
}

/// Flow status of a flow control frame (ISO 15765-2 §9.6.5.1, Table 18).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlowStatus {
    /// `0`: continue to send.
    ContinueToSend,
    /// `1`: wait for another flow control.
    Wait,
    /// `2`: overflow, the message does not fit the receiver's buffer.
    Overflow,
}

impl FlowStatus {
    /// The FS nibble (ISO 15765-2 Table 18).
    pub const fn nibble(self) -> u8 {
        match self {
            FlowStatus::ContinueToSend => 0,
            FlowStatus::Wait => 1,
            FlowStatus::Overflow => 2,
        }
    }
}

/// A read-only view of one CAN frame's data as an N_PDU, checked so that the accessors
/// of its type never index out of range (smoltcp-style `new_checked`).
#[derive(Clone, Copy, Debug)]
pub struct Frame<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Frame<T> {
    /// Wraps `buffer` without checks; accessors may panic on a short buffer.
    pub const fn new_unchecked(buffer: T) -> Self {
        Frame { buffer }
    }

    /// Wraps `buffer` after [`Frame::check_len`].
    pub fn new_checked(buffer: T) -> Result<Self, PciError> {
        let frame = Self::new_unchecked(buffer);
        frame.check_len()?;
        Ok(frame)
    }

    /// Checks the type nibble and that the header of that type is present
    /// (ISO 15765-2 Table 9: SF 1 or 2 bytes, FF 2 or 6 bytes, CF 1, FC 3).
    pub fn check_len(&self) -> Result<(), PciError> {
        let data = self.buffer.as_ref();
        let first = *data.first().ok_or(PciError::Empty)?;
        let needed = match PciType::from_nibble(first >> 4)? {
            PciType::SingleFrame if first & 0x0F == 0 => 2,
            PciType::SingleFrame | PciType::ConsecutiveFrame => 1,
            PciType::FirstFrame if first & 0x0F == 0 && data.get(1) == Some(&0) => 6,
            PciType::FirstFrame => 2,
            PciType::FlowControl => 3,
        };
        if data.len() < needed {
            return Err(PciError::Truncated {
                needed,
                got: data.len(),
            });
        }
        Ok(())
    }

    /// The whole CAN data field (CAN_DL bytes).
    pub fn as_bytes(&self) -> &[u8] {
        self.buffer.as_ref()
    }

    /// Consumes the view, returning the buffer.
    pub fn into_inner(self) -> T {
        self.buffer
    }

    /// The N_PCI type (ISO 15765-2 Table 9).
    pub fn pci_type(&self) -> Result<PciType, PciError> {
        PciType::from_nibble(self.buffer.as_ref()[0] >> 4)
    }

    /// True if this SF or FF uses the escape form (SF_DL in byte 2, or 32-bit FF_DL).
    pub fn is_escape(&self) -> bool {
        let d = self.buffer.as_ref();
        match d[0] >> 4 {
            0 => d[0] & 0x0F == 0,
            1 => d[0] & 0x0F == 0 && d[1] == 0,
            _ => false,
        }
    }

    /// SF_DL of a single frame (ISO 15765-2 Table 10): low nibble, or byte 2 in the escape form.
    pub fn sf_dl(&self) -> u32 {
        let d = self.buffer.as_ref();
        if d[0] & 0x0F == 0 {
            u32::from(d[1])
        } else {
            u32::from(d[0] & 0x0F)
        }
    }

    /// Header length of a single frame: 1, or 2 in the escape form.
    pub fn sf_header_len(&self) -> usize {
        if self.is_escape() { 2 } else { 1 }
    }

    /// FF_DL of a first frame (ISO 15765-2 Table 13): 12 bits, or 32 bits after the escape.
    pub fn ff_dl(&self) -> u32 {
        let d = self.buffer.as_ref();
        if self.is_escape() {
            u32::from_be_bytes([d[2], d[3], d[4], d[5]])
        } else {
            (u32::from(d[0] & 0x0F) << 8) | u32::from(d[1])
        }
    }

    /// Header length of a first frame: 2, or 6 in the escape form.
    pub fn ff_header_len(&self) -> usize {
        if self.is_escape() { 6 } else { 2 }
    }

    /// Sequence number of a consecutive frame (ISO 15765-2 §9.6.4.3).
    pub fn sequence_number(&self) -> u8 {
        self.buffer.as_ref()[0] & 0x0F
    }

    /// Raw flow status nibble of a flow control frame (ISO 15765-2 Table 18).
    pub fn flow_status_nibble(&self) -> u8 {
        self.buffer.as_ref()[0] & 0x0F
    }

    /// Block size byte of a flow control frame (ISO 15765-2 §9.6.5.3).
    pub fn block_size(&self) -> u8 {
        self.buffer.as_ref()[1]
    }

    /// STmin byte of a flow control frame (ISO 15765-2 §9.6.5.4).
    pub fn st_min(&self) -> StMin {
        StMin(self.buffer.as_ref()[2])
    }
}

/// A parsed N_PDU (ISO 15765-2 §9.6). Data slices borrow the CAN frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Repr<'a> {
    /// Single frame: the whole message (SF_DL bytes, padding removed).
    SingleFrame {
        /// The message.
        data: &'a [u8],
    },
    /// First frame: the message length and the first bytes.
    FirstFrame {
        /// FF_DL, the length of the whole message.
        total_len: u32,
        /// The bytes after the header (all of them belong to the message).
        data: &'a [u8],
    },
    /// Consecutive frame: sequence number and data, which may include padding in the
    /// last frame of a message (the receiver knows how much it still needs).
    ConsecutiveFrame {
        /// SN, 0-15.
        sequence_number: u8,
        /// The bytes after the header.
        data: &'a [u8],
    },
    /// Flow control.
    FlowControl {
        /// FS.
        status: FlowStatus,
        /// BS, 0 = no further flow control.
        block_size: u8,
        /// STmin as sent (reserved codes kept; see [`StMin::duration`]).
        st_min: StMin,
    },
}

impl<'a> Repr<'a> {
    /// Parses and validates a frame (ISO 15765-2 §9.6.2-§9.6.5). Lengths are checked
    /// against the frame's CAN_DL (its data length): classic frames (≤ 8 bytes) use the
    /// short SF form only, CAN FD frames above 8 bytes the escape SF form only (Table 11).
    pub fn parse(frame: &Frame<&'a [u8]>) -> Result<Repr<'a>, PciError> {
        frame.check_len()?;
        let d: &'a [u8] = frame.buffer;
        let can_dl = d.len();
        match frame.pci_type()? {
            PciType::SingleFrame => {
                let sf_dl = frame.sf_dl();
                let header = frame.sf_header_len();
                let valid = if can_dl <= 8 {
                    header == 1 && sf_dl >= 1 && (sf_dl as usize) < can_dl
                } else {
                    header == 2 && sf_dl >= 1 && sf_dl as usize <= can_dl - 2
                };
                if !valid {
                    return Err(PciError::InvalidSingleFrameLength(sf_dl));
                }
                Ok(Repr::SingleFrame {
                    data: &d[header..header + sf_dl as usize],
                })
            }
            PciType::FirstFrame => {
                if can_dl < 8 {
                    return Err(PciError::Truncated {
                        needed: 8,
                        got: can_dl,
                    });
                }
                let ff_dl = frame.ff_dl();
                let header = frame.ff_header_len();
                // The smallest message that does not fit a single frame of this CAN_DL.
                let min = if can_dl == 8 { 8 } else { can_dl as u32 - 1 };
                if ff_dl < min || (header == 6 && ff_dl <= FF_DL_12BIT_MAX) {
                    return Err(PciError::InvalidFirstFrameLength(ff_dl));
                }
                let data = &d[header..];
                if data.len() as u64 > u64::from(ff_dl) {
                    return Err(PciError::InvalidFirstFrameLength(ff_dl));
                }
                Ok(Repr::FirstFrame {
                    total_len: ff_dl,
                    data,
                })
            }
            PciType::ConsecutiveFrame => Ok(Repr::ConsecutiveFrame {
                sequence_number: frame.sequence_number(),
                data: &d[1..],
            }),
            PciType::FlowControl => {
                let status = match frame.flow_status_nibble() {
                    0 => FlowStatus::ContinueToSend,
                    1 => FlowStatus::Wait,
                    2 => FlowStatus::Overflow,
                    fs => return Err(PciError::InvalidFlowStatus(fs)),
                };
                Ok(Repr::FlowControl {
                    status,
                    block_size: frame.block_size(),
                    st_min: frame.st_min(),
                })
            }
        }
    }

    /// Bytes [`Repr::emit`] writes (before padding).
    pub fn buffer_len(&self) -> usize {
        match self {
            Repr::SingleFrame { data } if data.len() <= 7 => 1 + data.len(),
            Repr::SingleFrame { data } => 2 + data.len(),
            Repr::FirstFrame { total_len, data } if *total_len <= FF_DL_12BIT_MAX => 2 + data.len(),
            Repr::FirstFrame { data, .. } => 6 + data.len(),
            Repr::ConsecutiveFrame { data, .. } => 1 + data.len(),
            Repr::FlowControl { .. } => 3,
        }
    }

    /// Writes header and data into `buf`, returning the bytes written (ISO 15765-2 Tables
    /// 10, 13, 15, 17). A single frame of up to 7 bytes uses the short form, a longer one
    /// (CAN FD only, up to 62 bytes) the escape form; a first frame uses the 32-bit FF_DL
    /// only above 4095 bytes.
    pub fn emit(&self, buf: &mut [u8]) -> Result<usize, PciError> {
        let len = self.buffer_len();
        if buf.len() < len {
            return Err(PciError::BufferTooSmall);
        }
        match *self {
            Repr::SingleFrame { data } => {
                if data.is_empty() || data.len() > 62 {
                    return Err(PciError::InvalidRepr);
                }
                if data.len() <= 7 {
                    buf[0] = data.len() as u8;
                    buf[1..len].copy_from_slice(data);
                } else {
                    buf[0] = 0;
                    buf[1] = data.len() as u8;
                    buf[2..len].copy_from_slice(data);
                }
            }
            Repr::FirstFrame { total_len, data } => {
                if (total_len as u64) < data.len() as u64 || total_len < 8 {
                    return Err(PciError::InvalidRepr);
                }
                if total_len <= FF_DL_12BIT_MAX {
                    buf[0] = 0x10 | (total_len >> 8) as u8;
                    buf[1] = total_len as u8;
                    buf[2..len].copy_from_slice(data);
                } else {
                    buf[0] = 0x10;
                    buf[1] = 0;
                    buf[2..6].copy_from_slice(&total_len.to_be_bytes());
                    buf[6..len].copy_from_slice(data);
                }
            }
            Repr::ConsecutiveFrame {
                sequence_number,
                data,
            } => {
                if sequence_number > 0x0F {
                    return Err(PciError::InvalidRepr);
                }
                buf[0] = 0x20 | sequence_number;
                buf[1..len].copy_from_slice(data);
            }
            Repr::FlowControl {
                status,
                block_size,
                st_min,
            } => {
                buf[0] = 0x30 | status.nibble();
                buf[1] = block_size;
                buf[2] = st_min.0;
            }
        }
        Ok(len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(bytes: &[u8]) -> Result<Repr<'_>, PciError> {
        Repr::parse(&Frame::new_unchecked(bytes))
    }

    /// Parses `bytes`, emits the result and checks the emitted bytes are a prefix of `bytes`.
    fn round_trip(bytes: &[u8]) {
        let repr = parse(bytes).unwrap();
        let mut out = [0u8; 64];
        let n = repr.emit(&mut out).unwrap();
        assert_eq!(&out[..n], &bytes[..n], "{repr:?}");
    }

    #[test]
    fn single_frame_short_form() {
        let bytes = [0x02, 0x01, 0x00, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA];
        assert_eq!(
            parse(&bytes),
            Ok(Repr::SingleFrame {
                data: &[0x01, 0x00]
            })
        );
        let mut out = [0u8; 8];
        let n = Repr::SingleFrame {
            data: &[0x01, 0x00],
        }
        .emit(&mut out)
        .unwrap();
        assert_eq!(&out[..n], &[0x02, 0x01, 0x00]);
    }

    #[test]
    fn single_frame_escape_form_can_fd() {
        // ISO 15765-2 Table 10: CAN_DL > 8 uses SF_DL in byte 2.
        let mut bytes = [0xCCu8; 12];
        bytes[0] = 0x00;
        bytes[1] = 9;
        for (i, b) in bytes[2..11].iter_mut().enumerate() {
            *b = i as u8;
        }
        assert_eq!(
            parse(&bytes),
            Ok(Repr::SingleFrame {
                data: &[0, 1, 2, 3, 4, 5, 6, 7, 8]
            })
        );
        round_trip(&bytes);
        // The escape form in a classic frame, and the short form in an FD frame, are invalid.
        assert_eq!(
            parse(&[0x00, 0x03, 1, 2, 3, 0, 0, 0]),
            Err(PciError::InvalidSingleFrameLength(3))
        );
        let mut fd_short = [0u8; 12];
        fd_short[0] = 0x03;
        assert_eq!(parse(&fd_short), Err(PciError::InvalidSingleFrameLength(3)));
    }

    #[test]
    fn single_frame_length_errors() {
        assert_eq!(parse(&[]), Err(PciError::Empty));
        assert_eq!(
            parse(&[0x00]),
            Err(PciError::Truncated { needed: 2, got: 1 })
        );
        assert_eq!(
            parse(&[0x00, 0x00, 0, 0, 0, 0, 0, 0]),
            Err(PciError::InvalidSingleFrameLength(0))
        );
        // SF_DL 7 needs 8 bytes.
        assert_eq!(
            parse(&[0x07, 1, 2, 3]),
            Err(PciError::InvalidSingleFrameLength(7))
        );
        // SF_DL 8..15 never fits a classic frame.
        assert_eq!(
            parse(&[0x08, 1, 2, 3, 4, 5, 6, 7]),
            Err(PciError::InvalidSingleFrameLength(8))
        );
        // Unpadded frames (CAN_DL = SF_DL + 1) are valid.
        assert_eq!(
            parse(&[0x01, 0x3E]),
            Ok(Repr::SingleFrame { data: &[0x3E] })
        );
    }

    #[test]
    fn first_frame_12_bit() {
        let bytes = [0x10, 0x14, 0x49, 0x02, 0x01, 0x31, 0x44, 0x34];
        assert_eq!(
            parse(&bytes),
            Ok(Repr::FirstFrame {
                total_len: 20,
                data: &[0x49, 0x02, 0x01, 0x31, 0x44, 0x34]
            })
        );
        round_trip(&bytes);
        let max = [0x1F, 0xFF, 0, 0, 0, 0, 0, 0];
        assert!(matches!(
            parse(&max),
            Ok(Repr::FirstFrame {
                total_len: 4095,
                ..
            })
        ));
    }

    #[test]
    fn first_frame_32_bit_escape() {
        // ISO 15765-2 Table 13: FF_DL > 4095 as 0x10 0x00 and 32 bits.
        let bytes = [0x10, 0x00, 0x00, 0x00, 0x10, 0x00, 0xAB, 0xCD];
        assert_eq!(
            parse(&bytes),
            Ok(Repr::FirstFrame {
                total_len: 4096,
                data: &[0xAB, 0xCD]
            })
        );
        round_trip(&bytes);
        // An escape that would have fitted 12 bits is invalid.
        assert_eq!(
            parse(&[0x10, 0x00, 0x00, 0x00, 0x0F, 0xFF, 0, 0]),
            Err(PciError::InvalidFirstFrameLength(4095))
        );
    }

    #[test]
    fn first_frame_length_errors() {
        // FF_DL < 8 on classic CAN would have been a single frame.
        assert_eq!(
            parse(&[0x10, 0x07, 1, 2, 3, 4, 5, 6]),
            Err(PciError::InvalidFirstFrameLength(7))
        );
        // A first frame always fills the CAN frame.
        assert_eq!(
            parse(&[0x10, 0x20, 1, 2]),
            Err(PciError::Truncated { needed: 8, got: 4 })
        );
        // CAN FD, CAN_DL 64: FF_DL must be at least 63.
        let mut fd = [0u8; 64];
        fd[0] = 0x10;
        fd[1] = 62;
        assert_eq!(parse(&fd), Err(PciError::InvalidFirstFrameLength(62)));
        fd[1] = 63;
        assert!(parse(&fd).is_ok());
    }

    #[test]
    fn consecutive_frame_sequence_numbers() {
        for sn in 0..16u8 {
            let bytes = [0x20 | sn, 1, 2, 3, 4, 5, 6, 7];
            assert_eq!(
                parse(&bytes),
                Ok(Repr::ConsecutiveFrame {
                    sequence_number: sn,
                    data: &[1, 2, 3, 4, 5, 6, 7]
                })
            );
            round_trip(&bytes);
        }
        let mut out = [0u8; 8];
        assert_eq!(
            Repr::ConsecutiveFrame {
                sequence_number: 16,
                data: &[]
            }
            .emit(&mut out),
            Err(PciError::InvalidRepr)
        );
    }

    #[test]
    fn flow_control_frames() {
        assert_eq!(
            parse(&[0x30, 0x00, 0x00, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA]),
            Ok(Repr::FlowControl {
                status: FlowStatus::ContinueToSend,
                block_size: 0,
                st_min: StMin(0)
            })
        );
        assert_eq!(
            parse(&[0x31, 0x08, 0xF5]),
            Ok(Repr::FlowControl {
                status: FlowStatus::Wait,
                block_size: 8,
                st_min: StMin(0xF5)
            })
        );
        assert_eq!(
            parse(&[0x32, 0x00, 0x00]),
            Ok(Repr::FlowControl {
                status: FlowStatus::Overflow,
                block_size: 0,
                st_min: StMin(0)
            })
        );
        round_trip(&[0x30, 0x05, 0x14]);
        assert_eq!(parse(&[0x33, 0, 0]), Err(PciError::InvalidFlowStatus(3)));
        assert_eq!(
            parse(&[0x30, 0]),
            Err(PciError::Truncated { needed: 3, got: 2 })
        );
    }

    #[test]
    fn unknown_pci_types() {
        for nibble in 4..16u8 {
            assert_eq!(
                parse(&[nibble << 4, 0, 0, 0, 0, 0, 0, 0]),
                Err(PciError::UnknownType(nibble))
            );
        }
    }

    #[test]
    fn emit_rejects_small_buffers_and_bad_reprs() {
        let mut small = [0u8; 2];
        assert_eq!(
            Repr::SingleFrame { data: &[1, 2] }.emit(&mut small),
            Err(PciError::BufferTooSmall)
        );
        let mut out = [0u8; 64];
        assert_eq!(
            Repr::SingleFrame { data: &[] }.emit(&mut out),
            Err(PciError::InvalidRepr)
        );
        assert_eq!(
            Repr::FirstFrame {
                total_len: 3,
                data: &[1, 2, 3, 4, 5, 6]
            }
            .emit(&mut out),
            Err(PciError::InvalidRepr)
        );
    }
}
