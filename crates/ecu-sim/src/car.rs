//! The whole simulated car: the physical model plus the engine ECU's diagnostic state
//! (misfire counting, fuel-trim and O2-sensor monitors, DTC memory, readiness, counters
//! since clear), advanced together in fixed steps so that it is deterministic per seed.

use crate::crank::CrankSim;
use crate::dtc::{self, Dtc, DtcStore};
use crate::misfire_counter::MisfireCounter;
use crate::readiness::{Monitor, Readiness};
use crate::scenario::Scenario;
use crate::vehicle::{CYLINDERS, Snapshot, Vehicle};
use crate::vin;

/// Integration step of the model, s.
pub const STEP_S: f64 = 0.1;
/// Combined trim (STFT + LTFT, %) above which the fuel system monitor flags a lean bank.
pub const LEAN_LIMIT_PCT: f64 = 25.0;
/// O2 sensor rich-to-lean switch time limit, ms (Mode 06 MID 01 TID 05 maximum).
pub const O2_SWITCH_LIMIT_MS: f64 = 200.0;

/// Identity of an ECU: what service 09 reports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EcuIdentity {
    /// Calibration IDs (service 09 InfoType 04), up to 16 ASCII characters each.
    pub cal_ids: Vec<String>,
    /// Calibration verification numbers (InfoType 06), one per calibration ID.
    pub cvns: Vec<u32>,
    /// ECU name (InfoType 0A): acronym and text, e.g. ("ECM", "EngineControl").
    pub name: (String, String),
}

/// The car: physics plus the engine ECU's diagnostic memory.
#[derive(Clone, Debug)]
pub struct Car {
    vehicle: Vehicle,
    misfire: MisfireCounter,
    crank: CrankSim,
    /// Engine ECU fault memory.
    pub dtcs: DtcStore,
    /// Engine ECU readiness monitors.
    pub readiness: Readiness,
    vin: [u8; 17],
    /// Engine ECU identity.
    pub engine_id: EcuIdentity,
    /// Transmission ECU identity.
    pub trans_id: EcuIdentity,
    since_clear_km: f64,
    since_clear_s: f64,
    mil_km: f64,
    mil_s: f64,
    warmups: u8,
    warmed: bool,
    start_coolant: f64,
    lean_s: f64,
    misfire_fails: u32,
    o2_switch_ms: f64,
    o2_tested: bool,
    cleared_once: bool,
}

impl Car {
    /// A car just started, running `scenario`; everything derives from `seed`.
    pub fn new(scenario: Scenario, seed: u64) -> Self {
        let vehicle = Vehicle::new(scenario, seed);
        let start_coolant = vehicle.snapshot().coolant_c;
        // The crank's first operating point (the cold idle after the first step) is built
        // now, so that the first requests of a real-time session are not delayed by it.
        let mut crank = CrankSim::new(scenario, seed);
        let mut first = vehicle.clone();
        first.step(STEP_S);
        let s1 = first.snapshot();
        crank.prepare(s1.run_time_s, s1.rpm, s1.load_pct);
        let cvn_e = 0x1A2B_0000 | (seed as u32 & 0xFFFF);
        Car {
            vehicle,
            misfire: MisfireCounter::default(),
            crank,
            dtcs: DtcStore::default(),
            readiness: Readiness::default(),
            vin: vin::generate(seed),
            engine_id: EcuIdentity {
                cal_ids: vec!["OBDK-ECM-20A1".into(), "OBDK-ECM-BOOT".into()],
                cvns: vec![cvn_e, 0x0BAD_F00D],
                name: ("ECM".into(), "EngineControl".into()),
            },
            trans_id: EcuIdentity {
                cal_ids: vec!["OBDK-TCM-07B2".into()],
                cvns: vec![0x7C3D_9E11],
                name: ("TCM".into(), "TransmissionCtl".into()),
            },
            since_clear_km: 0.0,
            since_clear_s: 0.0,
            mil_km: 0.0,
            mil_s: 0.0,
            warmups: 0,
            warmed: false,
            start_coolant,
            lean_s: 0.0,
            misfire_fails: 0,
            o2_switch_ms: 0.0,
            o2_tested: false,
            cleared_once: false,
        }
    }

    /// The VIN (17 ASCII characters, valid check digit).
    pub fn vin(&self) -> &[u8; 17] {
        &self.vin
    }

    /// Seconds since engine start.
    pub fn time_s(&self) -> f64 {
        self.vehicle.time_s()
    }

    /// Current live values.
    pub fn snapshot(&self) -> Snapshot {
        self.vehicle.snapshot()
    }

    /// Misfire counters (Mode 06 MIDs A1-A5).
    pub fn misfire(&self) -> &MisfireCounter {
        &self.misfire
    }

    /// The simulated crank and its misfire monitor (Markov counters, per-cylinder counts).
    pub fn crank(&self) -> &CrankSim {
        &self.crank
    }

    /// The simulated crank, to drain its tooth events.
    pub fn crank_mut(&mut self) -> &mut CrankSim {
        &mut self.crank
    }

    /// Distance since codes cleared, km (PID 31).
    pub fn since_clear_km(&self) -> f64 {
        self.since_clear_km
    }
    /// Minutes since codes cleared (PID 4E).
    pub fn since_clear_min(&self) -> f64 {
        self.since_clear_s / 60.0
    }
    /// Distance travelled with the MIL on, km (PID 21).
    pub fn mil_km(&self) -> f64 {
        self.mil_km
    }
    /// Minutes run with the MIL on (PID 4D).
    pub fn mil_min(&self) -> f64 {
        self.mil_s / 60.0
    }
    /// Warm-ups since codes cleared (PID 30).
    pub fn warmups(&self) -> u8 {
        self.warmups
    }
    /// Last measured O2 B1S1 rich-to-lean switch time, ms (0 until the monitor has run).
    pub fn o2_switch_ms(&self) -> f64 {
        self.o2_switch_ms
    }
    /// True once the O2 sensor response test has run since the last clear.
    pub fn o2_tested(&self) -> bool {
        self.o2_tested
    }

    /// Advance the car to `t_s` seconds since engine start (no-op if already there).
    pub fn advance_to(&mut self, t_s: f64) {
        while self.vehicle.time_s() + STEP_S <= t_s + 1e-9 {
            self.step();
        }
    }

    fn step(&mut self) {
        let dt = STEP_S;
        self.vehicle.step(dt);
        let s = self.vehicle.snapshot();
        let t = s.run_time_s;
        self.since_clear_s += dt;
        self.since_clear_km += s.speed_kmh * dt / 3600.0;
        if self.dtcs.mil {
            self.mil_s += dt;
            self.mil_km += s.speed_kmh * dt / 3600.0;
        }
        if !self.warmed && s.coolant_c >= 70.0 && s.coolant_c - self.start_coolant >= 22.0 {
            self.warmed = true;
            self.warmups = self.warmups.saturating_add(1);
        }
        self.readiness.run_s += dt;
        if s.coolant_c > 60.0 {
            self.readiness.warm_s += dt;
        }

        // Misfire monitor: the crank model's cycles through the monitor, 1000-revolution
        // windows of its verdicts.
        let verdicts = self.crank.advance(t, dt, s.rpm, s.load_pct);
        let windows: Vec<_> = verdicts
            .into_iter()
            .filter_map(|v| self.misfire.record(v))
            .collect();
        for w in windows {
            if w.failed {
                self.misfire_fails += 1;
                // The window's failure names a cylinder when one cylinder has more than half
                // of this driving cycle's misfires (more of them than one window holds, so
                // less noisy); otherwise random/multiple (P0300).
                let counts = self.misfire.this_cycle;
                let total: u32 = counts.iter().sum();
                let (cyl, worst) = counts
                    .iter()
                    .enumerate()
                    .max_by_key(|(_, c)| **c)
                    .map(|(i, c)| (i, *c))
                    .unwrap_or((0, 0));
                let code = if 2 * worst > total {
                    dtc::misfire_dtc(cyl + 1)
                } else {
                    dtc::P0300
                };
                if self.misfire_fails >= 2 {
                    self.dtcs.confirm(code, &s);
                } else {
                    self.dtcs.set_pending(code, &s);
                }
            } else {
                for c in 1..=CYLINDERS {
                    self.dtcs.passed(dtc::misfire_dtc(c));
                }
            }
        }

        // Fuel system monitor: lean bank 1.
        if s.closed_loop && s.stft_pct + s.ltft_pct > LEAN_LIMIT_PCT {
            self.lean_s += dt;
            if self.lean_s >= 10.0 {
                self.dtcs.set_pending(dtc::P0171, &s);
            }
            if self.lean_s >= 40.0 {
                self.dtcs.confirm(dtc::P0171, &s);
            }
        }

        // O2 sensor response monitor, run once per clear when the O2 monitor completes.
        if !self.o2_tested && self.readiness.warm_s >= 120.0 && s.closed_loop {
            self.o2_tested = true;
            self.o2_switch_ms = if self.vehicle.scenario() == Scenario::O2 {
                380.0
            } else {
                72.0
            };
            if self.o2_switch_ms > O2_SWITCH_LIMIT_MS {
                self.readiness.blocked.push(Monitor::O2Sensor);
                self.dtcs.set_pending(dtc::P0133, &s);
            } else {
                self.dtcs.passed(dtc::P0133);
            }
        }
        if self.o2_tested
            && self.o2_switch_ms > O2_SWITCH_LIMIT_MS
            && self.readiness.warm_s >= 200.0
        {
            self.dtcs.confirm(dtc::P0133, &s);
        }
    }

    /// Service 04: clear DTCs, freeze frame, Mode 06 results and readiness; reset the
    /// since-clear counters (J1979 §6.5 lists what is erased).
    pub fn clear_diagnostics(&mut self) {
        self.dtcs.clear();
        self.readiness.clear();
        self.readiness.blocked.clear();
        self.misfire.clear();
        self.since_clear_km = 0.0;
        self.since_clear_s = 0.0;
        self.mil_km = 0.0;
        self.mil_s = 0.0;
        self.warmups = 0;
        self.lean_s = 0.0;
        self.misfire_fails = 0;
        self.o2_tested = false;
        self.o2_switch_ms = 0.0;
        self.cleared_once = true;
    }

    /// True once service 04 has been executed.
    pub fn cleared_once(&self) -> bool {
        self.cleared_once
    }

    /// All stored codes of the engine ECU.
    pub fn confirmed(&self) -> &[Dtc] {
        &self.dtcs.confirmed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misfire3_goes_pending_then_confirmed_with_mil() {
        let mut car = Car::new(Scenario::Misfire3, 3);
        car.advance_to(60.0);
        assert!(car.dtcs.pending.is_empty());
        let mut pending_at = None;
        let mut t = 60.0;
        while t < 900.0 && !car.dtcs.mil {
            t += 1.0;
            car.advance_to(t);
            if pending_at.is_none() && !car.dtcs.pending.is_empty() {
                pending_at = Some(t);
                assert!(car.dtcs.confirmed.is_empty());
            }
        }
        assert!(car.dtcs.mil, "MIL never came on");
        assert!(pending_at.is_some());
        assert_eq!(car.dtcs.confirmed, vec![dtc::misfire_dtc(3)]);
        assert_eq!(car.dtcs.freeze.unwrap().dtc, dtc::misfire_dtc(3));
        // Counts come from the monitor on the simulated crank: cylinder 3 dominates, and
        // the engine model really misfired cylinder 3 only.
        let m = car.misfire();
        assert!(m.this_cycle[2] > 2 * m.this_cycle[0], "{:?}", m.this_cycle);
        assert!(m.this_cycle[2] > 10 * (m.this_cycle[1] + m.this_cycle[3] + 1));
        let truth = car.crank().true_misfires();
        assert!(
            truth[2] > 0 && truth[0] + truth[1] + truth[3] == 0,
            "{truth:?}"
        );
    }

    #[test]
    fn healthy_car_stays_clean_and_monitors_complete() {
        let mut car = Car::new(Scenario::Healthy, 3);
        car.advance_to(900.0);
        assert!(car.dtcs.pending.is_empty() && !car.dtcs.mil);
        assert_eq!(car.readiness.bytes_cd().1, 0);
        assert_eq!(car.warmups(), 1);
        assert!(car.since_clear_km() > 5.0);
    }

    #[test]
    fn lean_and_o2_scenarios_set_their_codes() {
        let mut car = Car::new(Scenario::Lean, 3);
        car.advance_to(600.0);
        assert!(car.confirmed().contains(&dtc::P0171));
        let mut car = Car::new(Scenario::O2, 3);
        car.advance_to(600.0);
        assert!(car.confirmed().contains(&dtc::P0133));
        assert_ne!(car.readiness.bytes_cd().1 & (1 << 5), 0);
    }

    #[test]
    fn clear_erases_all_but_permanent() {
        let mut car = Car::new(Scenario::Misfire3, 3);
        car.advance_to(600.0);
        assert!(car.dtcs.mil);
        car.clear_diagnostics();
        assert!(car.dtcs.confirmed.is_empty() && car.dtcs.freeze.is_none());
        assert!(!car.dtcs.permanent.is_empty());
        assert_ne!(car.readiness.bytes_cd().1, 0);
        assert_eq!(car.misfire().this_cycle, [0; 4]);
    }
}
