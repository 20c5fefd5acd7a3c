//! Hex digit helpers shared by the reply and command grammars.

/// The value of one ASCII hex digit (either case), or `None`.
pub const fn digit_value(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'A'..=b'F' => Some(c - b'A' + 10),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    }
}

/// The upper-case ASCII hex digit for the low nibble of `n`.
pub const fn nibble(n: u8) -> u8 {
    b"0123456789ABCDEF"[(n & 0x0F) as usize]
}

/// Two upper-case hex digits for `b`.
pub const fn byte_digits(b: u8) -> [u8; 2] {
    [nibble(b >> 4), nibble(b)]
}

/// True for an ASCII hex digit.
pub const fn is_hex(c: u8) -> bool {
    digit_value(c).is_some()
}
