//! Plain-language DTC descriptions: a table written for obdkit (`data/dtc-en.tsv`,
//! `code<TAB>text`, sorted by code), embedded with `include_str!` and searched by binary
//! search over its lines, plus the misfire rule for P0300-P0312 (SAE J2012 code
//! structure: P030x = cylinder x misfire). No allocation; works in `no_std`.

use crate::dtc::Dtc;

/// The embedded English table.
pub const DTC_TABLE_EN: &str = include_str!("../data/dtc-en.tsv");

/// A description of a DTC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Description {
    /// Text from a table.
    Text(&'static str),
    /// P0300 (`cylinder: None`, random / multiple) or P0301-P0312.
    Misfire {
        /// The cylinder, 1-12.
        cylinder: Option<u8>,
    },
}

impl core::fmt::Display for Description {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Description::Text(t) => f.write_str(t),
            Description::Misfire { cylinder: None } => {
                f.write_str("Random or multiple cylinder misfire detected")
            }
            Description::Misfire { cylinder: Some(c) } => {
                write!(f, "Cylinder {c} misfire detected")
            }
        }
    }
}

/// The misfire rule: P0300 and P0301-P0312 (cylinders 1-9 are P0301-P0309, 10-12 are
/// P0310-P0312).
pub fn misfire_rule(dtc: Dtc) -> Option<Description> {
    let n = dtc.0;
    match n {
        0x0300 => Some(Description::Misfire { cylinder: None }),
        0x0301..=0x0309 => Some(Description::Misfire {
            cylinder: Some((n - 0x0300) as u8),
        }),
        0x0310..=0x0312 => Some(Description::Misfire {
            cylinder: Some((n - 0x0310) as u8 + 10),
        }),
        _ => None,
    }
}

/// Binary search a sorted `code<TAB>text` table (comment lines starting with `#` only at
/// the top) for a five-character code.
pub fn lookup_in<'t>(table: &'t str, code: &str) -> Option<&'t str> {
    let bytes = table.as_bytes();
    let (mut lo, mut hi) = (0usize, bytes.len());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let start = bytes[lo..mid]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(lo, |i| lo + i + 1);
        let end = bytes[start..hi]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(hi, |i| start + i);
        let line = table.get(start..end)?;
        let (key, text) = line.split_once('\t').unwrap_or((line, ""));
        match key.cmp(code) {
            core::cmp::Ordering::Equal => return Some(text.trim_end_matches('\r')),
            core::cmp::Ordering::Less => lo = end + 1,
            core::cmp::Ordering::Greater => hi = start,
        }
    }
    None
}

/// The built-in description of `dtc`, if there is one.
pub fn describe(dtc: Dtc) -> Option<Description> {
    if let Some(d) = misfire_rule(dtc) {
        return Some(d);
    }
    let code = dtc.to_ascii();
    let code = core::str::from_utf8(&code).ok()?;
    lookup_in(DTC_TABLE_EN, code).map(Description::Text)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn table_is_sorted_and_parses() {
        let mut prev: Option<&str> = None;
        let mut in_header = true;
        let mut n = 0;
        for line in DTC_TABLE_EN.lines() {
            if line.starts_with('#') {
                assert!(in_header, "comment after data: {line}");
                continue;
            }
            in_header = false;
            let (code, text) = line.split_once('\t').expect("code<TAB>text");
            let dtc: Dtc = code.parse().expect(code);
            assert_eq!(dtc.to_string(), code, "canonical upper-case code");
            assert!(!text.trim().is_empty());
            assert!(misfire_rule(dtc).is_none(), "{code} comes from the rule");
            if let Some(p) = prev {
                assert!(p < code, "{p} before {code}");
            }
            prev = Some(code);
            n += 1;
            assert_eq!(describe(dtc), Some(Description::Text(text)), "{code}");
        }
        assert!(n >= 300, "{n} descriptions");
    }

    #[test]
    fn lookups() {
        assert_eq!(
            describe(Dtc(0x0420)).map(|d| d.to_string()).as_deref(),
            Some("Catalyst efficiency below threshold (bank 1)")
        );
        assert_eq!(
            describe(Dtc(0x0303)).map(|d| d.to_string()).as_deref(),
            Some("Cylinder 3 misfire detected")
        );
        assert_eq!(
            describe(Dtc(0x0311)),
            Some(Description::Misfire { cylinder: Some(11) })
        );
        assert_eq!(
            describe(Dtc(0x0300)),
            Some(Description::Misfire { cylinder: None })
        );
        assert_eq!(describe(Dtc(0x1234)), None);
        assert_eq!(describe(Dtc(0x0000)), None);
        assert_eq!(describe(Dtc(0xFFFF)), None);
        assert_eq!(lookup_in("", "P0100"), None);
        assert_eq!(lookup_in("P0100\tx\nP0200\ty", "P0200"), Some("y"));
        assert_eq!(lookup_in("P0100\tx\r\nP0200\ty\r\n", "P0100"), Some("x"));
    }
}
