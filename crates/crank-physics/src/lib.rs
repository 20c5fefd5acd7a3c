//! A physics-based crank simulator of a four-stroke spark-ignition engine, written to test
//! the misfire monitor (`misfire`) on an engine it was not tuned to. It is independent of the
//! `engine-sim` crate.
//!
//! # Model
//!
//! **Kinematics** ([`geometry`], Heywood, *Internal Combustion Engine Fundamentals*, 1988,
//! ch. 2 §2.2): crank radius `a = S/2`, rod `l`, angle `θ` from TDC;
//! `s(θ) = a + l − a cos θ − sqrt(l² − a² sin² θ)` is the piston travel, `V = V_c + A_p s`,
//! `V_c = V_d/(r_c − 1)`. The gas torque of a cylinder is `T_g = (p − p_cc) A_p ds/dθ`
//! (virtual work). The reciprocating mass `m` gives the angle-dependent inertia
//! `J_r(θ) = m (ds/dθ)²`; its kinetic energy `½ J_r θ̇²` in Lagrange's equations gives
//! `J_r θ̈ + ½ J_r'(θ) θ̇²` — the classical reciprocating inertia torque, consistent with the
//! piston acceleration `m s̈ ds/dθ`.
//!
//! **Cylinder pressure** (Heywood ch. 9 §9.2.4 Wiebe function; single-zone first law, ch. 10
//! §10.3 "heat-release analysis"): intake stroke at the manifold pressure `p_in`
//! (`p_in = p_min + (p_max − p_min)·load`, default 0.3–1.0 bar, first-order manifold lag
//! 50 ms), valves ideal at the dead centres except the exhaust valve, which opens at
//! EVO = 140° ATDC and blends the pressure to the exhaust pressure (1.05 bar) by BDC.
//! Compression and expansion follow
//! `dp/dφ = −κ (p/V) dV/dφ + (κ − 1)/V · dQ/dφ` (κ = 1.3) with the Wiebe burn law
//! `x_b = 1 − exp(−a ((φ − φ₀)/Δφ)^(m+1))`, φ₀ = −8°, Δφ = 55°, a = 5, m = 2. The equation
//! is linear in `(p, Q)`, so `p(φ) = p_in·P_A(φ) + Q·P_B(φ) + p_exh·P_C(φ)` with
//! `P_A = (V_bdc/V)^κ` (motored) and `P_B = (κ − 1) V^−κ ∫ V^(κ−1) dx_b`; the three shapes
//! and the torques are tabulated every 0.1° once. The heat `Q` per combustion is
//! proportional to the trapped charge (`Q = q·p_in`) and `q` is chosen so that the net
//! IMEP `∮ p dV / V_d` at full load is 11 bar. Each combustion is scaled by a Gaussian
//! `1 + σ·N(0, 1)` (σ default 2 %); a misfire releases no heat (the motored curve remains),
//! a weak cylinder a fraction.
//!
//! **Crank** ([`engine`]): two lumps, the nose (pulley, damper hub, timing gear; the tone
//! wheel by default) and the flywheel, joined by a torsional spring `k` and a viscous damper
//! `c`. Throw `i` (cylinder `i` counted from the nose) sits at the lever-rule position
//! `w_i = (i − 1)/(N − 1)` between the lumps: its angle is `θ_i = (1 − w_i) θ_n + w_i θ_f`,
//! its gas torque, friction and inertia (throw `J_t` plus `J_r(θ_i)`) are distributed by the
//! same weights (a consistent lumping: the mass matrix `M(θ)` has an off-diagonal term). The
//! Lagrangian gives `M(θ) q̈ = Σ_i [1 − w_i, w_i]ᵀ (T_g,i − ½ J_r'(θ_i) θ̇_i² − T_f,i)
//! − K q − C q̇ − [0, T_load]ᵀ`, solved as a 2×2 system each evaluation. `k` is set from the
//! requested first mode (default 300 Hz, [`Torsion::STIFF`] 900 Hz): with the angle-mean mass
//! matrix, `ω₁² = k (m₁₁ + m₂₂ + 2m₁₂)/(m₁₁m₂₂ − m₁₂²)` (two-degree-of-freedom torsional
//! system, e.g. Thomson & Dahleh, *Theory of Vibration with Applications*, ch. 6; Den Hartog,
//! *Mechanical Vibrations*, torsional two-mass system); `c = 2ζω₁μ` with the modal inertia
//! `μ` and ζ = 0.05. [`Torsion::Rigid`] is one inertia. Defaults: nose 0.008 kg·m², flywheel
//! 0.12 kg·m², throw 0.0025 kg·m², reciprocating mass 0.55 kg, bore × stroke 86 × 86 mm, rod
//! 143.5 mm, r_c 10.5.
//!
//! **Friction** (Chen & Flynn, SAE 650733; Heywood ch. 13): per cylinder
//! `FMEP = A + B p_max + C S̄_p + D S̄_p²` (0.5 bar, 0.005, 0.08 bar/(m/s), 0.0009
//! bar/(m/s)²), `S̄_p` from the throw's instantaneous speed, torque `FMEP·V_d/4π` against the
//! rotation.
//!
//! **Load** ([`Governor`]): a dynamometer-like speed governor on the flywheel. Load torque =
//! feed-forward (the model's mean net torque at the current manifold pressure and target
//! speed, minus `J·dω*/dt`) + PI on the flywheel's sliding 720° mean speed, updated every
//! firing interval (crossover 1 Hz, at most 1/6 of the cycle rate), through a 20 ms actuator
//! lag; the integrator starts at the torque the faults are expected to lose. The speed
//! therefore fluctuates within a cycle and wanders from cycle to cycle (cycle-to-cycle variation, misfires,
//! [`Operation::torque_steps`] that the feed-forward does not know). Target speeds are
//! piecewise linear ([`Operation::speed_points`], ramps up to ±1000 rpm/s); the throttle
//! follows the ramp (+0.2 load per +1000 rpm/s) and [`Operation::load_steps`].
//!
//! **Integration** ([`simulate`]): classical RK4 with a fixed step
//! `dt = min(pitch/20, 1°) / (6 · 1.1 · rpm_max)` and `dt ≤ 1/(40 f₁)` (see
//! [`step_size_s`]); state: the two angles, two speeds and the gas work.
//!
//! **Sensor**: a `misfire::Wheel` on the nose or the flywheel; an edge is the time the lump's
//! angle crosses a tooth angle (cubic Hermite interpolation of the step, Newton), with a
//! per-tooth Gaussian position error fixed by the seed, Gaussian jitter and timer
//! quantisation (default 500 ns). One cam edge per cycle at cycle angle 663° (57° before
//! cycle angle 0). Angles follow docs/tooth-event-csv.md: crank angle 0 is the reference
//! tooth, cycle angle 0 the first reference tooth after the cam edge, cylinder 1's firing
//! TDC is at cycle angle `tdc_offset_deg` (default 90) and the others follow in firing order
//! every 720/N degrees. For N = 8 the engine is an inline (straight) eight with equal 90°
//! intervals, firing order 1-6-2-5-8-3-7-4 (the firing intervals equal a flat-plane V8's).
//!
//! # Not modelled
//!
//! Valve timing overlap and wave dynamics, heat transfer as such (κ is effective),
//! residual gas, knock, the crank's higher torsional modes and bending, bearing clearances,
//! driveline and tyre dynamics (the governor stands for them), sensor magnetics.
//!
//! # Example
//!
//! ```
//! use crank_physics::{FaultKind, SimConfig, simulate};
//! let cfg = SimConfig::new(2000.0, 20).with_fault(3, FaultKind::Continuous);
//! let run = simulate(&cfg).unwrap();
//! assert!(run.combustions.iter().filter(|c| c.cylinder == 3).all(|c| c.misfire));
//! ```

pub mod config;
pub mod engine;
pub mod geometry;
mod output;
pub mod rng;
pub mod sim;

pub use config::{
    ConfigError, CrankConfig, EngineConfig, Fault, FaultKind, Friction, Governor, Location,
    Operation, SensorConfig, SimConfig, Torsion, Wiebe, default_firing_order,
};
pub use engine::Engine;
pub use geometry::SliderCrank;
pub use sim::{Combustion, CycleStat, Run, TracePoint, simulate, step_size_s};

#[cfg(test)]
mod tests;
