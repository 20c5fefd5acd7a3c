//! CAN identifiers and frames (classic CAN and CAN FD), as ISO 11898-1 defines them.

/// A CAN identifier: 11-bit base format or 29-bit extended format (ISO 11898-1 §10.4.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CanId {
    /// 11-bit identifier, `0x000..=0x7FF`.
    Standard(u16),
    /// 29-bit identifier, `0x0000_0000..=0x1FFF_FFFF`.
    Extended(u32),
}

impl CanId {
    /// An 11-bit identifier, or `None` if `id > 0x7FF`.
    pub const fn standard(id: u16) -> Option<Self> {
        if id <= 0x7FF {
            Some(CanId::Standard(id))
        } else {
            None
        }
    }

    /// A 29-bit identifier, or `None` if `id > 0x1FFF_FFFF`.
    pub const fn extended(id: u32) -> Option<Self> {
        if id <= 0x1FFF_FFFF {
            Some(CanId::Extended(id))
        } else {
            None
        }
    }

    /// The raw identifier bits.
    pub const fn raw(self) -> u32 {
        match self {
            CanId::Standard(id) => id as u32,
            CanId::Extended(id) => id,
        }
    }

    /// True for a 29-bit identifier.
    pub const fn is_extended(self) -> bool {
        matches!(self, CanId::Extended(_))
    }
}

/// Why a frame could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// More data than the frame format carries (8 bytes classic, 64 bytes FD).
    TooLong(usize),
    /// An FD payload length that is not one of the DLC sizes (0-8, 12, 16, 20, 24, 32, 48, 64).
    InvalidFdLength(usize),
}

/// The payload lengths a CAN FD DLC can encode (ISO 11898-1 Table 5).
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// One CAN or CAN FD data frame. Remote frames are not used by OBD and are not modelled.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct CanFrame {
    id: CanId,
    fd: bool,
    len: u8,
    data: [u8; 64],
}

impl CanFrame {
    /// A classic CAN frame with up to 8 data bytes.
    pub fn new(id: CanId, data: &[u8]) -> Result<Self, FrameError> {
        if data.len() > 8 {
            return Err(FrameError::TooLong(data.len()));
        }
        Ok(Self::filled(id, false, data))
    }

    /// A CAN FD frame; `data.len()` must be a valid FD length.
    pub fn new_fd(id: CanId, data: &[u8]) -> Result<Self, FrameError> {
        if data.len() > 64 {
            return Err(FrameError::TooLong(data.len()));
        }
        if !FD_LENGTHS.contains(&data.len()) {
            return Err(FrameError::InvalidFdLength(data.len()));
        }
        Ok(Self::filled(id, true, data))
    }

    fn filled(id: CanId, fd: bool, data: &[u8]) -> Self {
        let mut buf = [0u8; 64];
        buf[..data.len()].copy_from_slice(data);
        CanFrame {
            id,
            fd,
            len: data.len() as u8,
            data: buf,
        }
    }

    /// The frame's identifier.
    pub const fn id(&self) -> CanId {
        self.id
    }

    /// True for a CAN FD frame.
    pub const fn is_fd(&self) -> bool {
        self.fd
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }
}

impl core::fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.id {
            CanId::Standard(id) => write!(f, "{id:03X}")?,
            CanId::Extended(id) => write!(f, "{id:08X}")?,
        }
        if self.fd {
            f.write_str(" FD")?;
        }
        f.write_str(" [")?;
        for (i, b) in self.data().iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            write!(f, "{b:02X}")?;
        }
        f.write_str("]")
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::format;

    #[test]
    fn ids_are_range_checked() {
        assert_eq!(CanId::standard(0x7DF), Some(CanId::Standard(0x7DF)));
        assert_eq!(CanId::standard(0x800), None);
        assert_eq!(
            CanId::extended(0x18DB_33F1).map(CanId::raw),
            Some(0x18DB_33F1)
        );
        assert_eq!(CanId::extended(0x2000_0000), None);
    }

    #[test]
    fn frames_check_length() {
        let id = CanId::Standard(0x7E8);
        let f = CanFrame::new(id, &[0x02, 0x41, 0x00]).unwrap();
        assert_eq!(f.data(), &[0x02, 0x41, 0x00]);
        assert_eq!(format!("{f:?}"), "7E8 [02 41 00]");
        assert_eq!(CanFrame::new(id, &[0; 9]), Err(FrameError::TooLong(9)));
        assert_eq!(
            CanFrame::new_fd(id, &[0; 9]),
            Err(FrameError::InvalidFdLength(9))
        );
        assert!(CanFrame::new_fd(id, &[0; 64]).unwrap().is_fd());
    }
}
