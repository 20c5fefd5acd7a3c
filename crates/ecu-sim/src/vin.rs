//! Vehicle identification numbers: 17 characters with the check digit in position 9, as
//! ISO 3779 and 49 CFR 565.15 define it (transliteration table and weights).

use crate::rng::SimRng;

/// The characters a VIN may contain (ISO 3779: no I, O or Q).
const ALPHABET: &[u8] = b"ABCDEFGHJKLMNPRSTUVWXYZ0123456789";

/// Position weights of 49 CFR 565.15(c), positions 1-17.
const WEIGHTS: [u32; 17] = [8, 7, 6, 5, 4, 3, 2, 10, 0, 9, 8, 7, 6, 5, 4, 3, 2];

/// The transliterated value of a VIN character (49 CFR 565.15(b)), `None` if not allowed.
pub fn transliterate(c: u8) -> Option<u32> {
    Some(match c {
        b'0'..=b'9' => (c - b'0') as u32,
        b'A' | b'J' => 1,
        b'B' | b'K' | b'S' => 2,
        b'C' | b'L' | b'T' => 3,
        b'D' | b'M' | b'U' => 4,
        b'E' | b'N' | b'V' => 5,
        b'F' | b'W' => 6,
        b'G' | b'P' | b'X' => 7,
        b'H' | b'Y' => 8,
        b'R' | b'Z' => 9,
        _ => return None,
    })
}

/// The check digit (`0`-`9` or `X`) for a 17-character VIN; position 9 is ignored.
pub fn check_digit(vin: &[u8; 17]) -> Option<u8> {
    let mut sum = 0;
    for (i, &c) in vin.iter().enumerate() {
        sum += transliterate(c)? * WEIGHTS[i];
    }
    Some(match sum % 11 {
        10 => b'X',
        d => b'0' + d as u8,
    })
}

/// True if `vin` is 17 allowed characters with a correct check digit.
pub fn is_valid(vin: &[u8]) -> bool {
    let Ok(v) = <&[u8; 17]>::try_from(vin) else {
        return false;
    };
    check_digit(v) == Some(v[8])
}

/// A plausible VIN derived from `seed`: a fixed fictitious WMI, model year in position 10,
/// a random serial, and a correct check digit.
pub fn generate(seed: u64) -> [u8; 17] {
    let mut rng = SimRng::new(seed ^ 0x0B1D_0000);
    let mut v = *b"1OBDK00000A000000";
    v[1] = b'S'; // "1S" - a WMI no real manufacturer uses for passenger cars here.
    for c in v.iter_mut().take(8).skip(3) {
        *c = ALPHABET[rng.range_u64(0, ALPHABET.len() as u64 - 1) as usize];
    }
    v[9] = b'L'; // model year 2020
    v[10] = b'A';
    for c in v.iter_mut().skip(11) {
        *c = b'0' + rng.range_u64(0, 9) as u8;
    }
    v[8] = check_digit(&v).unwrap_or(b'0');
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_vin_validates() {
        // The worked example VIN of 49 CFR 565 literature: 1M8GDM9AXKP042788.
        assert!(is_valid(b"1M8GDM9AXKP042788"));
        assert!(!is_valid(b"1M8GDM9A1KP042788"));
        assert!(!is_valid(b"1M8GDM9AXKP04278"));
        assert!(!is_valid(b"1M8GDM9AXKP04278I"));
    }

    #[test]
    fn generated_vins_are_valid_and_deterministic() {
        for seed in 0..200 {
            let v = generate(seed);
            assert!(is_valid(&v), "{}", String::from_utf8_lossy(&v));
            assert_eq!(v, generate(seed));
        }
        assert_ne!(generate(1), generate(2));
    }
}
