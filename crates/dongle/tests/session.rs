//! The dongle application end to end on the host: ELM327 commands in, the built-in simulated
//! car on the CAN side, a cylinder-3 misfire from the engine simulator on the crank input —
//! the same code the QEMU image and the STM32 board run, on a virtual clock.

use dongle::Dongle;
use dongle::sim::car::SimCar;
use engine_sim::{CylinderFault, EngineConfig, FiringOrder};
use misfire::{Monitor, MonitorConfig, ToothEvent, Wheel};
use obd_wire::{Duration, Instant};

struct Bench {
    dongle: Dongle<SimCar, 4>,
    now: Instant,
    crank: Vec<ToothEvent>,
    next_edge: usize,
}

impl Bench {
    fn new(crank: Vec<ToothEvent>) -> Self {
        let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
        let dongle = Dongle::new(
            SimCar::new(),
            Monitor::new(cfg).expect("valid monitor config"),
        );
        let mut b = Bench {
            dongle,
            now: Instant(1_000),
            crank,
            next_edge: 0,
        };
        let banner = b.drain_until_prompt(Duration::from_millis(10));
        assert!(banner.contains("ELM327 v1.5"), "{banner:?}");
        b
    }

    /// Advance the virtual clock by `step` at a time, feeding crank edges that are due.
    fn advance(&mut self, step: Duration) {
        self.now += step;
        while let Some(ev) = self.crank.get(self.next_edge) {
            if ev.time_ns / 1_000 > self.now.0 {
                break;
            }
            self.dongle.on_tooth(*ev);
            self.next_edge += 1;
        }
        self.dongle.poll(self.now);
    }

    fn drain_until_prompt(&mut self, limit: Duration) -> String {
        let end = self.now + limit;
        let mut out = Vec::new();
        let mut buf = [0u8; 256];
        while self.now < end {
            self.dongle.poll(self.now);
            loop {
                let n = self.dongle.read_output(&mut buf);
                if n == 0 {
                    break;
                }
                out.extend_from_slice(&buf[..n]);
            }
            if out.last() == Some(&b'>') {
                break;
            }
            self.advance(Duration::from_micros(500));
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    fn command(&mut self, line: &str) -> String {
        self.dongle.on_host_bytes(line.as_bytes(), self.now);
        self.dongle.on_host_bytes(b"\r", self.now);
        self.drain_until_prompt(Duration::from_secs(5))
    }
}

fn misfire_crank(cycles: u64) -> Vec<ToothEvent> {
    let order = FiringOrder::parse("1-3-4-2").expect("firing order");
    let mut cfg = EngineConfig::new(order, Wheel::W36_1, 800.0);
    cfg.set_fault(3, CylinderFault::misfiring(1.0));
    cfg.seed = 7;
    engine_sim::simulate(&cfg, cycles).expect("simulate").events
}

#[test]
fn elm327_session_against_the_built_in_car() {
    let mut b = Bench::new(Vec::new());
    assert!(b.command("ATZ").contains("ELM327 v1.5"));
    assert!(b.command("ATE0").contains("OK"));
    assert!(b.command("ATSP0").contains("OK"));
    let r = b.command("0100");
    assert!(r.contains("41 00 98 18 00 00"), "{r:?}");
    assert!(
        b.command("ATDPN").contains("A6"),
        "searched protocol is 6 (CAN 11/500)"
    );
    let r = b.command("03");
    assert!(r.contains("43 01 03 03"), "stored P0303: {r:?}");
    let r = b.command("0902");
    // The VIN is a multi-frame ISO-TP reply (the interpreter sent the flow control itself),
    // shown in ELM327's headers-off multi-frame form: length line, then numbered frames.
    assert!(
        r.starts_with("014\r0: 49 02 01 31 44 4B\r1: 54 53 30 33"),
        "VIN 1DKTS03...: {r:?}"
    );
    let r = b.command("0142");
    assert!(r.contains("NO DATA"), "unsupported PID: {r:?}");
    assert!(b.command("ATRV").contains("13.9V"));
}

#[test]
fn misfire_tap_names_cylinder_3() {
    let crank = misfire_crank(400);
    let end_us = crank.last().map(|e| e.time_ns / 1_000).unwrap_or(0);
    let mut b = Bench::new(crank);
    assert!(b.command("OBKI").contains("OBDKIT TAP 1"));
    while b.now.0 < end_us {
        b.advance(Duration::from_millis(5));
    }
    let status = b.dongle.tap().monitor().status();
    assert_eq!(
        status,
        misfire::Status::Running,
        "monitor synced and phased"
    );
    assert!(b.dongle.tap().monitor().complete_cycles() > 300);
    let r = b.command("OBKM");
    let mut probs = [0u32; 4];
    for line in r.split(['\r', '\n']).filter(|l| l.starts_with("M ")) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let c = usize::from_str_radix(f[1], 16).unwrap();
        probs[c - 1] = u32::from_str_radix(f[2], 16).unwrap();
    }
    assert!(
        probs.iter().sum::<u32>().abs_diff(10_000) <= 4,
        "{probs:?} from {r:?}"
    );
    let best = probs
        .iter()
        .enumerate()
        .max_by_key(|(_, p)| **p)
        .map(|(i, _)| i + 1);
    assert_eq!(best, Some(3), "{probs:?}");
    assert!(
        probs[2] > 6_000,
        "continuous misfire dominates the chain: {probs:?}"
    );
    // The one verdict ends the report: cylinder 3 (bit 2), decided by the chain (the dongle
    // keeps no per-event counts).
    assert!(r.contains("V 0004 M"), "{r:?}");
    // Results already reported are not repeated until a new cycle completes.
    assert!(b.command("OBKM").contains("NO DATA"));
}

#[test]
fn line_noise_and_overlong_lines_answer_question_mark() {
    let mut b = Bench::new(Vec::new());
    let r = b.command("\u{1}\u{7f}zz!!");
    assert!(r.contains('?'), "{r:?}");
    let long = "0".repeat(500);
    let r = b.command(&long);
    assert!(r.contains('?'), "over-long line: {r:?}");
    assert!(b.command("ATI").contains("ELM327 v1.5"), "still answering");
}
