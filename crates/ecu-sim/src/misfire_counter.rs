//! The engine ECU's misfire counts as plain numbers, for readers that want counts rather than
//! codes (the virtual dongle's tap in `backends`). No rules live here: the counts are copied
//! from the car's `misfire::RegulationMonitor` ([`crate::car::Car::regulation`]), which owns
//! the 200 / 1000-revolution windows, the P030n / P0300 choice and the code life cycle
//! (CARB 13 CCR 1968.2(e)(3), SAE J1979 Mode 06 MIDs $A1 - $AD).

use crate::vehicle::CYLINDERS;

/// A copy of the regulation monitor's counts, updated by the car at every step.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MisfireCounter {
    /// Misfires per cylinder in the current driving cycle (`RegulationMonitor::trip_counts`,
    /// Mode 06 TID $0C).
    pub this_cycle: [u32; CYLINDERS],
    /// 1000-revolution (emissions) windows the regulation monitor closed since engine start.
    pub windows: u32,
}
