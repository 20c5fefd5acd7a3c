//! One verdict from every view of the same question: which cylinders misfire or are weak.
//!
//! The monitor has four views of it: the regulation windows (CARB 13 CCR 1968.2(e)(3): a
//! P030n / P0300 code), the continuous-misfire decision ([`crate::continuous`]), the
//! per-event classifier's counts with the CUSUM early warning ([`crate::classify`],
//! [`crate::cusum`]), and the thesis's Markov chain (Eq 6.9 states, chapter 6). They answer
//! differently on purpose: the chain names *some* cylinder in every cycle, so its limiting
//! probability measures a bias, not a misfire rate (thesis section 6.2.5 leaves the threshold
//! "between 1/N and 1"). [`decide`] turns them into one answer and says which view decided:
//!
//! | order | view | names a cylinder when |
//! |---|---|---|
//! | 1 | regulation | a P030n code is pending or confirmed (P0300 alone: the cylinders the counts name, else none, "multiple") |
//! | 2 | continuous misfire | the continuous decision holds on it |
//! | 3 | counts | at least [`COUNT_MIN`] misfires and a misfire rate whose lower confidence bound (z = 3.3) is above [`FALSE_RATE_PER_10000`] |
//! | 4 | early warning | its CUSUM alarmed and it has at least [`COUNT_MIN`] misfires |
//! | 5 | chain | no view above named anything, the chain has [`CHAIN_MIN_CYCLES`] cycles, the cylinder's state share has a lower confidence bound (z = 3.3) above `1/N +` [`CHAIN_MARGIN_PERMILLE`], and its mean loss against the stroke before it is above 3.3 standard errors of the mean, above what the profile's own error may leave on a healthy cylinder and, on an engine whose losses vary less than the timer's resolution, above that resolution ([`crate::Detector::chain_loss_floor_ppm`]), and above the tooth-error allowance when no profile corrects the wheel or the run is outside the speeds the profile was learned near ([`crate::Profile::covers_speed`]): a weak cylinder |
//!
//! The first view in that order that names a cylinder decides; the chain never overrides
//! the counts. A cylinder that view names is kept only if it has at least a fifth
//! ([`SPILL_RATIO`]) of the misfires of the cylinder that misfires most: a heavy misfire
//! disturbs the crank (its recovery, a governor's ringing at idle), and the few flags that
//! spill onto healthy cylinders then can reach a code of their own under the regulation's
//! P0300 rule. On the dongle, which keeps only the chain's integer counters, the same
//! function decides from the chain alone. Integer only (`no_std`).

use crate::classify::isqrt;

/// Fewest misfires the counts need to name a cylinder.
pub const COUNT_MIN: u32 = 5;
/// The false-flag rate a healthy cylinder may show (per 10 000 judged events): the counts name
/// a cylinder only when its misfire rate is significantly above it.
pub const FALSE_RATE_PER_10000: u32 = 20;
/// A cylinder a view names is kept only with at least `1 / SPILL_RATIO` of the misfires of
/// the cylinder that misfires most.
pub const SPILL_RATIO: u32 = 5;
/// Fewest chain cycles before the chain may name a weak cylinder.
pub const CHAIN_MIN_CYCLES: u32 = 30;
/// How far above the even share `1/N` (permille) a weak cylinder's state share must be,
/// with confidence: a healthy chain's shares stay within `1/N ± 0.06`.
pub const CHAIN_MARGIN_PERMILLE: u32 = 60;
/// `z^2` of the one-sided confidence bounds, `z = 3.3` (about 1 in 2 000 for one cylinder).
const Z2_X100: u128 = 1089;
/// The largest tooth-spacing error (1 sigma, mdeg) the allowance assumes for an uncorrected
/// wheel.
pub const TOOTH_ERROR_MDEG: u32 = 100;

/// Which view decided the verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
#[cfg_attr(feature = "std", serde(rename_all = "snake_case"))]
pub enum DecidedBy {
    /// No view named a cylinder: no misfire found.
    Nothing,
    /// A P030n / P0300 code of the regulation windows.
    Regulation,
    /// The continuous-misfire decision.
    ContinuousMisfire,
    /// The per-event classifier's counts.
    Counts,
    /// The CUSUM early warning (backed by the counts).
    EarlyWarning,
    /// The thesis's chain: a weak cylinder, no misfires counted.
    Chain,
}

impl DecidedBy {
    /// The view's name as in the JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            DecidedBy::Nothing => "nothing",
            DecidedBy::Regulation => "regulation",
            DecidedBy::ContinuousMisfire => "continuous_misfire",
            DecidedBy::Counts => "counts",
            DecidedBy::EarlyWarning => "early_warning",
            DecidedBy::Chain => "chain",
        }
    }
}

/// The per-event views (absent on a monitor that runs the chain alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CountEvidence<const N: usize> {
    /// Judged combustions per cylinder (by cylinder number - 1).
    pub judged: [u32; N],
    /// Misfires counted per cylinder.
    pub misfires: [u32; N],
    /// Cylinders with a pending or confirmed P030n code (bit `c - 1`).
    pub codes: u16,
    /// P0300 is pending or confirmed.
    pub multiple: bool,
    /// The cylinder in continuous misfire (1-based).
    pub continuous: Option<u8>,
    /// Cylinders whose CUSUM alarmed (bit `c - 1`).
    pub early_warning: u16,
}

/// The thesis chain's view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChainEvidence<const N: usize> {
    /// Cycles per state (by cylinder number - 1).
    pub state_counts: [u32; N],
    /// Cycles in the chain.
    pub cycles: u32,
    /// Mean trend-free loss per cylinder, ppm ([`crate::Monitor::mean_loss_ppm`]).
    pub mean_loss_ppm: [i32; N],
    /// `None` when a profile corrects the wheel; otherwise the mean loss an uncorrected
    /// tooth-spacing error could explain ([`tooth_error_allowance_ppm`]).
    pub allowance_ppm: Option<u32>,
    /// The smallest mean loss that is a weak cylinder rather than a residual bias or the
    /// noise of the mean, ppm ([`crate::Detector::chain_loss_floor_ppm`]); 0 where the
    /// caller does not bound it (the dongle: its chain is uncorrected, and the tooth-error
    /// allowance is far larger).
    pub min_loss_ppm: u32,
    /// The chain's cycles ran at a speed the profile was not learned near
    /// ([`crate::Profile::covers_speed`]): its corrections are an extrapolation there, no
    /// better than none, and the tooth-error allowance applies as without a profile
    /// (`allowance_ppm` is then set).
    pub outside_profile: bool,
}

/// Everything [`decide`] weighs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Evidence<const N: usize> {
    /// Cylinders of the engine.
    pub cylinders: u8,
    /// The per-event views, if the monitor has them.
    pub counts: Option<CountEvidence<N>>,
    /// The chain.
    pub chain: ChainEvidence<N>,
}

/// The one answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// The cylinders named (bit `c - 1`); empty when healthy.
    pub suspects: u16,
    /// Which view decided.
    pub decided_by: DecidedBy,
    /// A P0300 (random or multiple misfire) code is set.
    pub multiple: bool,
    /// The cylinders the chain's test alone would name (bit `c - 1`), whatever decided.
    pub chain_suspects: u16,
}

impl Verdict {
    /// A fault was found: a cylinder named, or a P0300 code set.
    pub fn is_fault(&self) -> bool {
        self.suspects != 0 || self.multiple
    }

    /// The named cylinders, ascending (1-based), as a bit iterator.
    pub fn suspect_cylinders(&self) -> impl Iterator<Item = u8> + '_ {
        (0..16u8)
            .filter(|c| self.suspects & (1 << c) != 0)
            .map(|c| c + 1)
    }
}

/// Whether `x` of `k` is significantly above the rate `p = p_num / p_den`: the normal
/// approximation's lower bound `x/k - z sqrt(x (k - x) / k^3) > p`, in integers.
fn significantly_above(x: u32, k: u32, p_num: u128, p_den: u128) -> bool {
    if k == 0 || x == 0 {
        return false;
    }
    let (x, k) = (u128::from(x), u128::from(k));
    // x / k - p = (x p_den - p_num k) / (k p_den)
    let Some(d) = (x * p_den).checked_sub(p_num * k) else {
        return false;
    };
    if d == 0 {
        return false;
    }
    // d^2 k > z^2 p_den^2 x (k - x), with z^2 = Z2_X100 / 100.
    d.saturating_mul(d).saturating_mul(k).saturating_mul(100)
        > Z2_X100
            .saturating_mul(p_den * p_den)
            .saturating_mul(x)
            .saturating_mul(k - x.min(k))
}

/// The counts' test for one cylinder (rule 3).
pub fn counts_name(misfires: u32, judged: u32) -> bool {
    misfires >= COUNT_MIN
        && significantly_above(misfires, judged, FALSE_RATE_PER_10000.into(), 10_000)
}

/// The chain's test for one cylinder (rule 5), `c` 0-based.
pub fn chain_names<const N: usize>(chain: &ChainEvidence<N>, cylinders: u8, c: usize) -> bool {
    let n = u128::from(cylinders.max(1));
    if chain.cycles < CHAIN_MIN_CYCLES || c >= N {
        return false;
    }
    // Share above 1/N + margin: (1000 + n margin) / (1000 n).
    let p_num = 1000 + n * u128::from(CHAIN_MARGIN_PERMILLE);
    let p_den = 1000 * n;
    let loss = i64::from(chain.mean_loss_ppm[c]);
    let floor = i64::from(chain.min_loss_ppm.max(chain.allowance_ppm.unwrap_or(0)));
    let loses = loss > 0 && loss > floor;
    loses && significantly_above(chain.state_counts[c], chain.cycles, p_num, p_den)
}

/// The one verdict (module docs: the decision table).
pub fn decide<const N: usize>(e: &Evidence<N>) -> Verdict {
    let n = usize::from(e.cylinders).min(N).min(16);
    let mut chain_suspects = 0u16;
    for c in 0..n {
        if chain_names(&e.chain, e.cylinders, c) {
            chain_suspects |= 1 << c;
        }
    }
    let mut v = Verdict {
        suspects: 0,
        decided_by: DecidedBy::Nothing,
        multiple: false,
        chain_suspects,
    };
    if let Some(k) = &e.counts {
        let mut counted = 0u16;
        let mut warned = 0u16;
        for c in 0..n {
            if counts_name(k.misfires[c], k.judged[c]) {
                counted |= 1 << c;
            }
            if k.early_warning & (1 << c) != 0 && k.misfires[c] >= COUNT_MIN {
                warned |= 1 << c;
            }
        }
        let mask = if n >= 16 { u16::MAX } else { (1u16 << n) - 1 };
        v.multiple = k.multiple;
        let top = k.misfires[..n].iter().copied().max().unwrap_or(0);
        // A cylinder whose misfires are fewer than a fifth of the most-misfiring one's is the
        // spill-over of that one's disturbance (its recovery, a governor's ringing), not a
        // misfire of its own.
        let dominant = |c: usize| k.misfires[c].saturating_mul(SPILL_RATIO) >= top;
        let continuous = k
            .continuous
            .filter(|&c| c >= 1 && usize::from(c) <= n && dominant(usize::from(c) - 1))
            .map_or(0, |c| 1u16 << (c - 1));
        let order = [
            (k.codes & mask, DecidedBy::Regulation),
            (if k.multiple { counted } else { 0 }, DecidedBy::Regulation),
            (continuous, DecidedBy::ContinuousMisfire),
            (counted, DecidedBy::Counts),
            (warned, DecidedBy::EarlyWarning),
        ];
        if let Some(&(s, by)) = order.iter().find(|(s, _)| *s != 0) {
            let kept = (0..n)
                .filter(|&c| {
                    s & (1 << c) != 0 && (by == DecidedBy::ContinuousMisfire || dominant(c))
                })
                .fold(0u16, |m, c| m | (1 << c));
            // Nothing left only when every named cylinder has no misfire at all (a code from
            // an earlier trip): keep the view's answer then.
            v.suspects = if kept != 0 { kept } else { s };
            v.decided_by = by;
            return v;
        }
        if k.multiple {
            v.decided_by = DecidedBy::Regulation;
            return v;
        }
    }
    if chain_suspects != 0 {
        v.suspects = chain_suspects;
        v.decided_by = DecidedBy::Chain;
    }
    v
}

/// The mean trend-free loss (ppm) that an uncorrected tone wheel's tooth-spacing error of
/// [`TOOTH_ERROR_MDEG`] (1 sigma, independent per tooth) could put on one cylinder, three
/// sigma: a window of `W = 720/N` degrees fitted through `n` edges of pitch `p` has a relative
/// slope error `sigma / sqrt(sum (theta_i - mean)^2)` with `sum = p^2 n (n^2 - 1) / 12`; the loss
/// compares two windows (`sqrt 2`). The error is fixed per wheel, so averaging cycles does not
/// remove it; a profile does.
pub fn tooth_error_allowance_ppm<const N: usize>(cfg: &crate::config::MonitorConfig<N>) -> u32 {
    let (positions, missing) = match cfg.wheel {
        crate::wheel::Wheel::MissingTooth { positions, missing } => (positions, missing),
        crate::wheel::Wheel::ExtraTooth { positions } => (positions, 1),
    };
    let pitch_mdeg = u64::from(crate::wheel::REV_MDEG / u32::from(positions.max(1)));
    let window = u64::from(crate::config::CYCLE_MDEG / u32::from(cfg.cylinders.max(1)));
    let edges = (window / pitch_mdeg.max(1))
        .saturating_sub(u64::from(missing))
        .max(2);
    // sqrt(sum) in mdeg: p sqrt(n (n^2 - 1) / 12).
    let root = isqrt(edges * (edges * edges - 1) * 1_000_000 / 12); // x1000
    let spread_mdeg = pitch_mdeg * root / 1000;
    // 3 sqrt 2 = 4.243
    let ppm = 4243 * u64::from(TOOTH_ERROR_MDEG) * 1000 / spread_mdeg.max(1);
    u32::try_from(ppm).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MonitorConfig;
    use crate::wheel::Wheel;

    fn chain(states: [u32; 4], loss: [i32; 4], allowance: Option<u32>) -> ChainEvidence<4> {
        ChainEvidence {
            state_counts: states,
            cycles: states.iter().sum(),
            mean_loss_ppm: loss,
            allowance_ppm: allowance,
            min_loss_ppm: 0,
            outside_profile: false,
        }
    }

    fn counts(misfires: [u32; 4]) -> CountEvidence<4> {
        CountEvidence {
            judged: [2000; 4],
            misfires,
            codes: 0,
            multiple: false,
            continuous: None,
            early_warning: 0,
        }
    }

    #[test]
    fn a_healthy_chain_within_the_margin_names_nobody() {
        // 2000 cycles, shares 0.29 0.25 0.23 0.23: cylinder 1 is 0.04 above the even share.
        let e = Evidence {
            cylinders: 4,
            counts: Some(counts([0, 1, 0, 0])),
            chain: chain([580, 500, 460, 460], [50, 0, -20, -30], None),
        };
        let v = decide(&e);
        assert_eq!(v.suspects, 0);
        assert_eq!(v.decided_by, DecidedBy::Nothing);
        assert!(!v.is_fault());
    }

    #[test]
    fn the_counts_decide_against_the_chain() {
        // The chain's bias names cylinder 1; the counts say cylinder 2 misfires.
        let mut k = counts([0, 80, 0, 0]);
        let e = Evidence {
            cylinders: 4,
            counts: Some(k),
            chain: chain([900, 500, 300, 300], [900, 400, -500, -800], None),
        };
        let v = decide(&e);
        assert_eq!(v.suspects, 0b10);
        assert_eq!(v.decided_by, DecidedBy::Counts);
        assert_eq!(v.chain_suspects, 0b1);
        // A code decides over the counts; P0300 alone names the counted cylinders.
        k.codes = 0b10;
        let v = decide(&Evidence {
            counts: Some(k),
            ..e
        });
        assert_eq!((v.suspects, v.decided_by), (0b10, DecidedBy::Regulation));
        k.codes = 0;
        k.multiple = true;
        k.misfires = [0, 0, 0, 3];
        let v = decide(&Evidence {
            counts: Some(k),
            ..e
        });
        assert_eq!((v.suspects, v.decided_by), (0, DecidedBy::Regulation));
        assert!(v.is_fault());
    }

    #[test]
    fn spill_over_onto_healthy_cylinders_is_not_named() {
        // P0300 with every cylinder's code: cylinder 3 misfires at 14 %, the others' flags are
        // the disturbance it causes.
        let mut k = counts([11, 16, 137, 9]);
        k.codes = 0b1111;
        k.multiple = true;
        let e = Evidence {
            cylinders: 4,
            counts: Some(k),
            chain: chain([250, 250, 250, 250], [0; 4], None),
        };
        let v = decide(&e);
        assert_eq!((v.suspects, v.decided_by), (0b100, DecidedBy::Regulation));
        // Two cylinders misfiring alike are both named.
        k.misfires = [60, 0, 0, 55];
        k.codes = 0b1001;
        let v = decide(&Evidence {
            counts: Some(k),
            ..e
        });
        assert_eq!(v.suspects, 0b1001);
        // A continuous decision on a cylinder with a fraction of another's misfires is
        // spill-over too: the counts decide.
        k = counts([2, 0, 90, 3]);
        k.continuous = Some(4);
        let v = decide(&Evidence {
            counts: Some(k),
            ..e
        });
        assert_eq!((v.suspects, v.decided_by), (0b100, DecidedBy::Counts));
    }

    #[test]
    fn a_few_false_flags_are_not_significant_but_a_four_percent_misfire_is() {
        assert!(!counts_name(4, 2000));
        assert!(!counts_name(6, 20_000));
        assert!(counts_name(80, 2000));
        // 1 % of an engine's combustions on one cylinder of four = 4 %: 20 of 500.
        assert!(counts_name(20, 500));
    }

    #[test]
    fn the_chain_names_a_weak_cylinder_only_with_significant_evidence() {
        let c = chain([400, 200, 200, 200], [6000, -2000, -2000, -2000], None);
        assert!(chain_names(&c, 4, 0));
        // Too few cycles for the same shares.
        let c = chain([12, 6, 6, 6], [6000, -2000, -2000, -2000], None);
        assert!(!chain_names(&c, 4, 0));
        // Without a profile, a loss inside the tooth-error allowance is not a weak cylinder.
        let c = chain([400, 200, 200, 200], [900, -300, -300, -300], Some(1500));
        assert!(!chain_names(&c, 4, 0));
        // A residual bias of a few ppm, far below the classifier's threshold, is not a weak
        // cylinder however significant its share.
        let mut c = chain([700, 100, 100, 100], [8, -3, -3, -2], None);
        assert!(chain_names(&c, 4, 0));
        c.min_loss_ppm = 30;
        assert!(!chain_names(&c, 4, 0));
        let e = Evidence {
            cylinders: 4,
            counts: Some(counts([0; 4])),
            chain: chain([400, 200, 200, 200], [6000, -2000, -2000, -2000], None),
        };
        let v = decide(&e);
        assert_eq!((v.suspects, v.decided_by), (1, DecidedBy::Chain));
        // The dongle decides from the chain alone.
        let v = decide(&Evidence { counts: None, ..e });
        assert_eq!((v.suspects, v.decided_by), (1, DecidedBy::Chain));
    }

    #[test]
    fn the_allowance_shrinks_with_finer_wheels() {
        let a12 =
            tooth_error_allowance_ppm(&MonitorConfig::<4>::new(4, Wheel::THESIS_12_PLUS_1, 0));
        let a36 = tooth_error_allowance_ppm(&MonitorConfig::<4>::new(4, Wheel::W36_1, 0));
        let a60 = tooth_error_allowance_ppm(&MonitorConfig::<4>::new(4, Wheel::W60_2, 0));
        assert!(a12 > a36 && a36 > a60, "{a12} {a36} {a60}");
        // 36-1, four cylinders: 17 edges of 10 degrees, about 2 000 ppm.
        assert!((1500..3000).contains(&a36), "{a36}");
    }
}
