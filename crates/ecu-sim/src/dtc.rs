//! Diagnostic trouble codes as the ECU stores them: pending, confirmed (stored) and
//! permanent lists, the MIL, and the freeze frame (SAE J1979 services 02, 03, 04, 07, 0A).
//! The misfire codes' life cycle is `misfire::RegulationMonitor`'s ([`crate::car`]); this
//! store holds the other monitors' codes, and the freeze frame and permanent codes of all.

use crate::vehicle::Snapshot;
use core::fmt;

/// A DTC in its two-byte J1979 encoding (SAE J2012 / J1979 §6.3: bits 15-14 the system
/// letter P/C/B/U, then four hex digits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Dtc(pub u16);

impl Dtc {
    /// A powertrain code `P` + four hex digits, e.g. `Dtc::p(0x0303)` is P0303.
    pub const fn p(code: u16) -> Self {
        Dtc(code & 0x3FFF)
    }

    /// The two bytes sent on the wire.
    pub const fn to_bytes(self) -> [u8; 2] {
        self.0.to_be_bytes()
    }
}

impl fmt::Display for Dtc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let letter = ['P', 'C', 'B', 'U'][(self.0 >> 14) as usize];
        write!(f, "{letter}{:04X}", self.0 & 0x3FFF)
    }
}

/// P0171: system too lean, bank 1.
pub const P0171: Dtc = Dtc::p(0x0171);
/// P0133: O2 sensor circuit slow response, bank 1 sensor 1.
pub const P0133: Dtc = Dtc::p(0x0133);

/// The DTC of a misfire code (SAE J2012: P0300, P0301 - P0312).
pub fn misfire_dtc(code: misfire::MisfireCode) -> Dtc {
    Dtc(u16::from_be_bytes(code.to_bytes()))
}

/// True for P0300 - P0312.
pub fn is_misfire_dtc(d: Dtc) -> bool {
    (0x0300..=0x0312).contains(&d.0)
}

/// The data the ECU froze when the first emission-related DTC was stored (J1979 service 02,
/// frame 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreezeFrame {
    /// The DTC that caused the freeze frame (PID 02).
    pub dtc: Dtc,
    /// The live values at that moment.
    pub values: Snapshot,
}

/// The fault memory of one ECU.
#[derive(Clone, Debug, Default)]
pub struct DtcStore {
    /// Pending codes (service 07): failed in the current or last driving cycle.
    pub pending: Vec<Dtc>,
    /// Confirmed codes (service 03).
    pub confirmed: Vec<Dtc>,
    /// Permanent codes (service 0A): not erasable by service 04.
    pub permanent: Vec<Dtc>,
    /// The freeze frame, if one is stored.
    pub freeze: Option<FreezeFrame>,
    /// Malfunction indicator lamp commanded on.
    pub mil: bool,
}

impl DtcStore {
    /// Record a first failure: the code becomes pending; the first stored code also freezes
    /// a frame (misfire and fuel-system codes freeze at the pending stage, 40 CFR 86.1806-05(j)).
    pub fn set_pending(&mut self, dtc: Dtc, now: &Snapshot) {
        if !self.pending.contains(&dtc) {
            self.pending.push(dtc);
        }
        if self.freeze.is_none() {
            self.freeze = Some(FreezeFrame { dtc, values: *now });
        }
    }

    /// Record a confirmed failure: stored code, permanent code, MIL on.
    pub fn confirm(&mut self, dtc: Dtc, now: &Snapshot) {
        self.set_pending(dtc, now);
        if !self.confirmed.contains(&dtc) {
            self.confirmed.push(dtc);
        }
        if !self.permanent.contains(&dtc) {
            self.permanent.push(dtc);
        }
        self.mil = true;
    }

    /// Service 04: erase pending and confirmed codes and the freeze frame, MIL off.
    /// Permanent codes stay until the monitor passes again (J1979 §6.10, service 0A).
    pub fn clear(&mut self) {
        self.pending.clear();
        self.confirmed.clear();
        self.freeze = None;
        self.mil = false;
    }

    /// A monitor ran and passed for `dtc`: a permanent code whose fault is gone is erased.
    pub fn passed(&mut self, dtc: Dtc) {
        if !self.confirmed.contains(&dtc) {
            self.permanent.retain(|d| *d != dtc);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::vehicle::Vehicle;

    #[test]
    fn codes_format_and_encode() {
        assert_eq!(
            misfire_dtc(misfire::MisfireCode::Cylinder(3)).to_string(),
            "P0303"
        );
        assert_eq!(
            misfire_dtc(misfire::MisfireCode::Cylinder(3)).to_bytes(),
            [0x03, 0x03]
        );
        assert_eq!(
            misfire_dtc(misfire::MisfireCode::Cylinder(12)).to_string(),
            "P0312"
        );
        assert!(is_misfire_dtc(Dtc::p(0x0300)) && !is_misfire_dtc(P0171));
        assert_eq!(Dtc(0x4123).to_string(), "C0123");
        assert_eq!(Dtc(0xC001).to_string(), "U0001");
    }

    #[test]
    fn lifecycle_pending_confirmed_clear_permanent() {
        let s = Vehicle::new(Scenario::Healthy, 1).snapshot();
        let mut st = DtcStore::default();
        st.set_pending(misfire_dtc(misfire::MisfireCode::Cylinder(3)), &s);
        assert_eq!(
            st.pending,
            vec![misfire_dtc(misfire::MisfireCode::Cylinder(3))]
        );
        assert!(!st.mil && st.freeze.is_some());
        st.confirm(misfire_dtc(misfire::MisfireCode::Cylinder(3)), &s);
        assert!(st.mil);
        assert_eq!(
            st.permanent,
            vec![misfire_dtc(misfire::MisfireCode::Cylinder(3))]
        );
        st.clear();
        assert!(st.pending.is_empty() && st.confirmed.is_empty() && st.freeze.is_none());
        assert_eq!(
            st.permanent,
            vec![misfire_dtc(misfire::MisfireCode::Cylinder(3))]
        );
        st.passed(misfire_dtc(misfire::MisfireCode::Cylinder(3)));
        assert!(st.permanent.is_empty());
    }
}
