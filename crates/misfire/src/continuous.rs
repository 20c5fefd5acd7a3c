//! Continuous misfire of one cylinder (isolated within 20 engine cycles at any
//! speed), decided from two views over the last [`SPAN`] judged events of each cylinder:
//!
//! - **Classifier flags**: the cylinder was flagged in at least half of its last [`SPAN`]
//!   events (a random misfire at the regulations' rates, a few per cent, never comes close).
//! - **Mean loss**: the classifier's deviations of this cylinder average below
//!   `-threshold / 4` over its last [`MEAN_SPAN`] judged events (none of which needs to pass
//!   the threshold). With a threshold of about 12 sigma of one event that is about 8 sigma of
//!   an 8-event mean: a dead cylinder whose single events drown in the timer noise at high
//!   speed still shows. A weak cylinder (say 90 % of its work) loses a tenth of a misfire's
//!   signal, and with 3 % cycle-to-cycle variation of the combustions the healthy spread alone
//!   keeps the threshold above about a third of a misfire's signal, so a weak cylinder stays
//!   below a quarter of the threshold in the mean.
//! - **Thesis largest diagonal** (section 6.2.7): the thesis monitor's state (Eq 6.9, the
//!   cylinder that lost the most speed in the cycle) was this cylinder in each of the last
//!   [`SPAN`] cycles, so F's diagonal grows on it alone, *and* the classifier's deviations of
//!   this cylinder average below `-threshold / 8` over its last [`SPAN`] events: with a
//!   threshold of about 12 sigma of one event, that mean is about 6 sigma of a [`SPAN`]-event
//!   mean below zero. This view sees a dead cylinder whose single events drown in the
//!   timer noise at high speed (the mean of 16 events has a quarter of the noise); the second
//!   condition keeps a cylinder that is only the weakest (the thesis's states always name
//!   some cylinder) from being called dead once the classifier's per-cylinder baseline has
//!   absorbed it.
//!
//! While a cylinder is in continuous misfire, the detector counts each of its judged events that lost speed (deviation below a quarter of the threshold's loss) as
//! a misfire in the regulation windows. `no_std`, no allocation, integers only.

/// Events (engine cycles) the flag and thesis views look back over.
pub const SPAN: usize = 16;
/// Events the mean-loss view averages.
pub const MEAN_SPAN: usize = 8;

/// The per-cylinder histories of the continuous-misfire decision, up to `N` cylinders.
#[derive(Clone, Debug)]
pub struct ContinuousMisfire<const N: usize> {
    cylinders: u8,
    /// Classifier flags of each cylinder's last events (bit 0 = newest).
    flags: [u16; N],
    /// Judged events seen per cylinder (saturating at [`SPAN`]).
    seen: [u8; N],
    /// Deviations of each cylinder's last events, ppm (ring).
    dev: [[i32; SPAN]; N],
    head: [u8; N],
    /// The thesis's last states (cylinder numbers) and how many are known.
    states: [u8; SPAN],
    states_len: u8,
    states_head: u8,
    /// The least mean loss the thesis view accepts, ppm of the metric (0: none).
    states_floor_ppm: u32,
    active: Option<u8>,
}

impl<const N: usize> ContinuousMisfire<N> {
    /// Empty histories for `cylinders` cylinders.
    pub fn new(cylinders: u8) -> Self {
        ContinuousMisfire {
            cylinders: cylinders.clamp(1, N as u8),
            flags: [0; N],
            seen: [0; N],
            dev: [[0; SPAN]; N],
            head: [0; N],
            states: [0; SPAN],
            states_len: 0,
            states_head: 0,
            states_floor_ppm: 0,
            active: None,
        }
    }

    /// The least mean loss (ppm of the metric) the thesis view accepts besides its
    /// `-threshold / 8`: what a profile's own error may leave on a healthy cylinder
    /// ([`crate::Profile::correction_error_bound_ppm`], twice that in the metric). The thesis's
    /// states follow such an offset in every cycle once the cylinders' spreads are smaller
    /// than it (a profile learned at idle used at 3000 rpm), so without this floor they and
    /// the offset alone would call a healthy cylinder dead. Kept across [`Self::reset`].
    pub fn set_states_floor_ppm(&mut self, floor_ppm: u32) {
        self.states_floor_ppm = floor_ppm;
    }

    /// Forgets everything (after a sync loss: the histories no longer follow each other).
    pub fn reset(&mut self) {
        let floor = self.states_floor_ppm;
        *self = Self::new(self.cylinders);
        self.states_floor_ppm = floor;
    }

    /// The cylinder (1-based) in continuous misfire, if any.
    pub fn active(&self) -> Option<u8> {
        self.active
    }

    /// One thesis state (the cycle's cylinder number, Eq 6.9).
    pub fn on_state(&mut self, cylinder: u8) {
        self.states[usize::from(self.states_head)] = cylinder;
        self.states_head = ((usize::from(self.states_head) + 1) % SPAN) as u8;
        self.states_len = (usize::from(self.states_len) + 1).min(SPAN) as u8;
    }

    /// One judged event of `cylinder` (1-based): its flag, deviation and the threshold in
    /// force (ppm). Returns the cylinder in continuous misfire after it.
    pub fn on_event(
        &mut self,
        cylinder: u8,
        flagged: bool,
        deviation_ppm: i32,
        threshold_ppm: u32,
    ) -> Option<u8> {
        let Some(ci) = usize::from(cylinder)
            .checked_sub(1)
            .filter(|&i| i < usize::from(self.cylinders))
        else {
            return self.active;
        };
        self.flags[ci] = (self.flags[ci] << 1) | u16::from(flagged);
        self.seen[ci] = (usize::from(self.seen[ci]) + 1).min(SPAN) as u8;
        self.dev[ci][usize::from(self.head[ci])] = deviation_ppm;
        self.head[ci] = ((usize::from(self.head[ci]) + 1) % SPAN) as u8;
        let full = usize::from(self.seen[ci]) == SPAN;
        let by_flags = self.flags[ci].count_ones() as usize * 2 >= SPAN;
        // The mean-loss view is for a cylinder whose single events are *not* flagged: it
        // averages the unflagged ones among the last MEAN_SPAN (at least six of them), and
        // stays out while any cylinder has two or more flags among its last MEAN_SPAN events
        // (the classifier sees the misfires itself; a misfire also disturbs its neighbours'
        // deviations, which must not name them).
        let recent_mask = (1u16 << MEAN_SPAN) - 1;
        let quiet = (0..usize::from(self.cylinders))
            .all(|c| (self.flags[c] & recent_mask).count_ones() < 2);
        let by_mean = quiet && usize::from(self.seen[ci]) >= MEAN_SPAN && {
            let (sum, n) = (1..=MEAN_SPAN)
                .filter(|&k| self.flags[ci] & (1 << (k - 1)) == 0)
                .map(|k| {
                    let i = (usize::from(self.head[ci]) + SPAN - k) % SPAN;
                    i64::from(self.dev[ci][i])
                })
                .fold((0i64, 0i64), |(s, n), d| (s + d, n + 1));
            n * 4 >= 3 * MEAN_SPAN as i64 && sum * 4 < -i64::from(threshold_ppm) * n
        };
        let by_states = full
            && usize::from(self.states_len) == SPAN
            && self.states.iter().all(|&s| s == cylinder)
            && {
                let sum: i64 = self.dev[ci].iter().map(|&d| i64::from(d)).sum();
                sum * 8 < -i64::from(threshold_ppm) * SPAN as i64
                    && sum < -i64::from(self.states_floor_ppm) * SPAN as i64
            };
        // The flags view may take over from the others; they may not take over from it.
        let held_by_flags = self.active.is_some_and(|a| {
            a != cylinder
                && usize::from(a) >= 1
                && self.flags[usize::from(a) - 1].count_ones() as usize * 2 >= SPAN
        });
        if by_flags || ((by_mean || by_states) && !held_by_flags) {
            self.active = Some(cylinder);
        } else if self.active == Some(cylinder)
            && self.flags[ci].count_ones() as usize * 8 <= SPAN
            && !self.states.iter().all(|&s| s == cylinder)
        {
            // Ends once the views have let go (at most an eighth flagged, the mean loss under a
            // quarter threshold, states mixed).
            self.active = None;
        }
        self.active
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_the_events_flagged_is_continuous() {
        let mut c = ContinuousMisfire::<4>::new(4);
        for k in 0..7 {
            assert_eq!(c.on_event(2, true, -5000, 1000), None, "{k}");
            c.on_event(1, false, 10, 1000);
        }
        assert_eq!(c.on_event(2, true, -5000, 1000), Some(2));
        // A 10 % random misfire never gets there.
        let mut r = ContinuousMisfire::<4>::new(4);
        for k in 0..200 {
            assert_eq!(r.on_event(3, k % 10 == 0, 0, 1000), None);
        }
    }

    #[test]
    fn a_mean_loss_of_a_quarter_threshold_is_continuous() {
        // Deviations alternating -150 / -400 (mean -275, none flagged), states mixed.
        let mut c = ContinuousMisfire::<4>::new(4);
        for k in 0..MEAN_SPAN {
            c.on_state((k % 4 + 1) as u8);
            let d = if k % 2 == 0 { -150 } else { -400 };
            let got = c.on_event(4, false, d, 1000);
            assert_eq!(got, (k + 1 == MEAN_SPAN).then_some(4), "{k}");
        }
        // A weak cylinder: a tenth of a threshold, for ever.
        let mut w = ContinuousMisfire::<4>::new(4);
        for k in 0..100u8 {
            w.on_state(k % 4 + 1);
            assert_eq!(w.on_event(4, false, -100, 1000), None);
        }
        // A random misfire: one flagged loss of three thresholds among eight events is not a
        // mean loss (flagged events are left out of the mean).
        let mut r = ContinuousMisfire::<4>::new(4);
        for k in 0..100u32 {
            let f = k % 9 == 0;
            assert_eq!(r.on_event(2, f, if f { -3000 } else { 0 }, 1000), None);
        }
        // A cylinder flagged continuously takes precedence over a neighbour whose deviations
        // its misfires pull down (the stroke before a misfire loses too).
        let mut n = ContinuousMisfire::<4>::new(4);
        for _ in 0..SPAN {
            n.on_event(4, false, -600, 1000);
            n.on_event(2, true, -6000, 1000);
        }
        assert_eq!(n.active(), Some(2));
    }

    #[test]
    fn the_thesis_run_needs_a_mean_loss_too() {
        // Deviations of an eighth threshold and a bit (no single flag, not a quarter),
        // states all cylinder 4.
        let mut c = ContinuousMisfire::<4>::new(4);
        for k in 0..SPAN {
            c.on_state(4);
            let got = c.on_event(4, false, -130, 1000);
            assert_eq!(got, (k + 1 == SPAN).then_some(4), "{k}");
        }
        // The same states with a mean loss of a tenth threshold: only the weakest cylinder.
        let mut w = ContinuousMisfire::<4>::new(4);
        for _ in 0..40 {
            w.on_state(4);
            assert_eq!(w.on_event(4, false, -100, 1000), None);
        }
    }

    #[test]
    fn it_ends_when_both_views_let_go_and_a_reset_forgets() {
        let mut c = ContinuousMisfire::<4>::new(4);
        for _ in 0..SPAN {
            c.on_state(2);
            c.on_event(2, true, -5000, 1000);
        }
        assert_eq!(c.active(), Some(2));
        let mut k = 0;
        while c.active().is_some() {
            c.on_state((k % 4 + 1) as u8);
            c.on_event(2, false, 0, 1000);
            k += 1;
            assert!(k < 40);
        }
        assert!(k >= SPAN - 2, "{k}");
        c.on_event(2, true, -5000, 1000);
        c.reset();
        assert_eq!(c.active(), None);
        assert_eq!(c.on_event(9, true, 0, 1000), None);
    }

    #[test]
    fn the_thesis_run_needs_a_loss_past_the_profile_error() {
        // Sixteen cycles of states on cylinder 4 with a mean deviation of -130 (past
        // -threshold / 8): continuous, unless the profile's error could leave 200 on it.
        let mut c = ContinuousMisfire::<4>::new(4);
        c.set_states_floor_ppm(200);
        for _ in 0..SPAN * 2 {
            c.on_state(4);
            assert_eq!(c.on_event(4, false, -130, 1000), None);
        }
        c.reset();
        for k in 0..SPAN {
            c.on_state(4);
            let got = c.on_event(4, false, -240, 1000);
            assert_eq!(
                got,
                (k + 1 == SPAN).then_some(4),
                "{k}: floor kept across reset"
            );
        }
    }
}
