//! The engine model: per-cylinder pressure and torque tables, the two-lump crank and the
//! equations of motion.

use crate::ConfigError;
use crate::config::{CrankConfig, EngineConfig, Torsion, check};
use crate::geometry::SliderCrank;
use core::f64::consts::{PI, TAU};

/// Table cells per crank degree.
const CELLS_PER_DEG: usize = 10;
/// Table cells per engine cycle (720°).
const CELLS: usize = 720 * CELLS_PER_DEG;
const BAR: f64 = 1e5;

/// One table entry, at cylinder angle φ from firing TDC (−360 ≤ φ < 360):
/// gas torque `T = p_in·ta + Q·tb + tc` and the reciprocating inertia `jr = m (ds/dθ)²`,
/// `djr = d jr / dθ`.
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    ta: f64,
    tb: f64,
    tc: f64,
    jr: f64,
    djr: f64,
}

/// A table cell: the entry at its left node and the change to its right node, so that one
/// lookup reads one contiguous record.
#[derive(Clone, Copy, Debug, Default)]
struct Cell {
    at: Entry,
    delta: Entry,
}

/// Per-cylinder state the equations of motion need (latched once per cycle).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CylForce {
    /// Trapped manifold pressure, Pa.
    pub p_in: f64,
    /// Heat released this cycle, J.
    pub heat: f64,
    /// Constant part of the friction torque (A + B·p_max terms), N·m.
    pub fric0: f64,
}

/// State of the crank: angles (rad, continuous, 0 = cycle angle 0 of the nose) and speeds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct State {
    pub q: [f64; 2],
    pub v: [f64; 2],
    /// Indicated (gas) work done so far, J.
    pub work: f64,
}

/// The assembled engine model.
#[derive(Clone, Debug)]
pub struct Engine {
    cfg: EngineConfig,
    kin: SliderCrank,
    table: Vec<Cell>,
    /// `p(φ) = p_in·pa + Q·pb + p_exh·pc` at the table nodes (kept for `p_max` and tests).
    pa: Vec<f64>,
    pb: Vec<f64>,
    pc: Vec<f64>,
    /// ∮ pa dV, ∮ pb dV, ∮ pc dV (m³, J/J·m³ ... see `indicated_work_j`).
    wa: f64,
    wb: f64,
    wc: f64,
    /// Heat per combustion per Pa of trapped manifold pressure at nominal burn, J/Pa.
    heat_per_pa: f64,
    /// Per cylinder (by cylinder number − 1): weight on the flywheel lump (lever rule).
    weight: Vec<f64>,
    /// Per cylinder: cycle angle (deg) of its firing TDC minus `tdc_offset` (0 for cylinder 1).
    tdc_rel_deg: Vec<f64>,
    j_nose: f64,
    j_fly: f64,
    rigid: bool,
    k: f64,
    c: f64,
    /// Angle-mean mass matrix [m11, m12, m22].
    mean_mass: [f64; 3],
    /// Friction: N·m per (rad/s) and per (rad/s)², per cylinder.
    fric1: f64,
    fric2: f64,
    /// FMEP → torque factor V_d/(4π) per cylinder, m³.
    vd_per_4pi: f64,
    /// p_max sample indices (φ from −20° to 70° every 0.5°).
    peak_idx: Vec<usize>,
    /// Peak pressure at nominal heat per bar of manifold pressure (both scale together).
    peak_per_bar: f64,
}

fn node_phi(k: usize) -> f64 {
    -360.0 + k as f64 / CELLS_PER_DEG as f64
}

impl Engine {
    /// Builds the model (tables, stiffness from the requested mode frequency).
    pub fn new(e: &EngineConfig, c: &CrankConfig) -> Result<Engine, ConfigError> {
        let n = e.cylinders;
        check((1..=12).contains(&n), "cylinders must be 1..=12")?;
        let mut fo = e.firing_order.clone();
        check(
            fo.len() == usize::from(n),
            "firing_order must list every cylinder once",
        )?;
        fo.sort_unstable();
        check(
            fo.iter().enumerate().all(|(i, &x)| usize::from(x) == i + 1),
            "firing_order must be a permutation of 1..=N",
        )?;
        check(
            e.bore_m > 0.0 && e.stroke_m > 0.0,
            "bore and stroke must be positive",
        )?;
        check(
            e.conrod_m > 0.5 * e.stroke_m * 1.5,
            "conrod must exceed 1.5 crank radii",
        )?;
        check(e.compression_ratio > 1.0, "compression_ratio must exceed 1")?;
        check(e.reciprocating_mass_kg >= 0.0, "reciprocating_mass_kg >= 0")?;
        check(e.throw_inertia_kgm2 >= 0.0, "throw_inertia_kgm2 >= 0")?;
        check(
            e.polytropic_exponent > 1.0 && e.polytropic_exponent < 1.7,
            "polytropic_exponent in (1, 1.7)",
        )?;
        check(
            e.manifold_min_bar >= 0.0 && e.manifold_max_bar >= e.manifold_min_bar,
            "manifold pressures 0 <= min <= max",
        )?;
        check(
            e.manifold_time_constant_s >= 0.0,
            "manifold_time_constant_s >= 0",
        )?;
        let w = e.wiebe;
        check(
            w.start_deg > -90.0
                && w.duration_deg > 1.0
                && w.start_deg + w.duration_deg < e.exhaust_valve_open_deg,
            "Wiebe start in (-90, ...) and combustion must end before EVO",
        )?;
        check(
            e.exhaust_valve_open_deg > 60.0 && e.exhaust_valve_open_deg < 180.0,
            "exhaust_valve_open_deg in (60, 180)",
        )?;
        check(w.a > 0.0 && w.m >= 0.0, "Wiebe a > 0, m >= 0")?;
        check(
            c.nose_inertia_kgm2 > 0.0 && c.flywheel_inertia_kgm2 > 0.0,
            "lump inertias must be positive",
        )?;

        let kin = SliderCrank::new(e.stroke_m, e.conrod_m);
        let area = PI * 0.25 * e.bore_m * e.bore_m;
        let vd = area * e.stroke_m;
        let vc = vd / (e.compression_ratio - 1.0);
        let kappa = e.polytropic_exponent;
        let vol = |phi_deg: f64| vc + area * kin.travel(phi_deg.to_radians());
        let vbdc = vc + vd;
        let evo = e.exhaust_valve_open_deg;
        let blend = |phi: f64| 0.5 * (1.0 + (PI * (phi - evo) / (180.0 - evo)).cos());

        // Combustion part: d(p V^κ)/dφ = (κ − 1) V^(κ−1) dQ/dφ for Q = 1 J, integrated from
        // BDC (−180°) on the table grid with 8 midpoint sub-steps per cell.
        let mut pa = vec![0.0; CELLS + 1];
        let mut pb = vec![0.0; CELLS + 1];
        let mut pc = vec![0.0; CELLS + 1];
        let mut integral = 0.0;
        for k in 0..=CELLS {
            let phi = node_phi(k);
            if k > 0 && phi > -180.0 && phi <= 180.0 {
                let h = 1.0 / (CELLS_PER_DEG as f64 * 8.0);
                let lo = node_phi(k - 1);
                for j in 0..8 {
                    let a = lo + j as f64 * h;
                    let dx = w.burned(a + h) - w.burned(a);
                    if dx != 0.0 {
                        integral += vol(a + 0.5 * h).powf(kappa - 1.0) * dx;
                    }
                }
            }
            let v = vol(phi);
            let poly = (vbdc / v).powf(kappa);
            let comb = (kappa - 1.0) * integral / v.powf(kappa);
            let (a, b, cc) = if phi < -180.0 {
                (1.0, 0.0, 0.0)
            } else if phi < evo {
                (poly, comb, 0.0)
            } else if phi < 180.0 {
                let b = blend(phi);
                (b * poly, b * comb, 1.0 - b)
            } else {
                (0.0, 0.0, 1.0)
            };
            pa[k] = a;
            pb[k] = b;
            pc[k] = cc;
        }
        let (mut wa, mut wb, mut wc) = (0.0, 0.0, 0.0);
        for k in 0..CELLS {
            let dv = vol(node_phi(k + 1)) - vol(node_phi(k));
            wa += 0.5 * (pa[k] + pa[k + 1]) * dv;
            wb += 0.5 * (pb[k] + pb[k + 1]) * dv;
            wc += 0.5 * (pc[k] + pc[k + 1]) * dv;
        }
        let p_full = e.manifold_max_bar * BAR;
        let p_exh = e.exhaust_bar * BAR;
        let heat_per_pa = if p_full > 0.0 {
            (e.imep_full_load_bar * BAR * vd - p_full * wa - p_exh * wc) / (wb * p_full)
        } else {
            0.0
        };
        check(
            heat_per_pa >= 0.0,
            "imep_full_load_bar too low for the gas exchange losses",
        )?;

        let m = e.reciprocating_mass_kg;
        let p_cc = e.crankcase_bar * BAR;
        let table: Vec<Entry> = (0..=CELLS)
            .map(|k| {
                let th = node_phi(k).to_radians();
                let s1 = kin.ds_dtheta(th);
                let s2 = kin.d2s_dtheta2(th);
                Entry {
                    ta: area * s1 * pa[k],
                    tb: area * s1 * pb[k],
                    tc: area * s1 * (p_exh * pc[k] - p_cc),
                    jr: m * s1 * s1,
                    djr: 2.0 * m * s1 * s2,
                }
            })
            .collect();

        let weight: Vec<f64> = (0..n)
            .map(|i| {
                if n == 1 {
                    0.5
                } else {
                    f64::from(i) / f64::from(n - 1)
                }
            })
            .collect();
        let mut tdc_rel_deg = vec![0.0; usize::from(n)];
        for (j, &cyl) in e.firing_order.iter().enumerate() {
            tdc_rel_deg[usize::from(cyl - 1)] = j as f64 * 720.0 / f64::from(n);
        }

        // Angle-mean reciprocating inertia.
        let jr_mean = table[..CELLS].iter().map(|t| t.jr).sum::<f64>() / CELLS as f64;
        let table: Vec<Cell> = table
            .windows(2)
            .map(|w| Cell {
                at: w[0],
                delta: Entry {
                    ta: w[1].ta - w[0].ta,
                    tb: w[1].tb - w[0].tb,
                    tc: w[1].tc - w[0].tc,
                    jr: w[1].jr - w[0].jr,
                    djr: w[1].djr - w[0].djr,
                },
            })
            .collect();
        let mut mm = [c.nose_inertia_kgm2, 0.0, c.flywheel_inertia_kgm2];
        for &wt in &weight {
            let j = e.throw_inertia_kgm2 + jr_mean;
            mm[0] += (1.0 - wt) * (1.0 - wt) * j;
            mm[1] += (1.0 - wt) * wt * j;
            mm[2] += wt * wt * j;
        }
        let (rigid, k, cdamp) = match c.torsion {
            Torsion::Rigid => (true, 0.0, 0.0),
            Torsion::TwoMass {
                mode_hz,
                damping_ratio,
            } => {
                check(mode_hz > 0.0, "mode_hz must be positive")?;
                check(damping_ratio >= 0.0, "damping_ratio >= 0")?;
                let mu = modal_inertia(mm);
                let om = TAU * mode_hz;
                (false, om * om * mu, 2.0 * damping_ratio * om * mu)
            }
        };
        let vd_per_4pi = vd / (4.0 * PI);
        let sp = e.stroke_m / PI; // mean piston speed per rad/s
        let fric1 = vd_per_4pi * e.friction.c_bar_per_mps * BAR * sp;
        let fric2 = vd_per_4pi * e.friction.d_bar_per_mps2 * BAR * sp * sp;
        let peak_idx = (0..=180)
            .map(|i| ((-20.0 + 0.5 * i as f64 + 360.0) * CELLS_PER_DEG as f64).round() as usize)
            .collect();
        Ok(Engine {
            cfg: e.clone(),
            kin,
            table,
            pa,
            pb,
            pc,
            wa,
            wb,
            wc,
            heat_per_pa,
            weight,
            tdc_rel_deg,
            j_nose: c.nose_inertia_kgm2,
            j_fly: c.flywheel_inertia_kgm2,
            rigid,
            k,
            c: cdamp,
            mean_mass: mm,
            fric1,
            fric2,
            vd_per_4pi,
            peak_idx,
            peak_per_bar: 0.0,
        })
        .map(|mut eng: Engine| {
            eng.peak_per_bar = eng.peak_pressure_bar(1.0, eng.nominal_heat_j(1.0));
            eng
        })
    }

    /// The engine configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.cfg
    }

    /// The slider-crank mechanism.
    pub fn kinematics(&self) -> SliderCrank {
        self.kin
    }

    /// Displacement of one cylinder, m³.
    pub fn displacement_per_cylinder_m3(&self) -> f64 {
        PI * 0.25 * self.cfg.bore_m * self.cfg.bore_m * self.cfg.stroke_m
    }

    /// True for the single-inertia model.
    pub fn is_rigid(&self) -> bool {
        self.rigid
    }

    /// Torsional stiffness between the lumps, N·m/rad (0 when rigid).
    pub fn stiffness_nm_per_rad(&self) -> f64 {
        self.k
    }

    /// Viscous damping between the lumps, N·m·s/rad (0 when rigid).
    pub fn damping_nms_per_rad(&self) -> f64 {
        self.c
    }

    /// Total angle-mean inertia of the crank (all lumps, throws and reciprocating parts),
    /// kg·m².
    pub fn total_inertia_kgm2(&self) -> f64 {
        let m = self.mean_mass;
        m[0] + 2.0 * m[1] + m[2]
    }

    /// First torsional natural frequency, Hz, of the undamped two-lump model with the
    /// angle-mean mass matrix `M` and stiffness `K = k [[1, −1], [−1, 1]]`: the nonzero root
    /// of `det(K − ω² M) = 0`, `ω² = k (m11 + m22 + 2 m12) / (m11 m22 − m12²)`. `None` for the
    /// rigid model.
    pub fn first_mode_hz(&self) -> Option<f64> {
        if self.rigid {
            None
        } else {
            Some((self.k / modal_inertia(self.mean_mass)).sqrt() / TAU)
        }
    }

    /// Manifold pressure at load (throttle) 0..1, bar.
    pub fn manifold_bar(&self, load: f64) -> f64 {
        let e = &self.cfg;
        e.manifold_min_bar + (e.manifold_max_bar - e.manifold_min_bar) * load.clamp(0.0, 1.0)
    }

    /// Nominal heat released by one combustion at manifold pressure `p_in_bar`, J (the
    /// trapped charge, hence the fuel, is proportional to the manifold pressure).
    pub fn nominal_heat_j(&self, p_in_bar: f64) -> f64 {
        self.heat_per_pa * p_in_bar * BAR
    }

    /// Net indicated work of one cylinder over one cycle, `∮ p dV` over 720°, J, for a trapped
    /// manifold pressure and a released heat.
    pub fn indicated_work_j(&self, p_in_bar: f64, heat_j: f64) -> f64 {
        p_in_bar * BAR * self.wa + heat_j * self.wb + self.cfg.exhaust_bar * BAR * self.wc
    }

    /// Net IMEP at manifold pressure `p_in_bar` with `heat_fraction` of the nominal heat, bar.
    pub fn imep_bar(&self, p_in_bar: f64, heat_fraction: f64) -> f64 {
        self.indicated_work_j(p_in_bar, heat_fraction * self.nominal_heat_j(p_in_bar))
            / self.displacement_per_cylinder_m3()
            / BAR
    }

    /// Cylinder pressure at `phi_deg` from firing TDC (−360 ≤ φ ≤ 360), bar.
    pub fn pressure_bar(&self, phi_deg: f64, p_in_bar: f64, heat_j: f64) -> f64 {
        let k = (((phi_deg + 360.0) * CELLS_PER_DEG as f64).round() as usize).min(CELLS);
        p_in_bar * self.pa[k] + heat_j * self.pb[k] / BAR + self.cfg.exhaust_bar * self.pc[k]
    }

    /// Peak cylinder pressure (sampled every 0.5° from −20° to 70°), bar.
    pub fn peak_pressure_bar(&self, p_in_bar: f64, heat_j: f64) -> f64 {
        self.peak_idx
            .iter()
            .map(|&k| p_in_bar * self.pa[k] + heat_j * self.pb[k] / BAR)
            .fold(0.0, f64::max)
    }

    /// Friction torque of one throw at `omega` rad/s with peak pressure `p_max_bar`, N·m
    /// (`FMEP · V_d / 4π`).
    pub fn friction_torque_nm(&self, omega: f64, p_max_bar: f64) -> f64 {
        self.fric0(p_max_bar) + self.fric1 * omega.abs() + self.fric2 * omega * omega
    }

    pub(crate) fn fric0(&self, p_max_bar: f64) -> f64 {
        let f = &self.cfg.friction;
        self.vd_per_4pi * (f.a_bar + f.b * p_max_bar) * BAR
    }

    /// Mean net torque of the whole engine at manifold pressure `p_in_bar`, nominal heat and
    /// speed `omega`, N·m (indicated minus friction).
    pub fn mean_net_torque_nm(&self, p_in_bar: f64, omega: f64) -> f64 {
        let q = self.nominal_heat_j(p_in_bar);
        let n = f64::from(self.cfg.cylinders);
        let ind = self.indicated_work_j(p_in_bar, q) / (4.0 * PI);
        let fr = self.friction_torque_nm(omega, self.peak_per_bar * p_in_bar);
        n * (ind - fr)
    }

    /// Lever-rule weight of cylinder `c` (1-based) on the flywheel lump.
    pub fn flywheel_weight(&self, c: u8) -> f64 {
        self.weight[usize::from(c - 1)]
    }

    /// Cycle angle of cylinder `c`'s firing TDC relative to cylinder 1's, degrees.
    pub fn tdc_relative_deg(&self, c: u8) -> f64 {
        self.tdc_rel_deg[usize::from(c - 1)]
    }

    pub(crate) fn weights(&self) -> &[f64] {
        &self.weight
    }

    /// Accelerations and gas power for a state. `shift_cells[i]` converts cylinder `i`'s throw
    /// angle in table cells to its table coordinate; `load` acts on the flywheel.
    #[inline]
    pub(crate) fn deriv(
        &self,
        s: &State,
        cyl: &[CylForce],
        shift_cells: &[f64],
        load: f64,
    ) -> ([f64; 2], f64) {
        const CELLS_PER_RAD: f64 = (CELLS_PER_DEG as f64) * 180.0 / PI;
        const N: f64 = CELLS as f64;
        const INV_N: f64 = 1.0 / CELLS as f64;
        let mut m = [self.j_nose, 0.0, self.j_fly];
        let (mut fn_, mut ff, mut power) = (0.0, 0.0, 0.0);
        let jt = self.cfg.throw_inertia_kgm2;
        for ((&w, c), &shift) in self.weight.iter().zip(cyl).zip(shift_cells) {
            let wn = 1.0 - w;
            let th = wn * s.q[0] + w * s.q[1];
            let om = wn * s.v[0] + w * s.v[1];
            // `shift` carries two extra cycles so that `u` is positive and truncation floors
            // (`f64::floor` is a library call on baseline x86-64).
            let mut u = th * CELLS_PER_RAD + shift;
            u -= N * ((u * INV_N) as u64) as f64;
            let i = (u as usize).min(CELLS - 1);
            let fr = u - i as f64;
            let Cell { at: a, delta: d } = self.table[i];
            let ta = a.ta + fr * d.ta;
            let tb = a.tb + fr * d.tb;
            let tc = a.tc + fr * d.tc;
            let jr = a.jr + fr * d.jr;
            let djr = a.djr + fr * d.djr;
            let gas = c.p_in * ta + c.heat * tb + tc;
            let fric = (c.fric0 + self.fric1 * om.abs() + self.fric2 * om * om) * om.signum();
            let f = gas - 0.5 * djr * om * om - fric;
            let j = jt + jr;
            m[0] += wn * wn * j;
            m[1] += wn * w * j;
            m[2] += w * w * j;
            fn_ += wn * f;
            ff += w * f;
            power += gas * om;
        }
        ff -= load;
        if self.rigid {
            let a = (fn_ + ff) / (m[0] + 2.0 * m[1] + m[2]);
            return ([a, a], power);
        }
        let spring = self.k * (s.q[0] - s.q[1]) + self.c * (s.v[0] - s.v[1]);
        fn_ -= spring;
        ff += spring;
        let det = m[0] * m[2] - m[1] * m[1];
        (
            [
                (m[2] * fn_ - m[1] * ff) / det,
                (m[0] * ff - m[1] * fn_) / det,
            ],
            power,
        )
    }

    /// One classical RK4 step of length `dt`.
    #[inline]
    pub(crate) fn rk4(
        &self,
        s: &State,
        dt: f64,
        cyl: &[CylForce],
        shift_cells: &[f64],
        load: f64,
    ) -> State {
        let f = |x: &State| self.deriv(x, cyl, shift_cells, load);
        let add = |x: &State, dq: [f64; 2], dv: [f64; 2], h: f64| State {
            q: [x.q[0] + h * dq[0], x.q[1] + h * dq[1]],
            v: [x.v[0] + h * dv[0], x.v[1] + h * dv[1]],
            work: x.work,
        };
        let (a1, p1) = f(s);
        let s2 = add(s, s.v, a1, 0.5 * dt);
        let (a2, p2) = f(&s2);
        let s3 = add(s, s2.v, a2, 0.5 * dt);
        let (a3, p3) = f(&s3);
        let s4 = add(s, s3.v, a3, dt);
        let (a4, p4) = f(&s4);
        let h6 = dt / 6.0;
        State {
            q: [
                s.q[0] + h6 * (s.v[0] + 2.0 * s2.v[0] + 2.0 * s3.v[0] + s4.v[0]),
                s.q[1] + h6 * (s.v[1] + 2.0 * s2.v[1] + 2.0 * s3.v[1] + s4.v[1]),
            ],
            v: [
                s.v[0] + h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0]),
                s.v[1] + h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1]),
            ],
            work: s.work + h6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4),
        }
    }

    pub(crate) const fn cells_per_deg() -> f64 {
        CELLS_PER_DEG as f64
    }
}

/// Modal inertia of the twist coordinate: `(m11 m22 − m12²) / (m11 + m22 + 2 m12)`.
fn modal_inertia(m: [f64; 3]) -> f64 {
    (m[0] * m[2] - m[1] * m[1]) / (m[0] + m[2] + 2.0 * m[1])
}
