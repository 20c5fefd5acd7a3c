//! Offline VIN decoding: structure (ISO 3779), world manufacturer identifier (ISO 3780),
//! check digit and model year (49 CFR 565.15), with the problems found stated in words.
//!
//! `no_std` and allocation-free: the manufacturer table (`data/wmi.tsv`) is compiled in and
//! searched line by line.
//!
//! - Positions 1-3: the WMI. Position 1 is the ISO 3780 region, positions 1-2 the country.
//! - Position 9: the check digit. 49 CFR 565.15(c) requires it on vehicles for the United
//!   States and Canada (Mexico adopted the same rule); other regions may leave it free, so a
//!   mismatch there is reported as "not used by this region", not as an error.
//! - Position 10: the model year code, repeating every 30 years (A = 1980 or 2010, ...).
//!   For North-American vehicles of 49 CFR 565.15 (passenger cars, MPVs, light trucks and
//!   buses up to 4 536 kg GVWR) position 7 selects the cycle: a digit means 1980-2009, a
//!   letter 2010-2039 (a letter on a VIN of before 2010, whose late year is still to come,
//!   falls back to the early cycle). Elsewhere the most recent year not after next year is
//!   taken.
//!
//! ```
//! use obd_service::vin::{decode, CheckDigit};
//! let v = decode("1M8GDM9AXKP042788", 2026).unwrap();
//! assert_eq!(v.check_digit, CheckDigit::Valid);
//! assert_eq!(v.region, "North America");
//! assert_eq!(v.model_year.map(|y| y.year), Some(1989));
//! ```

use core::fmt;

/// The manufacturer table, `WMI<TAB>manufacturer<TAB>country`, `#` comment lines.
pub const WMI_TABLE: &str = include_str!("../data/wmi.tsv");

/// Position weights of 49 CFR 565.15(c), positions 1-17 (position 9, the check digit
/// itself, weighs 0).
const WEIGHTS: [u32; 17] = [8, 7, 6, 5, 4, 3, 2, 10, 0, 9, 8, 7, 6, 5, 4, 3, 2];

/// Why a string is not a VIN at all (ISO 3779 structure).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VinError {
    /// Not 17 characters long.
    Length(usize),
    /// A letter ISO 3779 excludes (I, O, Q: mistaken for 1 and 0) at this 1-based position.
    ExcludedLetter {
        /// 1-based position.
        position: u8,
        /// The letter found.
        letter: char,
    },
    /// Not a digit or a Latin capital letter, at this 1-based position.
    BadCharacter {
        /// 1-based position.
        position: u8,
    },
}

impl fmt::Display for VinError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            VinError::Length(n) => write!(f, "a VIN has 17 characters, this one has {n}"),
            VinError::ExcludedLetter { position, letter } => write!(
                f,
                "position {position} holds the letter {letter}, which a VIN never uses (I, O \
                 and Q are excluded to avoid confusion with 1 and 0)"
            ),
            VinError::BadCharacter { position } => {
                write!(f, "position {position} is not a digit or a capital letter")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for VinError {}

/// The result of the position 9 check digit test (49 CFR 565.15(c)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case", tag = "result"))]
pub enum CheckDigit {
    /// Position 9 matches the weighted sum of the other 16 characters.
    Valid,
    /// A North-American VIN whose position 9 does not match: mistyped or not genuine.
    Invalid {
        /// The check digit the other 16 characters give (`0`-`9` or `X`).
        expected: char,
        /// The character in position 9.
        found: char,
    },
    /// Position 9 does not match, but this region does not require the check digit.
    NotUsedByRegion,
}

impl CheckDigit {
    /// The result in words.
    pub fn describe(&self) -> &'static str {
        match self {
            CheckDigit::Valid => "valid",
            CheckDigit::Invalid { .. } => "WRONG (mistyped or altered VIN)",
            CheckDigit::NotUsedByRegion => "not used by this region",
        }
    }
}

/// How the 30-year ambiguity of position 10 was resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case"))]
pub enum YearBasis {
    /// Position 7 (49 CFR 565.15: a letter there means 2010-2039, a digit 1980-2009).
    Position7,
    /// The most recent of the candidate years that is not after next year.
    MostRecent,
}

/// The model year from position 10.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct ModelYear {
    /// The year chosen.
    pub year: u16,
    /// The other year the same code stands for (30 years apart).
    pub alternative: u16,
    /// How the choice was made.
    pub basis: YearBasis,
}

/// A plausibility problem of a structurally valid VIN, in words by `Display`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case", tag = "problem"))]
pub enum Problem {
    /// The check digit of a North-American VIN does not match.
    CheckDigit {
        /// The check digit the other 16 characters give.
        expected: char,
        /// The character in position 9.
        found: char,
    },
    /// Position 9 of a North-American VIN is neither a digit nor X.
    CheckDigitCharacter {
        /// The character in position 9.
        found: char,
    },
    /// Position 10 is not a model year code (U, Z and 0 are never used there).
    YearCode {
        /// The character in position 10.
        found: char,
    },
    /// Position 1 is not assigned to any region by ISO 3780.
    UnassignedRegion {
        /// The character in position 1.
        found: char,
    },
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Problem::CheckDigit { expected, found } => write!(
                f,
                "check digit (position 9) is {found} but the other characters give {expected}: \
                 the VIN was misread, mistyped or altered"
            ),
            Problem::CheckDigitCharacter { found } => write!(
                f,
                "position 9 holds {found}; a North-American check digit is 0-9 or X"
            ),
            Problem::YearCode { found } => write!(
                f,
                "position 10 holds {found}, which is not a model year code (U, Z and 0 are \
                 never used)"
            ),
            Problem::UnassignedRegion { found } => write!(
                f,
                "position 1 holds {found}, which ISO 3780 assigns to no region"
            ),
        }
    }
}

/// Everything an offline decode of one VIN tells.
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct VinInfo {
    /// The VIN, upper case.
    #[cfg_attr(feature = "std", serde(serialize_with = "ser_ascii"))]
    pub vin: [u8; 17],
    /// The world manufacturer identifier (positions 1-3).
    #[cfg_attr(feature = "std", serde(serialize_with = "ser_ascii"))]
    pub wmi: [u8; 3],
    /// The manufacturer, from the table; `None` for a WMI it does not list.
    pub manufacturer: Option<&'static str>,
    /// The country: from the table's entry, else from the ISO 3780 country ranges.
    pub country: Option<&'static str>,
    /// The ISO 3780 region of position 1.
    pub region: &'static str,
    /// The position 9 check digit.
    pub check_digit: CheckDigit,
    /// The model year, `None` if position 10 is no year code.
    pub model_year: Option<ModelYear>,
    /// What looks wrong, in order of position.
    pub problems: heapless::Vec<Problem, 4>,
}

#[cfg(feature = "std")]
fn ser_ascii<S: serde::Serializer, const N: usize>(b: &[u8; N], s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(core::str::from_utf8(b).unwrap_or(""))
}

impl VinInfo {
    /// The VIN as text.
    pub fn as_str(&self) -> &str {
        core::str::from_utf8(&self.vin).unwrap_or("")
    }

    /// True when nothing looks wrong.
    pub fn plausible(&self) -> bool {
        self.problems.is_empty()
    }

    /// True when the vehicle was made for North America (WMI country United States, Canada or
    /// Mexico, else ISO 3780 region 1-5), where 49 CFR 565 applies.
    pub fn north_american(&self) -> bool {
        match self.country {
            Some(c) => matches!(c, "United States" | "Canada" | "Mexico"),
            None => matches!(self.vin[0], b'1'..=b'5'),
        }
    }
}

/// The transliterated value of a VIN character (49 CFR 565.15(c) table), `None` for a
/// character a VIN cannot hold.
pub const fn transliterate(c: u8) -> Option<u32> {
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

/// The check digit (`0`-`9` or `X`) the 16 other characters of `vin` give (weighted sum
/// modulo 11, remainder 10 written X); `None` if a character cannot be transliterated.
pub fn check_digit(vin: &[u8; 17]) -> Option<u8> {
    let mut sum = 0;
    for (&c, w) in vin.iter().zip(WEIGHTS) {
        sum += transliterate(c)? * w;
    }
    Some(match sum % 11 {
        10 => b'X',
        d => b'0' + d as u8,
    })
}

/// Check the ISO 3779 structure: 17 characters, digits and capital letters without I, O, Q
/// (lower case is accepted and raised).
pub fn parse(s: &str) -> Result<[u8; 17], VinError> {
    let b = s.trim().as_bytes();
    if b.len() != 17 {
        return Err(VinError::Length(s.trim().chars().count()));
    }
    let mut out = [0u8; 17];
    for (i, (o, &c)) in out.iter_mut().zip(b).enumerate() {
        let c = c.to_ascii_uppercase();
        let position = i as u8 + 1;
        if matches!(c, b'I' | b'O' | b'Q') {
            return Err(VinError::ExcludedLetter {
                position,
                letter: c as char,
            });
        }
        if !c.is_ascii_alphanumeric() {
            return Err(VinError::BadCharacter { position });
        }
        *o = c;
    }
    Ok(out)
}

/// The first year (1980-2009 cycle) of a position 10 code, `None` if it is none.
const fn year_code(c: u8) -> Option<u16> {
    Some(match c {
        b'A'..=b'H' => 1980 + (c - b'A') as u16,
        b'J'..=b'N' => 1988 + (c - b'J') as u16,
        b'P' => 1993,
        b'R'..=b'T' => 1994 + (c - b'R') as u16,
        b'V'..=b'Y' => 1997 + (c - b'V') as u16,
        b'1'..=b'9' => 2001 + (c - b'1') as u16,
        _ => return None,
    })
}

/// The ISO 3780 region of position 1.
pub const fn region(c: u8) -> &'static str {
    match c {
        b'A'..=b'H' => "Africa",
        b'J'..=b'R' => "Asia",
        b'S'..=b'Z' => "Europe",
        b'1'..=b'5' => "North America",
        b'6' | b'7' => "Oceania",
        b'8' | b'9' => "South America",
        _ => "unassigned",
    }
}

/// The country of positions 1-2 by the ISO 3780 country ranges (the common ones).
pub fn country(a: u8, b: u8) -> Option<&'static str> {
    // Position 2 order of ISO 3780: A-Z then 1-9, 0.
    let k = match b {
        b'A'..=b'Z' => b - b'A',
        b'1'..=b'9' => 26 + (b - b'1'),
        b'0' => 35,
        _ => return None,
    };
    let r = |from: u8, to: u8| -> bool {
        let idx = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'1'..=b'9' => 26 + (c - b'1'),
            _ => 35,
        };
        (idx(from)..=idx(to)).contains(&k)
    };
    Some(match a {
        b'1' | b'4' | b'5' => "United States",
        b'2' => "Canada",
        b'3' if r(b'A', b'W') => "Mexico",
        b'3' if r(b'X', b'7') => "Costa Rica",
        b'6' if r(b'A', b'W') => "Australia",
        b'7' if r(b'A', b'E') => "New Zealand",
        b'8' if r(b'A', b'E') => "Argentina",
        b'8' if r(b'F', b'K') => "Chile",
        b'9' if r(b'A', b'E') || r(b'3', b'9') => "Brazil",
        b'A' if r(b'A', b'H') => "South Africa",
        b'J' => "Japan",
        b'K' if r(b'L', b'R') => "South Korea",
        b'L' => "China",
        b'M' if r(b'A', b'E') => "India",
        b'M' if r(b'F', b'K') => "Indonesia",
        b'M' if r(b'L', b'R') => "Thailand",
        b'N' if r(b'L', b'R') => "Turkey",
        b'P' if r(b'L', b'R') => "Malaysia",
        b'S' if r(b'A', b'M') => "United Kingdom",
        b'S' if r(b'U', b'Z') => "Poland",
        b'T' if r(b'A', b'H') => "Switzerland",
        b'T' if r(b'J', b'P') => "Czech Republic",
        b'T' if r(b'R', b'V') => "Hungary",
        b'U' if r(b'5', b'7') => "Slovakia",
        b'V' if r(b'A', b'E') => "Austria",
        b'V' if r(b'F', b'R') => "France",
        b'V' if r(b'S', b'W') => "Spain",
        b'W' => "Germany",
        b'X' if r(b'L', b'R') => "Netherlands",
        b'X' if r(b'S', b'W') || r(b'3', b'0') => "Russia",
        b'Y' if r(b'A', b'E') => "Belgium",
        b'Y' if r(b'F', b'K') => "Finland",
        b'Y' if r(b'S', b'W') => "Sweden",
        b'Z' if r(b'A', b'R') => "Italy",
        _ => return None,
    })
}

/// The table's entry for a WMI: (manufacturer, country).
pub fn lookup_wmi(wmi: &[u8; 3]) -> Option<(&'static str, &'static str)> {
    WMI_TABLE
        .lines()
        .filter(|l| !l.starts_with('#'))
        .find_map(|l| {
            let mut f = l.split('\t');
            let code = f.next()?;
            (code.as_bytes() == wmi).then_some(())?;
            Some((f.next()?, f.next()?))
        })
}

/// Decode a VIN offline. `this_year` (the current calendar year) bounds the model year:
/// a model year may be at most one year ahead of the calendar.
pub fn decode(s: &str, this_year: u16) -> Result<VinInfo, VinError> {
    let vin = parse(s)?;
    let wmi = [vin[0], vin[1], vin[2]];
    let entry = lookup_wmi(&wmi);
    let mut info = VinInfo {
        vin,
        wmi,
        manufacturer: entry.map(|e| e.0),
        country: entry.map(|e| e.1).or_else(|| country(vin[0], vin[1])),
        region: region(vin[0]),
        check_digit: CheckDigit::Valid,
        model_year: None,
        problems: heapless::Vec::new(),
    };
    let na = info.north_american();
    if info.region == "unassigned" {
        let _ = info.problems.push(Problem::UnassignedRegion {
            found: vin[0] as char,
        });
    }
    // Every character was checked by `parse`, so the sum exists.
    let expected = check_digit(&vin).unwrap_or(b'0');
    if vin[8] != expected {
        if na {
            info.check_digit = CheckDigit::Invalid {
                expected: expected as char,
                found: vin[8] as char,
            };
            let problem = if vin[8].is_ascii_digit() || vin[8] == b'X' {
                Problem::CheckDigit {
                    expected: expected as char,
                    found: vin[8] as char,
                }
            } else {
                Problem::CheckDigitCharacter {
                    found: vin[8] as char,
                }
            };
            let _ = info.problems.push(problem);
        } else {
            info.check_digit = CheckDigit::NotUsedByRegion;
        }
    }
    match year_code(vin[9]) {
        None => {
            let _ = info.problems.push(Problem::YearCode {
                found: vin[9] as char,
            });
        }
        Some(early) => {
            let late = early + 30;
            let newest = this_year.saturating_add(1);
            // North America: a letter in position 7 means 2010-2039, unless that year is
            // still to come (VINs made before 2010 used letters there freely). Elsewhere the
            // more recent candidate, unless it is after next year.
            let (prefer_late, basis) = if na {
                (vin[6].is_ascii_alphabetic(), YearBasis::Position7)
            } else {
                (true, YearBasis::MostRecent)
            };
            let (year, alternative) = if prefer_late && late <= newest {
                (late, early)
            } else {
                (early, late)
            };
            info.model_year = Some(ModelYear {
                year,
                alternative,
                basis,
            });
        }
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Real VINs quoted in public sources (NHTSA recall notices, manufacturers' manuals,
    /// the 49 CFR 565 worked example) with what they decode to.
    const REAL: &[(&str, &str, u16)] = &[
        // The check-digit worked example of 49 CFR 565 literature (a 1989 MCI coach:
        // position 7 is a digit, so K is 1989, not 2019).
        ("1M8GDM9AXKP042788", "United States", 1989),
        // Sample VINs published with public VIN decoders (NHTSA vPIC and manufacturers').
        ("1HGCM82633A004352", "United States", 2003),
        // Position 7 is a letter but 2033 would be in the future: 2003.
        ("1GNEK13ZX3R298984", "United States", 2003),
        ("4T1BE46K19U856421", "United States", 2009),
        ("JHMCM56557C404453", "Japan", 2007),
    ];

    #[test]
    fn real_vins_have_valid_check_digits_and_years() {
        for &(v, country, year) in REAL {
            let d = decode(v, 2026).unwrap();
            assert_eq!(d.check_digit, CheckDigit::Valid, "{v}");
            assert_eq!(d.country, Some(country), "{v}");
            assert_eq!(d.model_year.map(|y| y.year), Some(year), "{v}");
            assert!(d.plausible(), "{v}: {:?}", d.problems);
        }
    }

    #[test]
    fn manufacturer_from_the_table() {
        let d = decode("1HGCM82633A004352", 2026).unwrap();
        assert_eq!(d.manufacturer, Some("Honda"));
        assert_eq!(d.region, "North America");
        let d = decode("WBA3A5C51CF256985", 2026).unwrap();
        assert_eq!(d.manufacturer, Some("BMW"));
        assert_eq!(d.country, Some("Germany"));
        assert_eq!(d.region, "Europe");
        let d = decode("JTDKB20U693505012", 2026).unwrap();
        assert_eq!(d.manufacturer, Some("Toyota"));
        assert_eq!(d.country, Some("Japan"));
    }

    #[test]
    fn unknown_wmi_still_gets_country_and_region() {
        let d = decode("1SABC5DE6LA123456", 2026).unwrap();
        assert_eq!(d.manufacturer, None);
        assert_eq!(d.country, Some("United States"));
        let d = decode("VGZZZZZZZZZ000001", 2026).unwrap();
        assert_eq!(d.manufacturer, None);
        assert_eq!(d.country, Some("France"));
        assert_eq!(d.region, "Europe");
        // V followed by X lies outside France's VF-VR range.
        let d = decode("VXZZZZZZZZZ000001", 2026).unwrap();
        assert_eq!(d.country, None);
    }

    #[test]
    fn table_is_well_formed() {
        let mut n = 0;
        for l in WMI_TABLE.lines().filter(|l| !l.starts_with('#')) {
            let f: heapless::Vec<&str, 4> = l.split('\t').collect();
            assert_eq!(f.len(), 3, "{l}");
            let wmi: [u8; 3] = f[0].as_bytes().try_into().unwrap();
            assert!(wmi.iter().all(|c| transliterate(*c).is_some()), "{l}");
            n += 1;
        }
        assert!(n >= 250, "{n} entries");
        assert!(WMI_TABLE.lines().next().unwrap().starts_with('#'));
        assert!(WMI_TABLE.contains("vpic.nhtsa.dot.gov"));
    }

    #[test]
    fn wrong_check_digit_in_north_america_is_a_problem() {
        let d = decode("1M8GDM9A1KP042788", 2026).unwrap();
        assert_eq!(
            d.check_digit,
            CheckDigit::Invalid {
                expected: 'X',
                found: '1'
            }
        );
        assert_eq!(
            d.problems.as_slice(),
            &[Problem::CheckDigit {
                expected: 'X',
                found: '1'
            }]
        );
        let text = std::format!("{}", d.problems[0]);
        assert!(
            text.contains("is 1 but the other characters give X"),
            "{text}"
        );
        // A letter in position 9 is named as such.
        let d = decode("1M8GDM9AAKP042788", 2026).unwrap();
        assert_eq!(
            d.problems.as_slice(),
            &[Problem::CheckDigitCharacter { found: 'A' }]
        );
    }

    #[test]
    fn european_vin_without_check_digit_is_not_a_problem() {
        // A Volkswagen Golf from Wolfsburg: position 9 is a filler Z.
        let d = decode("WVWZZZ1JZ3W386752", 2026).unwrap();
        assert_eq!(d.check_digit, CheckDigit::NotUsedByRegion);
        assert!(d.plausible(), "{:?}", d.problems);
        assert_eq!(d.manufacturer, Some("Volkswagen"));
        assert_eq!(d.check_digit.describe(), "not used by this region");
        // 3 = 2003 or 2033: the most recent not in the future is 2003.
        assert_eq!(
            d.model_year,
            Some(ModelYear {
                year: 2003,
                alternative: 2033,
                basis: YearBasis::MostRecent
            })
        );
    }

    #[test]
    fn position_7_selects_the_cycle_in_north_america() {
        // Position 7 a letter: A = 2010, not 1980.
        let mut v = *b"1G1ZB5EBXAF000001";
        v[8] = check_digit(&v).unwrap();
        let d = decode(core::str::from_utf8(&v).unwrap(), 2026).unwrap();
        let y = d.model_year.unwrap();
        assert_eq!(
            (y.year, y.alternative, y.basis),
            (2010, 1980, YearBasis::Position7)
        );
        // Position 7 a digit: the same code is 1980... even though 2010 is possible.
        let mut v = *b"1G1ZB55BXAF000001";
        v[8] = check_digit(&v).unwrap();
        let d = decode(core::str::from_utf8(&v).unwrap(), 2026).unwrap();
        assert_eq!(d.model_year.unwrap().year, 1980);
    }

    #[test]
    fn most_recent_year_not_in_the_future_elsewhere() {
        // T = 1996 or 2026: in 2025 the model year 2026 may already be on sale.
        let d = decode("WVWZZZ1JZTW000001", 2025).unwrap();
        assert_eq!(d.model_year.unwrap().year, 2026);
        // In 2024, 2026 is too far ahead: 1996.
        let d = decode("WVWZZZ1JZTW000001", 2024).unwrap();
        assert_eq!(d.model_year.unwrap().year, 1996);
    }

    #[test]
    fn year_codes_cover_the_cycle() {
        let codes = b"ABCDEFGHJKLMNPRSTVWXY123456789";
        for (i, &c) in codes.iter().enumerate() {
            assert_eq!(year_code(c), Some(1980 + i as u16), "{}", c as char);
        }
        for c in [b'U', b'Z', b'0', b'I', b'O', b'Q'] {
            assert_eq!(year_code(c), None);
        }
        let d = decode("WVWZZZ1JZUW000001", 2026).unwrap();
        assert_eq!(d.model_year, None);
        assert_eq!(d.problems.as_slice(), &[Problem::YearCode { found: 'U' }]);
    }

    #[test]
    fn structural_errors_in_words() {
        assert_eq!(decode("1HGCM82633A00435", 2026), Err(VinError::Length(16)));
        assert_eq!(
            decode("1HGCM82633A0O4352", 2026),
            Err(VinError::ExcludedLetter {
                position: 13,
                letter: 'O'
            })
        );
        assert_eq!(
            decode("1HGCM82633A-04352", 2026),
            Err(VinError::BadCharacter { position: 12 })
        );
        let t = std::format!("{}", VinError::Length(16));
        assert_eq!(t, "a VIN has 17 characters, this one has 16");
        // Lower case is raised.
        assert!(decode("1hgcm82633a004352", 2026).unwrap().plausible());
    }

    #[test]
    fn tesla_from_7sa_is_north_american() {
        // 7SA is in the Oceania block but assigned to a US plant: the table's country wins.
        let mut v = *b"7SAYGDEE0PF000001";
        v[8] = check_digit(&v).unwrap();
        let d = decode(core::str::from_utf8(&v).unwrap(), 2026).unwrap();
        assert!(d.north_american());
        assert_eq!(d.model_year.unwrap().year, 2023);
        v[8] = if v[8] == b'1' { b'2' } else { b'1' };
        let d = decode(core::str::from_utf8(&v).unwrap(), 2026).unwrap();
        assert!(matches!(d.check_digit, CheckDigit::Invalid { .. }));
    }
}
