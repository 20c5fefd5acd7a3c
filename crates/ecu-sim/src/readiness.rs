//! Readiness (I/M) monitors: which on-board monitors the ECU supports and whether each has
//! completed since the codes were last cleared (J1979 PID 01 bytes B-D, PID 41 for the
//! current driving cycle; spark-ignition layout).

/// A non-continuous monitor of a spark-ignition engine (PID 01 byte C/D bit positions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Monitor {
    /// Catalyst (bit 0).
    Catalyst = 0,
    /// Evaporative system (bit 2).
    Evap = 2,
    /// Oxygen sensor (bit 5).
    O2Sensor = 5,
    /// Oxygen sensor heater (bit 6).
    O2Heater = 6,
    /// EGR / VVT system (bit 7).
    Egr = 7,
}

/// Seconds of warm running (coolant above 60 °C; heater: any running) after which each
/// supported monitor completes, if its fault is absent.
pub const COMPLETE_AFTER_S: [(Monitor, f64); 5] = [
    (Monitor::O2Heater, 40.0),
    (Monitor::O2Sensor, 120.0),
    (Monitor::Catalyst, 240.0),
    (Monitor::Egr, 300.0),
    (Monitor::Evap, 600.0),
];

/// Progress of the monitors since the last clear.
#[derive(Clone, Debug, Default)]
pub struct Readiness {
    /// Warm running seconds since clear.
    pub warm_s: f64,
    /// Running seconds since clear (for the heater monitor).
    pub run_s: f64,
    /// Monitors held incomplete because their fault is present.
    pub blocked: Vec<Monitor>,
}

impl Readiness {
    /// True if monitor `m` has completed since the last clear.
    pub fn complete(&self, m: Monitor) -> bool {
        if self.blocked.contains(&m) {
            return false;
        }
        COMPLETE_AFTER_S.iter().any(|&(x, after)| {
            x == m
                && if m == Monitor::O2Heater {
                    self.run_s >= after
                } else {
                    self.warm_s >= after
                }
        })
    }

    /// PID 01 byte C (supported) and byte D (1 = not complete).
    pub fn bytes_cd(&self) -> (u8, u8) {
        let mut sup = 0u8;
        let mut inc = 0u8;
        for &(m, _) in &COMPLETE_AFTER_S {
            sup |= 1 << m as u8;
            if !self.complete(m) {
                inc |= 1 << m as u8;
            }
        }
        (sup, inc)
    }

    /// Service 04 resets every monitor to not complete.
    pub fn clear(&mut self) {
        self.warm_s = 0.0;
        self.run_s = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monitors_complete_over_time_and_reset_on_clear() {
        let mut r = Readiness::default();
        assert_eq!(r.bytes_cd(), (0b1110_0101, 0b1110_0101));
        r.run_s = 50.0;
        r.warm_s = 130.0;
        assert_eq!(r.bytes_cd().1, 0b1000_0101);
        r.warm_s = 1000.0;
        assert_eq!(r.bytes_cd().1, 0);
        r.blocked.push(Monitor::Catalyst);
        assert_eq!(r.bytes_cd().1, 1);
        r.clear();
        assert_eq!(r.bytes_cd().1, 0b1110_0101);
    }
}
