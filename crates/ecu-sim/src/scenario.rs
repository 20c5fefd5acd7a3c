//! Fault scenarios the simulated vehicle can run (what a mechanic meets in the workshop).

use core::fmt;
use core::str::FromStr;

/// What is wrong with the simulated car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scenario {
    /// Nothing: monitors complete, no DTC.
    Healthy,
    /// Cylinder 3 starts to misfire after [`MISFIRE3_ONSET_S`] seconds: its Mode 06 counts
    /// rise, P0303 goes pending then confirmed, the MIL comes on.
    Misfire3,
    /// An intake leak: long-term fuel trim climbs past +25 %, P0171 (system too lean, bank 1).
    Lean,
    /// A lazy upstream O2 sensor: slow switching, P0133 (O2 sensor slow response B1S1).
    O2,
}

/// Engine run time (s) after which cylinder 3 begins to misfire in [`Scenario::Misfire3`].
pub const MISFIRE3_ONSET_S: f64 = 60.0;

impl Scenario {
    /// Every scenario.
    pub const ALL: [Scenario; 4] = [
        Scenario::Healthy,
        Scenario::Misfire3,
        Scenario::Lean,
        Scenario::O2,
    ];

    /// The name used on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Scenario::Healthy => "healthy",
            Scenario::Misfire3 => "misfire3",
            Scenario::Lean => "lean",
            Scenario::O2 => "o2",
        }
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A scenario name that is not one of [`Scenario::name`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownScenario(pub String);

impl fmt::Display for UnknownScenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown scenario {:?} (expected healthy, misfire3, lean or o2)",
            self.0
        )
    }
}

impl std::error::Error for UnknownScenario {}

impl FromStr for Scenario {
    type Err = UnknownScenario;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let l = s.to_ascii_lowercase();
        Scenario::ALL
            .into_iter()
            .find(|x| x.name() == l)
            .ok_or_else(|| UnknownScenario(s.to_string()))
    }
}
