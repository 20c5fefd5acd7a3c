//! Slider-crank kinematics (Heywood, *Internal Combustion Engine Fundamentals*, 1988, §2.2).
//!
//! With crank radius `a = stroke / 2`, connecting-rod length `l` and crank angle `θ` from the
//! cylinder's top dead centre, the distance from the crank axis to the piston pin is
//!
//! ```text
//! x(θ) = a cos θ + sqrt(l² − a² sin² θ)
//! ```
//!
//! and the piston's travel from TDC is `s(θ) = a + l − x(θ)`. The torque arm of the gas force
//! is `ds/dθ` (the virtual-work relation `T = F · ds/dθ`), and the cylinder volume is
//! `V(θ) = V_c + A_p s(θ)` with `V_c = V_d / (r_c − 1)`.

/// Slider-crank mechanism of one cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliderCrank {
    /// Crank radius `a` (half the stroke), m.
    pub crank_radius_m: f64,
    /// Connecting-rod length `l` (centre to centre), m.
    pub conrod_m: f64,
}

impl SliderCrank {
    /// The mechanism for a stroke and rod length (m).
    pub fn new(stroke_m: f64, conrod_m: f64) -> SliderCrank {
        SliderCrank {
            crank_radius_m: 0.5 * stroke_m,
            conrod_m,
        }
    }

    fn root(&self, sin: f64) -> f64 {
        let (a, l) = (self.crank_radius_m, self.conrod_m);
        (l * l - a * a * sin * sin).sqrt()
    }

    /// Piston travel from TDC `s(θ)`, m (`θ` in rad from TDC).
    pub fn travel(&self, theta: f64) -> f64 {
        let (sin, cos) = theta.sin_cos();
        let a = self.crank_radius_m;
        a + self.conrod_m - (a * cos + self.root(sin))
    }

    /// Torque arm `ds/dθ = a sin θ (1 + a cos θ / sqrt(l² − a² sin² θ))`, m/rad.
    pub fn ds_dtheta(&self, theta: f64) -> f64 {
        let (sin, cos) = theta.sin_cos();
        let a = self.crank_radius_m;
        a * sin + a * a * sin * cos / self.root(sin)
    }

    /// `d²s/dθ² = a cos θ + a² cos 2θ / R + a⁴ sin² θ cos² θ / R³` with
    /// `R = sqrt(l² − a² sin² θ)`, m/rad².
    pub fn d2s_dtheta2(&self, theta: f64) -> f64 {
        let (sin, cos) = theta.sin_cos();
        let a = self.crank_radius_m;
        let r = self.root(sin);
        a * cos
            + a * a * (cos * cos - sin * sin) / r
            + a.powi(4) * sin * sin * cos * cos / (r * r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let k = SliderCrank::new(0.086, 0.1435);
        assert!(k.travel(0.0).abs() < 1e-15);
        assert!((k.travel(core::f64::consts::PI) - 0.086).abs() < 1e-12);
        for i in 0..72 {
            let th = i as f64 * 0.0873 + 0.01;
            let h = 1e-5;
            let d1 = (k.travel(th + h) - k.travel(th - h)) / (2.0 * h);
            let d2 = (k.ds_dtheta(th + h) - k.ds_dtheta(th - h)) / (2.0 * h);
            assert!((d1 - k.ds_dtheta(th)).abs() < 1e-9, "{th}");
            assert!((d2 - k.d2s_dtheta2(th)).abs() < 1e-8, "{th}");
        }
    }
}
