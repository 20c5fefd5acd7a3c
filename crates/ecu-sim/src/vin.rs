//! Vehicle identification numbers for the simulated cars: 17 characters with the check
//! digit in position 9 (ISO 3779, 49 CFR 565.15; the transliteration and the check digit are
//! obd-service's, the decoder's own).

use crate::rng::SimRng;

/// The characters a VIN may contain (ISO 3779: no I, O or Q).
const ALPHABET: &[u8] = b"ABCDEFGHJKLMNPRSTUVWXYZ0123456789";

pub use obd_service::vin::{check_digit, transliterate};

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
