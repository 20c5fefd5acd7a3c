//! Crank tooth decoder: finds the wheel's reference, keeps the tooth index and crank angle,
//! and detects a missing or extra edge (thesis section 6.2.7, Figure 6.3: "each transition of
//! a gear tooth is the completion of an angular displacement"; the reference is the thesis's
//! double tooth, section 7.2, or the gap of an `N-M` wheel).
//!
//! Every check is a ratio of the current period to the previous one, compared with the ratio
//! of the two intervals' nominal angles, so the decoder follows speed changes:
//! `period * interval_prev` must lie within `tolerance` of `prev_period * interval`. Integers
//! only (`u64` products of `u32` values).
//!
//! Acquisition: on an `N-M` wheel a period at least `(M + 2) / 2` times the previous one is
//! taken as the gap; on an `N+1` wheel a period at most 3/4 of the previous one ends at the
//! extra tooth. The candidate becomes *confirmed* when the next reference arrives exactly where
//! the tooth count expects it; only a loss from the confirmed state counts as a sync loss.

use crate::wheel::Wheel;

/// Tolerance on period ratios, in permille: 1500 accepts a period between 1/1.5 and 1.5
/// times the one the previous period predicts. Must stay below 2000 so that one missing edge
/// (a doubled period) is always caught.
pub const DEFAULT_TOLERANCE_PERMILLE: u32 = 1500;

/// Why the decoder dropped its synchronisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum SyncLossReason {
    /// A period out of the tolerated ratio: a missing edge, an extra edge, or a reference where
    /// none was expected (or none where one was).
    RatioOutOfBounds,
    /// An edge earlier than the previous one (or at the same time).
    TimeNotIncreasing,
    /// A period longer than `u32::MAX` ns or no edge until the stall deadline.
    Stall,
}

/// One decoded crank edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tooth {
    /// Tooth index from the reference (0 = the reference tooth).
    pub index: u16,
    /// Crank angle of this edge in millidegrees (0..360 000).
    pub angle_mdeg: u32,
    /// Nominal angle of the interval that ends at this edge, millidegrees.
    pub interval_mdeg: u32,
    /// Measured duration of that interval, ns.
    pub period_ns: u32,
    /// Time of this edge, ns.
    pub time_ns: u64,
    /// The reference has been seen twice at the expected place since the last loss.
    pub confirmed: bool,
}

/// What one crank edge did to the decoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decoded {
    /// Not synchronised yet (still looking for the reference).
    Searching,
    /// A tooth with a known index and angle.
    Tooth(Tooth),
    /// Synchronisation was lost at this edge. `counted` is true when the decoder had been
    /// confirmed (so `sync_losses` went up). The same edge may already have started a new
    /// acquisition.
    Lost {
        /// Why.
        reason: SyncLossReason,
        /// Whether this loss was counted in `sync_losses`.
        counted: bool,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    /// No edge yet.
    Idle,
    /// Have the last edge (and maybe its period) but no reference.
    Searching { last_period: u32 },
    /// Tooth index known.
    Synced {
        index: u16,
        last_period: u32,
        confirmed: bool,
        /// Angle of tooth `index` and of the interval ending at it (cached: one division
        /// per edge instead of five).
        angle: u32,
        interval: u32,
    },
}

/// The tooth decoder (sans-IO: feed it edge times, it never reads a clock).
#[derive(Clone, Debug)]
pub struct ToothDecoder {
    wheel: Wheel,
    /// `wheel.teeth()`, kept (the per-edge path reads it).
    teeth: u16,
    tolerance_permille: u32,
    last_time_ns: u64,
    state: State,
    sync_losses: u32,
    syncs: u32,
}

/// The wheel cannot be decoded (see [`crate::WheelError`]) or the tolerance is not in
/// `1001..=1999` permille.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecoderConfigError;

impl ToothDecoder {
    /// A decoder for `wheel` with [`DEFAULT_TOLERANCE_PERMILLE`].
    pub fn new(wheel: Wheel) -> Result<Self, DecoderConfigError> {
        Self::with_tolerance(wheel, DEFAULT_TOLERANCE_PERMILLE)
    }

    /// A decoder for `wheel` accepting period ratios within `tolerance_permille` / 1000.
    pub fn with_tolerance(
        wheel: Wheel,
        tolerance_permille: u32,
    ) -> Result<Self, DecoderConfigError> {
        if wheel.validate().is_err() || !(1001..=1999).contains(&tolerance_permille) {
            return Err(DecoderConfigError);
        }
        Ok(ToothDecoder {
            wheel,
            teeth: wheel.teeth(),
            tolerance_permille,
            last_time_ns: 0,
            state: State::Idle,
            sync_losses: 0,
            syncs: 0,
        })
    }

    /// The wheel being decoded.
    pub fn wheel(&self) -> Wheel {
        self.wheel
    }

    /// Losses of a confirmed synchronisation so far.
    pub fn sync_losses(&self) -> u32 {
        self.sync_losses
    }

    /// Times a synchronisation was confirmed (the first sync and every re-sync).
    pub fn syncs(&self) -> u32 {
        self.syncs
    }

    /// True when the tooth index is known and confirmed.
    pub fn is_confirmed(&self) -> bool {
        matches!(
            self.state,
            State::Synced {
                confirmed: true,
                ..
            }
        )
    }

    /// Time of the last edge, ns (0 before the first).
    pub fn last_time_ns(&self) -> u64 {
        self.last_time_ns
    }

    /// The time (ns) after which, without a new edge, the engine is taken as stalled:
    /// eight times the longest interval the wheel has, at the last period's speed.
    pub fn stall_deadline_ns(&self) -> Option<u64> {
        let last_period = match self.state {
            State::Idle => return None,
            State::Searching { last_period } | State::Synced { last_period, .. } => last_period,
        };
        if last_period == 0 {
            return None;
        }
        let factor = 8 * (u64::from(self.wheel.missing()) + 1);
        Some(
            self.last_time_ns
                .saturating_add(u64::from(last_period).saturating_mul(factor)),
        )
    }

    /// No edge arrived by `now_ns`: drop the synchronisation if the stall deadline passed.
    pub fn handle_timeout(&mut self, now_ns: u64) -> Option<Decoded> {
        match self.stall_deadline_ns() {
            Some(deadline) if now_ns >= deadline => {
                let counted = self.is_confirmed();
                if counted {
                    self.sync_losses = self.sync_losses.saturating_add(1);
                }
                self.state = State::Idle;
                Some(Decoded::Lost {
                    reason: SyncLossReason::Stall,
                    counted,
                })
            }
            _ => None,
        }
    }

    #[inline]
    fn ratio_ok(&self, period: u32, interval: u32, prev_period: u32, prev_interval: u32) -> bool {
        // period / interval ≈ prev_period / prev_interval, within the tolerance.
        let t = self.tolerance_permille;
        if interval == prev_interval {
            // Two intervals of one angle (every regular tooth): the angles cancel, and the
            // comparison is 32 x 32 -> 64 bits.
            let (p, q) = (u64::from(period), u64::from(prev_period));
            return p * 1000 <= q * u64::from(t) && q * 1000 <= p * u64::from(t);
        }
        let x = u64::from(period) * u64::from(prev_interval);
        let y = u64::from(prev_period) * u64::from(interval);
        let t = u64::from(self.tolerance_permille);
        x * 1000 <= y * t && y * 1000 <= x * t
    }

    /// Is `period` (following `prev_period`) the wheel's reference interval?
    fn is_reference_candidate(&self, period: u32, prev_period: u32) -> bool {
        if prev_period == 0 || period == 0 {
            return false;
        }
        let p = u64::from(period);
        let q = u64::from(prev_period);
        match self.wheel {
            Wheel::MissingTooth { missing, .. } => 2 * p >= q * (u64::from(missing) + 2),
            Wheel::ExtraTooth { .. } => 4 * p <= 3 * q,
        }
    }

    fn lose(&mut self, reason: SyncLossReason) -> Decoded {
        let counted = self.is_confirmed();
        if counted {
            self.sync_losses = self.sync_losses.saturating_add(1);
        }
        Decoded::Lost { reason, counted }
    }

    /// Feeds one crank edge at `time_ns`.
    pub fn on_edge(&mut self, time_ns: u64) -> Decoded {
        if matches!(self.state, State::Idle) {
            self.last_time_ns = time_ns;
            self.state = State::Searching { last_period: 0 };
            return Decoded::Searching;
        }
        if time_ns <= self.last_time_ns {
            let d = self.lose(SyncLossReason::TimeNotIncreasing);
            self.last_time_ns = time_ns;
            self.state = State::Searching { last_period: 0 };
            return d;
        }
        let Ok(period) = u32::try_from(time_ns - self.last_time_ns) else {
            let d = self.lose(SyncLossReason::Stall);
            self.last_time_ns = time_ns;
            self.state = State::Searching { last_period: 0 };
            return d;
        };
        self.last_time_ns = time_ns;
        let teeth = self.teeth;
        match self.state {
            State::Idle => Decoded::Searching,
            State::Searching { last_period } => self.acquire(period, last_period, time_ns),
            State::Synced {
                index,
                last_period,
                confirmed,
                angle,
                interval: prev_interval,
            } => {
                let next = if index + 1 >= teeth { 0 } else { index + 1 };
                let next_angle = self.angle(next);
                let interval = if next_angle > angle {
                    next_angle - angle
                } else {
                    next_angle + crate::wheel::REV_MDEG - angle
                };
                if self.ratio_ok(period, interval, last_period, prev_interval) {
                    let now_confirmed = confirmed || next == 0;
                    if now_confirmed && !confirmed {
                        self.syncs = self.syncs.saturating_add(1);
                    }
                    self.state = State::Synced {
                        index: next,
                        last_period: period,
                        confirmed: now_confirmed,
                        angle: next_angle,
                        interval,
                    };
                    Decoded::Tooth(Tooth {
                        index: next,
                        angle_mdeg: next_angle,
                        interval_mdeg: interval,
                        period_ns: period,
                        time_ns,
                        confirmed: now_confirmed,
                    })
                } else {
                    let d = self.lose(SyncLossReason::RatioOutOfBounds);
                    // The same period may be the reference we were not expecting.
                    let _ = self.acquire(period, last_period, time_ns);
                    d
                }
            }
        }
    }

    fn acquire(&mut self, period: u32, last_period: u32, time_ns: u64) -> Decoded {
        if self.is_reference_candidate(period, last_period) {
            self.state = State::Synced {
                index: 0,
                last_period: period,
                confirmed: false,
                angle: 0,
                interval: self.interval(0),
            };
            Decoded::Tooth(Tooth {
                index: 0,
                angle_mdeg: 0,
                interval_mdeg: self.interval(0),
                period_ns: period,
                time_ns,
                confirmed: false,
            })
        } else {
            self.state = State::Searching {
                last_period: period,
            };
            Decoded::Searching
        }
    }

    fn interval(&self, i: u16) -> u32 {
        self.wheel.interval_mdeg(i).unwrap_or(1)
    }

    /// `wheel.tooth_angle_mdeg(i)` for `i < teeth` (the per-edge path: one 32-bit division,
    /// no range checks; `i * REV_MDEG` fits in 32 bits for every valid wheel).
    #[inline]
    fn angle(&self, i: u16) -> u32 {
        let rev = crate::wheel::REV_MDEG;
        match self.wheel {
            Wheel::MissingTooth { positions, .. } => u32::from(i) * rev / u32::from(positions),
            Wheel::ExtraTooth { positions } => {
                let pitch = rev / u32::from(positions);
                if i == 0 {
                    0
                } else {
                    pitch / 2 + (u32::from(i) - 1) * pitch
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Edge times of a wheel at constant speed: `revs` revolutions at `ns_per_rev`.
    fn edges(wheel: Wheel, revs: u32, ns_per_rev: u64, start: u64) -> impl Iterator<Item = u64> {
        let teeth = wheel.teeth();
        (0..revs).flat_map(move |r| {
            (0..teeth).map(move |i| {
                let a = u64::from(wheel.tooth_angle_mdeg(i).unwrap());
                start + u64::from(r) * ns_per_rev + a * ns_per_rev / 360_000
            })
        })
    }

    fn run(d: &mut ToothDecoder, it: impl Iterator<Item = u64>) -> (u32, Option<Tooth>) {
        let mut n = 0;
        let mut last = None;
        for t in it {
            if let Decoded::Tooth(tooth) = d.on_edge(t) {
                n += 1;
                last = Some(tooth);
            }
        }
        (n, last)
    }

    #[test]
    fn the_per_edge_angle_is_the_wheels() {
        let max = crate::wheel::MAX_POSITIONS;
        for positions in 2..=max {
            let mut wheels = std::vec![Wheel::ExtraTooth { positions }];
            for missing in 1..positions {
                wheels.push(Wheel::MissingTooth { positions, missing });
            }
            for w in wheels {
                let Ok(d) = ToothDecoder::new(w) else {
                    continue;
                };
                assert_eq!(d.teeth, w.teeth());
                for i in 0..w.teeth() {
                    assert_eq!(Some(d.angle(i)), w.tooth_angle_mdeg(i), "{w} tooth {i}");
                }
            }
        }
    }

    #[test]
    fn syncs_on_36_1_gap_and_keeps_angle() {
        let w = Wheel::W36_1;
        let mut d = ToothDecoder::new(w).unwrap();
        // Start mid-wheel: the first revolution is a partial one.
        let (_, last) = run(&mut d, edges(w, 3, 75_000_000, 1_000).skip(10));
        let last = last.unwrap();
        assert!(last.confirmed);
        assert_eq!(last.index, 34);
        assert_eq!(last.angle_mdeg, 340_000);
        assert_eq!(d.sync_losses(), 0);
        assert_eq!(d.syncs(), 1);
    }

    #[test]
    fn syncs_on_12_plus_1_extra_tooth() {
        let w = Wheel::THESIS_12_PLUS_1;
        let mut d = ToothDecoder::new(w).unwrap();
        let (_, last) = run(&mut d, edges(w, 3, 60_000_000, 0).skip(4));
        let last = last.unwrap();
        assert!(last.confirmed);
        assert_eq!(last.index, 12);
        assert_eq!(last.angle_mdeg, 345_000);
    }

    #[test]
    fn missing_edge_is_a_counted_loss_and_resyncs() {
        let w = Wheel::W60_2;
        let mut d = ToothDecoder::new(w).unwrap();
        let all: std::vec::Vec<u64> = edges(w, 6, 20_000_000, 0).collect();
        let mut lost = 0;
        for (k, t) in all.iter().enumerate() {
            if k == 150 {
                continue; // drop one edge
            }
            if let Decoded::Lost { counted: true, .. } = d.on_edge(*t) {
                lost += 1;
            }
        }
        assert_eq!(lost, 1);
        assert_eq!(d.sync_losses(), 1);
        assert_eq!(d.syncs(), 2);
        assert!(d.is_confirmed());
    }

    #[test]
    fn extra_edge_is_detected() {
        let w = Wheel::W36_1;
        let mut d = ToothDecoder::new(w).unwrap();
        let all: std::vec::Vec<u64> = edges(w, 5, 36_000_000, 0).collect();
        for (k, t) in all.iter().enumerate() {
            d.on_edge(*t);
            if k == 80 {
                d.on_edge(*t + 300_000); // a glitch between two teeth
            }
        }
        assert_eq!(d.sync_losses(), 1);
        assert!(d.is_confirmed());
    }

    #[test]
    fn follows_acceleration() {
        // 800 -> 4000 rpm over 20 revolutions, no sync loss.
        let w = Wheel::W36_1;
        let mut d = ToothDecoder::new(w).unwrap();
        let mut t = 0u64;
        let mut angle_deg = 0.0f64;
        let mut n = 0;
        while angle_deg < 20.0 * 360.0 {
            let rpm = 800.0 + 3200.0 * angle_deg / (20.0 * 360.0);
            let pos = (angle_deg / 10.0).round() as u64 % 36;
            if pos != 35 {
                d.on_edge(t);
                n += 1;
            }
            let dt = 10.0 / (rpm * 6.0) * 1e9;
            t += dt as u64;
            angle_deg += 10.0;
        }
        assert!(n > 600);
        assert_eq!(d.sync_losses(), 0);
        assert!(d.is_confirmed());
    }

    #[test]
    fn backwards_time_and_stall() {
        let w = Wheel::W36_1;
        let mut d = ToothDecoder::new(w).unwrap();
        run(&mut d, edges(w, 3, 36_000_000, 10_000_000));
        assert!(d.is_confirmed());
        assert!(matches!(
            d.on_edge(5),
            Decoded::Lost {
                reason: SyncLossReason::TimeNotIncreasing,
                counted: true
            }
        ));
        run(&mut d, edges(w, 3, 36_000_000, 100_000_000));
        assert!(d.is_confirmed());
        let deadline = d.stall_deadline_ns().unwrap();
        assert_eq!(d.handle_timeout(deadline - 1), None);
        assert!(matches!(
            d.handle_timeout(deadline),
            Some(Decoded::Lost {
                reason: SyncLossReason::Stall,
                ..
            })
        ));
        assert_eq!(d.sync_losses(), 2);
    }

    #[test]
    fn cached_intervals_equal_the_wheel_s() {
        for w in [
            Wheel::W36_1,
            Wheel::W60_2,
            Wheel::THESIS_12_PLUS_1,
            Wheel::MissingTooth {
                positions: 7,
                missing: 2,
            },
        ] {
            let mut d = ToothDecoder::new(w).unwrap();
            let ns = 7_000_000u64 * u64::from(w.teeth());
            for t in edges(w, 4, ns, 0) {
                if let Decoded::Tooth(tooth) = d.on_edge(t) {
                    assert_eq!(Some(tooth.interval_mdeg), w.interval_mdeg(tooth.index));
                    assert_eq!(Some(tooth.angle_mdeg), w.tooth_angle_mdeg(tooth.index));
                }
            }
            assert!(d.is_confirmed(), "{w}");
        }
    }

    #[test]
    fn rejects_bad_config() {
        assert!(ToothDecoder::with_tolerance(Wheel::W36_1, 2000).is_err());
        assert!(
            ToothDecoder::new(Wheel::MissingTooth {
                positions: 3,
                missing: 2
            })
            .is_err()
        );
    }
}
