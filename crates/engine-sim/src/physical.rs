//! Parameters of the torque-balance engine model ([`crate::Dynamics::TorqueBalance`]) and its
//! operating-point rules: the friction mean effective pressure (Heywood 1988, Eq 13.16 after
//! Barnes-Moss 1975) and the mapping of `EngineConfig::load` onto the indicated mean
//! effective pressure.

use crate::config::{ConfigError, first_out_of_range, within};
use crate::slider_crank::SliderCrank;

/// Physical parameters of the torque-balance model. Defaults
/// ([`PhysicalParams::inline_four_2l`]) are those of a 2.0 l inline four with an 86 x 86 mm
/// bore and stroke; for other cylinder counts the displacement is shared equally.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalParams {
    /// Total displacement `V_d`, m^3 (default 2.0e-3).
    pub displacement_m3: f64,
    /// Rotating inertia `J` of crankshaft, flywheel and clutch, kg m^2 (default 0.15: a
    /// dual-mass or solid flywheel with clutch of a 2 l engine is 0.10-0.15, the crankshaft
    /// with pulley about 0.02).
    pub inertia_kg_m2: f64,
    /// Indicated mean effective pressure at full load (`load` 1.0), Pa (default 11 bar, a
    /// naturally aspirated SI engine at wide-open throttle).
    pub imep_full_pa: f64,
    /// Reciprocating mass per cylinder (piston, rings, pin, small-end share of the rod), kg
    /// (default 0.5 for an 86 mm bore).
    pub reciprocating_mass_kg: f64,
    /// Crank radius `r`, m (default 0.043: half the 86 mm stroke).
    pub crank_radius_m: f64,
    /// `lambda = r / l` (default 0.3: a 143 mm connecting rod).
    pub rod_ratio: f64,
    /// Geometric compression ratio (default 10). 1 turns the compression torque off.
    pub compression_ratio: f64,
    /// Polytropic exponent of compression and expansion of the trapped charge (default 1.3,
    /// Heywood section 9.2).
    pub polytropic_exponent: f64,
    /// Pressure of the trapped charge at BDC at full load, Pa (default 1 bar); at part load
    /// it scales with the IMEP (a throttled SI engine's indicated work is proportional to
    /// the trapped mass, i.e. the manifold pressure).
    pub intake_pressure_full_pa: f64,
    /// Crank angle after firing TDC of the combustion torque's peak, degrees (default 20).
    pub gas_peak_deg: f64,
    /// Friction mean effective pressure `fmep = f0 + f1 (n/1000) + f2 (n/1000)^2` with `n`
    /// the instantaneous speed in rpm, Pa (default Heywood Eq 13.16, Barnes-Moss, SI engines
    /// 0.845-2.0 l: 97, 15 and 5 kPa).
    pub fmep_pa: [f64; 3],
    /// Exponent `e` of the load torque's dependence on the cycle-mean speed,
    /// `T_load = T_load0 (w_cycle / w_0)^e` (default 1: between rolling resistance, 0, and
    /// aerodynamic drag, 2; with 2 the bare engine's load loop turns unstable at 800 rpm and
    /// full load, where one stroke's work is as large as the flywheel's kinetic energy). The
    /// load acts through the driveline, which passes only the cycle-mean speed, so within a
    /// stroke it is constant (updated every TDC from the last 720 degrees).
    pub load_speed_exponent: f64,
}

impl PhysicalParams {
    /// The 2.0 l inline four described field by field above.
    pub const fn inline_four_2l() -> Self {
        PhysicalParams {
            displacement_m3: 2.0e-3,
            inertia_kg_m2: 0.15,
            imep_full_pa: 11.0e5,
            reciprocating_mass_kg: 0.5,
            crank_radius_m: 0.043,
            rod_ratio: 0.3,
            compression_ratio: 10.0,
            polytropic_exponent: 1.3,
            intake_pressure_full_pa: 1.0e5,
            gas_peak_deg: 20.0,
            fmep_pa: [97.0e3, 15.0e3, 5.0e3],
            load_speed_exponent: 1.0,
        }
    }

    /// The crank throw geometry.
    pub fn crank(&self) -> SliderCrank {
        SliderCrank {
            radius_m: self.crank_radius_m,
            rod_ratio: self.rod_ratio,
        }
    }

    /// Friction mean effective pressure at `rpm`, Pa (Heywood Eq 13.16 form).
    pub fn fmep_at_pa(&self, rpm: f64) -> f64 {
        let n = rpm / 1000.0;
        self.fmep_pa[0] + self.fmep_pa[1] * n + self.fmep_pa[2] * n * n
    }

    /// IMEP of the operating point `rpm`, `load`, Pa: `fmep + load (imep_full - fmep)`, so
    /// load 0 is the zero-brake-torque line (where OBD misfire monitoring ends) and load 1
    /// full load.
    pub fn imep_pa(&self, rpm: f64, load: f64) -> f64 {
        let f = self.fmep_at_pa(rpm);
        f + load * (self.imep_full_pa - f)
    }

    /// Indicated work of one cylinder per cycle `W = IMEP V_d / N`, J.
    pub fn work_per_cylinder_j(&self, rpm: f64, load: f64, cylinders: usize) -> f64 {
        self.imep_pa(rpm, load) * self.displacement_m3 / cylinders as f64
    }

    /// Checks every field, and that full load exceeds friction at `rpm`.
    pub fn validate(&self, rpm: f64) -> Result<(), ConfigError> {
        #[rustfmt::skip]
        first_out_of_range(&[
            (within(self.displacement_m3, 1e-5, 0.1), "displacement_m3", "in [1e-5, 0.1]"),
            (within(self.inertia_kg_m2, 1e-3, 100.0), "inertia_kg_m2", "in [0.001, 100]"),
            (within(self.imep_full_pa, 0.0, 5e6), "imep_full_pa", "in [0, 5e6]"),
            (within(self.reciprocating_mass_kg, 0.0, 50.0), "reciprocating_mass_kg", "in [0, 50]"),
            (within(self.crank_radius_m, 1e-3, 1.0), "crank_radius_m", "in [0.001, 1]"),
            (within(self.rod_ratio, 0.0, 0.6), "rod_ratio", "in [0, 0.6]"),
            (within(self.compression_ratio, 1.0, 30.0), "compression_ratio", "in [1, 30]"),
            (within(self.polytropic_exponent, 1.0, 1.67), "polytropic_exponent", "in [1, 1.67]"),
            (within(self.intake_pressure_full_pa, 0.0, 5e5), "intake_pressure_full_pa",
                "in [0, 5e5]"),
            (within(self.gas_peak_deg, 1.0, 90.0), "gas_peak_deg", "in [1, 90]"),
            (self.fmep_pa.iter().all(|&f| within(f, 0.0, 1e6)), "fmep_pa", "each in [0, 1e6]"),
            (within(self.load_speed_exponent, 0.0, 4.0), "load_speed_exponent", "in [0, 4]"),
            (self.imep_full_pa >= self.fmep_at_pa(rpm), "imep_full_pa",
                "at least the friction mep at the requested rpm"),
        ])?;
        Ok(())
    }
}

impl Default for PhysicalParams {
    fn default() -> Self {
        Self::inline_four_2l()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operating_point_rules() {
        let p = PhysicalParams::inline_four_2l();
        // Barnes-Moss at 2000 rpm: 97 + 30 + 20 kPa.
        assert!((p.fmep_at_pa(2000.0) - 147e3).abs() < 1e-6);
        assert!((p.imep_pa(2000.0, 1.0) - 11e5).abs() < 1e-6);
        assert!((p.imep_pa(2000.0, 0.0) - 147e3).abs() < 1e-6);
        // 11 bar * 0.5 l = 550 J per cylinder per cycle.
        assert!((p.work_per_cylinder_j(3000.0, 1.0, 4) - 550.0).abs() < 1e-9);
        assert!(p.validate(6000.0).is_ok());
        let mut bad = p;
        bad.imep_full_pa = 1e5;
        assert!(matches!(
            bad.validate(3000.0),
            Err(ConfigError::OutOfRange {
                field: "imep_full_pa",
                ..
            })
        ));
        bad = p;
        bad.rod_ratio = f64::NAN;
        assert!(bad.validate(3000.0).is_err());
    }
}
