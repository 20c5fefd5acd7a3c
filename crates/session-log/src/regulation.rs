//! The Misfire screen's regulation view as a recording holds it (format version 2): the
//! regulation monitor's open 200- / 1000-revolution windows per cylinder (CARB 13 CCR
//! 1968.2(e)(3.4.1): catalyst damage over 200 revolutions, emissions over 1000), the P030n /
//! P0300 state (pending, confirmed: (e)(3.4.2)), the MIL, the CUSUM early warnings, the
//! counting gate and the driving cycle (`docs/session-recording.md`).

use serde::{Deserialize, Serialize};

/// Where a misfire code stands (CARB 13 CCR 1968.2(e)(3.4.2)), as recorded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedCode {
    /// Not set.
    #[default]
    Clear,
    /// Detected once (Mode 07).
    Pending,
    /// Detected again in a later driving cycle (Mode 03), MIL on.
    Confirmed,
}

/// One cylinder's row of the regulation view.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordedCylinder {
    /// Misfires in the open 200-revolution window.
    pub misfires_200: u32,
    /// Misfire rate in the open 200-revolution window (`null` in the file for NaN).
    #[serde(deserialize_with = "crate::nullable::f64")]
    pub rate_200: f64,
    /// Misfires in the open 1000-revolution window.
    pub misfires_1000: u32,
    /// Misfire rate in the open 1000-revolution window (`null` in the file for NaN).
    #[serde(deserialize_with = "crate::nullable::f64")]
    pub rate_1000: f64,
    /// This cylinder's P030n.
    pub code: RecordedCode,
    /// The CUSUM early warning alarmed for this cylinder.
    pub early_warning: bool,
}

/// The regulation view at the time of a `misfire` line (its optional `regulation` field).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RegulationSnapshot {
    /// Per cylinder, cylinder 1 first.
    pub cylinders: Vec<RecordedCylinder>,
    /// Revolutions into the open 200-revolution window.
    pub revs_200: u32,
    /// Revolutions into the open 1000-revolution window.
    pub revs_1000: u32,
    /// P0300 (random / multiple cylinders).
    pub multiple: RecordedCode,
    /// MIL commanded on.
    pub mil_on: bool,
    /// MIL blinking (catalyst-damage rate).
    pub mil_blinking: bool,
    /// Whether events were counted, in words (`counting`, `counting suspended: rough road`).
    pub gate: String,
    /// The driving cycle of the session, 1-based (0: not known).
    #[serde(default)]
    pub trip: u32,
    /// The driving cycle in words (what ended the last one, what confirmation needs).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub trip_note: String,
}
