//! Profile correction: per-cylinder corrections of the segment speeds and of
//! the thesis's per-stroke peaks, learned on a healthy (or fuel-cut) stretch.
//!
//! A tone wheel's tooth-spacing error makes each stroke window span a slightly different true
//! angle than its nominal `720/N` degrees, so its mean (segment) speed is biased by a fixed
//! factor; the peaks (one tooth interval) are biased by that tooth's error. On a healthy engine
//! every cylinder does the same work, so the learned factor of cylinder `c` is the mean over
//! the learning cycles of `mean_of_cycle / value_c` (Q24 for the segment speeds: at high speed
//! a stroke's healthy spread is a few tens of ppm, and Q16's 15 ppm step would itself bias the
//! trend-free state; Q16 for the peaks). The same factors absorb any other
//! fixed per-window bias (the engine's own pattern, a window placement error). The learner
//! then measures, with the corrections applied, the healthy spread of the event metric of
//! [`crate::classify`] (the starting point of its adaptive threshold).
//!
//! **Bands.** On a crank that twists (the wheel on the nose of a torsional crank) the
//! per-window bias is not only the wheel's: the crank's response within each window moves with
//! speed and with the indicated torque, so one set of factors learned at one operating point
//! does not fit another (the thesis, section 6.2.6, leaves every operating point but one
//! open). [`Bands`] holds one set of segment-speed factors per cell of a fixed grid of speed
//! bands ([`SPEED_BANDS`] of 500 rpm) and load bands ([`LOAD_BANDS`] of half an octave of the
//! load proxy, [`OperatingPoint::load_log_q8`]). The learner puts each healthy cycle into the
//! cell of the operating point its corrections are read at: the previous cycle's, smoothed
//! (`crate::detector::Detector::operating_point`). A cell is learned from the trend-free steps
//! between consecutive strokes, not from the ratio to the cycle's mean, so that a band whose
//! cycles mostly accelerate does not learn the acceleration as a bias of its first and last
//! windows. A cell with fewer than [`MIN_BAND_CYCLES`] cycles borrows
//! the factors of the nearest learned cell. The detector reads the factors for the next cycle
//! at the last cycle's operating point, interpolated bilinearly between the four nearest cell
//! centres ([`Bands::correction_at`]). A healthy stretch that fills fewer than two cells gives
//! no bands (one set, as before). The thesis's peaks keep one global set.

use crate::monitor::CycleObservation;

/// One in the Q16 fixed point of the peak corrections.
pub const Q16_ONE: u32 = 1 << 16;
/// One in the Q24 fixed point of the segment-speed corrections.
pub const Q24_ONE: u32 = 1 << 24;

/// Speed bands of a [`Bands`] grid: 500 rpm each (the default step) from 0 to 8000 rpm.
pub const SPEED_BANDS: usize = 16;
/// Load bands of a [`Bands`] grid: half an octave of the load proxy each, the first learned
/// cycle's load in the middle one (so the grid reaches an octave either side of it).
pub const LOAD_BANDS: usize = 5;
/// The default speed step of a band, mdeg/s (500 rpm).
pub const DEFAULT_SPEED_STEP_MDEG_S: u32 = 3_000_000;
/// The default load step of a band, log2 of the load proxy in Q8 (half an octave).
pub const DEFAULT_LOAD_STEP_Q8: u16 = 128;
/// Healthy cycles a band needs to keep its own factors; fewer, and it borrows the nearest
/// learned band's.
pub const MIN_BAND_CYCLES: u32 = 48;

/// `log2(x)` in Q8 (the fraction linear in the mantissa: monotone, within 0.09 of the true
/// logarithm); 0 for 0.
pub fn log2_q8(x: u64) -> u16 {
    if x == 0 {
        return 0;
    }
    let l = x.ilog2();
    let frac = if l >= 8 {
        (x >> (l - 8)) & 255
    } else {
        (x << (8 - l)) & 255
    };
    (l * 256 + frac as u32) as u16
}

/// Where an engine cycle ran: its mean segment speed and its load proxy.
///
/// The load proxy is the cycle's mean over its strokes of `(w_max - w_min) * w_seg`, the
/// window's kinetic-energy swing per unit inertia (`J w dw`): on a rigid crank it is the
/// indicated work of the stroke against the mean torque, independent of the speed, so it
/// scales with the indicated torque (the load) and needs nothing but the tooth times.
/// [`LoadProxy`] accumulates it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct OperatingPoint {
    /// Mean segment speed of the cycle, mdeg/s.
    pub speed_mdeg_s: u32,
    /// `log2` of the load proxy, Q8 ([`log2_q8`]).
    pub load_log_q8: u16,
}

/// Accumulates the load proxy of [`OperatingPoint`] over one cycle's strokes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct LoadProxy {
    acc: u64,
    n: u8,
}

impl LoadProxy {
    /// Adds one stroke (its fastest and slowest tooth speed and its segment speed, mdeg/s).
    /// The first stroke of the firing order starts a new cycle.
    pub fn on_stroke(&mut self, position: u8, max_speed: u32, min_speed: u32, segment: u32) {
        if position == 0 {
            *self = LoadProxy::default();
        }
        let swing = u64::from(max_speed.saturating_sub(min_speed)) * u64::from(segment);
        self.acc = self.acc.saturating_add(swing);
        self.n = self.n.saturating_add(1);
    }

    /// The cycle's load proxy, `log2` in Q8 (0 before any stroke).
    pub fn load_log_q8(&self) -> u16 {
        log2_q8(self.acc / u64::from(self.n.max(1)))
    }
}

/// Per-band segment-speed corrections (module docs): a fixed grid of [`SPEED_BANDS`] x
/// [`LOAD_BANDS`] cells, each with its own Q24 factors and the healthy cycles it was learned
/// over. Band `i` of speed is centred on `(i + 1/2) * speed_step`, band `j` of load on
/// `load_base + j * load_step` (log2 of the load proxy, Q8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bands<const N: usize> {
    /// Width of a speed band, mdeg/s (at least 256).
    pub speed_step_mdeg_s: u32,
    /// Centre of load band 0, log2 of the load proxy in Q8.
    pub load_base_q8: u16,
    /// Width of a load band, log2 Q8 (at least 1).
    pub load_step_q8: u16,
    /// Healthy cycles each cell was learned over (0: borrowed), `[speed][load]`.
    pub cycles: [[u32; LOAD_BANDS]; SPEED_BANDS],
    /// Each cell's segment-speed corrections, Q24, `[speed][load][cylinder - 1]`.
    pub segment_q24: [[[u32; N]; LOAD_BANDS]; SPEED_BANDS],
}

impl<const N: usize> Bands<N> {
    /// An empty grid (every cell the identity, none learned) with the default steps and the
    /// load grid centred on `load_log_q8`.
    pub fn centred_on(load_log_q8: u16) -> Self {
        let half = (LOAD_BANDS / 2) as u16 * DEFAULT_LOAD_STEP_Q8;
        Bands {
            speed_step_mdeg_s: DEFAULT_SPEED_STEP_MDEG_S,
            load_base_q8: load_log_q8.saturating_sub(half),
            load_step_q8: DEFAULT_LOAD_STEP_Q8,
            cycles: [[0; LOAD_BANDS]; SPEED_BANDS],
            segment_q24: [[[Q24_ONE; N]; LOAD_BANDS]; SPEED_BANDS],
        }
    }

    /// Position on the speed axis in Q8 band units from the centre of band 0, clamped to the
    /// grid.
    fn speed_pos_q8(&self, speed_mdeg_s: u32) -> u32 {
        let unit = (self.speed_step_mdeg_s / 256).max(1);
        (speed_mdeg_s / unit)
            .saturating_sub(128)
            .min((SPEED_BANDS as u32 - 1) * 256)
    }

    /// Position on the load axis in Q8 band units from the centre of band 0, clamped.
    fn load_pos_q8(&self, load_log_q8: u16) -> u32 {
        let d = u32::from(load_log_q8.saturating_sub(self.load_base_q8));
        (d * 256 / u32::from(self.load_step_q8.max(1))).min((LOAD_BANDS as u32 - 1) * 256)
    }

    /// The four cells around an operating point and their bilinear weights, Q16 (summing to
    /// 65 536): `[(speed band, load band, weight); 4]`.
    pub fn corners(&self, op: OperatingPoint) -> [(usize, usize, u32); 4] {
        let ps = self.speed_pos_q8(op.speed_mdeg_s);
        let pl = self.load_pos_q8(op.load_log_q8);
        let (i0, fs) = ((ps / 256) as usize, ps % 256);
        let (j0, fl) = ((pl / 256) as usize, pl % 256);
        let i1 = (i0 + 1).min(SPEED_BANDS - 1);
        let j1 = (j0 + 1).min(LOAD_BANDS - 1);
        [
            (i0, j0, (256 - fs) * (256 - fl)),
            (i1, j0, fs * (256 - fl)),
            (i0, j1, (256 - fs) * fl),
            (i1, j1, fs * fl),
        ]
    }

    /// The cell an operating point falls in (nearest centre): `(speed band, load band)`.
    pub fn cell_of(&self, op: OperatingPoint) -> (usize, usize) {
        let s = (self.speed_pos_q8(op.speed_mdeg_s) + 128) / 256;
        let l = (self.load_pos_q8(op.load_log_q8) + 128) / 256;
        (s as usize, l as usize)
    }

    /// Cells learned over at least [`MIN_BAND_CYCLES`] cycles.
    pub fn learned_cells(&self) -> usize {
        self.cycles
            .iter()
            .flatten()
            .filter(|&&c| c >= MIN_BAND_CYCLES)
            .count()
    }

    /// Lets every cell with fewer than [`MIN_BAND_CYCLES`] cycles borrow the factors of the
    /// nearest learned cell (grid distance, speed and load bands alike; on a tie the cell
    /// learned over more cycles, then the lower one), or `global` when no cell is learned. A
    /// borrowing cell's cycle count is set to 0.
    pub fn borrow(&mut self, global: &[u32; N]) {
        let learned: [[bool; LOAD_BANDS]; SPEED_BANDS] = core::array::from_fn(|i| {
            core::array::from_fn(|j| self.cycles[i][j] >= MIN_BAND_CYCLES)
        });
        for i in 0..SPEED_BANDS {
            for j in 0..LOAD_BANDS {
                if learned[i][j] {
                    continue;
                }
                let mut best: Option<(usize, u32, usize, usize)> = None;
                for (a, row) in learned.iter().enumerate() {
                    for (b, &ok) in row.iter().enumerate() {
                        if !ok {
                            continue;
                        }
                        let d = a.abs_diff(i) + b.abs_diff(j);
                        let c = self.cycles[a][b];
                        if best.is_none_or(|(bd, bc, _, _)| d < bd || (d == bd && c > bc)) {
                            best = Some((d, c, a, b));
                        }
                    }
                }
                self.segment_q24[i][j] = match best {
                    Some((_, _, a, b)) => self.segment_q24[a][b],
                    None => *global,
                };
                self.cycles[i][j] = 0;
            }
        }
    }

    /// The corrections at an operating point: bilinear between the four nearest cell centres
    /// (constant beyond the outer centres). Integer only: `4 N` multiplies.
    pub fn correction_at(&self, op: OperatingPoint, cylinders: u8) -> [u32; N] {
        let corners = self.corners(op);
        let n = usize::from(cylinders).min(N);
        let mut out = [Q24_ONE; N];
        for (c, o) in out.iter_mut().enumerate().take(n) {
            let v: u64 = corners
                .iter()
                .map(|&(i, j, w)| u64::from(self.segment_q24[i][j][c]) * u64::from(w))
                .sum();
            *o = ((v + (1 << 15)) >> 16).min(u64::from(u32::MAX)) as u32;
        }
        out
    }

    /// Every factor of the first `cylinders` cylinders within 0.5 .. 2, and the steps usable.
    pub fn is_plausible(&self, cylinders: u8) -> bool {
        let n = usize::from(cylinders).min(N);
        self.speed_step_mdeg_s >= 256
            && self.load_step_q8 >= 1
            && self.segment_q24.iter().flatten().all(|cell| {
                cell[..n]
                    .iter()
                    .all(|&q| (Q24_ONE / 2..=Q24_ONE * 2).contains(&q))
            })
    }
}

/// A learned profile for up to `N` cylinders. All arrays are indexed by cylinder number - 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Profile<const N: usize> {
    /// Cylinders the profile was learned for.
    pub cylinders: u8,
    /// Multiplicative correction of each cylinder's segment speed, Q24 (`Q24_ONE` = none).
    pub segment_q24: [u32; N],
    /// Multiplicative correction of each cylinder's thesis peak `w_i`, Q16.
    pub peak_q16: [u32; N],
    /// Mean absolute deviation of the event metric on the learning stretch, ppm of kinetic
    /// energy (with the corrections applied).
    pub metric_spread_ppm: u32,
    /// Mean segment speed of the learning stretch, mdeg/s.
    pub speed_mdeg_s: u32,
    /// Cycles the corrections were averaged over.
    pub cycles: u32,
    /// Per speed and load band corrections ([`Bands`]), when the learning stretch filled at
    /// least two bands; `segment_q24` is then the global set, used until the first cycle's
    /// operating point is known.
    pub bands: Option<Bands<N>>,
}

impl<const N: usize> Profile<N> {
    /// The identity profile (no correction) with a given metric spread.
    pub fn identity(cylinders: u8, metric_spread_ppm: u32) -> Self {
        Profile {
            cylinders,
            segment_q24: [Q24_ONE; N],
            peak_q16: [Q16_ONE; N],
            metric_spread_ppm,
            speed_mdeg_s: 0,
            cycles: 0,
            bands: None,
        }
    }

    /// The segment-speed corrections for a cycle at `op`: the bands' (interpolated) when the
    /// profile has bands, else the global set.
    pub fn segment_correction_at(&self, op: OperatingPoint) -> [u32; N] {
        match &self.bands {
            Some(b) => b.correction_at(op, self.cylinders),
            None => self.segment_q24,
        }
    }

    /// `value * q16 / 2^16`, saturating.
    pub fn apply(value: u32, q16: u32) -> u32 {
        let v = (u64::from(value) * u64::from(q16)) >> 16;
        u32::try_from(v).unwrap_or(u32::MAX)
    }

    /// `value * q24 / 2^24`, saturating (the segment-speed corrections).
    pub fn apply_q24(value: u32, q24: u32) -> u32 {
        let v = (u64::from(value) * u64::from(q24)) >> 24;
        u32::try_from(v).unwrap_or(u32::MAX)
    }

    /// A profile is usable when every factor is within 0.5 .. 2 (a sanity bound: tooth errors
    /// of a real wheel move a window by far less).
    pub fn is_plausible(&self) -> bool {
        let n = usize::from(self.cylinders).min(N);
        n > 0
            && self.segment_q24[..n]
                .iter()
                .all(|&q| (Q24_ONE / 2..=Q24_ONE * 2).contains(&q))
            && self.peak_q16[..n]
                .iter()
                .all(|&q| (Q16_ONE / 2..=Q16_ONE * 2).contains(&q))
            && self
                .bands
                .as_ref()
                .is_none_or(|b| b.is_plausible(self.cylinders))
    }
}

/// The per-cylinder ratios `mean / v_c` of one cycle in `Q<shift>`; `None` when the cycle is
/// unusable.
fn ratios<const N: usize>(values: &[u32; N], n: usize, shift: u32) -> Option<[u64; N]> {
    let sum: u64 = values[..n].iter().map(|&v| u64::from(v)).sum();
    if n == 0 || values[..n].contains(&0) {
        return None;
    }
    let mut r = [0u64; N];
    for c in 0..n {
        // (sum / n) / v_c in Q<shift>; sum < 12 * 2^32, so sum << 24 < 2^64.
        r[c] = (sum << shift) / (n as u64 * u64::from(values[c]));
    }
    Some(r)
}

/// Learns a [`Profile`] from complete cycles: `cycles` cycles for the corrections, then as many
/// events again for the metric spread (the classifier's metric with the new corrections).
#[derive(Clone, Debug)]
pub struct ProfileLearner<const N: usize> {
    cylinders: u8,
    cycles: u32,
    seen: u32,
    seg_acc: [u64; N],
    peak_acc: [u64; N],
    speed_acc: u64,
    /// The band grid being learned (its load axis centred on the first cycle's load).
    grid: Option<Bands<N>>,
    /// Per-cell sums of each firing position's trend-free speed step (below), Q24 of the
    /// cycle's mean speed, `[speed][load][position]`.
    band_acc: [[[i64; N]; LOAD_BANDS]; SPEED_BANDS],
    /// The firing order (cylinder numbers), for the trend-free steps.
    firing_order: [u8; N],
    /// The last usable cycle: its index and raw segment speeds.
    last: Option<(u32, [u32; N])>,
    /// Histogram of the absolute metric deviations (log scale, [`SPREAD_BINS`] bins).
    spread_hist: [u16; SPREAD_BINS],
    spread_n: u32,
    profile: Option<Profile<N>>,
}

/// Bins of the spread histogram: four per octave from 1 ppm to 2^24 ppm.
pub const SPREAD_BINS: usize = 96;

/// The histogram bin of `x` ppm: four per octave.
fn spread_bin(x: u32) -> usize {
    if x < 4 {
        return x as usize;
    }
    let l = x.ilog2();
    let frac = (x >> (l - 2)) & 3;
    ((4 * l + frac) as usize - 4).min(SPREAD_BINS - 1)
}

/// The middle of bin `k`, ppm.
fn spread_bin_mid(k: usize) -> u32 {
    if k < 4 {
        return k as u32;
    }
    let k = k as u32 + 4;
    let (l, frac) = (k / 4, k % 4);
    // [2^l (1 + frac/4), 2^l (1 + (frac + 1)/4)): the middle is 2^l (1 + (2 frac + 1) / 8).
    ((1u64 << l) * u64::from(8 + 2 * frac + 1) / 8).min(u64::from(u32::MAX)) as u32
}

impl<const N: usize> ProfileLearner<N> {
    /// A learner over `cycles` (at least 1) healthy cycles of `cylinders` cylinders.
    pub fn new(cylinders: u8, cycles: u32) -> Self {
        ProfileLearner {
            cylinders: cylinders.min(N as u8),
            cycles: cycles.max(1),
            seen: 0,
            seg_acc: [0; N],
            peak_acc: [0; N],
            speed_acc: 0,
            grid: None,
            band_acc: [[[0; N]; LOAD_BANDS]; SPEED_BANDS],
            firing_order: core::array::from_fn(|i| (i + 1) as u8),
            last: None,
            spread_hist: [0; SPREAD_BINS],
            spread_n: 0,
            profile: None,
        }
    }

    /// The engine's firing order (cylinder numbers; the default is `1, 2, ..., N`): the bands
    /// are learned from the steps between strokes consecutive in it.
    pub fn with_firing_order(mut self, order: &[u8]) -> Self {
        for (f, &o) in self.firing_order.iter_mut().zip(order) {
            *f = o;
        }
        self
    }

    /// A learner that keeps the identity corrections and only measures the metric spread
    /// (`cycles * cylinders` events): for a run that cannot be assumed healthy, where learning
    /// corrections would teach the monitor to ignore a dead cylinder.
    pub fn spread_only(cylinders: u8, cycles: u32) -> Self {
        let mut l = Self::new(cylinders, cycles);
        l.profile = Some(Profile::identity(l.cylinders, 0));
        l
    }

    /// Feeds one complete cycle at its own mean speed and an unknown load (every cycle in
    /// one load band): [`Self::add_cycle_at`].
    pub fn add_cycle(&mut self, cyc: &CycleObservation<N>) -> Option<Profile<N>> {
        let n = usize::from(self.cylinders).max(1);
        let s: u64 = cyc.segment_speeds[..n].iter().map(|&v| u64::from(v)).sum();
        let op = OperatingPoint {
            speed_mdeg_s: (s / n as u64) as u32,
            load_log_q8: 0,
        };
        self.add_cycle_at(cyc, op)
    }

    /// Feeds one complete cycle that ran at `op`. Returns the corrections once `cycles` usable
    /// cycles were seen (the spread is still 0 then; see [`Self::add_metric_deviation`]): the
    /// global set over all of them and, when at least two bands got [`MIN_BAND_CYCLES`]
    /// cycles, the [`Bands`] (the others borrowing).
    pub fn add_cycle_at(
        &mut self,
        cyc: &CycleObservation<N>,
        op: OperatingPoint,
    ) -> Option<Profile<N>> {
        let n = usize::from(self.cylinders);
        if self.profile.is_some() {
            return None;
        }
        let (Some(seg), Some(peak)) = (
            ratios(&cyc.segment_speeds, n, 24),
            ratios(&cyc.peaks, n, 16),
        ) else {
            return None;
        };
        for c in 0..n {
            self.seg_acc[c] += seg[c];
            self.peak_acc[c] += peak[c];
        }
        // The bands are learned from the trend-free steps (module docs of
        // `crate::residual::trend_free`): position k's step is `(w_prev - w_k) / mean`, less the
        // cycle's mean step. An acceleration moves every step alike, so a band whose cycles
        // mostly accelerate (or decelerate) still learns only the per-window bias; the ratio to
        // the cycle's mean would learn the trend as a bias of the first and last windows.
        let grid = self
            .grid
            .get_or_insert_with(|| Bands::centred_on(op.load_log_q8));
        if let Some((last_index, last)) = self.last
            && last_index.wrapping_add(1) == cyc.index
        {
            let order: [usize; N] = core::array::from_fn(|k| {
                usize::from(self.firing_order[k])
                    .saturating_sub(1)
                    .min(N - 1)
            });
            let w = &cyc.segment_speeds;
            let mean = w[..n].iter().map(|&v| i64::from(v)).sum::<i64>() / n as i64;
            let mut steps = [0i64; N];
            let mut prev = i64::from(last[order[n - 1]]);
            for k in 0..n {
                let x = i64::from(w[order[k]]);
                steps[k] = ((prev - x) << 24) / mean.max(1);
                prev = x;
            }
            let avg = steps[..n].iter().sum::<i64>() / n as i64;
            let (i, j) = grid.cell_of(op);
            grid.cycles[i][j] += 1;
            for k in 0..n {
                self.band_acc[i][j][k] += steps[k] - avg;
            }
        }
        self.last = Some((cyc.index, cyc.segment_speeds));
        let s: u64 = cyc.segment_speeds[..n].iter().map(|&v| u64::from(v)).sum();
        self.speed_acc += s / n as u64;
        self.seen += 1;
        if self.seen < self.cycles {
            return None;
        }
        let k = u64::from(self.seen);
        let mut p = Profile::identity(self.cylinders, 0);
        for c in 0..n {
            p.segment_q24[c] = u32::try_from(self.seg_acc[c] / k).unwrap_or(u32::MAX);
            p.peak_q16[c] = u32::try_from(self.peak_acc[c] / k).unwrap_or(u32::MAX);
        }
        p.speed_mdeg_s = u32::try_from(self.speed_acc / k).unwrap_or(u32::MAX);
        p.cycles = self.seen;
        if let Some(mut g) = self.grid
            && g.learned_cells() >= 2
        {
            let order: [usize; N] = core::array::from_fn(|k| {
                usize::from(self.firing_order[k])
                    .saturating_sub(1)
                    .min(N - 1)
            });
            for i in 0..SPEED_BANDS {
                for j in 0..LOAD_BANDS {
                    let m = i64::from(g.cycles[i][j].max(1));
                    // The log-correction `b` of position k must cancel its mean step:
                    // `b_k = b_(k-1) + E[step_k]` (the steps sum to zero around the cycle),
                    // then centred; the factor is `1 + b` to first order.
                    let mut b = [0i64; N];
                    for k in 1..n {
                        b[k] = b[k - 1] + self.band_acc[i][j][k] / m;
                    }
                    let centre = b[..n].iter().sum::<i64>() / n as i64;
                    for k in 0..n {
                        let q = i64::from(Q24_ONE) + b[k] - centre;
                        g.segment_q24[i][j][order[k]] = q.clamp(0, i64::from(u32::MAX)) as u32;
                    }
                }
            }
            g.borrow(&p.segment_q24);
            p.bands = Some(g);
        }
        self.profile = Some(p);
        Some(p)
    }

    /// The corrections, once learned.
    pub fn corrections(&self) -> Option<Profile<N>> {
        self.profile
    }

    /// Feeds the absolute deviation of one event metric (ppm) measured with the corrections.
    /// Returns the finished profile after `cycles * cylinders` deviations.
    ///
    /// The spread is taken from the lower quartile of the deviations, as the mean absolute
    /// deviation of a normal distribution with that quartile (`2.505 q25`): a run that is not
    /// healthy (the spread of `obdkit misfire analyze` without a profile is learned on the run
    /// itself) still gives the healthy spread while fewer than three quarters of its events are
    /// misfires and their recoveries. A mean would take the misfires in: with a dead cylinder
    /// the threshold rose above the misfires themselves, their recoveries were taken for a rough
    /// road, and nine in ten events went unjudged.
    pub fn add_metric_deviation(&mut self, abs_dev_ppm: u32) -> Option<Profile<N>> {
        let mut p = self.profile?;
        let b = spread_bin(abs_dev_ppm);
        self.spread_hist[b] = self.spread_hist[b].saturating_add(1);
        self.spread_n += 1;
        if self.spread_n < self.cycles.saturating_mul(u32::from(self.cylinders)) {
            return None;
        }
        let quarter = self.spread_n.div_ceil(4);
        let mut seen = 0u32;
        let mut q25 = 0;
        for (k, &c) in self.spread_hist.iter().enumerate() {
            seen += u32::from(c);
            if seen >= quarter {
                q25 = spread_bin_mid(k);
                break;
            }
        }
        p.metric_spread_ppm = (u64::from(q25) * 2505 / 1000).min(u64::from(u32::MAX)) as u32;
        Some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(seg: [u32; 4], peaks: [u32; 4]) -> CycleObservation<4> {
        CycleObservation {
            index: 0,
            peaks,
            segment_speeds: seg,
            tdc_time_ns: [0; 4],
            residual: [0; 4],
            state: None,
        }
    }

    fn banded_learner(speeds_rpm: &[u32], cycles_each: u32) -> Option<Profile<4>> {
        // Cylinder 2's window reads 1 % fast below 2500 rpm and 1 % slow above it.
        let total = speeds_rpm.len() as u32 * cycles_each;
        let mut l = ProfileLearner::<4>::new(4, total);
        let mut got = None;
        let mut index = 0;
        for &rpm in speeds_rpm {
            // A gap between the stretches: their first cycles have no predecessor.
            index += 1;
            for k in 0..cycles_each {
                let base = rpm * 6000 + 10 * k;
                let c2 = if rpm < 2500 {
                    base + base / 100
                } else {
                    base - base / 100
                };
                let seg = [base, c2, base, base];
                let op = OperatingPoint {
                    speed_mdeg_s: base,
                    load_log_q8: 9000,
                };
                let mut cyc = cycle(seg, seg);
                cyc.index = index;
                index += 1;
                got = l.add_cycle_at(&cyc, op).or(got);
            }
        }
        got
    }

    #[test]
    fn log2_q8_is_monotone_and_close() {
        assert_eq!(log2_q8(0), 0);
        assert_eq!(log2_q8(1), 0);
        assert_eq!(log2_q8(2), 256);
        assert_eq!(log2_q8(3), 256 + 128);
        assert_eq!(log2_q8(1 << 40), 40 * 256);
        let mut last = 0;
        for x in (1..100_000u64).step_by(7) {
            let l = log2_q8(x);
            assert!(l >= last);
            last = l;
            let exact = (x as f64).log2() * 256.0;
            assert!((f64::from(l) - exact).abs() < 0.09 * 256.0, "{x}");
        }
    }

    #[test]
    fn a_log_at_one_speed_gives_one_band_and_a_swing_gives_bands() {
        let one = banded_learner(&[1500], 200).unwrap();
        assert!(one.bands.is_none(), "one band: today's single set");
        let p = banded_learner(&[1500, 4000], 100).unwrap();
        let b = p.bands.expect("two bands learned");
        assert_eq!(b.learned_cells(), 2);
        let at = |rpm: u32| {
            p.segment_correction_at(OperatingPoint {
                speed_mdeg_s: rpm * 6000,
                load_log_q8: 9000,
            })
        };
        // Each band removes its own bias (centred: a 1 % fast window among four is 0.75 %
        // above the mean); the global set would be off by 0.75 % either way.
        let lo = at(1500)[1];
        let hi = at(4000)[1];
        assert!(
            (i64::from(lo) - i64::from(Q24_ONE - Q24_ONE / 400 * 3)).abs() < 4000,
            "{lo}"
        );
        assert!(
            (i64::from(hi) - i64::from(Q24_ONE + Q24_ONE / 400 * 3)).abs() < 4000,
            "{hi}"
        );
        // Between the learned bands the borrowed ones give a step at the midpoint of the two,
        // and the interpolation softens it; beyond them the outer band holds.
        assert_eq!(at(7000)[1], hi);
        assert_eq!(at(200)[1], lo);
        let mid = at(2900)[1];
        assert!(mid > lo && mid < hi, "{lo} {mid} {hi}");
    }

    #[test]
    fn bands_select_interpolate_and_borrow() {
        let mut b = Bands::<2>::centred_on(5000);
        assert_eq!(b.load_base_q8, 5000 - 2 * DEFAULT_LOAD_STEP_Q8);
        let op = |rpm: u32, load: u16| OperatingPoint {
            speed_mdeg_s: rpm * 6000,
            load_log_q8: load,
        };
        // Speed band i spans [500 i, 500 (i + 1)) rpm; load band j is centred on base + j step.
        assert_eq!(b.cell_of(op(1600, 5000)), (3, 2));
        assert_eq!(b.cell_of(op(1740, 5000 + 64)), (3, 3));
        assert_eq!(b.cell_of(op(20_000, 0)), (SPEED_BANDS - 1, 0));
        b.cycles[3][2] = MIN_BAND_CYCLES;
        b.segment_q24[3][2] = [Q24_ONE + 1000, Q24_ONE];
        b.cycles[5][2] = MIN_BAND_CYCLES + 10;
        b.segment_q24[5][2] = [Q24_ONE + 3000, Q24_ONE];
        b.cycles[4][2] = MIN_BAND_CYCLES - 1;
        b.segment_q24[4][2] = [Q24_ONE + 99_999, Q24_ONE];
        b.borrow(&[Q24_ONE; 2]);
        // The thin band borrows from the nearest learned one (a tie: the one with more cycles).
        assert_eq!(b.cycles[4][2], 0);
        assert_eq!(b.segment_q24[4][2][0], Q24_ONE + 3000);
        assert_eq!(b.segment_q24[0][0][0], Q24_ONE + 1000);
        assert_eq!(b.segment_q24[15][4][0], Q24_ONE + 3000);
        assert_eq!(b.learned_cells(), 2);
        // At a centre the cell's own factors; between two centres the linear blend.
        assert_eq!(b.correction_at(op(1750, 5000), 2)[0], Q24_ONE + 1000);
        let q = b.correction_at(op(2000, 5000), 2)[0];
        assert_eq!(q, Q24_ONE + 2000);
        assert!(b.is_plausible(2));
        // No learned cell at all: the global set everywhere.
        let mut e = Bands::<2>::centred_on(0);
        e.borrow(&[Q24_ONE + 7, Q24_ONE - 7]);
        assert_eq!(
            e.correction_at(op(3000, 100), 2),
            [Q24_ONE + 7, Q24_ONE - 7]
        );
    }

    #[test]
    fn the_load_proxy_is_the_mean_energy_swing() {
        let mut l = LoadProxy::default();
        l.on_stroke(0, 110, 90, 100);
        l.on_stroke(1, 130, 70, 100);
        assert_eq!(l.load_log_q8(), log2_q8(4000));
        l.on_stroke(0, 101, 99, 100);
        assert_eq!(l.load_log_q8(), log2_q8(200));
    }

    #[test]
    fn a_fixed_window_bias_is_learned_and_removed() {
        let mut l = ProfileLearner::<4>::new(4, 10);
        let mut got = None;
        for k in 0..10u32 {
            // cylinder 2's window is 1 % long (it reads 1 % fast), cylinder 4's 1 % short.
            let base = 4_800_000 + 1000 * k;
            let seg = [base, base + base / 100, base, base - base / 100];
            got = l.add_cycle(&cycle(seg, seg));
        }
        let p = got.expect("learned after 10 cycles");
        let base = 5_000_000;
        let seg = [base, base + base / 100, base, base - base / 100];
        let corrected: [u32; 4] =
            core::array::from_fn(|c| Profile::<4>::apply_q24(seg[c], p.segment_q24[c]));
        for c in 0..4 {
            assert!(
                (corrected[c] as i64 - base as i64).abs() < 200,
                "{corrected:?}"
            );
        }
        assert!(p.is_plausible());
        assert_eq!(p.cycles, 10);
        // The spread needs cycles * cylinders deviations; it is read from the lower quartile
        // (2.505 q25, the mean absolute deviation of a normal law with that quartile), so a
        // quarter of outliers does not move it.
        for k in 0..39u32 {
            let d = if k % 4 == 0 { 50_000 } else { 100 };
            assert!(l.add_metric_deviation(d).is_none());
        }
        let spread = l.add_metric_deviation(100).unwrap().metric_spread_ppm;
        assert!((230..=270).contains(&spread), "{spread}");
    }

    #[test]
    fn spread_bins_cover_every_value_in_order() {
        let mut last = 0;
        for x in [0u32, 1, 3, 4, 5, 7, 8, 100, 1000, 65_535, 1 << 20, u32::MAX] {
            let b = spread_bin(x);
            assert!(b >= last && b < SPREAD_BINS, "{x} -> {b}");
            last = b;
        }
        for x in [10u32, 100, 1000, 12_345] {
            let mid = spread_bin_mid(spread_bin(x));
            assert!(mid * 10 >= x * 8 && mid * 10 <= x * 12, "{x}: {mid}");
        }
    }

    #[test]
    fn zero_speeds_are_skipped_and_implausible_profiles_detected() {
        let mut l = ProfileLearner::<4>::new(4, 1);
        assert!(l.add_cycle(&cycle([0, 1, 1, 1], [1, 1, 1, 1])).is_none());
        assert!(l.corrections().is_none());
        let p = l.add_cycle(&cycle([1, 1, 1, 10], [1, 1, 1, 1])).unwrap();
        assert!(!p.is_plausible());
        assert!(Profile::<4>::identity(4, 0).is_plausible());
        assert!(!Profile::<4>::identity(0, 0).is_plausible());
    }
}
