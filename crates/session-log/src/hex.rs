//! J1979 message bytes as upper-case hex text (`"410C1AF8"`), the form a mechanic reads in
//! an ELM327 terminal and the form recordings store.

use core::fmt;

/// Why a string is not hex bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HexError {
    /// An odd number of digits.
    OddLength,
    /// A character that is not a hex digit, at this byte offset.
    BadDigit(usize),
}

impl fmt::Display for HexError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HexError::OddLength => f.write_str("odd number of hex digits"),
            HexError::BadDigit(at) => write!(f, "not a hex digit at offset {at}"),
        }
    }
}

impl std::error::Error for HexError {}

/// `bytes` as upper-case hex, two digits per byte, no separators.
pub fn encode(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    let mut s = String::with_capacity(bytes.len() * 2);
    for &b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 0x0F)] as char);
    }
    s
}

/// `bytes` as spaced hex (`"41 0C 1A F8"`), for messages to a person.
pub fn spaced(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 3);
    for (i, b) in bytes.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        s.push_str(&format!("{b:02X}"));
    }
    s
}

fn digit(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

/// The bytes of a hex string (either case, no separators); the inverse of [`encode`].
pub fn decode(text: &str) -> Result<Vec<u8>, HexError> {
    let t = text.as_bytes();
    if t.len() % 2 != 0 {
        return Err(HexError::OddLength);
    }
    t.chunks_exact(2)
        .enumerate()
        .map(|(i, pair)| {
            let hi = digit(pair[0]).ok_or(HexError::BadDigit(2 * i))?;
            let lo = digit(pair[1]).ok_or(HexError::BadDigit(2 * i + 1))?;
            Ok((hi << 4) | lo)
        })
        .collect()
}

/// Bytes that serialize as a hex string (serde helper for the recording format).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct HexBytes(pub Vec<u8>);

impl serde::Serialize for HexBytes {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&encode(&self.0))
    }
}

impl<'de> serde::Deserialize<'de> for HexBytes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(d)?;
        decode(&s).map(HexBytes).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_and_decodes() {
        assert_eq!(encode(&[0x41, 0x0C, 0x1A, 0xF8]), "410C1AF8");
        assert_eq!(spaced(&[0x41, 0x0C]), "41 0C");
        assert_eq!(decode("410c1aF8"), Ok(vec![0x41, 0x0C, 0x1A, 0xF8]));
        assert_eq!(decode(""), Ok(vec![]));
        assert_eq!(decode("410"), Err(HexError::OddLength));
        assert_eq!(decode("4G"), Err(HexError::BadDigit(1)));
        assert_eq!(decode("é"), Err(HexError::BadDigit(0)));
    }

    proptest::proptest! {
        #[test]
        fn round_trips(b in proptest::collection::vec(proptest::num::u8::ANY, 0..64)) {
            proptest::prop_assert_eq!(decode(&encode(&b)), Ok(b));
        }

        #[test]
        fn arbitrary_text_never_panics(s in "(?s).{0,40}") {
            let _ = decode(&s);
        }
    }
}
