//! The whole simulated car: the physical model plus the engine ECU's diagnostic state
//! (misfire monitor, fuel-trim and O2-sensor monitors, DTC memory, readiness, counters
//! since clear), advanced together in fixed steps so that it is deterministic per seed.
//!
//! Misfire: the crank model's per-combustion-event flags ([`crate::crank`],
//! [`crate::crank::CycleVerdict::events`]) drive one `misfire::RegulationMonitor` (CARB 13
//! CCR 1968.2(e)(3)): its 200 / 1000-revolution windows, the 90 % / 10 % rule,
//! pending / confirmed / MIL. Its codes are the engine ECU's misfire DTCs (services 07 / 03 /
//! 0A), its MIL is in PID 01 01, its `mode06` answers MIDs $A1 - $AD, service 04 calls
//! `clear_codes`, and the end of each driving cycle of the car model
//! ([`crate::vehicle::drive_cycles_completed`], or [`Car::end_driving_cycle`]) calls
//! `end_trip`. The other monitors' codes live in [`DtcStore`].

use crate::crank::CrankSim;
use crate::dtc::{self, Dtc, DtcStore, is_misfire_dtc, misfire_dtc};
use crate::misfire_counter::MisfireCounter;
use crate::readiness::{Monitor, Readiness};
use crate::scenario::Scenario;
use crate::vehicle::{self, CYLINDERS, Snapshot, Vehicle};
use crate::vin;
use misfire::{MisfireCode, RegulationConfig, RegulationMonitor};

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
    regulation: RegulationMonitor<CYLINDERS>,
    drive_cycles: u64,
    crank: CrankSim,
    /// Engine ECU fault memory of the monitors other than misfire (their codes, the freeze
    /// frame, permanent codes of every monitor); the misfire codes are the
    /// [`Car::regulation`] monitor's ([`Car::pending_dtcs`], [`Car::confirmed_dtcs`]).
    pub dtcs: DtcStore,
    /// Engine ECU readiness monitors.
    pub readiness: Readiness,
    vin: [u8; 17],
    /// Engine ECU identity.
    pub engine_id: EcuIdentity,
    /// Transmission ECU identity.
    pub trans_id: EcuIdentity,
    /// The ABS, airbag and body modules' memories (ISO 14229-1 DTCs).
    pub modules: crate::modules::Modules,
    since_clear_km: f64,
    since_clear_s: f64,
    mil_km: f64,
    mil_s: f64,
    warmups: u8,
    warmed: bool,
    start_coolant: f64,
    lean_s: f64,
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
            regulation: RegulationMonitor::new(RegulationConfig::new(CYLINDERS as u8)),
            drive_cycles: 0,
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
            modules: crate::modules::Modules::default(),
            since_clear_km: 0.0,
            since_clear_s: 0.0,
            mil_km: 0.0,
            mil_s: 0.0,
            warmups: 0,
            warmed: false,
            start_coolant,
            lean_s: 0.0,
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

    /// The misfire counts of the current driving cycle and the windows closed, copied from
    /// [`Car::regulation`] (for the virtual dongle's tap).
    pub fn misfire(&self) -> &MisfireCounter {
        &self.misfire
    }

    /// The engine ECU's misfire monitor: windows, codes, MIL, Mode 06.
    pub fn regulation(&self) -> &RegulationMonitor<CYLINDERS> {
        &self.regulation
    }

    /// Driving cycles ended since engine start.
    pub fn drive_cycles(&self) -> u64 {
        self.drive_cycles
    }

    /// Pending codes (service 07): the misfire monitor's pending codes, then the others'.
    pub fn pending_dtcs(&self) -> Vec<Dtc> {
        self.misfire_codes(|s| s.pending)
            .chain(self.dtcs.pending.iter().copied())
            .collect()
    }

    /// Confirmed (stored) codes (service 03): the misfire monitor's, then the others'.
    pub fn confirmed_dtcs(&self) -> Vec<Dtc> {
        self.misfire_codes(|s| s.confirmed)
            .chain(self.dtcs.confirmed.iter().copied())
            .collect()
    }

    /// Permanent codes (service 0A).
    pub fn permanent_dtcs(&self) -> &[Dtc] {
        &self.dtcs.permanent
    }

    /// The MIL is commanded on (PID 01 01 byte A bit 7): by the misfire monitor or another.
    pub fn mil_on(&self) -> bool {
        self.dtcs.mil || self.regulation.mil_on()
    }

    fn misfire_codes(
        &self,
        pick: impl Fn(&misfire::CodeStatus) -> bool + 'static,
    ) -> impl Iterator<Item = Dtc> + '_ {
        self.regulation
            .codes()
            .filter(move |(_, s)| pick(s))
            .map(|(c, _)| misfire_dtc(c))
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
        if self.mil_on() {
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

        // Misfire monitor: the crank model's cycles through the thesis monitor, their
        // per-event flags through the regulation windows and code life cycle.
        let verdicts = self.crank.advance(t, dt, s.rpm, s.load_pct);
        let mut passed = false;
        for v in verdicts {
            for (cylinder, misfire) in v.events() {
                let e = self.regulation.on_event(cylinder, misfire);
                if let Some(exceeded) = e.emission_window {
                    self.misfire.windows = self.misfire.windows.saturating_add(1);
                    passed |= !exceeded;
                }
            }
        }
        self.sync_misfire_memory(&s, passed);
        let cycles = vehicle::drive_cycles_completed(t);
        if cycles > self.drive_cycles {
            self.drive_cycles = cycles;
            self.end_driving_cycle();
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

    /// The end of a driving cycle (key off and on): the misfire monitor's `end_trip` ages its
    /// codes (pending erased or confirmed, the MIL off after three good trips) and updates
    /// its Mode 06 EWMA. Called by the car model at the end of each loop of its drive
    /// profile; a test may call it to key the car off and on at any time.
    pub fn end_driving_cycle(&mut self) {
        self.regulation.end_trip();
        let s = self.vehicle.snapshot();
        self.sync_misfire_memory(&s, false);
    }

    /// Brings the fault memory in line with the misfire monitor: the counts copy, a freeze
    /// frame for the first misfire code (misfire codes freeze at the pending stage,
    /// 40 CFR 86.1806-05(j)) and dropped with it, permanent codes for confirmed ones, erased
    /// when the monitor no longer commands the MIL for them, or, after a service 04, when a
    /// 1000-revolution window `passed` (J1979 service 0A).
    fn sync_misfire_memory(&mut self, now: &Snapshot, passed: bool) {
        for (c, n) in self
            .misfire
            .this_cycle
            .iter_mut()
            .zip(self.regulation.trip_counts())
        {
            *c = u32::from(*n);
        }
        let trip = *self.regulation.trip_counts();
        // The code a freeze frame names: the set cylinder code with most misfires this trip,
        // else P0300.
        let stored = self
            .regulation
            .codes()
            .filter(|(_, st)| st.pending || st.confirmed)
            .max_by_key(|(code, _)| match code {
                MisfireCode::Multiple => 0,
                MisfireCode::Cylinder(c) => {
                    1 + u32::from(
                        trip.get(usize::from(*c).wrapping_sub(1))
                            .copied()
                            .unwrap_or(0),
                    )
                }
            })
            .map(|(code, _)| misfire_dtc(code));
        if let Some(dtc) = stored
            && !self.dtcs.freeze.is_some_and(|f| is_misfire_dtc(f.dtc))
        {
            // Frame 0 holds a misfire code once one is stored (misfire takes it from any
            // other kind; a second misfire code does not replace the first).
            self.dtcs.freeze_for(dtc, now);
        }
        let any = stored.is_some();
        for (code, st) in self.regulation.codes() {
            let dtc = misfire_dtc(code);
            if st.confirmed && st.mil {
                if !self.dtcs.permanent.contains(&dtc) {
                    self.dtcs.permanent.push(dtc);
                }
            } else if st.confirmed || passed {
                self.dtcs.permanent.retain(|d| *d != dtc);
            }
        }
        if let Some(f) = self.dtcs.freeze
            && is_misfire_dtc(f.dtc)
            && !any
        {
            self.dtcs.drop_frame(f.dtc);
        }
    }

    /// Service 04: clear DTCs (the misfire monitor's `clear_codes` too), freeze frame and
    /// readiness; reset the since-clear counters (J1979 §6.5 lists what is erased). The
    /// misfire monitor's Mode 06 counts are not reset (`RegulationMonitor` has no call for
    /// it).
    pub fn clear_diagnostics(&mut self) {
        self.dtcs.clear();
        self.regulation.clear_codes();
        self.readiness.clear();
        self.readiness.blocked.clear();
        self.since_clear_km = 0.0;
        self.since_clear_s = 0.0;
        self.mil_km = 0.0;
        self.mil_s = 0.0;
        self.warmups = 0;
        self.lean_s = 0.0;
        self.o2_tested = false;
        self.o2_switch_ms = 0.0;
        self.cleared_once = true;
    }

    /// True once service 04 has been executed.
    pub fn cleared_once(&self) -> bool {
        self.cleared_once
    }

    /// All stored codes of the engine ECU ([`Car::confirmed_dtcs`]).
    pub fn confirmed(&self) -> Vec<Dtc> {
        self.confirmed_dtcs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use misfire::MisfireCode::Cylinder;

    /// P0303 through the regulation monitor: pending in a driving cycle (at the first
    /// 1000-revolution window after a start), confirmed with the MIL when detected again in a
    /// later one, never before a driving cycle has ended; the freeze frame names P0303.
    #[test]
    fn misfire3_goes_pending_then_confirmed_with_mil_in_a_later_driving_cycle() {
        let mut car = Car::new(Scenario::Misfire3, 3);
        car.advance_to(60.0);
        assert!(car.pending_dtcs().is_empty());
        let p0303 = misfire_dtc(Cylinder(3));
        let (mut pending_at, mut confirmed_at) = (None, None);
        let mut t = 60.0;
        while t < 900.0 && confirmed_at.is_none() {
            t += 1.0;
            car.advance_to(t);
            if pending_at.is_none() && car.pending_dtcs().contains(&p0303) {
                pending_at = Some((t, car.drive_cycles()));
                assert!(car.confirmed_dtcs().is_empty() && !car.mil_on());
            }
            if car.confirmed_dtcs().contains(&p0303) {
                confirmed_at = Some((t, car.drive_cycles()));
            }
        }
        let (p, c) = (
            pending_at.expect("never pending"),
            confirmed_at.expect("never confirmed"),
        );
        assert!(p.0 < c.0 && p.1 < c.1, "pending {p:?} confirmed {c:?}");
        assert!(car.mil_on());
        assert_eq!(car.dtcs.freeze.unwrap().dtc, p0303);
        assert!(car.permanent_dtcs().contains(&p0303));
        let st = car.regulation().status(Cylinder(3));
        assert!(st.confirmed && st.mil && !st.pending);
        // PID 01 01 counts the confirmed codes; the MIL minutes run.
        car.advance_to(t + 60.0);
        assert!(car.mil_min() > 0.9);
        // The counts copy follows the monitor, and the engine model really misfired
        // cylinder 3 only.
        let trip: Vec<u32> = car
            .regulation()
            .trip_counts()
            .iter()
            .map(|&n| u32::from(n))
            .collect();
        assert_eq!(car.misfire().this_cycle.to_vec(), trip);
        assert!(car.misfire().windows >= 10);
        let truth = car.crank().true_misfires();
        assert!(
            truth[2] > 0 && truth[0] + truth[1] + truth[3] == 0,
            "{truth:?}"
        );
    }

    /// Each loop of the drive profile is a driving cycle: the monitor's trip ends at
    /// 285 s, 525 s, ... (the Mode 06 TID $0C count restarts, the EWMA takes the trip).
    #[test]
    fn driving_cycles_of_the_car_model_end_the_monitor_trip() {
        let mut car = Car::new(Scenario::Misfire3, 3);
        let end1 = vehicle::IDLE_S + vehicle::DRIVE_LOOP_S;
        car.advance_to(end1 - 1.0);
        assert_eq!(car.drive_cycles(), 0);
        let before = car.regulation().trip_counts()[2];
        assert!(before > 0);
        car.advance_to(end1 + 0.5);
        assert_eq!(car.drive_cycles(), 1);
        assert!(car.regulation().trip_counts()[2] < before);
        let [ewma, _] = car.regulation().mode06(0xA4).unwrap();
        assert!(ewma.value > 0);
        car.advance_to(end1 + vehicle::DRIVE_LOOP_S + 0.5);
        assert_eq!(car.drive_cycles(), 2);
        car.end_driving_cycle();
        assert_eq!(
            car.drive_cycles(),
            2,
            "a manual key cycle is not a loop of the profile"
        );
    }

    #[test]
    fn healthy_car_stays_clean_and_monitors_complete() {
        let mut car = Car::new(Scenario::Healthy, 3);
        car.advance_to(900.0);
        assert!(car.pending_dtcs().is_empty() && car.confirmed_dtcs().is_empty());
        assert!(!car.mil_on());
        assert_eq!(car.drive_cycles(), 3);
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
        car.advance_to(700.0);
        assert!(car.mil_on());
        car.clear_diagnostics();
        assert!(car.confirmed_dtcs().is_empty() && car.pending_dtcs().is_empty());
        assert!(!car.mil_on() && car.dtcs.freeze.is_none());
        assert!(
            car.regulation()
                .codes()
                .all(|(_, s)| s == Default::default())
        );
        assert!(car.permanent_dtcs().contains(&misfire_dtc(Cylinder(3))));
        assert_ne!(car.readiness.bytes_cd().1, 0);
    }
}
