//! The vehicle's physical state over time: warm-up from ambient, an idle then a repeating
//! urban/extra-urban drive cycle, and every live value consistent with the others
//! (rpm from speed and gear; MAP from load; MAF from MAP, IAT and rpm by the speed-density
//! equation; trims, O2 switching, timing, temperatures, fuel, voltage, distances).

use crate::rng::SimRng;
use crate::scenario::Scenario;

/// Engine displacement in litres (a 2.0 L four-cylinder).
pub const DISPLACEMENT_L: f64 = 2.0;
/// Number of cylinders.
pub const CYLINDERS: usize = 4;
/// Fuel tank capacity in litres.
pub const TANK_L: f64 = 55.0;
/// Duration of the warm-up idle before the first drive-cycle loop, s.
pub const IDLE_S: f64 = 45.0;

/// Speed profile of one drive-cycle loop: (time in loop s, km/h), linearly interpolated.
const LOOP: [(f64, f64); 9] = [
    (0.0, 0.0),
    (12.0, 50.0),
    (60.0, 50.0),
    (75.0, 0.0),
    (95.0, 0.0),
    (120.0, 90.0),
    (180.0, 90.0),
    (210.0, 0.0),
    (240.0, 0.0),
];
const LOOP_S: f64 = 240.0;
/// Length of one loop of the drive profile, s: the warm-up idle plus the first loop, and each
/// later loop, is one driving cycle of the car model ([`drive_cycles_completed`]).
pub const DRIVE_LOOP_S: f64 = LOOP_S;

/// Driving cycles completed by engine run time `t` s: the car's drive profile ends each loop
/// standing still for 30 s, where the model's driver keys off and on again (a warm restart the
/// physics does not model; the engine ECU ends its driving cycle there, SAE J1979 §3 /
/// CARB 13 CCR 1968.2(c) "driving cycle": engine start to engine shut-off). The first cycle is
/// the warm-up idle plus the first loop.
pub fn drive_cycles_completed(t: f64) -> u64 {
    if t.is_finite() && t >= IDLE_S + LOOP_S {
        ((t - IDLE_S) / LOOP_S).floor() as u64
    } else {
        0
    }
}

/// Every live value the ECU reports, at one instant (SI-ish units, J1979 value ranges).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Seconds since engine start (PID 1F).
    pub run_time_s: f64,
    /// Engine speed, rpm (PID 0C).
    pub rpm: f64,
    /// Vehicle speed, km/h (PID 0D).
    pub speed_kmh: f64,
    /// Calculated load value, % (PID 04, J1979 definition: airflow / peak WOT airflow).
    pub load_pct: f64,
    /// Absolute load value, % (PID 43: air mass per intake stroke / (1.184 g/L x cylinder volume)).
    pub abs_load_pct: f64,
    /// Intake manifold absolute pressure, kPa (PID 0B).
    pub map_kpa: f64,
    /// Mass air flow, g/s (PID 10).
    pub maf_gs: f64,
    /// Throttle position, % (PID 11).
    pub throttle_pct: f64,
    /// Engine coolant temperature, °C (PID 05).
    pub coolant_c: f64,
    /// Intake air temperature, °C (PID 0F).
    pub iat_c: f64,
    /// Ambient air temperature, °C (PID 46).
    pub ambient_c: f64,
    /// Engine oil temperature, °C (PID 5C).
    pub oil_c: f64,
    /// Catalyst temperature bank 1 sensor 1, °C (PID 3C).
    pub cat_c: f64,
    /// Short-term fuel trim bank 1, % (PID 06).
    pub stft_pct: f64,
    /// Long-term fuel trim bank 1, % (PID 07).
    pub ltft_pct: f64,
    /// Upstream O2 sensor (B1S1) voltage, V (PID 14).
    pub o2_b1s1_v: f64,
    /// Downstream O2 sensor (B1S2) voltage, V (PID 15).
    pub o2_b1s2_v: f64,
    /// Ignition timing advance for cylinder 1, ° before TDC (PID 0E).
    pub timing_deg: f64,
    /// Fuel tank level, % (PID 2F).
    pub fuel_pct: f64,
    /// Control module voltage, V (PID 42).
    pub module_v: f64,
    /// Barometric pressure, kPa (PID 33).
    pub baro_kpa: f64,
    /// Commanded equivalence ratio (lambda) (PID 44).
    pub lambda_cmd: f64,
    /// Closed-loop fuel control active (PID 03 fuel system status).
    pub closed_loop: bool,
    /// Total distance driven since engine start, km.
    pub trip_km: f64,
}

/// The physical model. Deterministic for a given seed and sequence of [`Vehicle::step`] calls.
#[derive(Clone, Debug)]
pub struct Vehicle {
    rng: SimRng,
    scenario: Scenario,
    t: f64,
    s: Snapshot,
    prev_speed: f64,
    fuel_l: f64,
}

fn profile_speed(t: f64) -> f64 {
    if t < IDLE_S {
        return 0.0;
    }
    let u = (t - IDLE_S) % LOOP_S;
    for w in LOOP.windows(2) {
        let ((t0, v0), (t1, v1)) = (w[0], w[1]);
        if u >= t0 && u <= t1 {
            return v0 + (v1 - v0) * (u - t0) / (t1 - t0);
        }
    }
    0.0
}

/// rpm per km/h in gears 1-5 of a typical 5-speed manual with 205/55R16 tyres.
const RPM_PER_KMH: [f64; 5] = [115.0, 62.0, 42.0, 32.0, 26.0];

fn gear_for(speed: f64) -> usize {
    match speed {
        s if s < 15.0 => 0,
        s if s < 30.0 => 1,
        s if s < 48.0 => 2,
        s if s < 70.0 => 3,
        _ => 4,
    }
}

impl Vehicle {
    /// A vehicle just started (engine cranked at t = 0) at a seed-dependent ambient
    /// temperature (-5 to 28 °C) and fuel level (25-85 %).
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        let mut rng = SimRng::new(seed);
        let ambient = rng.range(-5.0, 28.0).round();
        let fuel_pct = rng.range(25.0, 85.0);
        let s = Snapshot {
            run_time_s: 0.0,
            rpm: 1200.0,
            speed_kmh: 0.0,
            load_pct: 25.0,
            abs_load_pct: 25.0,
            map_kpa: 40.0,
            maf_gs: 5.0,
            throttle_pct: 14.0,
            coolant_c: ambient,
            iat_c: ambient,
            ambient_c: ambient,
            oil_c: ambient,
            cat_c: ambient,
            stft_pct: 0.0,
            ltft_pct: rng.range(-2.0, 2.0),
            o2_b1s1_v: 0.45,
            o2_b1s2_v: 0.45,
            timing_deg: 10.0,
            fuel_pct,
            module_v: 14.2,
            baro_kpa: 101.0,
            lambda_cmd: 1.0,
            closed_loop: false,
            trip_km: 0.0,
        };
        Vehicle {
            rng,
            scenario,
            t: 0.0,
            s,
            prev_speed: 0.0,
            fuel_l: TANK_L * fuel_pct / 100.0,
        }
    }

    /// The current live values.
    pub fn snapshot(&self) -> Snapshot {
        self.s
    }

    /// Seconds since engine start.
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// The scenario this car runs.
    pub fn scenario(&self) -> Scenario {
        self.scenario
    }

    /// Advance the model by `dt` seconds (explicit Euler; callers use steps of at most 0.1 s).
    pub fn step(&mut self, dt: f64) {
        let t = self.t + dt;
        let s = &mut self.s;
        let speed = profile_speed(t);
        let accel = (speed - self.prev_speed) / dt.max(1e-6); // km/h per s
        self.prev_speed = speed;

        // Temperatures: coolant warms toward the thermostat (90 °C) faster under load.
        let load_frac = (s.load_pct / 100.0).clamp(0.0, 1.0);
        let heat = (0.6 + 1.5 * load_frac) * dt / 160.0;
        s.coolant_c += (95.0 - s.coolant_c) * heat.min(1.0);
        if s.coolant_c > 90.0 {
            s.coolant_c = 90.0 + (s.coolant_c - 90.0) * 0.2; // thermostat open, fan
        }
        s.oil_c += (s.coolant_c + 5.0 - s.oil_c) * (dt / 300.0).min(1.0);
        let soak = 12.0 * (1.0 - (speed / 80.0).min(1.0));
        s.iat_c += (s.ambient_c + 4.0 + soak - s.iat_c) * (dt / 40.0).min(1.0);

        // rpm from gear; idle speed raised while cold.
        let cold = ((70.0 - s.coolant_c) / 60.0).clamp(0.0, 1.0);
        let idle = 760.0 + 380.0 * cold + self.rng.range(-8.0, 8.0);
        let rpm = if speed < 6.0 {
            idle
        } else {
            (speed * RPM_PER_KMH[gear_for(speed)]).max(idle)
        };

        // Load: road load + acceleration; closed throttle on overrun.
        let load = if accel < -0.5 {
            0.14
        } else {
            (0.19 + 0.0035 * speed + 0.09 * accel.max(0.0)).clamp(0.15, 0.95)
        };
        let map = s.baro_kpa * (0.22 + 0.78 * load) + self.rng.range(-0.4, 0.4);
        let ve = 0.85;
        let rho = map * 1000.0 / (287.05 * (s.iat_c + 273.15)); // kg/m3
        let maf = rho * DISPLACEMENT_L / 1000.0 * rpm / 120.0 * ve * 1000.0; // g/s
        let peak = 1.184 * DISPLACEMENT_L * rpm / 120.0 * 0.9; // g/s at WOT, STP
        s.rpm = rpm;
        s.speed_kmh = speed;
        s.map_kpa = map;
        s.maf_gs = maf;
        s.load_pct = (100.0 * maf / peak).clamp(0.0, 100.0);
        s.abs_load_pct = 100.0 * (maf / (rpm / 120.0)) / (1.184 * DISPLACEMENT_L);
        s.throttle_pct = (8.0 + 85.0 * (load - 0.14)).clamp(6.0, 100.0);

        // Fuel control: open loop until the O2 sensor heater and coolant are ready.
        s.closed_loop = t > 25.0 && s.coolant_c > 35.0;
        s.lambda_cmd = if s.closed_loop { 1.0 } else { 0.92 };
        let switch_hz = match self.scenario {
            Scenario::O2 => 0.22,
            _ => 1.1,
        };
        if s.closed_loop {
            let lean_err = match self.scenario {
                // An intake leak matters most at low airflow.
                Scenario::Lean => (t / 8.0).min(34.0) * (1.4 - load).clamp(0.6, 1.3),
                _ => 0.0,
            };
            let target = lean_err.clamp(-25.0, 25.0);
            s.ltft_pct += (target - s.ltft_pct) * (dt / 20.0).min(1.0);
            let phase = (2.0 * core::f64::consts::PI * switch_hz * t).sin();
            s.stft_pct = (lean_err - s.ltft_pct).clamp(-25.0, 25.0) + 4.0 * phase.signum() * 0.8;
            let amp = if self.scenario == Scenario::O2 {
                0.25
            } else {
                0.38
            };
            s.o2_b1s1_v = 0.45 + amp * (3.0 * phase).tanh();
            s.o2_b1s2_v = 0.66 + 0.04 * (0.05 * t).sin();
        } else {
            s.stft_pct = 0.0;
            s.o2_b1s1_v = if t < 15.0 { 0.45 } else { 0.8 };
            s.o2_b1s2_v = 0.45;
        }

        // Spark advance: more at speed, less under load.
        s.timing_deg = (6.0 + 18.0 * ((rpm - 700.0) / 2500.0).clamp(0.0, 1.2)
            - 12.0 * (load - 0.3).max(0.0))
        .clamp(2.0, 40.0);

        // Catalyst temperature follows exhaust heat.
        let cat_target = s.ambient_c + 300.0 + 420.0 * load + 1.5 * speed;
        s.cat_c += (cat_target - s.cat_c) * (dt / 45.0).min(1.0);

        // Fuel used (stoichiometric 14.7, 745 g/L) and distance.
        self.fuel_l = (self.fuel_l - maf / 14.7 / s.lambda_cmd / 745.0 * dt).max(0.0);
        s.fuel_pct = 100.0 * self.fuel_l / TANK_L;
        s.trip_km += speed * dt / 3600.0;
        s.module_v = 14.15 + 0.1 * (0.3 * t).sin() + self.rng.range(-0.03, 0.03);
        s.run_time_s = t;
        self.t = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(scenario: Scenario, secs: f64) -> Vec<Snapshot> {
        let mut v = Vehicle::new(scenario, 42);
        let mut out = Vec::new();
        let n = (secs / 0.1) as usize;
        for _ in 0..n {
            v.step(0.1);
            out.push(v.snapshot());
        }
        out
    }

    #[test]
    fn warms_up_idles_then_drives() {
        let h = run(Scenario::Healthy, 600.0);
        let first = h[0];
        let last = h[h.len() - 1];
        assert!(first.coolant_c < 40.0);
        assert!(
            (85.0..=92.0).contains(&last.coolant_c),
            "{}",
            last.coolant_c
        );
        // Idle phase: zero speed, raised idle while cold.
        assert_eq!(h[100].speed_kmh, 0.0);
        assert!(h[100].rpm > 800.0);
        // Somewhere in the cycle we cruise at 90 km/h.
        assert!(h.iter().any(|s| s.speed_kmh > 89.0));
        assert!(last.trip_km > 2.0);
        assert!(last.fuel_pct < first.fuel_pct);
    }

    #[test]
    fn values_are_mutually_consistent() {
        for s in run(Scenario::Healthy, 500.0) {
            assert!(s.rpm >= 700.0 && s.rpm < 4000.0);
            assert!(s.map_kpa > 20.0 && s.map_kpa <= s.baro_kpa);
            // Speed-density: MAF / (MAP * rpm) is the same constant up to IAT.
            let k = s.maf_gs / (s.map_kpa * s.rpm) * (s.iat_c + 273.15);
            assert!((k - 0.04935).abs() < 0.0005, "k={k}");
            assert!((0.0..=100.0).contains(&s.load_pct));
            assert!((0.0..=1.1).contains(&s.o2_b1s1_v));
            assert!(s.stft_pct.abs() <= 30.0 && s.ltft_pct.abs() <= 25.0);
        }
    }

    #[test]
    fn o2_switches_in_closed_loop_and_lean_raises_trims() {
        let h = run(Scenario::Healthy, 300.0);
        let closed: Vec<_> = h.iter().filter(|s| s.closed_loop).collect();
        assert!(closed.len() > 2000);
        let rich = closed.iter().filter(|s| s.o2_b1s1_v > 0.6).count();
        let lean = closed.iter().filter(|s| s.o2_b1s1_v < 0.3).count();
        assert!(rich > 200 && lean > 200);
        let l = run(Scenario::Lean, 300.0);
        assert!(l.last().unwrap().ltft_pct > 20.0);
    }

    #[test]
    fn deterministic_per_seed() {
        let a = run(Scenario::Healthy, 50.0);
        let b = run(Scenario::Healthy, 50.0);
        assert_eq!(a, b);
    }
}
