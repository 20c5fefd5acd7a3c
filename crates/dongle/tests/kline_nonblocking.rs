//! The K-line request does not block the dongle's main loop (virtual clock: time moves only
//! between the loop's calls, as the board's clock would while the loop waits): a request
//! held by the tester's keep-alive still gets its answer (the response timeout starts when
//! the request is on the line), crank edges that arrive during requests all reach the
//! misfire monitor through the board's 128-slot queue, and no call into the dongle takes
//! any virtual time (the old blocking exchange took up to `REQUEST_LIMIT`, 6 s, inside one).

use dongle::crank_queue::{self, Overruns};
use dongle::sim::kline_line::SimKLine;
use dongle::{Dongle, KLinePort};
use heapless::spsc::Queue;
use misfire::{Monitor, MonitorConfig, ToothEvent, Wheel};
use obd_kline::{EcuConfig, Protocol as K};
use obd_wire::{Duration, Instant};

mod common;
use common::NoCanNode;

/// The board's crank queue size (firmware `CRANK_SLOTS`).
const CRANK_SLOTS: usize = 128;
/// Edges the board's main loop drains per pass (firmware `EDGES_PER_PASS`).
const EDGES_PER_PASS: usize = 64;

/// A 36-1 wheel at a constant speed: the interrupt's edge times.
struct Crank {
    tooth_ns: u64,
    next_ns: u64,
    tooth: u32,
    made: u64,
}

impl Crank {
    fn at_rpm(rpm: u64, start: Instant) -> Self {
        Crank {
            tooth_ns: 60_000_000_000 / rpm / 36,
            next_ns: start.0 * 1_000,
            tooth: 0,
            made: 0,
        }
    }
    /// The next edge if it happened by `now`.
    fn edge_by(&mut self, now: Instant) -> Option<ToothEvent> {
        if self.next_ns > now.0 * 1_000 {
            return None;
        }
        let ev = ToothEvent::crank(self.next_ns);
        self.tooth = (self.tooth + 1) % 35;
        // 35 teeth, then the gap of the missing one.
        let gap = if self.tooth == 0 { 2 } else { 1 };
        self.next_ns += gap * self.tooth_ns;
        self.made += 1;
        Some(ev)
    }
}

struct Bench {
    dongle: Dongle<NoCanNode, 4, SimKLine<2>>,
    /// The longest virtual time one call into the dongle took.
    longest_call: Duration,
    /// Crank edges handed to the dongle.
    drained: u64,
}

fn monitor() -> Monitor<4> {
    let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
    Monitor::new(cfg).expect("valid monitor config")
}

impl Bench {
    fn new(ecus: &[EcuConfig]) -> Self {
        let mut line = SimKLine::<2>::new(Instant(1_000));
        for e in ecus {
            line.add_ecu(*e).expect("room for the ECU");
        }
        Bench {
            dongle: Dongle::with_kline(NoCanNode::default(), line, monitor()),
            longest_call: Duration::ZERO,
            drained: 0,
        }
    }

    fn line(&mut self) -> &mut SimKLine<2> {
        self.dongle.kline_port_mut().expect("a K-line board")
    }

    fn now(&mut self) -> Instant {
        self.line().now()
    }

    /// Runs `f` on the dongle and notes how much virtual time it took.
    fn call<R>(
        &mut self,
        f: impl FnOnce(&mut Dongle<NoCanNode, 4, SimKLine<2>>, Instant) -> R,
    ) -> R {
        let before = self.now();
        let r = f(&mut self.dongle, before);
        let took = self.now() - before;
        self.longest_call = self.longest_call.max(took);
        r
    }

    /// The board's main loop for `d` (or until the prompt, with `until_prompt`): host
    /// bytes, then the crank queue drained, then `poll`, then the output; between passes
    /// the clock moves on 100 µs (a loop pass), the crank interrupt queueing its edges.
    fn run(
        &mut self,
        d: Duration,
        until_prompt: bool,
        mut crank: Option<(&mut Crank, &Overruns)>,
        q: &mut Queue<ToothEvent, CRANK_SLOTS>,
    ) -> String {
        let end = self.now() + d;
        let mut out = Vec::new();
        let mut buf = [0u8; 64];
        let (mut producer, mut consumer) = q.split();
        loop {
            let now = self.now();
            if let Some((c, over)) = crank.as_mut() {
                while let Some(ev) = c.edge_by(now) {
                    crank_queue::push(&mut producer, over, ev);
                }
            }
            let n = self.call(|d, _| {
                crank_queue::drain(&mut consumer, EDGES_PER_PASS, |ev| d.on_tooth(ev))
            });
            self.drained += n as u64;
            self.call(|d, now| d.poll(now));
            loop {
                let n = self.dongle.read_output(&mut buf);
                if n == 0 {
                    break;
                }
                out.extend_from_slice(&buf[..n]);
            }
            if (until_prompt && out.last() == Some(&b'>')) || now >= end {
                break;
            }
            let next = now + Duration::from_micros(100);
            self.line().advance_to(next);
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    fn command(&mut self, line: &str) -> String {
        let mut q = Queue::new();
        self.send(line);
        self.run(Duration::from_secs(10), true, None, &mut q)
    }

    fn send(&mut self, line: &str) {
        let bytes = format!("{line}\r");
        self.call(|d, now| d.on_host_bytes(bytes.as_bytes(), now));
    }
}

fn iso9141() -> EcuConfig {
    EcuConfig::new(K::Iso9141, 0x10)
}

/// Two ISO 9141-2 ECUs, the second slower (P2 45 ms): a keep-alive exchange with both
/// answering lasts well past a short response timeout.
fn two_ecus() -> [EcuConfig; 2] {
    let mut tcm = EcuConfig::new(K::Iso9141, 0x18);
    tcm.answers_init = false;
    tcm.timing.p2 = Duration::from_millis(45);
    [iso9141(), tcm]
}

#[test]
fn a_request_held_by_the_keep_alive_still_gets_its_answer() {
    let mut b = Bench::new(&two_ecus());
    assert!(b.command("ATE0").contains("OK"));
    assert!(b.command("ATSP3").contains("OK"));
    // A shorter response timeout: AT ST 19 = 100 ms (the ECUs answer 30 and 45 ms after
    // the request).
    assert!(b.command("ATST19").contains("OK"));
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 00"), "{out:?}");
    // Wait for the keep-alive's first byte (the tester sends it about 4 s after the last
    // answer), then ask at once: the request waits for the whole keep-alive exchange.
    let mut q = Queue::new();
    let before = b.line().tester_bytes();
    for _ in 0..100 {
        b.run(Duration::from_millis(100), false, None, &mut q);
        if b.line().tester_bytes() > before {
            break;
        }
    }
    let ka = b.line().tester_bytes();
    assert!(ka > before, "the keep-alive started");
    assert!(
        ka - before < 6,
        "caught during the keep-alive's bytes: {}",
        ka - before
    );
    let asked = b.now();
    b.send("010C");
    // The request's first byte follows the keep-alive's 6 (`68 6A F1 01 00` + checksum).
    let mut out = String::new();
    while b.line().tester_bytes() <= before + 6 {
        out += &b.run(Duration::from_micros(100), false, None, &mut q);
        assert!(
            b.now() - asked < Duration::from_secs(1),
            "the request never went out"
        );
    }
    let held = b.now() - asked;
    out += &b.run(Duration::from_secs(2), true, None, &mut q);
    assert!(out.contains("41 0C"), "{out:?}");
    assert!(!out.contains("NO DATA"), "{out:?}");
    // Held longer than the response timeout: a timer started at the command would have
    // answered NO DATA.
    assert!(held > Duration::from_millis(100), "{held:?}");
    assert_eq!(b.longest_call, Duration::ZERO);
}

#[test]
fn crank_edges_during_kline_requests_all_reach_the_monitor() {
    let mut b = Bench::new(&two_ecus());
    assert!(b.command("ATE0").contains("OK"));
    assert!(b.command("ATSP3").contains("OK"));
    assert!(b.command("0100").contains("41 00"));
    let start = b.now();
    let mut crank = Crank::at_rpm(6_000, start);
    let over = Overruns::new();
    let mut q = Queue::new();
    let (mut answers, mut no_data) = (0, 0);
    // Requests back to back for 3 s at 6000 rpm (3600 edges/s); a NO DATA one among them.
    while b.now() < start + Duration::from_secs(3) {
        for pid in ["010C", "010D", "0142", "0105"] {
            b.send(pid);
            let out = b.run(
                Duration::from_secs(2),
                true,
                Some((&mut crank, &over)),
                &mut q,
            );
            if out.contains("41 ") {
                answers += 1;
            }
            if out.contains("NO DATA") {
                no_data += 1;
            }
        }
    }
    // Let the queue drain.
    b.run(
        Duration::from_millis(10),
        false,
        Some((&mut crank, &over)),
        &mut q,
    );
    assert!(answers >= 6 && no_data >= 2, "{answers} {no_data}");
    assert_eq!(over.get(), 0, "crank edges dropped");
    assert!(crank.made > 10_000, "{}", crank.made);
    let m = b.dongle.tap().monitor();
    assert!(m.syncs() >= 1);
    assert_eq!(m.sync_losses(), 0, "the monitor lost sync");
    assert_eq!(b.drained, crank.made, "every edge reached the monitor");
    assert_eq!(b.longest_call, Duration::ZERO);
}

#[test]
fn no_call_into_the_dongle_takes_virtual_time_whatever_the_kline_does() {
    // The cases the blocking exchange spent longest in: no answer (P2 window), a session
    // lost to an unanswered keep-alive, and a re-initialisation.
    let mut b = Bench::new(&[iso9141()]);
    assert!(b.command("ATSP3").contains("OK"));
    assert!(b.command("0100").contains("41 00"));
    assert!(b.command("0142").contains("NO DATA"));
    b.line().ecu_mut(0).expect("ecu").set_silent(true);
    let out = b.command("010C");
    assert!(out.contains("NO DATA"), "{out:?}");
    let mut q = Queue::new();
    b.run(Duration::from_secs(12), false, None, &mut q);
    assert!(b.dongle.kline().expect("kline").session().is_none());
    b.line().ecu_mut(0).expect("ecu").set_silent(false);
    let out = b.command("010C");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 0C"), "{out:?}");
    // Conformance bound on the virtual clock: not a microsecond inside any call.
    assert_eq!(b.longest_call, Duration::ZERO);
}

/// An ECU that answers "response pending" (`7F 01 78`) and its real answer 2 s later (within
/// P2*max, ISO 14230-4 §6.4): the interpreter's response timer (`AT ST`, 200 ms) is extended
/// to P2*max, so the answer is shown instead of `NO DATA`; the `7F` frame is not shown (the
/// tester hides it, as before the exchange became non-blocking).
#[test]
fn a_response_pending_ecu_is_waited_for() {
    let mut b = Bench::new(&[iso9141()]);
    assert!(b.command("ATE0").contains("OK"));
    assert!(b.command("ATSP3").contains("OK"));
    assert!(b.command("0100").contains("41 00"));
    b.line().response_pending = Some(Duration::from_secs(2));
    let asked = b.now();
    let out = b.command("010C");
    assert!(out.contains("41 0C"), "{out:?}");
    assert!(!out.contains("NO DATA"), "{out:?}");
    assert!(!out.contains("7F"), "{out:?}");
    assert!(
        b.now() - asked >= Duration::from_secs(2),
        "answered before the ECU did"
    );
    assert_eq!(b.longest_call, Duration::ZERO);
    // Past P2*max the request ends: an ECU that never follows its 78 up gives NO DATA.
    b.line().response_pending = Some(Duration::from_secs(8));
    let out = b.command("010D");
    assert!(out.contains("NO DATA"), "{out:?}");
}
