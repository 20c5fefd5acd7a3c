//! The persisted [`Profile`]: `obdkit misfire learn ... -o profile.json`
//! writes it, `obdkit misfire analyze ... --profile profile.json` reads it. JSON, with the
//! engine geometry it was learned for, so that a profile is never applied to another engine.
//!
//! ```text
//! {"format":"obdkit-misfire-profile/2","cylinders":4,"firing_order":[1,3,4,2],
//!  "wheel":"36-1","tdc_offset_deg":90.0,"segment_q24":[16773120,...],"peak_q16":[...],
//!  "metric_spread_ppm":6063,"speed_rpm":800.1,"cycles":200}
//! ```
//! Version 3 adds, when the healthy log covered more than one speed or load band with enough
//! cycles each ([`misfire::profile::Bands`]), the learned bands; `segment_q24` stays the global
//! set:
//!
//! ```text
//!  "bands":{"speed_step_rpm":500.0,"load_base_q8":11000,"load_step_q8":128,
//!           "cells":[{"speed_band":3,"load_band":2,"cycles":131,"segment_q24":[...]},...]}
//! ```
//! A profile learned over enough cycles also stores one standard error of its corrections
//! (`"correction_error_ppm"`, [`misfire::Profile::correction_error_ppm`]); files without it
//! are still read.
//!
//! Speed band `i` is centred on `(i + 1/2) * speed_step_rpm`, load band `j` on
//! `load_base_q8 + j * load_step_q8` (log2 of the load proxy in Q8,
//! [`misfire::profile::OperatingPoint`]). Only learned cells are stored; the others borrow from
//! the nearest one when the file is read. Version 2 files (no bands) and version 1 files
//! (segment corrections as `segment_q16`) are still read.
//! Every byte of such a file may be garbage: [`ProfileFile::parse`] returns a typed error.

use core::fmt;

use misfire::config::MAX_CYLINDERS;
use misfire::profile::{Bands, LOAD_BANDS, MIN_BAND_CYCLES, Profile, SPEED_BANDS};

/// The format tag written (version 3: segment corrections in Q24, optional bands).
pub const FORMAT: &str = "obdkit-misfire-profile/3";
/// The format tag of version 2 (segment corrections in Q24, no bands), still read.
pub const FORMAT_V2: &str = "obdkit-misfire-profile/2";
/// The format tag of version 1 (segment corrections in Q16), still read.
pub const FORMAT_V1: &str = "obdkit-misfire-profile/1";

/// A profile as stored.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProfileFile {
    /// [`FORMAT`] (or [`FORMAT_V1`] for a file read from version 1).
    pub format: String,
    /// Cylinders.
    pub cylinders: u8,
    /// Firing order it was learned with.
    pub firing_order: Vec<u8>,
    /// Tone wheel (`36-1`, `12+1`, ...).
    pub wheel: String,
    /// Cycle angle of cylinder 1's TDC, degrees.
    pub tdc_offset_deg: f64,
    /// Segment-speed corrections, Q24, by cylinder number (version 2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segment_q24: Vec<u32>,
    /// Segment-speed corrections, Q16, by cylinder number (version 1 files only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segment_q16: Vec<u32>,
    /// Peak corrections, Q16, by cylinder number.
    pub peak_q16: Vec<u32>,
    /// Healthy mean absolute deviation of the event metric, ppm.
    pub metric_spread_ppm: u32,
    /// Mean speed of the learning stretch, rpm.
    pub speed_rpm: f64,
    /// Cycles learned over.
    pub cycles: u32,
    /// One standard error of the corrections, ppm of the speed
    /// ([`Profile::correction_error_ppm`]); absent (0) in files written before it, whose
    /// error is then estimated from the metric's spread.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub correction_error_ppm: u32,
    /// Per speed and load band corrections (version 3, when learned).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bands: Option<BandsFile>,
}

/// Whether an optional count is absent (serde's `skip_serializing_if`).
fn is_zero(x: &u32) -> bool {
    *x == 0
}

/// The stored [`Bands`]: the grid's steps and its learned cells.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandsFile {
    /// Width of a speed band, rpm.
    pub speed_step_rpm: f64,
    /// Centre of load band 0, log2 of the load proxy in Q8.
    pub load_base_q8: u16,
    /// Width of a load band, log2 Q8.
    pub load_step_q8: u16,
    /// The learned cells (at least one; the learner writes bands only when it learned two or
    /// more).
    pub cells: Vec<BandCell>,
}

/// One learned cell of [`BandsFile`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandCell {
    /// Speed band, 0 .. [`SPEED_BANDS`].
    pub speed_band: u8,
    /// Load band, 0 .. [`LOAD_BANDS`].
    pub load_band: u8,
    /// Healthy cycles it was learned over (at least [`MIN_BAND_CYCLES`]).
    pub cycles: u32,
    /// Segment-speed corrections, Q24, by cylinder number.
    pub segment_q24: Vec<u32>,
}

/// Why a profile file was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum ProfileError {
    /// Not JSON of this shape (serde's message, with line and column).
    Syntax(String),
    /// Another format tag.
    Format(String),
    /// A field out of range (named).
    Invalid(&'static str),
    /// Learned for another engine geometry (named field).
    Mismatch(&'static str),
}

impl fmt::Display for ProfileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProfileError::Syntax(e) => write!(f, "not a misfire profile: {e}"),
            ProfileError::Format(t) => write!(f, "unknown profile format {t:?} (want {FORMAT})"),
            ProfileError::Invalid(w) => write!(f, "invalid profile: {w}"),
            ProfileError::Mismatch(w) => {
                write!(f, "the profile was learned for another engine: {w} differs")
            }
        }
    }
}

impl std::error::Error for ProfileError {}

impl ProfileFile {
    /// The stored form of `p`, learned on an engine with this geometry.
    pub fn new<const N: usize>(
        p: &Profile<N>,
        firing_order: &[u8],
        wheel: &str,
        tdc_offset_deg: f64,
    ) -> Self {
        let n = usize::from(p.cylinders).min(N);
        ProfileFile {
            format: FORMAT.into(),
            cylinders: p.cylinders,
            firing_order: firing_order.to_vec(),
            wheel: wheel.into(),
            tdc_offset_deg,
            segment_q24: p.segment_q24[..n].to_vec(),
            segment_q16: Vec::new(),
            peak_q16: p.peak_q16[..n].to_vec(),
            metric_spread_ppm: p.metric_spread_ppm,
            speed_rpm: f64::from(p.speed_mdeg_s) / 6000.0,
            cycles: p.cycles,
            correction_error_ppm: p.correction_error_ppm,
            bands: p.bands.as_ref().and_then(|b| {
                let mut cells = Vec::new();
                for i in 0..SPEED_BANDS {
                    for j in 0..LOAD_BANDS {
                        if b.cycles[i][j] >= MIN_BAND_CYCLES {
                            cells.push(BandCell {
                                speed_band: i as u8,
                                load_band: j as u8,
                                cycles: b.cycles[i][j],
                                segment_q24: b.segment_q24[i][j][..n].to_vec(),
                            });
                        }
                    }
                }
                // No learned cell: every cell is the global set, as without bands.
                (!cells.is_empty()).then(|| BandsFile {
                    speed_step_rpm: f64::from(b.speed_step_mdeg_s) / 6000.0,
                    load_base_q8: b.load_base_q8,
                    load_step_q8: b.load_step_q8,
                    cells,
                })
            }),
        }
    }

    /// Parses and checks a file's bytes.
    pub fn parse(bytes: &[u8]) -> Result<Self, ProfileError> {
        let mut f: ProfileFile =
            serde_json::from_slice(bytes).map_err(|e| ProfileError::Syntax(e.to_string()))?;
        if f.format == FORMAT_V1 && f.segment_q24.is_empty() {
            // Version 1: the same corrections at 8 bits less resolution.
            f.segment_q24 = f
                .segment_q16
                .iter()
                .map(|&q| q.saturating_mul(256))
                .collect();
        } else if f.format != FORMAT && f.format != FORMAT_V2 {
            return Err(ProfileError::Format(f.format));
        }
        if f.format != FORMAT && f.bands.is_some() {
            return Err(ProfileError::Invalid("bands need format 3"));
        }
        let n = usize::from(f.cylinders);
        if n == 0 || n > MAX_CYLINDERS {
            return Err(ProfileError::Invalid("cylinders must be 1 to 12"));
        }
        if f.segment_q24.len() != n || f.peak_q16.len() != n || f.firing_order.len() != n {
            return Err(ProfileError::Invalid(
                "one correction and one firing-order entry per cylinder",
            ));
        }
        if !f.tdc_offset_deg.is_finite() || !f.speed_rpm.is_finite() {
            return Err(ProfileError::Invalid("numbers must be finite"));
        }
        if let Some(b) = &f.bands {
            if !b.speed_step_rpm.is_finite() || !(1.0..=10_000.0).contains(&b.speed_step_rpm) {
                return Err(ProfileError::Invalid("speed_step_rpm must be 1 to 10000"));
            }
            if b.load_step_q8 == 0 {
                return Err(ProfileError::Invalid("load_step_q8 must be positive"));
            }
            if b.cells.is_empty() {
                return Err(ProfileError::Invalid("bands need at least one cell"));
            }
            let mut seen = [[false; LOAD_BANDS]; SPEED_BANDS];
            for c in &b.cells {
                let (i, j) = (usize::from(c.speed_band), usize::from(c.load_band));
                if i >= SPEED_BANDS || j >= LOAD_BANDS {
                    return Err(ProfileError::Invalid("band index out of the grid"));
                }
                if std::mem::replace(&mut seen[i][j], true) {
                    return Err(ProfileError::Invalid("a band is given twice"));
                }
                if c.cycles < MIN_BAND_CYCLES {
                    return Err(ProfileError::Invalid("a band has too few cycles"));
                }
                if c.segment_q24.len() != n {
                    return Err(ProfileError::Invalid("one band correction per cylinder"));
                }
            }
        }
        if !f.to_profile::<MAX_CYLINDERS>().is_plausible() {
            return Err(ProfileError::Invalid("corrections must be within 0.5 to 2"));
        }
        Ok(f)
    }

    /// The JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The profile for a detector of up to `N` cylinders (entries beyond `N` dropped).
    pub fn to_profile<const N: usize>(&self) -> Profile<N> {
        let mut p = Profile::identity(self.cylinders.min(N as u8), self.metric_spread_ppm);
        for (i, &q) in self.segment_q24.iter().take(N).enumerate() {
            p.segment_q24[i] = q;
        }
        for (i, &q) in self.peak_q16.iter().take(N).enumerate() {
            p.peak_q16[i] = q;
        }
        p.speed_mdeg_s = (self.speed_rpm * 6000.0).clamp(0.0, f64::from(u32::MAX)) as u32;
        p.cycles = self.cycles;
        p.correction_error_ppm = self.correction_error_ppm;
        p.bands = self.bands.as_ref().map(|bf| {
            let mut b = Bands::<N>::centred_on(0);
            b.speed_step_mdeg_s = (bf.speed_step_rpm * 6000.0)
                .round()
                .clamp(256.0, f64::from(u32::MAX)) as u32;
            b.load_base_q8 = bf.load_base_q8;
            b.load_step_q8 = bf.load_step_q8.max(1);
            for c in &bf.cells {
                let (i, j) = (usize::from(c.speed_band), usize::from(c.load_band));
                if i < SPEED_BANDS && j < LOAD_BANDS {
                    b.cycles[i][j] = c.cycles;
                    for (k, &q) in c.segment_q24.iter().take(N).enumerate() {
                        b.segment_q24[i][j][k] = q;
                    }
                }
            }
            b.borrow(&p.segment_q24);
            b
        });
        p
    }

    /// Checks that the profile fits an engine with this geometry.
    pub fn check(
        &self,
        cylinders: u8,
        firing_order: &[u8],
        wheel: &str,
        tdc_offset_deg: f64,
    ) -> Result<(), ProfileError> {
        if self.cylinders != cylinders {
            return Err(ProfileError::Mismatch("cylinders"));
        }
        if self.firing_order != firing_order {
            return Err(ProfileError::Mismatch("firing order"));
        }
        if self.wheel != wheel {
            return Err(ProfileError::Mismatch("wheel"));
        }
        if (self.tdc_offset_deg - tdc_offset_deg).abs() > 1e-6 {
            return Err(ProfileError::Mismatch("TDC offset"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use misfire::profile::Q24_ONE;

    fn sample() -> ProfileFile {
        let mut p = Profile::<4>::identity(4, 6000);
        p.segment_q24 = [Q24_ONE - 10, Q24_ONE + 20, Q24_ONE, Q24_ONE - 5];
        p.speed_mdeg_s = 4_800_000;
        p.cycles = 200;
        ProfileFile::new(&p, &[1, 3, 4, 2], "36-1", 90.0)
    }

    #[test]
    fn round_trip_and_geometry_check() {
        let f = sample();
        let back = ProfileFile::parse(f.to_json().as_bytes()).unwrap();
        assert_eq!(back, f);
        let p: Profile<4> = back.to_profile();
        assert_eq!(p.segment_q24[1], Q24_ONE + 20);
        assert_eq!(p.speed_mdeg_s, 4_800_000);
        assert!(back.check(4, &[1, 3, 4, 2], "36-1", 90.0).is_ok());
        assert_eq!(
            back.check(4, &[1, 2, 4, 3], "36-1", 90.0),
            Err(ProfileError::Mismatch("firing order"))
        );
        assert_eq!(
            back.check(4, &[1, 3, 4, 2], "60-2", 90.0),
            Err(ProfileError::Mismatch("wheel"))
        );
    }

    fn banded() -> ProfileFile {
        let mut p = Profile::<4>::identity(4, 6000);
        let mut b = Bands::<4>::centred_on(9000);
        b.cycles[3][2] = 100;
        b.segment_q24[3][2] = [Q24_ONE - 100, Q24_ONE + 200, Q24_ONE, Q24_ONE - 50];
        b.cycles[8][3] = MIN_BAND_CYCLES;
        b.segment_q24[8][3] = [Q24_ONE + 300, Q24_ONE - 200, Q24_ONE + 1, Q24_ONE];
        b.borrow(&p.segment_q24);
        p.bands = Some(b);
        p.cycles = 800;
        ProfileFile::new(&p, &[1, 3, 4, 2], "36-1", 90.0)
    }

    #[test]
    fn bands_round_trip_in_format_3() {
        let f = banded();
        let json = f.to_json();
        assert!(json.contains("obdkit-misfire-profile/3") && json.contains("\"cells\""));
        let back = ProfileFile::parse(json.as_bytes()).unwrap();
        assert_eq!(back, f);
        let cells = &back.bands.as_ref().unwrap().cells;
        assert_eq!(cells.len(), 2, "only learned cells are stored");
        let p: Profile<4> = back.to_profile();
        let b = p.bands.unwrap();
        assert_eq!(b.segment_q24[3][2][1], Q24_ONE + 200);
        assert_eq!(b.segment_q24[8][3][0], Q24_ONE + 300);
        // The others borrow again when read.
        assert_eq!(b.segment_q24[0][0][1], Q24_ONE + 200);
        assert_eq!(b.segment_q24[15][4][1], Q24_ONE - 200);
        assert_eq!(b.cycles[0][0], 0);
        assert_eq!(
            p.bands,
            ProfileFile::new(&p, &[1, 3, 4, 2], "36-1", 90.0)
                .to_profile::<4>()
                .bands
        );
        // Without bands the file is format 3 with no `bands` key, as format 2 was.
        let plain = sample();
        assert!(!plain.to_json().contains("bands"));
    }

    #[test]
    fn bad_bands_are_typed_errors() {
        let cases: [fn(&mut BandsFile); 6] = [
            |b| b.cells.clear(),
            |b| b.cells[0].speed_band = SPEED_BANDS as u8,
            |b| b.cells[1] = b.cells[0].clone(),
            |b| b.cells[0].cycles = MIN_BAND_CYCLES - 1,
            |b| {
                b.cells[0].segment_q24.pop();
            },
            |b| b.cells[0].segment_q24[0] = 3 * Q24_ONE,
        ];
        for (k, break_it) in cases.iter().enumerate() {
            let mut f = banded();
            break_it(f.bands.as_mut().unwrap());
            assert!(
                matches!(
                    ProfileFile::parse(f.to_json().as_bytes()),
                    Err(ProfileError::Invalid(_))
                ),
                "case {k}"
            );
        }
        let mut f = banded();
        f.bands.as_mut().unwrap().load_step_q8 = 0;
        assert!(ProfileFile::parse(f.to_json().as_bytes()).is_err());
        let mut f = banded();
        f.format = FORMAT_V2.into();
        assert!(
            ProfileFile::parse(f.to_json().as_bytes()).is_err(),
            "bands need format 3"
        );
    }

    #[test]
    fn the_corrections_error_is_kept_and_optional() {
        let mut p = Profile::<4>::identity(4, 6000);
        p.cycles = 800;
        p.correction_error_ppm = 146;
        let f = ProfileFile::new(&p, &[1, 3, 4, 2], "36-1", 90.0);
        let json = f.to_json();
        assert!(json.contains("\"correction_error_ppm\": 146"), "{json}");
        let back = ProfileFile::parse(json.as_bytes()).unwrap();
        assert_eq!(back.to_profile::<4>().correction_error_ppm, 146);
        // A file written before it: 0, and the bound falls back to the metric's spread.
        let old = sample();
        assert!(!old.to_json().contains("correction_error_ppm"));
        let q = ProfileFile::parse(old.to_json().as_bytes())
            .unwrap()
            .to_profile::<4>();
        assert_eq!(q.correction_error_ppm, 0);
        assert_eq!(q.correction_error_bound_ppm(), 6000 * 2925 / (1000 * 14));
    }

    #[test]
    fn a_version_2_file_is_read() {
        let mut f = sample();
        f.format = FORMAT_V2.into();
        let back = ProfileFile::parse(f.to_json().as_bytes()).unwrap();
        assert_eq!(back.to_profile::<4>().segment_q24[1], Q24_ONE + 20);
        assert!(back.bands.is_none());
    }

    #[test]
    fn a_version_1_file_is_read_at_its_resolution() {
        let v1 = br#"{"format":"obdkit-misfire-profile/1","cylinders":4,"firing_order":[1,3,4,2],
            "wheel":"36-1","tdc_offset_deg":90.0,"segment_q16":[65526,65556,65536,65531],
            "peak_q16":[65536,65536,65536,65536],"metric_spread_ppm":6000,"speed_rpm":800.0,
            "cycles":200}"#;
        let f = ProfileFile::parse(v1).unwrap();
        let p: Profile<4> = f.to_profile();
        assert_eq!(p.segment_q24[1], 65556 * 256);
        assert!(p.is_plausible());
    }

    #[test]
    fn bad_files_are_typed_errors() {
        assert!(matches!(
            ProfileFile::parse(b"{not json"),
            Err(ProfileError::Syntax(_))
        ));
        let mut f = sample();
        f.format = "other".into();
        assert!(matches!(
            ProfileFile::parse(f.to_json().as_bytes()),
            Err(ProfileError::Format(_))
        ));
        let mut f = sample();
        f.peak_q16.pop();
        assert!(matches!(
            ProfileFile::parse(f.to_json().as_bytes()),
            Err(ProfileError::Invalid(_))
        ));
        let mut f = sample();
        f.segment_q24[0] = 3 * Q24_ONE;
        assert!(matches!(
            ProfileFile::parse(f.to_json().as_bytes()),
            Err(ProfileError::Invalid(_))
        ));
        let mut f = sample();
        f.cylinders = 13;
        assert!(ProfileFile::parse(f.to_json().as_bytes()).is_err());
    }
}
