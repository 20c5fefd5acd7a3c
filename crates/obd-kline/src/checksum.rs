//! The K-line checksum, ISO 9141-2 §6 / ISO 14230-2 §4.3: the 8-bit sum, modulo 256, of
//! every byte of the frame before the checksum.

/// The 8-bit sum of `bytes`, ISO 9141-2 §6 / ISO 14230-2 §4.3.
pub fn checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |acc, &b| acc.wrapping_add(b))
}
