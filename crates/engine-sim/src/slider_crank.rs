//! Slider-crank kinematics of one cylinder and the inertia torque of its reciprocating mass
//! (Heywood, *Internal Combustion Engine Fundamentals*, 1988, section 2.2, Eq 2.4 for the
//! piston position; Taylor, *The Internal-Combustion Engine in Theory and Practice* vol. 2,
//! ch. 8, for the inertia torque series).
//!
//! Angles `phi` are crank angles in radians from the cylinder's TDC; `x(phi)` is the piston's
//! displacement from TDC, with `r` the crank radius, `l` the connecting-rod length and
//! `lambda = r / l`:
//!
//! `x = r (1 - cos phi) + l (1 - sqrt(1 - lambda^2 sin^2 phi))`.
//!
//! The reciprocating mass `m` (piston, pin, rings and the small-end share of the rod) has
//! kinetic energy `m x'(phi)^2 w^2 / 2`, so the crank sees a position-dependent inertia
//! `J_rec(phi) = m x'(phi)^2`. From the Lagrangian of the crank with that inertia,
//! `d/dtheta (J_eff w^2 / 2) = T_external` and at constant speed the reciprocating mass
//! exerts on the crank the torque
//!
//! `T_rec = -(1/2) J_rec'(phi) w^2 = -m w^2 x'(phi) x''(phi)`,
//!
//! whose series to first order in `lambda` is
//!
//! `T_rec = m r^2 w^2 (lambda/4 sin phi - 1/2 sin 2phi - 3 lambda/4 sin 3phi)`.
//!
//! (Sign: just after TDC the piston is accelerated away from rest, taking energy from the
//! crank, so the torque on the crank is negative for small `phi > 0`.)

/// The geometry of one crank throw with its connecting rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliderCrank {
    /// Crank radius `r` (half the stroke), metres.
    pub radius_m: f64,
    /// `lambda = r / l`, crank radius over connecting-rod length (0 = infinitely long rod).
    pub rod_ratio: f64,
}

impl SliderCrank {
    /// `sqrt(1 - lambda^2 sin^2 phi)` and `sin phi`, `cos phi`.
    fn parts(&self, phi: f64) -> (f64, f64, f64) {
        let (s, c) = phi.sin_cos();
        let l = self.rod_ratio;
        ((1.0 - l * l * s * s).sqrt(), s, c)
    }

    /// Piston displacement from TDC `x(phi)` in metres (Heywood Eq 2.4, rewritten
    /// `l (1 - root) = r lambda sin^2 phi / (1 + root)` so that `lambda = 0` is exact).
    pub fn displacement_m(&self, phi: f64) -> f64 {
        let (root, s, c) = self.parts(phi);
        self.radius_m * ((1.0 - c) + self.rod_ratio * s * s / (1.0 + root))
    }

    /// `x'(phi) = dx/dphi = r sin phi (1 + lambda cos phi / root)`, metres per radian.
    pub fn velocity_m_per_rad(&self, phi: f64) -> f64 {
        let (root, s, c) = self.parts(phi);
        self.radius_m * s * (1.0 + self.rod_ratio * c / root)
    }

    /// `x''(phi) = r (cos phi + lambda (cos 2phi + lambda^2 sin^4 phi) / root^3)`, metres per
    /// radian squared.
    pub fn acceleration_m_per_rad2(&self, phi: f64) -> f64 {
        let (root, s, c) = self.parts(phi);
        let l = self.rod_ratio;
        let s2 = s * s;
        self.radius_m * (c + l * ((c * c - s2) + l * l * s2 * s2) / (root * root * root))
    }

    /// `x(phi)` and `x'(phi)` from `sin phi` and `cos phi` (one root for both).
    pub fn displacement_and_velocity(&self, sin_phi: f64, cos_phi: f64) -> (f64, f64) {
        let (s, c, l) = (sin_phi, cos_phi, self.rod_ratio);
        let root = (1.0 - l * l * s * s).sqrt();
        (
            self.radius_m * ((1.0 - c) + l * s * s / (1.0 + root)),
            self.radius_m * s * (1.0 + l * c / root),
        )
    }

    /// `J_rec(phi) = m x'(phi)^2`, the inertia the reciprocating mass `m` adds to the crank.
    pub fn reciprocating_inertia_kg_m2(&self, mass_kg: f64, phi: f64) -> f64 {
        let v = self.velocity_m_per_rad(phi);
        mass_kg * v * v
    }

    /// Inertia torque on the crank of reciprocating mass `m` at constant crank speed `w`:
    /// `-m w^2 x'(phi) x''(phi)` (exact slider-crank, see the module docs).
    pub fn inertia_torque_nm(&self, mass_kg: f64, phi: f64, w_rad_s: f64) -> f64 {
        -mass_kg
            * w_rad_s
            * w_rad_s
            * self.velocity_m_per_rad(phi)
            * self.acceleration_m_per_rad2(phi)
    }

    /// The first-order series of [`SliderCrank::inertia_torque_nm`]:
    /// `m r^2 w^2 (lambda/4 sin phi - 1/2 sin 2phi - 3 lambda/4 sin 3phi)`.
    pub fn inertia_torque_first_order_nm(&self, mass_kg: f64, phi: f64, w_rad_s: f64) -> f64 {
        let l = self.rod_ratio;
        let r = self.radius_m;
        mass_kg
            * r
            * r
            * w_rad_s
            * w_rad_s
            * (l / 4.0 * phi.sin() - 0.5 * (2.0 * phi).sin() - 0.75 * l * (3.0 * phi).sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRANK: SliderCrank = SliderCrank {
        radius_m: 0.043,
        rod_ratio: 0.3,
    };

    #[test]
    fn displacement_spans_the_stroke_and_derivatives_match_finite_differences() {
        use core::f64::consts::PI;
        assert!(CRANK.displacement_m(0.0).abs() < 1e-15);
        assert!((CRANK.displacement_m(PI) - 0.086).abs() < 1e-12);
        let h = 1e-5;
        for k in 0..72 {
            let phi = k as f64 * 0.0873 - 3.1;
            let dx = (CRANK.displacement_m(phi + h) - CRANK.displacement_m(phi - h)) / (2.0 * h);
            assert!((dx - CRANK.velocity_m_per_rad(phi)).abs() < 1e-9, "{phi}");
            let ddx =
                (CRANK.velocity_m_per_rad(phi + h) - CRANK.velocity_m_per_rad(phi - h)) / (2.0 * h);
            assert!(
                (ddx - CRANK.acceleration_m_per_rad2(phi)).abs() < 1e-8,
                "{phi}"
            );
        }
    }

    #[test]
    fn inertia_torque_is_minus_half_the_inertia_derivative_and_matches_the_series() {
        let (m, w, h): (f64, f64, f64) = (0.5, 300.0, 1e-6);
        for k in 0..100 {
            let phi = k as f64 * 0.0628;
            let dj = (CRANK.reciprocating_inertia_kg_m2(m, phi + h)
                - CRANK.reciprocating_inertia_kg_m2(m, phi - h))
                / (2.0 * h);
            let t = CRANK.inertia_torque_nm(m, phi, w);
            assert!((t + 0.5 * dj * w * w).abs() < 1e-4, "{phi}: {t}");
            // The first-order series differs from the exact form by O(lambda^2) of the
            // amplitude m r^2 w^2.
            let amp = m * 0.043 * 0.043 * w * w;
            let series = CRANK.inertia_torque_first_order_nm(m, phi, w);
            assert!(
                (t - series).abs() < 0.3 * 0.3 * amp,
                "{phi}: {t} vs {series}"
            );
        }
        // Negative just after TDC (the piston takes energy from the crank).
        assert!(CRANK.inertia_torque_nm(m, 0.1, w) < 0.0);
        // With an infinitely long rod it is exactly -m r^2 w^2 sin(2 phi) / 2.
        let long = SliderCrank {
            radius_m: 0.043,
            rod_ratio: 0.0,
        };
        let phi: f64 = 0.7;
        let exact = -m * 0.043 * 0.043 * w * w * (2.0 * phi).sin() / 2.0;
        assert!((long.inertia_torque_nm(m, phi, w) - exact).abs() < 1e-9);
        assert!((long.inertia_torque_first_order_nm(m, phi, w) - exact).abs() < 1e-9);
    }
}
