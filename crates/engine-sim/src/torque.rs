//! The torques and the crank inertia of the torque-balance model
//! ([`crate::Dynamics::TorqueBalance`]), as functions of the cycle angle.
//!
//! The crank obeys the energy form of the torque balance (Lagrange's equation of a crank
//! with position-dependent inertia; Kiencke and Nielsen, *Automotive Control Systems*,
//! engine dynamics chapter; Rizzoni, IEEE Trans. Veh. Technol. 38(3), 1989):
//!
//! `d/dtheta (J_eff(theta) w^2 / 2) = sum_i (T_comb,i + T_comp,i)(theta) - T_fric(w) - T_load`
//!
//! with `J_eff = J + sum_i m_rec x'(phi_i)^2` ([`crate::slider_crank`]). Expanding the left
//! side gives `J_eff w dw/dtheta = ... + sum_i T_rec,i(theta, w)`, the reciprocating inertia
//! torque `T_rec = -m w^2 x' x''` (proportional to `w^2`, period `720 / N` for an even-firing
//! inline engine); the energy form keeps it exactly conservative.
//!
//! Per cylinder `i`, with `phi_i` the crank angle from its firing TDC in `[-360, 360)`:
//! * combustion, `0 <= phi_i < 180 deg`: `T_comb = g_i W f(phi_i)`, `W = IMEP V_d / N` the
//!   indicated work per cylinder and cycle, `g_i` the combustion's gain (0 misfire), and
//!   `f(phi) = phi^2 exp(-phi / a) / norm` a gamma-shaped pulse peaking at
//!   `gas_peak_deg = 2a`, normalised so that `integral_0^pi f = 1`;
//! * compression and expansion of the trapped charge, `|phi_i| < 180 deg`:
//!   `T_comp = (p(phi) - p_bdc) A x'(phi)`, `p = p_bdc ((V_c + V_s) / (V_c + A x))^kappa`,
//!   negative before TDC, positive after, symmetric in `phi` so its integral over the
//!   cycle is 0; present also on a misfire.

use crate::physical::PhysicalParams;
use crate::slider_crank::SliderCrank;

const DEG: f64 = core::f64::consts::PI / 180.0;

/// The torque model of one configuration (geometry, per-cylinder TDC angles, the work and
/// pressures of the operating point).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueModel {
    crank: SliderCrank,
    /// Cycle angles of each firing slot's TDC, degrees in `[0, 720)`.
    tdc_deg: Vec<f64>,
    /// Their sines and cosines.
    tdc_sin_cos: Vec<(f64, f64)>,
    flywheel_kg_m2: f64,
    rec_mass_kg: f64,
    piston_area_m2: f64,
    clearance_m3: f64,
    swept_m3: f64,
    bdc_pressure_pa: f64,
    kappa: f64,
    compression: bool,
    work_j: f64,
    profile_a: f64,
    profile_norm: f64,
}

impl TorqueModel {
    /// The model of `params` at `imep_pa` for the firing TDCs at cycle angles `tdc_deg`
    /// (one per firing slot, degrees).
    pub fn new(params: &PhysicalParams, tdc_deg: Vec<f64>, imep_pa: f64) -> Self {
        let tdc_deg: Vec<f64> = tdc_deg.iter().map(|a| a.rem_euclid(720.0)).collect();
        let tdc_sin_cos = tdc_deg.iter().map(|a| (a * DEG).sin_cos()).collect();
        let n = tdc_deg.len().max(1) as f64;
        let crank = params.crank();
        let swept = params.displacement_m3 / n;
        let area = swept / (2.0 * params.crank_radius_m);
        let compression = params.compression_ratio > 1.0;
        let clearance = if compression {
            swept / (params.compression_ratio - 1.0)
        } else {
            f64::INFINITY
        };
        let load_fraction = if params.imep_full_pa > 0.0 {
            (imep_pa / params.imep_full_pa).clamp(0.0, 2.0)
        } else {
            0.0
        };
        let a = params.gas_peak_deg * DEG / 2.0;
        let x = core::f64::consts::PI / a;
        // integral_0^pi phi^2 exp(-phi/a) dphi = 2 a^3 (1 - e^-x (1 + x + x^2/2)).
        let norm = 2.0 * a * a * a * (1.0 - (-x).exp() * (1.0 + x + 0.5 * x * x));
        TorqueModel {
            crank,
            tdc_deg,
            tdc_sin_cos,
            flywheel_kg_m2: params.inertia_kg_m2,
            rec_mass_kg: params.reciprocating_mass_kg,
            piston_area_m2: area,
            clearance_m3: clearance,
            swept_m3: swept,
            bdc_pressure_pa: params.intake_pressure_full_pa * load_fraction,
            kappa: params.polytropic_exponent,
            compression,
            work_j: imep_pa * swept,
            profile_a: a,
            profile_norm: norm,
        }
    }

    /// Number of cylinders.
    pub fn cylinders(&self) -> usize {
        self.tdc_deg.len()
    }

    /// `W`, indicated work of one cylinder per cycle at gain 1, J.
    pub fn work_per_cylinder_j(&self) -> f64 {
        self.work_j
    }

    /// The flywheel inertia `J` without the reciprocating masses, kg m^2.
    pub fn flywheel_inertia_kg_m2(&self) -> f64 {
        self.flywheel_kg_m2
    }

    /// The normalised combustion pulse `f(phi)` (1/rad) at `phi` radians after TDC.
    pub fn combustion_profile(&self, phi: f64) -> f64 {
        if (0.0..core::f64::consts::PI).contains(&phi) {
            phi * phi * (-phi / self.profile_a).exp() / self.profile_norm
        } else {
            0.0
        }
    }

    /// `phi` of slot `slot` at cycle angle `theta_deg`, degrees in `[-360, 360)`.
    fn phase_deg(&self, slot: usize, theta_deg: f64) -> f64 {
        let p = (theta_deg - self.tdc_deg[slot]).rem_euclid(720.0);
        if p >= 360.0 { p - 720.0 } else { p }
    }

    /// `J_eff(theta) = J + sum_i m_rec x'(phi_i)^2`, kg m^2.
    pub fn inertia_kg_m2(&self, theta_deg: f64) -> f64 {
        let mut j = self.flywheel_kg_m2;
        if self.rec_mass_kg > 0.0 {
            for slot in 0..self.tdc_deg.len() {
                let phi = self.phase_deg(slot, theta_deg) * DEG;
                j += self
                    .crank
                    .reciprocating_inertia_kg_m2(self.rec_mass_kg, phi);
            }
        }
        j
    }

    /// The compression/expansion torque of slot `slot`'s trapped charge, N m.
    pub fn compression_torque_nm(&self, slot: usize, theta_deg: f64) -> f64 {
        let phi_deg = self.phase_deg(slot, theta_deg);
        if !self.compression || phi_deg <= -180.0 || phi_deg >= 180.0 {
            return 0.0;
        }
        let phi = phi_deg * DEG;
        self.compression_at(phi, self.crank.velocity_m_per_rad(phi))
    }

    fn compression_at(&self, phi: f64, xp: f64) -> f64 {
        self.compression_with(self.crank.displacement_m(phi), xp)
    }

    fn compression_with(&self, x: f64, xp: f64) -> f64 {
        let ratio =
            (self.clearance_m3 + self.swept_m3) / (self.clearance_m3 + self.piston_area_m2 * x);
        let p = self.bdc_pressure_pa * ratio.powf(self.kappa);
        (p - self.bdc_pressure_pa) * self.piston_area_m2 * xp
    }

    /// `J_eff(theta)` and the gas torque `sum_i (scale g_i W f(phi_i) + T_comp,i)` at cycle
    /// angle `theta_deg`, for per-slot combustion gains `gains` (in firing-slot order; missing
    /// ones are 0) and a common `scale` (the idle governor). One `sin_cos` for all cylinders
    /// (`phi_i = theta - tdc_i` by the angle-difference identities).
    pub fn inertia_and_gas_torque(&self, theta_deg: f64, gains: &[f64], scale: f64) -> (f64, f64) {
        let local = theta_deg.rem_euclid(720.0);
        let (s0, c0) = (local * DEG).sin_cos();
        let mut j = self.flywheel_kg_m2;
        let mut t = 0.0;
        for (slot, (&tdc, &(sa, ca))) in self.tdc_deg.iter().zip(&self.tdc_sin_cos).enumerate() {
            let mut phi_deg = local - tdc;
            if phi_deg >= 360.0 {
                phi_deg -= 720.0;
            } else if phi_deg < -360.0 {
                phi_deg += 720.0;
            }
            let (s, c) = (s0 * ca - c0 * sa, c0 * ca + s0 * sa);
            let (x, xp) = self.crank.displacement_and_velocity(s, c);
            j += self.rec_mass_kg * xp * xp;
            if self.compression && phi_deg > -180.0 && phi_deg < 180.0 {
                t += self.compression_with(x, xp);
            }
            let gain = gains.get(slot).copied().unwrap_or(0.0);
            if gain != 0.0 && (0.0..180.0).contains(&phi_deg) {
                t += scale * gain * self.work_j * self.combustion_profile(phi_deg * DEG);
            }
        }
        (j, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(n: usize) -> TorqueModel {
        let p = PhysicalParams::inline_four_2l();
        let tdc = (0..n).map(|k| 90.0 + 720.0 * k as f64 / n as f64).collect();
        TorqueModel::new(&p, tdc, 8e5)
    }

    /// Simpson's rule over `[a, b]` degrees.
    fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let n = 7200;
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for k in 1..n {
            s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0 * DEG
    }

    #[test]
    fn combustion_pulse_carries_the_indicated_work_and_peaks_where_asked() {
        let m = model(4);
        let w = integrate(|p| m.combustion_profile(p * DEG), 0.0, 180.0);
        assert!((w - 1.0).abs() < 1e-8, "{w}");
        let peak = (0..1800)
            .map(|k| k as f64 * 0.1)
            .max_by(|a, b| {
                m.combustion_profile(a * DEG)
                    .total_cmp(&m.combustion_profile(b * DEG))
            })
            .unwrap();
        assert!((peak - 20.0).abs() < 0.11, "{peak}");
        // 8 bar * 0.5 l.
        assert!((m.work_per_cylinder_j() - 400.0).abs() < 1e-9);
        // One cylinder's combustion torque over its stroke integrates to W.
        let gains = [1.0, 0.0, 0.0, 0.0];
        let total = integrate(
            |th| m.inertia_and_gas_torque(th, &gains, 1.0).1 - cycle_compression(&m, th),
            0.0,
            720.0,
        );
        assert!((total - 400.0).abs() < 1e-5, "{total}");
    }

    fn cycle_compression(m: &TorqueModel, th: f64) -> f64 {
        (0..m.cylinders())
            .map(|s| m.compression_torque_nm(s, th))
            .sum()
    }

    #[test]
    fn compression_torque_is_conservative_and_negative_before_tdc() {
        let m = model(4);
        let e = integrate(|th| m.compression_torque_nm(0, th), 0.0, 720.0);
        let scale = integrate(|th| m.compression_torque_nm(0, th).abs(), 0.0, 720.0);
        assert!(scale > 10.0, "{scale}");
        assert!(e.abs() < 1e-9 * scale, "{e} of {scale}");
        assert!(m.compression_torque_nm(0, 90.0 - 30.0) < 0.0);
        assert!(m.compression_torque_nm(0, 90.0 + 30.0) > 0.0);
        assert_eq!(m.compression_torque_nm(0, 90.0 + 200.0), 0.0);
    }

    #[test]
    fn inertia_of_an_even_firing_engine_has_period_720_over_n() {
        for n in [3usize, 4, 6] {
            let m = model(n);
            let period = 720.0 / n as f64;
            for k in 0..50 {
                let th = 3.7 * k as f64;
                let a = m.inertia_kg_m2(th);
                assert!((a - m.inertia_kg_m2(th + period)).abs() < 1e-15, "{n} {th}");
                let (j, t) = m.inertia_and_gas_torque(th, &vec![1.0; n], 1.0);
                assert!((a - j).abs() < 1e-15);
                // The fast evaluation agrees with the per-cylinder functions.
                let slow: f64 = (0..n)
                    .map(|s| {
                        let phi = (th - 90.0 - 720.0 * s as f64 / n as f64).rem_euclid(720.0);
                        let phi = if phi >= 360.0 { phi - 720.0 } else { phi };
                        m.compression_torque_nm(s, th) + m.work_j * m.combustion_profile(phi * DEG)
                    })
                    .sum();
                assert!(
                    (t - slow).abs() < 1e-9 * (1.0 + slow.abs()),
                    "{n} {th}: {t} {slow}"
                );
            }
            assert!(m.inertia_kg_m2(0.0) > m.flywheel_inertia_kg_m2());
        }
    }
}
