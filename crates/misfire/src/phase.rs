//! The 720-degree phase: which of the two crank revolutions of an engine cycle the crank is
//! in (thesis section 7.3.1.2: the reference tooth or the igniter signal
//! fixes which cylinder each tooth belongs to).
//!
//! - Cam: cycle angle 0 is the first reference tooth after a cam edge. A later cam edge whose
//!   next reference does not land on cycle angle 0 is a phase error (the phase is re-set).
//! - Igniter: a pulse of cylinder `c` marks the region of its firing TDC. The revolution is
//!   chosen so that the pulse's cycle angle is the one closest (circularly) to that TDC, which
//!   tolerates spark advance up to +-180 degrees. (A wasted-spark system fires every
//!   revolution and cannot give the phase; use the cam.)
//! - Without either the tracker says "no phase" and the monitor produces no strokes.

use crate::config::CYCLE_MDEG;
use crate::wheel::REV_MDEG;

/// The phase tracker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhaseTracker {
    /// 0 or 1 when phased (the revolution of the engine cycle), `None` otherwise.
    rev: Option<u8>,
    /// A cam edge arrived; the next reference tooth is cycle angle 0.
    cam_pending: bool,
    errors: u32,
}

/// What a phase input did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseChange {
    /// Nothing new (already consistent, or still waiting).
    None,
    /// The phase became known.
    Acquired,
    /// The phase was known and the input contradicted it; the phase was re-set.
    Error,
}

impl Default for PhaseTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl PhaseTracker {
    /// No phase yet.
    pub const fn new() -> Self {
        PhaseTracker {
            rev: None,
            cam_pending: false,
            errors: 0,
        }
    }

    /// The revolution (0 or 1) when phased.
    pub fn revolution(&self) -> Option<u8> {
        self.rev
    }

    /// Phase errors seen (an input contradicting a known phase).
    pub fn errors(&self) -> u32 {
        self.errors
    }

    /// Forget the phase (the crank sync was lost).
    pub fn reset(&mut self) {
        self.rev = None;
        self.cam_pending = false;
    }

    /// A cam edge.
    pub fn on_cam(&mut self) {
        self.cam_pending = true;
    }

    /// A crank tooth at `crank_angle_mdeg` (0 = reference) was decoded. Returns the change
    /// and the cycle angle of the tooth when phased.
    pub fn on_tooth(
        &mut self,
        crank_angle_mdeg: u32,
        is_reference: bool,
    ) -> (PhaseChange, Option<u32>) {
        let mut change = PhaseChange::None;
        if is_reference {
            if self.cam_pending {
                self.cam_pending = false;
                change = match self.rev {
                    None => PhaseChange::Acquired,
                    Some(1) => PhaseChange::None, // about to toggle to 0: consistent
                    Some(_) => {
                        self.errors = self.errors.saturating_add(1);
                        PhaseChange::Error
                    }
                };
                self.rev = Some(0);
            } else if let Some(r) = self.rev {
                self.rev = Some(r ^ 1);
            }
        }
        let angle = self.rev.map(|r| crank_angle_mdeg + u32::from(r) * REV_MDEG);
        (change, angle)
    }

    /// An igniter pulse of the cylinder whose firing TDC is at cycle angle `tdc_mdeg`,
    /// arriving when the crank is at `crank_angle_mdeg` (the last decoded tooth).
    pub fn on_ignition(&mut self, crank_angle_mdeg: u32, tdc_mdeg: u32) -> PhaseChange {
        let dist = |a: u32| {
            let d = (a + CYCLE_MDEG - tdc_mdeg % CYCLE_MDEG) % CYCLE_MDEG;
            d.min(CYCLE_MDEG - d)
        };
        let a0 = crank_angle_mdeg % REV_MDEG;
        let rev = if dist(a0) <= dist(a0 + REV_MDEG) {
            0
        } else {
            1
        };
        match self.rev {
            None => {
                self.rev = Some(rev);
                PhaseChange::Acquired
            }
            Some(r) if r == rev => PhaseChange::None,
            Some(_) => {
                self.errors = self.errors.saturating_add(1);
                self.rev = Some(rev);
                PhaseChange::Error
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cam_sets_cycle_angle_zero_at_next_reference() {
        let mut p = PhaseTracker::new();
        assert_eq!(p.on_tooth(100_000, false), (PhaseChange::None, None));
        p.on_cam();
        assert_eq!(p.on_tooth(110_000, false), (PhaseChange::None, None));
        assert_eq!(p.on_tooth(0, true), (PhaseChange::Acquired, Some(0)));
        assert_eq!(p.on_tooth(10_000, false).1, Some(10_000));
        assert_eq!(p.on_tooth(0, true).1, Some(360_000));
        p.on_cam();
        assert_eq!(p.on_tooth(0, true), (PhaseChange::None, Some(0)));
        // A cam edge one revolution off is an error and re-phases.
        assert_eq!(p.on_tooth(0, true).1, Some(360_000));
        p.on_cam();
        assert_eq!(p.on_tooth(0, true), (PhaseChange::None, Some(0)));
        p.on_cam();
        assert_eq!(p.on_tooth(0, true), (PhaseChange::Error, Some(0)));
        assert_eq!(p.errors(), 1);
    }

    #[test]
    fn igniter_picks_the_revolution_near_tdc() {
        // Cylinder's TDC at cycle angle 450 deg; spark 20 deg before, crank at 70 deg.
        let mut p = PhaseTracker::new();
        assert_eq!(p.on_ignition(70_000, 450_000), PhaseChange::Acquired);
        assert_eq!(p.revolution(), Some(1));
        // TDC at 10 deg, spark at crank 350 deg of the previous revolution (cycle 710).
        let mut p = PhaseTracker::new();
        p.on_ignition(350_000, 10_000);
        assert_eq!(p.revolution(), Some(1));
        assert_eq!(p.on_ignition(350_000, 370_000), PhaseChange::Error);
        assert_eq!(p.revolution(), Some(0));
    }
}
