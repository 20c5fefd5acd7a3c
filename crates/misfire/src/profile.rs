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
    /// One standard error of the segment-speed corrections, ppm of the speed (the largest
    /// over the cylinders; [`ProfileLearner`] estimates it by batch means); 0 when unknown
    /// (a profile from a file that predates it, or fewer than [`MIN_ERROR_BATCHES`] batches).
    pub correction_error_ppm: u32,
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
            correction_error_ppm: 0,
            bands: None,
        }
    }

    /// Whether the profile was learned near `speed_mdeg_s`: within one speed band of a learned
    /// band when it has [`Bands`], else within a quarter of its learning speed or one default
    /// band ([`DEFAULT_SPEED_STEP_MDEG_S`], 500 rpm), whichever is wider; always for a profile
    /// with no learning speed (the identity). Outside that range the corrections are an
    /// extrapolation: the per-window pattern a torsionally flexible crank leaves on the
    /// signal changes with speed (by up to 540 ppm between 800 and 2500 rpm on the torsional
    /// model with the wheel on the crank nose), so a mean loss there is no evidence of a weak
    /// cylinder.
    pub fn covers_speed(&self, speed_mdeg_s: u32) -> bool {
        if let Some(b) = &self.bands {
            let op = OperatingPoint {
                speed_mdeg_s,
                load_log_q8: 0,
            };
            let (i, _) = b.cell_of(op);
            return (i.saturating_sub(1)..=(i + 1).min(SPEED_BANDS - 1))
                .any(|k| b.cycles[k].iter().any(|&c| c >= MIN_BAND_CYCLES));
        }
        if self.speed_mdeg_s == 0 {
            return true;
        }
        let reach = (self.speed_mdeg_s / 4).max(DEFAULT_SPEED_STEP_MDEG_S);
        speed_mdeg_s.abs_diff(self.speed_mdeg_s) <= reach
    }

    /// What a healthy cylinder may still show after this profile's corrections, ppm of the
    /// speed: 3.3 standard errors of the difference of two corrected windows (`3.3 sqrt 2`
    /// times [`Self::correction_error_ppm`]; a loss compares a window with the one before
    /// it). Each correction is the mean of the learning cycles, so it is known only to their
    /// cycle-to-cycle spread over the square root of their number, and that error is fixed by
    /// the learning log: averaging more analysed cycles does not remove it. Where the steps
    /// between windows vary much less than where the profile was learned (a profile learned
    /// at idle and used at 2500 rpm, where they vary about 65 times less on the thesis's
    /// model) it is many of their spreads, and it lands on whichever cylinder the learning
    /// log's draw gave (`docs/misfire-verdict-matrix.md`, "Learned at one speed").
    ///
    /// Without a batch estimate (a file that predates it) the error is taken from the
    /// metric's spread as if the learning cycles were independent: one sigma of a window's
    /// step is the metric's mean absolute deviation times 1.2533, halved (the metric is an
    /// energy, twice the relative speed change), over `sqrt(cycles)`. 0 for a profile
    /// averaged over no cycles.
    pub fn correction_error_bound_ppm(&self) -> u32 {
        if self.cycles == 0 {
            return 0;
        }
        if self.correction_error_ppm > 0 {
            // 3.3 * sqrt 2 = 4.667
            return u32::try_from(u64::from(self.correction_error_ppm) * 4667 / 1000)
                .unwrap_or(u32::MAX);
        }
        // 3.3 * sqrt 2 * 1.2533 / 2 = 2.925
        let root = crate::classify::isqrt(u64::from(self.cycles)).max(1);
        u32::try_from(u64::from(self.metric_spread_ppm) * 2925 / (1000 * root)).unwrap_or(u32::MAX)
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
    /// The batch-means estimate of the corrections' error: the current batch's sums of each
    /// cylinder's ratio (Q24) and its length, then the batches' count, and each cylinder's
    /// sum and sum of squares of the batch means less one (Q24).
    batch_acc: [u64; N],
    batch_len: u32,
    batches: u32,
    batch_sum: [i64; N],
    batch_sq: [u128; N],
    profile: Option<Profile<N>>,
}

/// Cycles in one batch of the corrections' error estimate (batch means: the cycles of a
/// healthy engine are not independent, its speed wanders over several of them under the idle
/// governor, so the spread of single cycles over `sqrt(cycles)` would understate the error of
/// their mean; the means of batches this long are nearly independent).
pub const ERROR_BATCH: u32 = 16;
/// Batches needed before the corrections' error is estimated (fewer leave it unknown, 0).
pub const MIN_ERROR_BATCHES: u32 = 8;

/// One standard error of the mean of `batches` batch means, from their sum and sum of squares
/// (Q24), in ppm; 0 with fewer than [`MIN_ERROR_BATCHES`] batches.
fn batch_error_ppm(batches: u32, sum: i64, sq: u128) -> u32 {
    if batches < MIN_ERROR_BATCHES {
        return 0;
    }
    let b = i128::from(batches);
    // Sample variance of the batch means, over b for the variance of their mean:
    // (b sq - sum^2) / (b^2 (b - 1)).
    let num = i128::try_from(sq).unwrap_or(i128::MAX).saturating_mul(b)
        - i128::from(sum) * i128::from(sum);
    let var = (num.max(0) / (b * b * (b - 1))).min(i128::from(u64::MAX)) as u64;
    let se_q24 = crate::classify::isqrt(var);
    u32::try_from((u128::from(se_q24) * 1_000_000) >> 24).unwrap_or(u32::MAX)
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
            batch_acc: [0; N],
            batch_len: 0,
            batches: 0,
            batch_sum: [0; N],
            batch_sq: [0; N],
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
            self.batch_acc[c] += seg[c];
        }
        self.batch_len += 1;
        if self.batch_len == ERROR_BATCH {
            for c in 0..n {
                let m = (self.batch_acc[c] / u64::from(ERROR_BATCH)) as i64 - i64::from(Q24_ONE);
                self.batch_sum[c] += m;
                self.batch_sq[c] += (i128::from(m) * i128::from(m)) as u128;
                self.batch_acc[c] = 0;
            }
            self.batch_len = 0;
            self.batches += 1;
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
        p.correction_error_ppm = (0..n)
            .map(|c| batch_error_ppm(self.batches, self.batch_sum[c], self.batch_sq[c]))
            .max()
            .unwrap_or(0);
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
            // Each band is the mean of its own cycles only: its error is about the global
            // one scaled by the square root of the cycles' ratio, at the least-learned band.
            let least = g
                .cycles
                .iter()
                .flatten()
                .copied()
                .filter(|&c| c >= MIN_BAND_CYCLES)
                .min()
                .unwrap_or(self.seen)
                .max(1);
            let scale_q8 = crate::classify::isqrt((u64::from(self.seen) << 16) / u64::from(least));
            p.correction_error_ppm =
                u32::try_from((u64::from(p.correction_error_ppm) * scale_q8) >> 8)
                    .unwrap_or(u32::MAX);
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
mod tests;
