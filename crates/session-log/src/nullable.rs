//! Serde helpers for numbers that may be NaN or infinite: JSON has no such numbers and
//! `serde_json` writes them as `null`, so a recording reads `null` back as NaN instead of
//! rejecting the line (a misfire probability is undefined before the first cycle).

use serde::{Deserialize, Deserializer};

/// An `f64` that may be `null` (read as NaN).
pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A list of `f64` whose items may be `null` (read as NaN).
pub fn f64_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}
