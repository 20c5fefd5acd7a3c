//! The dongle application (`dongle::app::Env`: the ELM327 interpreter's CAN bus, K-line bus
//! with the `obd_kline` tester core, and misfire tap) on the simulated car's ports
//! ([`super::sim_ports`], [`super::sim_tap`]), and the host's main loop around it: poll the
//! application, then wait on the car's clock until its next deadline, a received frame or
//! byte, or the caller's horizon, the way the firmware's loop sleeps until its next interrupt.
//!
//! One environment can serve several interpreters in turn (the TCP server gives each client
//! its own adapter on one car): the interpreter is passed to every call.

use std::sync::Arc;

use dongle::KLineObdBus;
use dongle::app::Env;
use dongle::can_bus::CanObdBus;
use ecu_sim::{Clock, SimVehicle};
use elm327::dongle::{Interpreter, ObdBus};
use obd_wire::{Duration, Instant};

use super::sim_ports::{SharedBuses, SimCanPort, SimKLinePort};
use super::sim_tap::SimTap;

/// The dongle application's environment on the simulated car.
pub type SimEnv = Env<SimCanPort, SimKLinePort, SimTap>;

/// Polls of the application one [`CarEnv::run`] may take (each waits on the clock at least
/// 1 µs unless something is delivered); only bounds a bug.
const MAX_POLLS: usize = 1_000_000;

/// The dongle application plugged into a simulated car.
pub struct CarEnv {
    env: SimEnv,
    buses: SharedBuses,
    clock: Arc<dyn Clock + Send + Sync>,
}

impl CarEnv {
    /// The application on `vehicle`'s buses (CAN and K-line), with its tap on the engine.
    pub fn new(vehicle: SimVehicle) -> Self {
        let (buses, clock) = SharedBuses::new(vehicle);
        let env = Env {
            bus: CanObdBus::new(SimCanPort::new(buses.clone())),
            kline: Some(KLineObdBus::new(SimKLinePort::new(
                buses.clone(),
                clock.clone(),
            ))),
            tap: SimTap::new(buses.clone(), clock.clone()),
        };
        CarEnv { env, buses, clock }
    }

    /// The application on the simulated J1939 truck (`ecu_sim::truck`, `scenario` chosen by
    /// [`TruckScenario::of`](ecu_sim::truck::TruckScenario::of)) on `clock`: its bus in
    /// place of the CAN bus, no K-line, no crank tap.
    pub fn truck(
        scenario: ecu_sim::Scenario,
        seed: u64,
        clock: Arc<dyn Clock + Send + Sync>,
    ) -> Self {
        let car = SimVehicle::with_clock(ecu_sim::Protocol::Can11_500, scenario, seed, clock);
        let (buses, clock) = SharedBuses::with_truck(car, |clock| {
            ecu_sim::truck::SimJ1939Bus::new(
                clock,
                ecu_sim::truck::TruckScenario::of(scenario),
                seed,
            )
        });
        let env = Env {
            bus: CanObdBus::new(SimCanPort::new(buses.clone())),
            kline: None,
            tap: SimTap::new(buses.clone(), clock.clone()),
        };
        CarEnv { env, buses, clock }
    }

    /// The clock the car (and so the dongle) runs on.
    pub fn clock(&self) -> &Arc<dyn Clock + Send + Sync> {
        &self.clock
    }

    /// The application's environment (the interpreter's `ObdBus` and `TapSource`).
    pub fn env_mut(&mut self) -> &mut SimEnv {
        &mut self.env
    }

    /// The car's buses (to inspect them).
    pub fn buses(&self) -> &SharedBuses {
        &self.buses
    }

    /// Inject faults into the simulated ECUs (both the CAN bus's and the K-line's).
    pub fn set_faults(&mut self, faults: ecu_sim::fault::Faults) {
        let mut b = self.buses.lock();
        b.can.faults = faults.clone();
        b.kline.faults = faults;
    }

    /// `OBKT` edges dropped because the host read slower than the engine turned.
    pub fn dropped_edges(&self) -> u64 {
        self.env.tap.dropped_edges()
    }

    /// True while a K-line initialisation runs or a K-line session is open: the line is
    /// where the next thing happens.
    fn kline_active(&self) -> bool {
        self.env
            .kline
            .as_ref()
            .is_some_and(|k| k.initialising() || k.session().is_some() || k.exchanging())
    }

    /// Waits on the car's clock until `until`, or until the active bus received something.
    fn wait(&mut self, until: Instant) {
        if self.kline_active() {
            if let Some(k) = self.env.kline.as_mut() {
                dongle::KLinePort::wait_until(k.port_mut(), until);
            }
        } else {
            self.env.bus.port_mut().wait_until(until);
        }
    }

    /// Runs the application for `interp` up to `horizon` on the car's clock: polls it, and
    /// between polls waits for its next deadline, a frame or byte from the car, or the
    /// horizon. Returns early once `interp` has output for the host (to be written at the
    /// serial byte time before it goes on). With `horizon` now, polls once.
    pub fn run(&mut self, interp: &mut Interpreter, horizon: Instant) {
        for _ in 0..MAX_POLLS {
            let now = self.clock.now();
            let next = self.env.poll(interp, now);
            if interp.has_output() || now >= horizon {
                return;
            }
            let until = next.map_or(horizon, |t| t.min(horizon));
            self.wait(until.max(now + Duration(1)));
        }
    }

    /// Runs the car up to the clock's present with no interpreter listening (no client has
    /// a request in progress): late frames are dropped, the K-line tester keeps an open
    /// session inside P3max (ISO 14230-4 §6.3 keep-alive), the car runs on.
    pub fn idle(&mut self) {
        let mut deaf = Interpreter::new();
        let now = self.clock.now();
        self.env.poll(&mut deaf, now);
        while deaf.read_output(&mut [0u8; 64]) > 0 {}
    }

    /// The client whose request was in progress went away: an initialisation it started is
    /// stopped (as a character from the host stops it on the chip); the answers still to
    /// come to its request are dropped by the next [`idle`](Self::idle). An open K-line
    /// session stays open for the next client.
    pub fn abandon(&mut self) {
        if self.env.kline.as_ref().is_some_and(|k| k.initialising()) {
            self.env.close();
            return;
        }
        if let Some(k) = self.env.kline.as_mut() {
            let _ = k.take_request_sent();
            let _ = k.take_init_result();
            let _ = k.take_request_failure();
            let _ = k.take_response_pending();
            while k.next_frame().is_some() {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ecu_sim::{Protocol as SimProtocol, Scenario};

    fn plugged(p: SimProtocol) -> (CarEnv, Interpreter) {
        let car = CarEnv::new(SimVehicle::new(p, Scenario::Healthy, 3));
        let mut interp = Interpreter::new();
        interp.power_on();
        while interp.read_output(&mut [0u8; 64]) > 0 {}
        (car, interp)
    }

    /// Sends `cmd` and runs the car until the prompt, waiting `late` on the clock before
    /// each round (a host thread busy elsewhere); the reply.
    fn ask_late(car: &mut CarEnv, interp: &mut Interpreter, cmd: &str, late: Duration) -> String {
        let now = car.clock().now();
        interp.receive(cmd.as_bytes(), now, car.env_mut());
        let mut out = Vec::new();
        for _ in 0..100_000 {
            let mut buf = [0u8; 64];
            let n = interp.read_output(&mut buf);
            out.extend_from_slice(&buf[..n]);
            if out.ends_with(b">") {
                return String::from_utf8_lossy(&out).into_owned();
            }
            let clock = car.clock().clone();
            if late == Duration::ZERO {
                car.run(interp, clock.now() + Duration::from_millis(2));
            } else {
                // One poll every `late`.
                clock.wait_until(clock.now() + late);
                car.run(interp, clock.now());
            }
        }
        panic!("no prompt: {:?}", String::from_utf8_lossy(&out));
    }

    fn ask(car: &mut CarEnv, interp: &mut Interpreter, cmd: &str) -> String {
        ask_late(car, interp, cmd, Duration::ZERO)
    }

    #[test]
    fn kline_request_after_init_is_answered_by_both_ecus() {
        let (mut car, mut interp) = plugged(SimProtocol::Iso9141_2);
        assert!(ask(&mut car, &mut interp, "ATH1\r").contains("OK"));
        ask(&mut car, &mut interp, "ATSP3\r");
        let out = ask(&mut car, &mut interp, "0100\r");
        assert!(out.contains("48 6B 10 41 00"), "{out:?}");
        assert!(out.contains("48 6B 18 41 00"), "{out:?}");
    }

    #[test]
    fn can_request_is_answered_at_the_right_bitrate_only() {
        let (mut car, mut interp) = plugged(SimProtocol::Can11_500);
        ask(&mut car, &mut interp, "ATSP8\r"); // ISO 15765-4 CAN 11/250
        let out = ask(&mut car, &mut interp, "0100\r");
        assert!(
            out.contains("NO DATA") || out.contains("CAN ERROR"),
            "{out:?}"
        );
        ask(&mut car, &mut interp, "ATSP6\r"); // ISO 15765-4 CAN 11/500
        let out = ask(&mut car, &mut interp, "0100\r");
        assert_eq!(out.matches("41 00").count(), 2, "{out:?}");
    }

    #[test]
    fn kline_session_is_kept_alive_between_requests() {
        let (mut car, mut interp) = plugged(SimProtocol::Iso9141_2);
        ask(&mut car, &mut interp, "ATSP3\r");
        assert!(ask(&mut car, &mut interp, "0100\r").contains("41 00"));
        // 12 s without a request: the tester's keep-alive keeps the ECU inside P3max, and
        // its answers are not shown.
        let now = car.clock().now();
        car.run(&mut interp, now + Duration::from_secs(12));
        assert!(!interp.has_output());
        assert!(car.buses().lock().kline.session_active());
        let out = ask(&mut car, &mut interp, "010C\r");
        assert!(
            out.contains("41 0C") && !out.contains("BUS INIT"),
            "{out:?}"
        );
    }

    #[test]
    fn fast_init_wake_up_is_timed_on_the_line_when_the_host_comes_late() {
        // TiniL must hold 25 ms ± 1 ms (ISO 14230-2 §5.2.4.2.3): a host that polls only
        // every 7 ms (so 3 ms late for the wake-up's edge) still wakes the ECU, because the
        // line times its own edges.
        let (mut car, mut interp) = plugged(SimProtocol::KwpFast);
        ask(&mut car, &mut interp, "ATSP5\r");
        let late = Duration::from_millis(7);
        let out = ask_late(&mut car, &mut interp, "0100\r", late);
        assert!(out.contains("41 00"), "{out:?}");
    }
}
