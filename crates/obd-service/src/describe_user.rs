//! User-extendable DTC descriptions (std): the built-in table plus TSV files the user
//! loads, whose entries override the built-in ones (same `code<TAB>text` format as
//! `data/dtc-en.tsv`, any order, `#` comments and blank lines allowed).

use std::borrow::Cow;
use std::collections::HashMap;
use std::string::{String, ToString};

use crate::describe::describe;
use crate::dtc::{Dtc, ParseDtcError};

/// Why a description file could not be loaded.
#[derive(Debug)]
pub enum TsvError {
    /// Reading the file failed.
    Io(std::io::Error),
    /// Line `line` (from 1) has no TAB or an invalid code.
    Line {
        /// 1-based line number.
        line: usize,
        /// What was wrong with the code, `None` when the TAB is missing.
        code: Option<ParseDtcError>,
    },
}

impl core::fmt::Display for TsvError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TsvError::Io(e) => write!(f, "cannot read DTC descriptions: {e}"),
            TsvError::Line { line, code: None } => {
                write!(f, "line {line}: expected CODE<TAB>description")
            }
            TsvError::Line {
                line,
                code: Some(e),
            } => write!(f, "line {line}: {e}"),
        }
    }
}

impl std::error::Error for TsvError {}

/// Built-in descriptions plus user overrides.
#[derive(Clone, Debug, Default)]
pub struct DtcDescriptions {
    extra: HashMap<Dtc, String>,
}

impl DtcDescriptions {
    /// Only the built-in table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add (or override) descriptions from TSV text; returns how many lines were added.
    /// Nothing is added if any line is invalid.
    pub fn load_tsv(&mut self, text: &str) -> Result<usize, TsvError> {
        let mut parsed = std::vec::Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim_end_matches('\r');
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            let (code, desc) = line.split_once('\t').ok_or(TsvError::Line {
                line: i + 1,
                code: None,
            })?;
            let dtc: Dtc = code.parse().map_err(|e| TsvError::Line {
                line: i + 1,
                code: Some(e),
            })?;
            parsed.push((dtc, desc.trim().to_string()));
        }
        let n = parsed.len();
        self.extra.extend(parsed);
        Ok(n)
    }

    /// Load a TSV file (see [`DtcDescriptions::load_tsv`]).
    pub fn load_file(&mut self, path: &std::path::Path) -> Result<usize, TsvError> {
        let text = std::fs::read_to_string(path).map_err(TsvError::Io)?;
        self.load_tsv(&text)
    }

    /// The description of `dtc`: a user entry first, then the built-in table and rule.
    pub fn describe(&self, dtc: Dtc) -> Option<Cow<'_, str>> {
        if let Some(t) = self.extra.get(&dtc) {
            return Some(Cow::Borrowed(t.as_str()));
        }
        describe(dtc).map(|d| Cow::Owned(d.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_and_errors() {
        let mut d = DtcDescriptions::new();
        assert_eq!(
            d.describe(Dtc(0x0301)).as_deref(),
            Some("Cylinder 1 misfire detected")
        );
        let n = d
            .load_tsv("# workshop notes\n\nP0301\tCyl 1 misfire: check coil pack first\nP1234\tMaker-specific pump code\r\n")
            .unwrap();
        assert_eq!(n, 2);
        assert_eq!(
            d.describe(Dtc(0x0301)).as_deref(),
            Some("Cyl 1 misfire: check coil pack first")
        );
        assert_eq!(
            d.describe(Dtc(0x1234)).as_deref(),
            Some("Maker-specific pump code")
        );
        assert!(matches!(
            d.load_tsv("P0100 no tab"),
            Err(TsvError::Line {
                line: 1,
                code: None
            })
        ));
        assert!(matches!(
            d.load_tsv("P0100\tok\nX0100\tbad"),
            Err(TsvError::Line {
                line: 2,
                code: Some(ParseDtcError::System)
            })
        ));
        // The failed load added nothing.
        assert_eq!(
            d.describe(Dtc(0x0100)).as_deref(),
            Some("Mass air flow (MAF) sensor A: circuit fault")
        );
        assert!(matches!(
            d.load_file(std::path::Path::new("/nonexistent/dtc.tsv")),
            Err(TsvError::Io(_))
        ));
    }
}
