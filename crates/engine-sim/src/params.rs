//! The hybrid model's physical parameters: thesis Table 7.1 and the operating-point rules
//! Eq 5.22 (`k3 = w^2`) and Eq 5.23 (`k2 = b w^2 + c`).

/// One mechanical horsepower in watts (Table 7.1 gives the cylinder power in hp).
pub const WATTS_PER_HP: f64 = 745.699_872;

/// Parameters of every cylinder subsystem of Eq 5.16,
/// `m v'' + k2 v' + k3 v = (gamma * eta / x_t) * P(x_t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    /// `m`, mass of the moving assembly in kg (Table 7.1: 20 kg).
    pub mass_kg: f64,
    /// `b`, the speed-squared friction coefficient of Eq 5.23 (Table 7.1: 0.2; thesis range
    /// 0.02 to 0.5).
    pub friction_b: f64,
    /// `c`, the constant friction term of Eq 5.23 (Table 7.1 gives none: 0).
    pub friction_c: f64,
    /// `gamma = Cp / Cv` (Table 7.1: 1.4).
    pub gamma: f64,
    /// `eta`, the conversion efficiency of Eq 5.5 (Table 7.1: 0.3).
    pub efficiency: f64,
    /// `P(x_t)`, power released in a cylinder at full load in watts (Table 7.1: 10 hp).
    pub power_w: f64,
    /// `x_t`, piston position at TDC from the closed end in metres (not given by the thesis;
    /// it only scales the model's output, which is rescaled to crank speed anyway).
    pub x_tdc_m: f64,
    /// Width of the rectangular combustion pulse after TDC in crank degrees (the thesis's
    /// "narrow pulse", section 5.2.2.2). Must be shorter than one stroke, `720 / N`.
    pub pulse_deg: f64,
    /// Override of `k3`; `None` applies Eq 5.22 at the operating speed.
    pub k3_override: Option<f64>,
}

impl ModelParams {
    /// Table 7.1 of the thesis (m = 20 kg, b = 0.2, gamma = 1.4, P = 10 hp, eta = 0.3), with
    /// `c = 0`, `x_t = 0.01 m` and a 30 degree pulse. At its operating speed w = 100 rad/s
    /// Eq 5.22 gives Table 7.1's `k3 = 10000`.
    pub const fn table_7_1() -> Self {
        ModelParams {
            mass_kg: 20.0,
            friction_b: 0.2,
            friction_c: 0.0,
            gamma: 1.4,
            efficiency: 0.3,
            power_w: 10.0 * WATTS_PER_HP,
            x_tdc_m: 0.01,
            pulse_deg: 30.0,
            k3_override: None,
        }
    }

    /// `k3` at crank speed `w` rad/s: Eq 5.22, `k3 = w^2 = (2 pi N_rps)^2`.
    pub fn k3(&self, w_rad_s: f64) -> f64 {
        self.k3_override.unwrap_or(w_rad_s * w_rad_s)
    }

    /// `k2` at crank speed `w` rad/s: Eq 5.23, `k2 = b w^2 + c`.
    pub fn k2(&self, w_rad_s: f64) -> f64 {
        self.friction_b * w_rad_s * w_rad_s + self.friction_c
    }

    /// Right-hand side of Eq 5.16 for a full-gain combustion at `load` (0..1 of `P`):
    /// `(gamma * eta / x_t) * P * load`.
    pub fn input_amplitude(&self, load: f64) -> f64 {
        self.gamma * self.efficiency / self.x_tdc_m * self.power_w * load
    }

    /// The slowest time constant of Eq 5.16 at crank speed `w` in seconds
    /// (1 / the smallest |real part| of the characteristic roots of `m s^2 + k2 s + k3`).
    pub fn slowest_time_constant_s(&self, w_rad_s: f64) -> f64 {
        let (m, k2, k3) = (self.mass_kg, self.k2(w_rad_s), self.k3(w_rad_s));
        let disc = k2 * k2 - 4.0 * m * k3;
        let slow = if disc > 0.0 {
            (k2 - disc.sqrt()) / (2.0 * m)
        } else {
            k2 / (2.0 * m)
        };
        if slow > 0.0 {
            1.0 / slow
        } else {
            f64::INFINITY
        }
    }
}

impl Default for ModelParams {
    fn default() -> Self {
        Self::table_7_1()
    }
}

/// Crank speed in rad/s of `rpm` revolutions per minute.
pub fn rad_s_from_rpm(rpm: f64) -> f64 {
    rpm * core::f64::consts::TAU / 60.0
}

/// Revolutions per minute of a crank speed `w` in rad/s.
pub fn rpm_from_rad_s(w: f64) -> f64 {
    w * 60.0 / core::f64::consts::TAU
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_7_1_operating_point_gives_k3_10000() {
        let p = ModelParams::table_7_1();
        assert!((p.k3(100.0) - 10_000.0).abs() < 1e-9);
        assert!((p.k2(100.0) - 2_000.0).abs() < 1e-9);
        // m s^2 + 2000 s + 10000: roots -5.28 and -94.7 -> slow time constant 0.189 s.
        let tau = p.slowest_time_constant_s(100.0);
        assert!((tau - 0.1893).abs() < 1e-3, "{tau}");
        assert!((rpm_from_rad_s(rad_s_from_rpm(800.0)) - 800.0).abs() < 1e-9);
    }
}
