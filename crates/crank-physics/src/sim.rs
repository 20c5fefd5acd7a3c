//! The time-domain simulation: integration, combustion scheduling, governor, sensor edges.

use crate::config::{ConfigError, FaultKind, Location, SimConfig, Torsion, check};
use crate::engine::{CylForce, Engine, State};
use crate::rng::Rng;
use core::f64::consts::TAU;
use misfire::{Channel, ToothEvent};

/// Ground truth of one combustion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Combustion {
    /// Cylinder number (1-based).
    pub cylinder: u8,
    /// Time the cylinder's throw passed its firing TDC, ns, in the events' time base, before
    /// timer quantisation and jitter.
    pub tdc_time_ns: u64,
    /// No heat was released (a misfire).
    pub misfire: bool,
    /// Heat released relative to the nominal heat at that manifold pressure (0 for a
    /// misfire; the fault's fraction times the cycle-to-cycle scale otherwise).
    pub heat_fraction: f64,
    /// The fault's scheduled fraction before cycle-to-cycle variation (1 healthy, 0 misfire).
    pub fault_fraction: f64,
    /// Trapped manifold pressure of this cycle, bar.
    pub manifold_bar: f64,
}

/// Per engine cycle of the flywheel (720° of its rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleStat {
    /// Time the cycle ended, s (the events' time base, ns / 1e9).
    pub end_time_s: f64,
    /// Flywheel mean speed over the cycle, rpm.
    pub mean_rpm: f64,
    /// Target speed at the middle of the cycle, rpm.
    pub target_rpm: f64,
    /// Governor load torque at the end of the cycle (without torque steps), N·m.
    pub load_torque_nm: f64,
    /// Manifold pressure at the end of the cycle, bar.
    pub manifold_bar: f64,
    /// Gas (indicated) work of all cylinders during the cycle, J.
    pub indicated_work_j: f64,
}

/// A sample of the crank state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Time, s.
    pub t_s: f64,
    /// Nose lump speed, rpm.
    pub nose_rpm: f64,
    /// Flywheel lump speed, rpm.
    pub flywheel_rpm: f64,
    /// Cycle angle of the nose, degrees (0..720).
    pub nose_cycle_deg: f64,
    /// Twist nose − flywheel, degrees.
    pub twist_deg: f64,
    /// Total load torque on the flywheel, N·m.
    pub load_nm: f64,
    /// Manifold pressure, bar.
    pub manifold_bar: f64,
}

/// The result of [`simulate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Crank and cam edges after the warm-up, time order, quantised.
    pub events: Vec<ToothEvent>,
    /// Ground truth, one per combustion whose TDC fell after the warm-up, time order.
    pub combustions: Vec<Combustion>,
    /// One row per flywheel engine cycle after the warm-up.
    pub cycles: Vec<CycleStat>,
    /// State samples (empty unless `trace_every > 0`).
    pub trace: Vec<TracePoint>,
    /// The configuration that produced the run.
    pub config: SimConfig,
    /// Integration step, s.
    pub dt_s: f64,
    /// Integration steps taken (including the warm-up).
    pub steps: u64,
    /// First torsional natural frequency of the model, Hz (`None` when rigid).
    pub first_mode_hz: Option<f64>,
    /// Time the recorded part starts, ns.
    pub start_time_ns: u64,
}

/// Where `target` lies on the cubic Hermite segment through `(q0, v0)` at `t0` and
/// `(q1, v1)` at `t0 + h` (`q0 < target ≤ q1`): Newton from the linear guess, kept inside the
/// bracket. Returns the time.
fn hermite_cross(t0: f64, h: f64, q0: f64, v0: f64, q1: f64, v1: f64, target: f64) -> f64 {
    let (m0, m1) = (h * v0, h * v1);
    let mut s = ((target - q0) / (q1 - q0)).clamp(0.0, 1.0);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..6 {
        let s2 = s * s;
        let s3 = s2 * s;
        let q = (2.0 * s3 - 3.0 * s2 + 1.0) * q0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * q1
            + (s3 - s2) * m1;
        let d = (6.0 * s2 - 6.0 * s) * q0
            + (3.0 * s2 - 4.0 * s + 1.0) * m0
            + (-6.0 * s2 + 6.0 * s) * q1
            + (3.0 * s2 - 2.0 * s) * m1;
        let f = q - target;
        if f > 0.0 {
            hi = s;
        } else {
            lo = s;
        }
        let mut next = if d > 0.0 { s - f / d } else { 0.5 * (lo + hi) };
        if !(lo..=hi).contains(&next) {
            next = 0.5 * (lo + hi);
        }
        if (next - s).abs() < 1e-12 {
            s = next;
            break;
        }
        s = next;
    }
    t0 + s * h
}

/// Piecewise-linear target speed (rpm) and its slope (rpm/s) at `t`.
fn target(points: &[(f64, f64)], t: f64) -> (f64, f64) {
    if t <= points[0].0 {
        return (points[0].1, 0.0);
    }
    for w in points.windows(2) {
        let ((t0, r0), (t1, r1)) = (w[0], w[1]);
        if t < t1 {
            let slope = (r1 - r0) / (t1 - t0);
            return (r0 + slope * (t - t0), slope);
        }
    }
    (points[points.len() - 1].1, 0.0)
}

/// The latest value of a step schedule at `t` (or `base`).
fn stepped(base: f64, steps: &[(f64, f64)], t: f64) -> f64 {
    steps.iter().rev().find(|s| s.0 <= t).map_or(base, |s| s.1)
}

struct CylRun {
    cyl: u8,
    w: f64,
    off_deg: f64,
    cycle: i64,
    /// Index into the combustion list and the absolute throw angle (rad) of its TDC.
    pending: Option<(usize, f64)>,
}

fn validate(cfg: &SimConfig) -> Result<(), ConfigError> {
    let s = &cfg.sensor;
    s.wheel
        .validate()
        .map_err(|e| ConfigError::Invalid(format!("wheel: {e:?}")))?;
    check(
        (0.0..720.0).contains(&s.tdc_offset_deg),
        "tdc_offset_deg in [0, 720)",
    )?;
    check(
        s.cam_angle_deg > 360.0 && s.cam_angle_deg < 720.0,
        "cam_angle_deg in (360, 720)",
    )?;
    check(
        (0.0..=1.0).contains(&s.tooth_error_deg),
        "tooth_error_deg in [0, 1]",
    )?;
    check(s.jitter_ns >= 0.0, "jitter_ns >= 0")?;
    let op = &cfg.operation;
    check(
        !op.speed_points.is_empty(),
        "speed_points must not be empty",
    )?;
    check(
        op.speed_points
            .iter()
            .all(|p| p.1 >= 50.0 && p.1 <= 12_000.0),
        "target speeds in [50, 12000] rpm",
    )?;
    check(
        op.speed_points.windows(2).all(|w| w[1].0 > w[0].0),
        "speed_points times strictly increasing",
    )?;
    check((0.0..=1.0).contains(&op.load), "load in [0, 1]")?;
    check(
        op.load_steps.windows(2).all(|w| w[1].0 >= w[0].0)
            && op.torque_steps.windows(2).all(|w| w[1].0 >= w[0].0),
        "load_steps and torque_steps in time order",
    )?;
    check(
        op.load_steps.iter().all(|s| (0.0..=1.0).contains(&s.1)),
        "load steps in [0, 1]",
    )?;
    check(
        op.governor.bandwidth_hz > 0.0 && op.governor.actuator_time_constant_s >= 0.0,
        "governor bandwidth > 0, actuator time constant >= 0",
    )?;
    for f in &cfg.faults {
        check(
            (1..=cfg.engine.cylinders).contains(&f.cylinder),
            "fault cylinder in 1..=N",
        )?;
        let ok = match f.kind {
            FaultKind::Continuous => true,
            FaultKind::Random(p) => (0.0..=1.0).contains(&p),
            FaultKind::Weak(x) => (0.0..=1.0).contains(&x),
        };
        check(ok, "fault probability / fraction in [0, 1]")?;
    }
    check(
        (0.0..=30.0).contains(&cfg.ccv_sigma_pct),
        "ccv_sigma_pct in [0, 30]",
    )?;
    check(cfg.cycles > 0, "cycles > 0")?;
    check(cfg.steps_per_tooth >= 4, "steps_per_tooth >= 4")?;
    check(cfg.max_deg_per_step > 0.0, "max_deg_per_step > 0")?;
    Ok(())
}

/// The fixed integration step for a configuration, s: the smallest of (shortest tooth
/// interval / `steps_per_tooth`) and `max_deg_per_step` at 1.1 × the highest target speed,
/// and 1/(40 f₁) for the torsional mode.
pub fn step_size_s(cfg: &SimConfig) -> f64 {
    let w = cfg.sensor.wheel;
    let pitch_deg = (0..w.teeth())
        .filter_map(|i| w.interval_mdeg(i))
        .min()
        .unwrap_or(1000) as f64
        / 1000.0;
    let rpm_max = cfg
        .operation
        .speed_points
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max)
        * 1.1;
    let deg = (pitch_deg / f64::from(cfg.steps_per_tooth)).min(cfg.max_deg_per_step);
    let mut dt = deg / (6.0 * rpm_max);
    if let Torsion::TwoMass { mode_hz, .. } = cfg.crank.torsion {
        dt = dt.min(1.0 / (40.0 * mode_hz));
    }
    dt
}

/// Runs a simulation. Deterministic for a given configuration (including the seed).
pub fn simulate(cfg: &SimConfig) -> Result<Run, ConfigError> {
    validate(cfg)?;
    let eng = Engine::new(&cfg.engine, &cfg.crank)?;
    let n = usize::from(cfg.engine.cylinders);
    let dt = step_size_s(cfg);
    let op = &cfg.operation;
    let sens = &cfg.sensor;
    let rpm2rad = TAU / 60.0;

    // Random streams: combustion, wheel geometry, jitter.
    let mut rng_comb = Rng::new(cfg.seed, 1);
    let mut rng_wheel = Rng::new(cfg.seed, 2);
    let mut rng_jit = Rng::new(cfg.seed, 3);

    // Tooth angles (rad within a revolution), with per-tooth errors.
    let wheel = sens.wheel;
    let teeth: Vec<f64> = (0..wheel.teeth())
        .map(|i| {
            let a = f64::from(wheel.tooth_angle_mdeg(i).unwrap_or(0)) / 1000.0;
            (a + sens.tooth_error_deg * rng_wheel.gaussian()).to_radians()
        })
        .collect();
    let sensing = match sens.location {
        Location::Nose => 0,
        Location::Flywheel => 1,
    };

    let mut fault_of = vec![None; n];
    for f in &cfg.faults {
        fault_of[usize::from(f.cylinder - 1)] = Some(f.kind);
    }

    // Start: both lumps at cycle angle 0, at the first target speed, in equilibrium with the
    // governor's feed-forward.
    let (rpm0, _) = target(&op.speed_points, 0.0);
    let throttle = |t: f64| {
        let (_, rate) = target(&op.speed_points, t);
        (stepped(op.load, &op.load_steps, t) + op.ramp_load_per_krpm_s * rate / 1000.0)
            .clamp(0.0, 1.0)
    };
    let mut p_man = eng.manifold_bar(throttle(0.0));
    let mut s = State {
        q: [0.0, 0.0],
        v: [rpm0 * rpm2rad; 2],
        work: 0.0,
    };
    let j_tot = eng.total_inertia_kgm2();
    // PI gains for the current target speed: crossover limited to 1/6 of the cycle rate.
    let gains = |rpm: f64| {
        let om_c = TAU * op.governor.bandwidth_hz.min(rpm / 120.0 / 6.0);
        (j_tot * om_c, j_tot * om_c * om_c / 4.0)
    };
    let feed_forward = |t: f64, p_man: f64| {
        let (rpm, rate) = target(&op.speed_points, t);
        eng.mean_net_torque_nm(p_man, rpm * rpm2rad) - j_tot * rate * rpm2rad
    };
    // The integrator starts in equilibrium with the expected torque lost to the faults (as
    // if the engine had been running like this for a while).
    let mut integ = 0.0;
    {
        let q = eng.nominal_heat_j(p_man);
        for f in &cfg.faults {
            let frac = match f.kind {
                FaultKind::Continuous => 0.0,
                FaultKind::Random(p) => 1.0 - p,
                FaultKind::Weak(x) => x,
            };
            integ -= (eng.indicated_work_j(p_man, q) - eng.indicated_work_j(p_man, frac * q))
                / (4.0 * core::f64::consts::PI);
        }
    }
    let mut pi_u = integ;
    let mut t_load = feed_forward(0.0, p_man) + pi_u;
    let a_man = if cfg.engine.manifold_time_constant_s > 0.0 {
        1.0 - (-dt / cfg.engine.manifold_time_constant_s).exp()
    } else {
        1.0
    };
    let a_act = if op.governor.actuator_time_constant_s > 0.0 {
        1.0 - (-dt / op.governor.actuator_time_constant_s).exp()
    } else {
        1.0
    };

    // Cylinders.
    let cpd = Engine::cells_per_deg();
    let mut cyls: Vec<CylRun> = (0..n)
        .map(|i| {
            let c = (i + 1) as u8;
            CylRun {
                cyl: c,
                w: eng.weights()[i],
                off_deg: sens.tdc_offset_deg + eng.tdc_relative_deg(c),
                cycle: i64::MIN,
                pending: None,
            }
        })
        .collect();
    // Table coordinate of a throw angle, plus two cycles so that it stays positive (see
    // `Engine::deriv`).
    let shift: Vec<f64> = cyls
        .iter()
        .map(|c| (360.0 + 1440.0 - c.off_deg) * cpd)
        .collect();
    let mut forces = vec![CylForce::default(); n];
    let mut combustions: Vec<Combustion> = Vec::new();
    let sigma = cfg.ccv_sigma_pct / 100.0;

    let mut latch = |c: &mut CylRun,
                     force: &mut CylForce,
                     cycle: i64,
                     p_man: f64,
                     combustions: &mut Vec<Combustion>| {
        let u = rng_comb.uniform();
        let g = rng_comb.gaussian();
        let fault = match fault_of[usize::from(c.cyl - 1)] {
            None => 1.0,
            Some(FaultKind::Continuous) => 0.0,
            Some(FaultKind::Random(p)) if u < p => 0.0,
            Some(FaultKind::Random(_)) => 1.0,
            Some(FaultKind::Weak(x)) => x,
        };
        let frac = if fault > 0.0 {
            fault * (1.0 + sigma * g).max(0.0)
        } else {
            0.0
        };
        let heat = frac * eng.nominal_heat_j(p_man);
        *force = CylForce {
            p_in: p_man * 1e5,
            heat,
            fric0: eng.fric0(eng.peak_pressure_bar(p_man, heat)),
        };
        c.cycle = cycle;
        let tdc = (c.off_deg + 720.0 * cycle as f64).to_radians();
        combustions.push(Combustion {
            cylinder: c.cyl,
            tdc_time_ns: 0,
            misfire: frac == 0.0,
            heat_fraction: frac,
            fault_fraction: fault,
            manifold_bar: p_man,
        });
        c.pending = Some((combustions.len() - 1, tdc));
    };
    let cycle_of = |c: &CylRun, q: &[f64; 2]| -> i64 {
        let th = ((1.0 - c.w) * q[0] + c.w * q[1]).to_degrees();
        // Truncation of a positive value (two cycles added) instead of `floor`.
        ((th - c.off_deg + 360.0 + 1440.0) / 720.0) as i64 - 2
    };
    for (c, f) in cyls.iter_mut().zip(forces.iter_mut()) {
        let cy = cycle_of(c, &s.q);
        latch(c, f, cy, p_man, &mut combustions);
        if c.pending.is_some_and(|p| p.1 <= 0.0) {
            c.pending = None;
        }
    }

    // Sensor and cycle bookkeeping.
    let mut tooth_k: usize = 1; // tooth 0 sits at angle 0 = the start
    let mut tooth_rev: f64 = 0.0;
    if teeth[0] > 0.0 {
        tooth_k = 0;
    }
    let cam = sens.cam_angle_deg.to_radians();
    let mut cam_next = cam;
    let sub_angle = 2.0 * TAU / n as f64;
    let mut fly_next = sub_angle;
    let mut marks: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
    marks.push_back(0.0);
    let mut last_mark = 0.0;
    let mut sub = 0usize;
    let mut fly_done: u32 = 0;
    let mut fly_prev_t = 0.0;
    let mut fly_prev_work = 0.0;
    let total_cycles = cfg.warmup_cycles + cfg.cycles;
    let mut keep_from = f64::INFINITY;
    let mut events: Vec<ToothEvent> =
        Vec::with_capacity((cfg.cycles as usize + 2) * (2 * usize::from(wheel.teeth()) + 1));
    let mut cycles_out = Vec::with_capacity(cfg.cycles as usize);
    let mut trace = Vec::new();
    let res = sens.resolution_ns.max(1);
    let stamp = |t: f64, rng: &mut Rng| -> u64 {
        let mut ns = t * 1e9;
        if sens.jitter_ns > 0.0 {
            ns += sens.jitter_ns * rng.gaussian();
        }
        let ns = ns.max(0.0) as u64;
        ns - ns % res
    };

    let mut t = 0.0;
    let mut steps: u64 = 0;
    let mut dist = stepped(0.0, &op.torque_steps, 0.0);
    loop {
        let new = eng.rk4(&s, dt, &forces, &shift, t_load + dist);
        let t1 = t + dt;
        steps += 1;

        // Crank teeth.
        let (q0, v0, q1, v1) = (s.q[sensing], s.v[sensing], new.q[sensing], new.v[sensing]);
        loop {
            let a = tooth_rev * TAU + teeth[tooth_k];
            if a > q1 {
                break;
            }
            let te = hermite_cross(t, dt, q0, v0, q1, v1, a);
            if te >= keep_from {
                events.push(ToothEvent::crank(stamp(te, &mut rng_jit)));
            }
            tooth_k += 1;
            if tooth_k == teeth.len() {
                tooth_k = 0;
                tooth_rev += 1.0;
            }
        }
        // Cam (driven from the nose).
        if new.q[0] >= cam_next {
            let te = hermite_cross(t, dt, s.q[0], s.v[0], new.q[0], new.v[0], cam_next);
            if te >= keep_from {
                events.push(ToothEvent {
                    time_ns: stamp(te, &mut rng_jit),
                    channel: Channel::Cam,
                });
            }
            cam_next += 2.0 * TAU;
        }
        // Firing TDCs and new cylinder cycles (latched at gas-exchange TDC).
        for (c, f) in cyls.iter_mut().zip(forces.iter_mut()) {
            let (wn, w) = (1.0 - c.w, c.w);
            let thq1 = wn * new.q[0] + w * new.q[1];
            if let Some((idx, tdc)) = c.pending
                && thq1 >= tdc
            {
                let te = hermite_cross(
                    t,
                    dt,
                    wn * s.q[0] + w * s.q[1],
                    wn * s.v[0] + w * s.v[1],
                    thq1,
                    wn * new.v[0] + w * new.v[1],
                    tdc,
                );
                combustions[idx].tdc_time_ns = (te * 1e9).round() as u64;
                c.pending = None;
            }
            let cy = cycle_of(c, &new.q);
            if cy > c.cycle {
                latch(c, f, cy, p_man, &mut combustions);
            }
        }
        // Flywheel: every 720/N degrees the governor updates from the speed averaged over
        // the last 720° (a sliding cycle mean); every N of them close a cycle's statistics.
        let mut finished = false;
        if new.q[1] >= fly_next {
            let te = hermite_cross(t, dt, s.q[1], s.v[1], new.q[1], new.v[1], fly_next);
            if marks.len() > n {
                marks.pop_front();
            }
            let span = te - marks.front().copied().unwrap_or(0.0);
            let om = marks.len() as f64 * sub_angle / span;
            marks.push_back(te);
            let (rpm_t, _) = target(&op.speed_points, te - 0.5 * span);
            let e = om - rpm_t * rpm2rad;
            let (kp, ki) = gains(rpm_t);
            integ += ki * e * (te - last_mark);
            last_mark = te;
            pi_u = integ + kp * e;
            sub += 1;
            fly_next += sub_angle;
            if sub == n {
                sub = 0;
                let period = te - fly_prev_t;
                let frac = (te - t) / dt;
                let work = s.work + frac * (new.work - s.work);
                fly_done += 1;
                if fly_done > cfg.warmup_cycles {
                    cycles_out.push(CycleStat {
                        end_time_s: te,
                        mean_rpm: 2.0 * TAU / period / rpm2rad,
                        target_rpm: target(&op.speed_points, te - 0.5 * period).0,
                        load_torque_nm: t_load,
                        manifold_bar: p_man,
                        indicated_work_j: work - fly_prev_work,
                    });
                }
                if fly_done == cfg.warmup_cycles {
                    keep_from = te;
                }
                fly_prev_t = te;
                fly_prev_work = work;
                finished = fly_done >= total_cycles;
            }
        }

        s = new;
        t = t1;
        if cfg.trace_every > 0 && t >= keep_from && steps % u64::from(cfg.trace_every) == 0 {
            trace.push(TracePoint {
                t_s: t,
                nose_rpm: s.v[0] / rpm2rad,
                flywheel_rpm: s.v[1] / rpm2rad,
                nose_cycle_deg: s.q[0].to_degrees().rem_euclid(720.0),
                twist_deg: (s.q[0] - s.q[1]).to_degrees(),
                load_nm: t_load + dist,
                manifold_bar: p_man,
            });
        }
        if finished {
            break;
        }
        if !(s.v[0].is_finite() && s.v[1].is_finite()) || s.v[1] <= 0.0 {
            return Err(ConfigError::Invalid(format!(
                "the crank stalled or diverged at t = {t:.3} s (speed {:.1} rpm)",
                s.v[1] / rpm2rad
            )));
        }
        // Inputs for the next step.
        p_man += (eng.manifold_bar(throttle(t)) - p_man) * a_man;
        t_load += (feed_forward(t, p_man) + pi_u - t_load) * a_act;
        dist = stepped(0.0, &op.torque_steps, t);
    }

    events.sort_by_key(|e| e.time_ns);
    let start_ns = (keep_from * 1e9).ceil() as u64;
    let mut combustions: Vec<Combustion> = combustions
        .into_iter()
        .filter(|c| c.tdc_time_ns >= start_ns && c.tdc_time_ns > 0)
        .collect();
    combustions.sort_by_key(|c| c.tdc_time_ns);
    Ok(Run {
        events,
        combustions,
        cycles: cycles_out,
        trace,
        config: cfg.clone(),
        dt_s: dt,
        steps,
        first_mode_hz: eng.first_mode_hz(),
        start_time_ns: start_ns,
    })
}
