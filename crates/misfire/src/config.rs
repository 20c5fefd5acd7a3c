//! Monitor configuration: engine geometry (cylinders, firing order, TDC offset), the wheel,
//! which per-stroke peak and which residual the thesis's method uses (sections 6.2.3, 6.2.6,
//! 6.2.7).

use crate::wheel::Wheel;

/// Largest number of cylinders the monitor supports.
pub const MAX_CYLINDERS: usize = 12;

/// Millidegrees in one engine cycle (two crank revolutions).
pub const CYCLE_MDEG: u32 = 720_000;

/// Where the stroke windows start, millidegrees after each firing TDC, by default (see
/// [`MonitorConfig::new`]).
pub const DEFAULT_WINDOW_SHIFT_MDEG: i32 = 40_000;

/// Which value of a stroke is its observation `w_i` (thesis section 6.2.1 / 6.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum PeakKind {
    /// The highest instantaneous speed within the stroke (the peak of section 6.2.1).
    MaxSpeed,
    /// The thesis's microcontroller variant (section 6.2.7): the longest tooth period of the
    /// stroke, i.e. its lowest instantaneous speed (periods are normalised by the nominal tooth
    /// angle so that the gap or half teeth compare fairly).
    LongestPeriod,
}

/// The reference vector `w_hat` of the model-based residual (Eq 6.7, 6.8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference<const N: usize> {
    /// Eq 6.7: `w_hat = ||w|| [1 .. 1]`. Any common scalar gives the same state (the argmax of
    /// `c - w_i` does not depend on `c`); the monitor uses the cycle's mean peak so that the
    /// residual values are meaningful.
    Uniform,
    /// A per-cylinder reference tuned offline, mdeg/s, indexed by cylinder number - 1.
    Fixed([u32; N]),
    /// Learned as the per-cylinder mean peak of the first `cycles` complete cycles, which
    /// produce no state (assumed healthy).
    Learn {
        /// Cycles to average.
        cycles: u16,
    },
}

/// Which residual turns a cycle's peaks into a state (Eq 6.8 or Eq 6.18).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResidualKind<const N: usize> {
    /// Eq 6.8: `r_i = w_hat_i - w_i`; the state is the cylinder whose peak fell furthest below
    /// its reference.
    ModelReference(Reference<N>),
    /// Eq 6.18: differences of consecutive strokes in firing order. The difference
    /// `w_prev - w_c` (previous stroke in firing order minus this one; the first stroke of the
    /// cycle takes the cycle's last stroke as its previous, as Eq 6.18's `w_4 - w_1` does) is
    /// assigned to cylinder `c`, so the largest one names the cylinder whose stroke lost speed.
    ConsecutiveDifference,
    /// The trend-free state (not the thesis's literal residual; see [`crate::residual`]):
    /// each stroke is judged against the stroke before it in firing order, across cycle
    /// boundaries, by the change of the crank's kinetic energy between their windows,
    /// `r_c = (w_prev^2 - w_c^2) / (2 w_mean)` on profile-corrected segment speeds (mdeg/s).
    /// A speed trend within the cycle (acceleration, a load that answers late, the random
    /// walk of combustion variation) moves every stroke's `r` alike, so the state (the
    /// largest `r`) no longer favours the cycle's first or last stroke as Eq 6.8's level
    /// and Eq 6.18's wrap-around do.
    TrendFree,
}

/// Where the 720-degree phase comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum PhaseSource {
    /// The cam edge or any igniter pulse, whichever arrives.
    Auto,
    /// Only the cam edge (cycle angle 0 = the first reference tooth after it).
    Cam,
    /// Only igniter pulses (`ignN` marks cylinder N's firing TDC region).
    Ignition,
}

/// Why a configuration was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum ConfigError {
    /// Cylinders not in `1..=N` (and `N <= MAX_CYLINDERS`).
    Cylinders,
    /// The firing order is not a permutation of `1..=cylinders` starting anywhere.
    FiringOrder,
    /// The TDC offset is not below 720 degrees, or the window shift not below 720/N.
    TdcOffset,
    /// The wheel is invalid or the tolerance is not in 1001..=1999 permille.
    Wheel,
    /// A learned reference needs at least one cycle; a fixed one must be non-zero.
    Reference,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Cylinders => {
                write!(f, "the number of cylinders must be 1 to {MAX_CYLINDERS}")
            }
            ConfigError::FiringOrder => f.write_str(
                "the firing order must name every cylinder 1 to N once, N being the number of \
                 cylinders (e.g. 1-3-4-2 for 4)",
            ),
            ConfigError::TdcOffset => f.write_str(
                "the TDC offset must be below 720 degrees and the window shift below 720/N \
                 degrees",
            ),
            ConfigError::Wheel => f.write_str(
                "the tone wheel is not one the decoder can follow (or the tooth tolerance is \
                 not 1001 to 1999 permille)",
            ),
            ConfigError::Reference => f.write_str(
                "the reference needs at least one learning cycle, or a non-zero fixed value",
            ),
        }
    }
}

/// Everything the monitor needs to know about the engine and the method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MonitorConfig<const N: usize> {
    /// Number of cylinders (`1..=N`).
    pub cylinders: u8,
    /// Firing order, cylinder numbers (1-based); the first `cylinders` entries are used.
    pub firing_order: [u8; N],
    /// Cycle angle of cylinder 1's firing TDC, millidegrees (`0..720 000`).
    pub tdc_offset_mdeg: u32,
    /// The crank tone wheel.
    pub wheel: Wheel,
    /// Decoder period-ratio tolerance, permille (see [`crate::decoder`]).
    pub tolerance_permille: u32,
    /// Which per-stroke value is the observation.
    pub peak: PeakKind,
    /// Which residual gives the state.
    pub residual: ResidualKind<N>,
    /// Where the phase comes from.
    pub phase: PhaseSource,
    /// Stroke windows start this many millidegrees after each firing TDC (may be negative,
    /// `|shift| < 720/N`). 0 is the thesis's power stroke `[TDC, TDC + 720/N)`; a shift moves
    /// the window to where a cylinder's combustion shows in the crank speed on a given engine
    /// (the speed trough and peak lag the TDC by an engine-dependent angle).
    pub window_shift_mdeg: i32,
}

impl<const N: usize> MonitorConfig<N> {
    /// A configuration with the defaults: the trend-free state ([`ResidualKind::TrendFree`];
    /// the thesis's Eq 6.8 / 6.18 stay selectable), the thesis's microcontroller peak (longest
    /// tooth period, section 6.2.7) for those residuals, phase from cam or igniter, firing
    /// order `1..=cylinders` until set, and windows that start [`DEFAULT_WINDOW_SHIFT_MDEG`]
    /// after each firing TDC.
    ///
    /// Why 40 degrees: consecutive windows' mean speeds differ by the work done between their
    /// middles, so a torque impulse at angle `phi` after a TDC is split between the stroke that
    /// starts there and the one before it, the one before getting `(shift - phi) / window` of
    /// it. A spark-ignition combustion's torque (cylinder pressure times the slider crank's
    /// lever, Heywood ch. 2 and 9) has its centroid some 30 to 45 degrees after TDC, so a
    /// window that starts there leaves nearly all of a cylinder's work, and of a misfire's
    /// loss, to that cylinder. Half a stroke (the earlier default, not in the thesis either)
    /// gave the stroke before a misfire about a third of it: on the physical and torsional
    /// models, the cylinder before a misfiring one was flagged with it.
    pub fn new(cylinders: u8, wheel: Wheel, tdc_offset_mdeg: u32) -> Self {
        let mut firing_order = [0u8; N];
        for (i, f) in firing_order.iter_mut().enumerate() {
            *f = (i + 1) as u8;
        }
        MonitorConfig {
            cylinders,
            firing_order,
            tdc_offset_mdeg,
            wheel,
            tolerance_permille: crate::decoder::DEFAULT_TOLERANCE_PERMILLE,
            peak: PeakKind::LongestPeriod,
            residual: ResidualKind::TrendFree,
            phase: PhaseSource::Auto,
            window_shift_mdeg: DEFAULT_WINDOW_SHIFT_MDEG
                .min((CYCLE_MDEG / u32::from(cylinders.max(1))) as i32 - 1),
        }
    }

    /// Sets the firing order from a slice of cylinder numbers (checked by [`Self::validate`]).
    pub fn with_firing_order(mut self, order: &[u8]) -> Self {
        for (i, f) in self.firing_order.iter_mut().enumerate() {
            *f = order.get(i).copied().unwrap_or(0);
        }
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = usize::from(self.cylinders);
        if N > MAX_CYLINDERS || n == 0 || n > N {
            return Err(ConfigError::Cylinders);
        }
        let mut seen = 0u16;
        for &c in &self.firing_order[..n] {
            if c == 0 || usize::from(c) > n || seen & (1 << c) != 0 {
                return Err(ConfigError::FiringOrder);
            }
            seen |= 1 << c;
        }
        if self.tdc_offset_mdeg >= CYCLE_MDEG
            || self.window_shift_mdeg.unsigned_abs() >= CYCLE_MDEG / u32::from(self.cylinders)
        {
            return Err(ConfigError::TdcOffset);
        }
        if self.wheel.validate().is_err() || !(1001..=1999).contains(&self.tolerance_permille) {
            return Err(ConfigError::Wheel);
        }
        match self.residual {
            ResidualKind::ModelReference(Reference::Learn { cycles: 0 }) => {
                Err(ConfigError::Reference)
            }
            ResidualKind::ModelReference(Reference::Fixed(r)) if r[..n].contains(&0) => {
                Err(ConfigError::Reference)
            }
            _ => Ok(()),
        }
    }

    /// Position of cylinder `c` (1-based) in the firing order, if it is one of the engine's.
    pub fn firing_position(&self, c: u8) -> Option<usize> {
        self.firing_order[..usize::from(self.cylinders).min(N)]
            .iter()
            .position(|&x| x == c)
    }

    /// Cycle angle (mdeg) of the firing TDC of the cylinder at firing position `k`:
    /// `tdc_offset + k * 720 / cylinders`.
    pub fn tdc_angle_mdeg(&self, k: usize) -> u32 {
        let n = u64::from(self.cylinders.max(1));
        let a = u64::from(self.tdc_offset_mdeg) + (k as u64) * u64::from(CYCLE_MDEG) / n;
        (a % u64::from(CYCLE_MDEG)) as u32
    }

    /// Cycle angle (mdeg) where the window of firing position `k` starts: its TDC plus the
    /// window shift.
    pub fn window_start_mdeg(&self, k: usize) -> u32 {
        let a = i64::from(self.tdc_angle_mdeg(k)) + i64::from(self.window_shift_mdeg);
        a.rem_euclid(i64::from(CYCLE_MDEG)) as u32
    }

    /// Firing position whose window `[TDC_k + shift, TDC_k + shift + 720/N)` holds cycle
    /// angle `a` (mdeg).
    pub fn window_of(&self, a: u32) -> usize {
        let start = self.window_start_mdeg(0);
        let rel = (u64::from(a) + u64::from(CYCLE_MDEG) - u64::from(start)) % u64::from(CYCLE_MDEG);
        (rel * u64::from(self.cylinders.max(1)) / u64::from(CYCLE_MDEG)) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_follow_the_firing_order() {
        let mut c =
            MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
        assert_eq!(c.window_shift_mdeg, DEFAULT_WINDOW_SHIFT_MDEG);
        c.window_shift_mdeg = 0;
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.tdc_angle_mdeg(0), 90_000);
        assert_eq!(c.tdc_angle_mdeg(3), 630_000);
        assert_eq!(c.window_of(90_000), 0);
        assert_eq!(c.window_of(269_999), 0);
        assert_eq!(c.window_of(270_000), 1);
        assert_eq!(c.window_of(0), 3);
        assert_eq!(c.firing_position(2), Some(3));
        assert_eq!(c.firing_position(5), None);
        let mut d = c;
        d.window_shift_mdeg = -100_000;
        assert_eq!(d.window_start_mdeg(0), 710_000);
        assert_eq!(d.window_of(0), 0);
        assert_eq!(d.window_of(169_999), 0);
        assert_eq!(d.window_of(170_000), 1);
        d.window_shift_mdeg = 180_000;
        assert_eq!(d.validate(), Err(ConfigError::TdcOffset));
    }

    #[test]
    fn rejects_bad_firing_orders() {
        let c = MonitorConfig::<4>::new(4, Wheel::W36_1, 0);
        assert_eq!(
            c.with_firing_order(&[1, 3, 3, 2]).validate(),
            Err(ConfigError::FiringOrder)
        );
        assert_eq!(
            c.with_firing_order(&[1, 3, 4]).validate(),
            Err(ConfigError::FiringOrder)
        );
        assert_eq!(
            c.with_firing_order(&[1, 5, 4, 2]).validate(),
            Err(ConfigError::FiringOrder)
        );
        let mut d = c;
        d.cylinders = 5;
        assert_eq!(d.validate(), Err(ConfigError::Cylinders));
        d = c;
        d.tdc_offset_mdeg = 720_000;
        assert_eq!(d.validate(), Err(ConfigError::TdcOffset));
    }
}
