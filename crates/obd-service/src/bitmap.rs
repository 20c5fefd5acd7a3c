//! Supported-parameter bitmaps: PIDs 00/20/40/... of services 01 and 02, OBDMIDs
//! 00/20/... of service 06, TIDs 00 of services 05/06 (K-line), InfoType 00 of service 09
//! (ISO 15031-5 §6.2.4.2 "PID $00 ... bit-encoded supported PIDs").
//!
//! Four bytes A-D cover parameters `base+1 ..= base+0x20`; the most significant bit of A
//! is `base+1`, the least significant bit of D is `base+0x20`, which itself says whether the
//! next range is supported.

/// The set of supported parameters (0x01-0xFF) of one service, from one ECU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct SupportedSet {
    bits: [u32; 8],
}

impl SupportedSet {
    /// The empty set.
    pub const fn new() -> Self {
        SupportedSet { bits: [0; 8] }
    }

    /// Add range `base` (a multiple of 0x20) from its four bitmap bytes.
    /// Returns `false` (and changes nothing) if `base` is not a multiple of 0x20.
    pub fn add_range(&mut self, base: u8, bitmap: [u8; 4]) -> bool {
        if base % 0x20 != 0 {
            return false;
        }
        self.bits[(base / 0x20) as usize] = u32::from_be_bytes(bitmap);
        true
    }

    /// True if parameter `id` is supported (0x00 is always reported as unsupported: it is
    /// the bitmap itself, which every ECU supports).
    pub fn contains(&self, id: u8) -> bool {
        if id == 0 {
            return false;
        }
        let i = id - 1;
        let word = self.bits[(i / 0x20) as usize];
        word & (0x8000_0000 >> (i % 0x20)) != 0
    }

    /// Mark parameter `id` supported.
    pub fn insert(&mut self, id: u8) {
        if id == 0 {
            return;
        }
        let i = id - 1;
        self.bits[(i / 0x20) as usize] |= 0x8000_0000 >> (i % 0x20);
    }

    /// True if the range after `base` is announced (bit `base + 0x20` set).
    pub fn next_range_supported(&self, base: u8) -> bool {
        match base.checked_add(0x20) {
            Some(next) => self.contains(next),
            None => false,
        }
    }

    /// The four bitmap bytes of range `base` (a multiple of 0x20; others give the range
    /// containing `base + 1`).
    pub fn range(&self, base: u8) -> [u8; 4] {
        self.bits[(base / 0x20) as usize].to_be_bytes()
    }

    /// Every supported parameter in increasing order, excluding the range PIDs
    /// (0x20, 0x40, ...) when `skip_ranges` is true.
    pub fn iter(&self, skip_ranges: bool) -> impl Iterator<Item = u8> + '_ {
        (1..=255u8).filter(move |&id| self.contains(id) && !(skip_ranges && id % 0x20 == 0))
    }

    /// Union with another ECU's set.
    pub fn union(&self, other: &SupportedSet) -> SupportedSet {
        let mut bits = self.bits;
        for (b, o) in bits.iter_mut().zip(other.bits.iter()) {
            *b |= *o;
        }
        SupportedSet { bits }
    }

    /// True if nothing is supported.
    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|&w| w == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bitmap_bit_order() {
        // 41 00 BE 1F A8 13: a common example response.
        let mut s = SupportedSet::new();
        assert!(s.add_range(0x00, [0xBE, 0x1F, 0xA8, 0x13]));
        let ids: heapless::Vec<u8, 32> = s.iter(false).collect();
        assert_eq!(
            ids.as_slice(),
            &[
                0x01, 0x03, 0x04, 0x05, 0x06, 0x07, 0x0C, 0x0D, 0x0E, 0x0F, 0x10, 0x11, 0x13, 0x15,
                0x1C, 0x1F, 0x20
            ]
        );
        assert!(s.next_range_supported(0x00));
        assert!(!s.next_range_supported(0x20));
        assert!(!s.contains(0x00));
        assert!(!s.add_range(0x10, [0xFF; 4]));
        assert_eq!(s.range(0x00), [0xBE, 0x1F, 0xA8, 0x13]);
        let mut t = SupportedSet::new();
        t.insert(0xFF);
        assert!(t.contains(0xFF));
        assert!(!s.union(&t).is_empty());
        assert!(!s.next_range_supported(0xE0));
    }
}
