//! The in-memory K-line of the simulated vehicle (ISO 9141-2, ISO 14230-4 KWP2000).
//!
//! One half-duplex wire on a [`Clock`]: every byte takes 10 bit times at the baud rate
//! (10400 baud: 961.5 µs) and reaches every node, the sender included (the tester reads
//! back its own bytes: echo); the tester can hold the line low for the 5-baud address
//! (ISO 9141-2 §5.2.2, 200 ms per bit) or the fast-init wake-up pattern (ISO 14230-2
//! §5.2.4.2.3: TiniL 25 ms low, TWuP 50 ms).
//!
//! The ECUs are `obd-kline`'s ECU-side core ([`obd_kline::EcuResponder`]): it decodes the
//! 5-baud address and the wake-up pattern, answers with W1-W4 timing (engine; the
//! transmission listens and joins the session), frames the answers, paces them with P1
//! and starts each one P2 after the line went idle, and ends the session after P3max.
//! This module moves bytes between the nodes in time order, answers their requests with
//! the J1979 server and injects the faults.

use crate::car::Car;
use crate::clock::Clock;
use crate::fault::{FaultState, Faults};
use crate::responder::{Incoming, plan};
use crate::rng::SimRng;
use crate::server::{Addressing, EcuKind};
use obd_kline::{EcuConfig, EcuEvent, EcuResponder, LineAction, LineLevel};
use obd_service::Framing;
use obd_wire::Protocol;
use obd_wire::{Duration, Instant};
use std::collections::VecDeque;
use std::sync::Arc;

/// The K-line bit rate of ISO 9141-2 and ISO 14230-4 OBD.
pub const BAUD: u32 = 10_400;
/// One 5-baud bit, ISO 9141-2 §5.2.1.
pub const FIVE_BAUD_BIT: Duration = Duration::from_millis(200);
/// How much later than the engine the transmission starts its answers, so that it finds
/// the line busy and answers P2 after the engine's last byte (ISO 9141-2 §5.3.2).
pub const TRANSMISSION_LAG: Duration = Duration::from_millis(8);

/// Time of one byte (start, 8 data, stop) at `baud`.
pub fn byte_time(baud: u32) -> Duration {
    Duration((10_000_000u64).div_ceil(baud.max(1) as u64))
}

/// A byte as the tester's UART received it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KByte {
    /// The byte.
    pub byte: u8,
    /// When its stop bit ended.
    pub at: Instant,
}

/// A byte in flight: arrival time (end of its stop bit), value, sender (`None` = tester),
/// and when its start bit pulled the line low.
type Wire = (Instant, u8, Option<usize>, Instant);

/// The vehicle's K-line with its ECUs, driven by tester calls.
pub struct SimKLine {
    clock: Arc<dyn Clock + Send + Sync>,
    car: Car,
    car_offset_s: f64,
    protocol: Protocol,
    /// Faults injected by the ECUs.
    pub faults: Faults,
    fault_state: Vec<FaultState>,
    rng: SimRng,
    /// The non-OBD modules' P2 draws, apart from `rng` (see `SimCan`).
    module_rng: SimRng,
    tester_baud: u32,
    ecus: Vec<(EcuKind, EcuResponder)>,
    backlog: Vec<VecDeque<(Vec<u8>, Duration)>>,
    received: Vec<crate::can_bus::ReceivedRequest>,
    now: Instant,
    line_free: Instant,
    tester_low: bool,
    wire: VecDeque<Wire>,
    rx: VecDeque<KByte>,
}

impl SimKLine {
    /// A vehicle speaking the K-line `protocol` (ISO 9141-2, KWP 5-baud or KWP fast). With a
    /// CAN protocol the K-line is present but no ECU listens on it.
    pub fn new(
        clock: Arc<dyn Clock + Send + Sync>,
        car: Car,
        protocol: Protocol,
        seed: u64,
    ) -> Self {
        let ecus = match obd_kline::Protocol::of(protocol) {
            // ABS, airbag and body only where they can be reached: KWP2000's physical
            // headers (ISO 9141-2 has none, and fewer nodes keep the real-time line light).
            Some(kp) => EcuKind::MODULES
                .iter()
                .filter(|k| k.is_obd() || kp.is_kwp())
                .map(|&k| {
                    let mut c = EcuConfig::new(kp, k.address());
                    // The engine answers the 5-baud init; the transmission listens for the
                    // inverted address and joins the session (ISO 9141-2 §5.2.3).
                    c.answers_init = k == EcuKind::Engine;
                    // ABS, airbag and body join the OBD session without answering its
                    // StartCommunication, and answer physical KWP2000 requests only.
                    c.joins_silently = !k.is_obd();
                    if k == EcuKind::Transmission {
                        c.timing.p2 = c.timing.p2 + TRANSMISSION_LAG;
                    }
                    (k, EcuResponder::new(c))
                })
                .collect(),
            None => Vec::new(),
        };
        SimKLine {
            clock,
            car,
            car_offset_s: 0.0,
            protocol,
            faults: Faults::default(),
            fault_state: vec![FaultState::default(); EcuKind::MODULES.len()],
            rng: SimRng::new(seed ^ 0x1A_14E),
            module_rng: SimRng::new(seed ^ 0x0D_14E),
            tester_baud: BAUD,
            ecus,
            backlog: vec![VecDeque::new(); EcuKind::MODULES.len()],
            received: Vec::new(),
            now: Instant::ZERO,
            line_free: Instant::ZERO,
            tester_low: false,
            wire: VecDeque::new(),
            rx: VecDeque::new(),
        }
    }

    /// The vehicle's protocol.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// The clock the line runs on.
    pub fn clock(&self) -> &Arc<dyn Clock + Send + Sync> {
        &self.clock
    }

    /// The car behind the ECUs.
    pub fn car_mut(&mut self) -> &mut Car {
        &mut self.car
    }

    /// Let the car run `secs` seconds ahead of the line's clock.
    pub fn fast_forward(&mut self, secs: f64) {
        self.car_offset_s += secs;
        let t = self.clock.now().as_micros() as f64 / 1e6 + self.car_offset_s;
        self.car.advance_to(t);
    }

    /// Every request the ECUs have received so far, in order.
    pub fn received_requests(&self) -> &[crate::can_bus::ReceivedRequest] {
        &self.received
    }

    /// True while the engine ECU has a session open.
    pub fn session_active(&self) -> bool {
        self.ecus.first().is_some_and(|(_, e)| e.in_session())
    }

    /// Set the tester UART's baud rate. ECUs only understand 10400 baud (±2 %).
    pub fn set_baud(&mut self, baud: u32) {
        self.tester_baud = baud;
    }

    fn baud_ok(&self) -> bool {
        let b = self.tester_baud as i64;
        (b - BAUD as i64).abs() * 50 <= BAUD as i64
    }

    /// The tester drives the line low (`true`, a break) or releases it (`false`) now.
    pub fn set_break(&mut self, low: bool) {
        let now = self.clock.now();
        self.run_until(now, false);
        self.tester_edge(low, now);
    }

    /// The tester's level becomes low (`true`) or high at `at`, if it changes: every ECU
    /// sees the edge, and what they do about it is run.
    fn tester_edge(&mut self, low: bool, at: Instant) {
        if low != self.tester_low {
            self.tester_low = low;
            let level = if low { LineLevel::Low } else { LineLevel::High };
            for (_, e) in self.ecus.iter_mut() {
                e.on_line_level(at, level);
            }
            self.drain_events(at);
        }
    }

    /// [`SimKLine::set_break`] with the edge at `at` (not after now): the edge as a line
    /// driver that times its own edges placed it, however late the caller comes. The ECUs
    /// see the edge at `at`, before anything later on the line is run.
    pub fn set_break_at(&mut self, low: bool, at: Instant) {
        let now = self.clock.now();
        self.tester_edge(low, at.min(now));
        self.run_until(now, false);
    }

    /// The tester holds the line low for exactly `width` from now, then releases it: a
    /// pulse timed by the line driver, as a UART's break generator or a timer-driven pin
    /// makes it, whatever the caller's scheduling (the fast-init wake-up's TiniL must hold
    /// 25 ms ± 1 ms, ISO 14230-2 §5.2.4.2). Returns at once; the release is at now + width on
    /// the line's time, and nothing should be written before then.
    pub fn pulse_low(&mut self, width: Duration) {
        let now = self.clock.now();
        self.run_until(now, false);
        let end = now + width;
        for (_, e) in self.ecus.iter_mut() {
            e.on_line_level(now, LineLevel::Low);
            e.on_line_level(end, LineLevel::High);
        }
        self.tester_low = false;
        self.drain_events(now);
    }

    /// The tester sends `bytes` at its baud rate, starting now (or when the line is free).
    pub fn write(&mut self, bytes: &[u8]) {
        self.write_spaced(bytes, Duration::ZERO);
    }

    /// [`SimKLine::write`] with `gap` between the end of one byte and the start of the next:
    /// a tester's inter-byte time P4 (ISO 9141-2 §5.3.2, ISO 14230-2: 5-20 ms).
    pub fn write_spaced(&mut self, bytes: &[u8], gap: Duration) {
        let now = self.clock.now();
        self.run_until(now, false);
        let bt = byte_time(self.tester_baud);
        let mut t = now.max(self.line_free);
        for (i, &b) in bytes.iter().enumerate() {
            if i > 0 {
                t += gap;
            }
            let start = t;
            t += bt;
            insert_sorted(&mut self.wire, (t, b, None, start));
            // The tester's UART reads its own byte back (half-duplex echo).
            insert_rx(&mut self.rx, KByte { byte: b, at: t });
        }
        self.line_free = t;
    }

    /// The next byte on the line (echo or ECU), waiting until `deadline` at most.
    pub fn read(&mut self, deadline: Instant) -> Option<KByte> {
        loop {
            // The tester is blocked until its next byte or the deadline: the ECUs run up to
            // that point only, and stop early when they put a byte in front of it.
            let target = self.rx.front().map_or(deadline, |b| b.at.min(deadline));
            self.run_until(target, true);
            match self.rx.front() {
                Some(b) if b.at <= deadline && b.at <= self.now => {
                    let b = *b;
                    self.rx.pop_front();
                    self.clock.wait_until(b.at);
                    return Some(b);
                }
                _ if self.now >= deadline => {
                    self.clock.wait_until(deadline);
                    return None;
                }
                _ => {}
            }
        }
    }

    /// Run the ECUs and the wire in time order up to `t`. With `stop_on_rx`, return as soon
    /// as an ECU byte reached the tester (the tester may react to it).
    fn run_until(&mut self, t: Instant, stop_on_rx: bool) {
        for _ in 0..1_000_000 {
            let at = self.now;
            // Every ECU acts at `at` until it has nothing more to do; one that sees another
            // node's byte on the line waits for it (listen before talk, below).
            for i in 0..self.ecus.len() {
                if self.line_busy_for(i, at) {
                    continue;
                }
                while let Some(a) = self.ecus[i].1.poll(at) {
                    if let LineAction::Send(b) = a {
                        let arrival = at + byte_time(BAUD);
                        insert_sorted(&mut self.wire, (arrival, b, Some(i), at));
                        self.line_free = self.line_free.max(arrival);
                    }
                }
            }
            self.drain_events(at);
            // Deliver bytes that have arrived.
            if let Some(&(arr, b, from, _)) = self.wire.front() {
                if arr <= at {
                    self.wire.pop_front();
                    let reaches_ecus = from.is_some() || self.baud_ok();
                    if reaches_ecus {
                        for (_, e) in self.ecus.iter_mut() {
                            e.on_byte(arr, b);
                        }
                    }
                    if let Some(i) = from {
                        if self.baud_ok() {
                            let b = self.maybe_corrupt(i, b);
                            insert_rx(&mut self.rx, KByte { byte: b, at: arr });
                            if stop_on_rx {
                                return;
                            }
                        }
                    }
                    continue;
                }
            }
            let mut next = self.wire.front().map(|w| w.0);
            for (i, (_, e)) in self.ecus.iter().enumerate() {
                // A waiting ECU acts again once the byte it saw has arrived (the wire front).
                if self.line_busy_for(i, at) {
                    continue;
                }
                if let Some(d) = e.next_deadline() {
                    next = Some(next.map_or(d, |n: Instant| n.min(d)));
                }
            }
            match next {
                Some(n) if n.max(at + Duration(1)) <= t => self.now = n.max(at + Duration(1)),
                _ => {
                    self.now = self.now.max(t);
                    return;
                }
            }
        }
    }

    /// Listen before talk (ISO 9141-2 §5.3.2 / ISO 14230-2 §5.3: an ECU answers P2 after the
    /// line went idle, so answers follow one another and never overlap): ECU `i` sees the
    /// start bit of another node's byte at once (the line is low), not only when the byte's
    /// stop bit has arrived, and does not act until that byte has been delivered (then its
    /// core sees the byte, restarts its P2 wait and waits for the end of that message). Two
    /// ECUs whose P2 ends within a byte time of each other thus answer in turn instead of
    /// colliding; at the very same microsecond the lower index (the engine) wins. Only other
    /// ECUs' bytes hold an ECU: its core already waits for the end of the tester's message,
    /// and holding it on the tester's bytes as well made ISO 14230 fast-init sessions on the
    /// real clock fail about one time in three (`obdkit --sim --sim-protocol kwp-fast`).
    fn line_busy_for(&self, i: usize, at: Instant) -> bool {
        self.wire.iter().any(|&(arr, _, from, start)| {
            from.is_some() && from != Some(i) && start <= at && at <= arr
        })
    }

    fn maybe_corrupt(&mut self, i: usize, b: u8) -> u8 {
        let kind = self.ecus[i].0;
        // A message is about ten bytes: a per-byte rate of a tenth gives the message rate.
        if self.faults.applies(kind)
            && self.faults.corrupt_rate > 0.0
            && self.rng.chance(self.faults.corrupt_rate / 10.0)
        {
            b ^ (1 << self.rng.range_u64(0, 7))
        } else {
            b
        }
    }

    /// Handle the ECUs' events: answer requests through the J1979 server.
    fn drain_events(&mut self, at: Instant) {
        for i in 0..self.ecus.len() {
            while let Some(ev) = self.ecus[i].1.poll_event() {
                if let EcuEvent::Request { data } = ev {
                    self.backlog[i].clear();
                    self.answer(i, &data, at);
                }
            }
            self.feed(i);
        }
    }

    fn answer(&mut self, i: usize, data: &[u8], at: Instant) {
        let kind = self.ecus[i].0;
        let t = at.as_micros() as f64 / 1e6 + self.car_offset_s;
        self.car.advance_to(t);
        let rng = if kind.is_obd() {
            &mut self.rng
        } else {
            &mut self.module_rng
        };
        let mut p2 = Duration(rng.range_u64(25_000, 35_000));
        if kind == EcuKind::Transmission {
            p2 = p2 + TRANSMISSION_LAG;
        }
        // ISO 9141-2 and the OBD KWP header C2 33 F1 are functional; physical KWP
        // requests (`8x addr F1`) reach only their target, which the core filters.
        let addressing = if self.ecus[i].1.last_request_physical() {
            Addressing::Physical
        } else {
            Addressing::Functional
        };
        self.received.push(crate::can_bus::ReceivedRequest {
            ecu: kind,
            addressing,
            data: data.to_vec(),
        });
        let inc = Incoming {
            ecu: kind,
            framing: Framing::KLine,
            addressing,
            req: data,
            ready: at + p2,
        };
        let msgs = plan(&mut self.car, inc, &self.faults, &mut self.fault_state[i]);
        let mut prev = at;
        for (ready, msg) in msgs {
            let delay = ready - prev;
            prev = ready;
            let faulty = self.faults.applies(kind);
            if faulty && self.faults.drop_rate > 0.0 && self.rng.chance(self.faults.drop_rate) {
                continue;
            }
            // Later messages of one answer follow P2 after the previous one at least.
            let delay = if self.backlog[i].is_empty() {
                delay
            } else {
                delay.max(Duration::from_millis(25))
            };
            self.backlog[i].push_back((msg, delay));
        }
    }

    /// Hand queued answers to the ECU core as its queue has room.
    fn feed(&mut self, i: usize) {
        while let Some((msg, delay)) = self.backlog[i].front() {
            match self.ecus[i].1.respond_after(msg, *delay) {
                Ok(()) => {
                    self.backlog[i].pop_front();
                }
                Err(obd_kline::ecu::EcuError::QueueFull) => break,
                Err(_) => {
                    self.backlog[i].clear();
                    break;
                }
            }
        }
    }
}

fn insert_sorted(q: &mut VecDeque<Wire>, w: Wire) {
    let pos = q.iter().position(|x| x.0 > w.0).unwrap_or(q.len());
    q.insert(pos, w);
}

fn insert_rx(q: &mut VecDeque<KByte>, b: KByte) {
    let pos = q.iter().position(|x| x.at > b.at).unwrap_or(q.len());
    q.insert(pos, b);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::VirtualClock;
    use crate::scenario::Scenario;
    use obd_kline::EcuTiming;

    fn checksum(bytes: &[u8]) -> u8 {
        bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b))
    }

    fn line(p: Protocol) -> (Arc<VirtualClock>, SimKLine) {
        let clock = Arc::new(VirtualClock::new());
        let car = Car::new(Scenario::Healthy, 4);
        (clock.clone(), SimKLine::new(clock, car, p, 4))
    }

    fn five_baud(k: &mut SimKLine, clock: &VirtualClock, addr: u8) {
        let mut bits = vec![false];
        bits.extend((0..8).map(|i| addr >> i & 1 == 1));
        bits.push(true);
        for b in bits {
            k.set_break(!b);
            clock.wait_until(clock.now() + FIVE_BAUD_BIT);
        }
    }

    /// The tester's fast init (ISO 14230-2): the line low for `low_ms`, high for 25 ms,
    /// then StartCommunication with its checksum, which it returns.
    fn fast_init(k: &mut SimKLine, clock: &VirtualClock, low_ms: u64) -> Vec<u8> {
        k.set_break(true);
        clock.wait_until(clock.now() + Duration::from_millis(low_ms));
        k.set_break(false);
        clock.wait_until(clock.now() + Duration::from_millis(25));
        let sc = [0xC1, 0x33, 0xF1, 0x81];
        let mut m = sc.to_vec();
        m.push(checksum(&sc));
        k.write(&m);
        m
    }

    fn read_all(k: &mut SimKLine, clock: &VirtualClock, gap_ms: u64) -> Vec<KByte> {
        let mut v = Vec::new();
        while let Some(b) = k.read(clock.now() + Duration::from_millis(gap_ms)) {
            v.push(b);
        }
        v
    }

    #[test]
    fn iso9141_five_baud_init_then_0100() {
        let (clock, mut k) = line(Protocol::Iso9141_2);
        five_baud(&mut k, &clock, 0x33);
        let t_end = clock.now();
        let sync = k.read(t_end + Duration::from_millis(300)).unwrap();
        assert_eq!(sync.byte, 0x55);
        assert_eq!(sync.at, t_end + EcuTiming::default().w1 + byte_time(BAUD));
        let kb1 = k.read(clock.now() + Duration::from_millis(20)).unwrap();
        let kb2 = k.read(clock.now() + Duration::from_millis(20)).unwrap();
        assert_eq!((kb1.byte, kb2.byte), (0x08, 0x08));
        clock.wait_until(clock.now() + Duration::from_millis(30));
        k.write(&[!0x08]);
        assert_eq!(
            k.read(clock.now() + Duration::from_millis(5)).unwrap().byte,
            0xF7
        );
        let inv = k.read(clock.now() + Duration::from_millis(60)).unwrap();
        assert_eq!(inv.byte, 0xCC);
        assert!(k.session_active());
        clock.wait_until(clock.now() + Duration::from_millis(60));
        let req = [0x68, 0x6A, 0xF1, 0x01, 0x00];
        let mut m = req.to_vec();
        m.push(checksum(&req));
        k.write(&m);
        let got = read_all(&mut k, &clock, 60);
        // Echo first, then engine's 48 6B 10 41 00 .. and the transmission's 48 6B 18 41 00 ..
        assert_eq!(got[..6].iter().map(|b| b.byte).collect::<Vec<_>>(), m);
        let rest: Vec<u8> = got[6..].iter().map(|b| b.byte).collect();
        assert_eq!(&rest[..5], &[0x48, 0x6B, 0x10, 0x41, 0x00]);
        assert_eq!(rest.len(), 20);
        assert_eq!(&rest[10..15], &[0x48, 0x6B, 0x18, 0x41, 0x00]);
        // P2: engine's first byte ends 25-35 ms + one byte time after the request's end.
        let p2 = got[6].at - got[5].at;
        assert!(
            p2 >= Duration::from_millis(25) && p2 <= Duration::from_millis(37),
            "{p2:?}"
        );
        // The transmission answers at least P2min after the engine's last byte.
        assert!(got[16].at - got[15].at >= Duration::from_millis(25));
    }

    /// Seed 11: over 300 functional requests the two ECUs never talk at once. Every byte the
    /// tester reads arrives at least one byte time after the previous one (overlapping bytes
    /// would not), both ECUs answer every request (ten bytes each), and the second answer
    /// starts at least P2min (25 ms) after the first one's last byte.
    #[test]
    fn seed_11_ecus_listen_before_talking_and_answer_in_turn() {
        let clock = Arc::new(VirtualClock::new());
        let car = Car::new(Scenario::Healthy, 11);
        let mut k = SimKLine::new(clock.clone(), car, Protocol::Iso9141_2, 11);
        five_baud(&mut k, &clock, 0x33);
        let sync = k.read(clock.now() + Duration::from_millis(400)).unwrap();
        assert_eq!(sync.byte, 0x55);
        let kb = read_all(&mut k, &clock, 25);
        assert_eq!(kb.iter().map(|b| b.byte).collect::<Vec<_>>(), [0x08, 0x08]);
        // read_all waited 25 ms (W4) after the second key byte.
        k.write(&[!0x08]);
        let inv = read_all(&mut k, &clock, 60);
        assert_eq!(inv.last().map(|b| b.byte), Some(0xCC));
        let req = [0x68, 0x6A, 0xF1, 0x01, 0x00];
        let mut m = req.to_vec();
        m.push(checksum(&req));
        let bt = byte_time(BAUD);
        for n in 0..300 {
            clock.wait_until(clock.now() + Duration::from_millis(60));
            k.write(&m);
            let got = read_all(&mut k, &clock, 60);
            assert_eq!(got.len(), 6 + 20, "request {n}: {got:02X?}");
            assert!(
                got.windows(2).all(|w| w[1].at - w[0].at >= bt),
                "request {n}"
            );
            let (first, second) = (&got[6..16], &got[16..26]);
            let mut sources = [first[2].byte, second[2].byte];
            sources.sort_unstable();
            assert_eq!(sources, [0x10, 0x18], "request {n}");
            // The second answer's first byte ends P2 + one byte time after the first's end.
            assert!(
                second[0].at - first[9].at >= Duration::from_millis(25) + bt,
                "request {n}"
            );
        }
    }

    #[test]
    fn wrong_address_or_wrong_baud_is_silent() {
        let (clock, mut k) = line(Protocol::Kwp5Baud);
        five_baud(&mut k, &clock, 0x34);
        assert!(k.read(clock.now() + Duration::from_millis(400)).is_none());
        let (clock, mut k) = line(Protocol::Kwp5Baud);
        k.set_baud(9600);
        five_baud(&mut k, &clock, 0x33);
        assert!(k.read(clock.now() + Duration::from_millis(400)).is_none());
    }

    #[test]
    fn kwp_fast_init_start_communication() {
        let (clock, mut k) = line(Protocol::KwpFast);
        clock.wait_until(Instant(400_000)); // idle high before the wake-up
        let m = fast_init(&mut k, &clock, 25);
        let got: Vec<u8> = read_all(&mut k, &clock, 60)
            .iter()
            .map(|b| b.byte)
            .collect();
        assert_eq!(&got[..5], &m[..]);
        assert_eq!(&got[5..12], &[0x83, 0xF1, 0x10, 0xC1, 0xE9, 0x8F, 0xBD]);
        assert!(k.session_active());
        // After P3max of silence the session is over.
        clock.wait_until(clock.now() + Duration::from_millis(5_100));
        k.read(clock.now());
        assert!(!k.session_active());
    }

    #[test]
    fn kwp_fast_init_with_bad_pulse_is_ignored() {
        let (clock, mut k) = line(Protocol::KwpFast);
        fast_init(&mut k, &clock, 40);
        let got = read_all(&mut k, &clock, 60);
        assert_eq!(got.len(), 5); // echo only
    }
}
