//! The in-memory K-line of the simulated vehicle (ISO 9141-2, ISO 14230-4 KWP2000).
//!
//! One half-duplex wire on a [`Clock`]: every byte takes 10 bit times at the baud rate
//! (10400 baud: 961.5 µs); the tester reads back its own bytes (echo); the tester can hold
//! the line low for the 5-baud address (ISO 9141-2 §8.2.1, 200 ms per bit) or the fast-init
//! wake-up pattern (ISO 14230-2 §5.2.4.2.3: TiniL 25 ms low, TWuP 50 ms). The ECUs answer
//! with ISO 9141-2 / ISO 14230-4 timing: W1-W4 during init, P1 inter-byte, P2 25-50 ms
//! before each response (and between the responses of several ECUs), P3 55 ms min / 5 s
//! max between a response and the next request (the session ends after P3max without
//! traffic), P4 inter-byte from the tester.

use crate::car::Car;
use crate::clock::Clock;
use crate::fault::{FaultState, Faults};
use crate::protocol::Protocol;
use crate::responder::{Incoming, plan};
use crate::rng::SimRng;
use crate::server::{Addressing, EcuKind};
use obd_service::Framing;
use obd_wire::{Duration, Instant};
use std::collections::VecDeque;
use std::sync::Arc;

/// The K-line bit rate of ISO 9141-2 and ISO 14230-4 OBD.
pub const BAUD: u32 = 10_400;
/// One 5-baud bit, ISO 9141-2 §8.2.1.
pub const FIVE_BAUD_BIT: Duration = Duration::from_millis(200);
/// W1 (end of address to sync byte), as this ECU uses it (ISO 9141-2: 20-300 ms).
pub const W1: Duration = Duration::from_millis(80);
/// W2 (sync to key byte 1) used by the ECU (ISO 9141-2: 5-20 ms).
pub const W2: Duration = Duration::from_millis(10);
/// W3 (key byte 1 to key byte 2) used by the ECU (ISO 9141-2: 0-20 ms).
pub const W3: Duration = Duration::from_millis(5);
/// W4 (inverted key byte 2 to inverted address) used by the ECU (ISO 9141-2: 25-50 ms).
pub const W4: Duration = Duration::from_millis(30);
/// P3min: the ECU ignores a request that starts sooner after its last response byte.
pub const P3_MIN: Duration = Duration::from_millis(55);
/// P3max: without a request for this long the ECU ends the session (needs a new init).
pub const P3_MAX: Duration = Duration::from_millis(5_000);
/// P4max / end-of-message gap: a tester message is complete after this much silence.
pub const MSG_GAP: Duration = Duration::from_millis(20);
/// The ECU's extra inter-byte gap P1 (ISO 9141-2: 0-20 ms).
pub const P1: Duration = Duration::from_micros(500);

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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Asleep,
    /// Key bytes sent; waiting for the tester's inverted key byte 2.
    KeyBytes {
        kb2: u8,
        by: Instant,
    },
    /// Fast-init wake-up seen; waiting for StartCommunication.
    WokenUp,
    /// Session established.
    Awake,
}

/// The vehicle's K-line with its ECUs, driven by tester calls.
pub struct SimKLine {
    clock: Arc<dyn Clock>,
    car: Car,
    car_offset_s: f64,
    protocol: Protocol,
    /// Faults injected by the ECUs.
    pub faults: Faults,
    fault_state: [FaultState; 2],
    rng: SimRng,
    tester_baud: u32,
    line_free: Instant,
    tester_low: bool,
    edges: Vec<(Instant, bool)>,
    rx: VecDeque<KByte>,
    req: Vec<KByte>,
    req_ignored: bool,
    state: State,
    last_ecu_end: Instant,
    last_activity: Instant,
    /// Requests the ECUs ignored because they came before P3min.
    pub early_requests: u32,
}

fn checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |a, b| a.wrapping_add(*b))
}

impl SimKLine {
    /// A vehicle speaking the K-line `protocol` (ISO 9141-2, KWP 5-baud or KWP fast). With a
    /// CAN protocol the K-line is present but no ECU listens on it.
    pub fn new(clock: Arc<dyn Clock>, car: Car, protocol: Protocol, seed: u64) -> Self {
        SimKLine {
            clock,
            car,
            car_offset_s: 0.0,
            protocol,
            faults: Faults::default(),
            fault_state: Default::default(),
            rng: SimRng::new(seed ^ 0x1A_14E),
            tester_baud: BAUD,
            line_free: Instant::ZERO,
            tester_low: false,
            edges: Vec::new(),
            rx: VecDeque::new(),
            req: Vec::new(),
            req_ignored: false,
            state: State::Asleep,
            last_ecu_end: Instant::ZERO,
            last_activity: Instant::ZERO,
            early_requests: 0,
        }
    }

    /// The vehicle's protocol.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// The clock the line runs on.
    pub fn clock(&self) -> &Arc<dyn Clock> {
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

    /// True once an init has succeeded and the session has not timed out.
    pub fn session_active(&self) -> bool {
        self.state == State::Awake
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
        if low != self.tester_low {
            self.tester_low = low;
            self.edges.push((now, low));
            self.last_activity = now;
        }
    }

    /// The tester sends `bytes` at its baud rate, starting now (or when the line is free).
    pub fn write(&mut self, bytes: &[u8]) {
        let now = self.clock.now();
        self.poll(now);
        let bt = byte_time(self.tester_baud);
        let mut t = now.max(self.line_free);
        if self.req.is_empty() {
            self.check_wakeup(t);
            if self.state == State::Awake && t < self.last_ecu_end + P3_MIN {
                self.req_ignored = true;
                self.early_requests += 1;
            }
        }
        for &b in bytes {
            t += bt;
            self.rx.push_back(KByte { byte: b, at: t }); // echo on the half-duplex line
            self.on_tester_byte(b, t);
        }
        self.line_free = t;
        self.last_activity = t;
        self.try_complete(t, false);
    }

    /// The next byte on the line (echo or ECU), waiting until `deadline` at most.
    pub fn read(&mut self, deadline: Instant) -> Option<KByte> {
        // The tester is blocked until the next byte or the deadline, whichever is first:
        // ECU-side timers (end-of-message gap, 5-baud address) run up to that point only.
        let next = self.rx.front().map_or(deadline, |b| b.at.min(deadline));
        self.poll(next);
        match self.rx.front() {
            Some(b) if b.at <= deadline => {
                let b = *b;
                self.rx.pop_front();
                self.clock.wait_until(b.at);
                Some(b)
            }
            _ => {
                self.clock.wait_until(deadline);
                None
            }
        }
    }

    fn ecu_byte(&mut self, byte: u8, at: Instant) {
        self.last_ecu_end = self.last_ecu_end.max(at);
        self.last_activity = self.last_activity.max(at);
        self.line_free = self.line_free.max(at);
        if !self.baud_ok() {
            return; // the tester's UART sees framing errors only
        }
        let pos = self
            .rx
            .iter()
            .position(|b| b.at > at)
            .unwrap_or(self.rx.len());
        self.rx.insert(pos, KByte { byte, at });
    }

    fn level_at(&self, t: Instant) -> bool {
        self.edges
            .iter()
            .rev()
            .find(|(e, _)| *e <= t)
            .is_some_and(|(_, low)| *low)
    }

    /// Advance ECU-side processing up to `horizon` (the tester does not act before it).
    fn poll(&mut self, horizon: Instant) {
        if let State::KeyBytes { by, .. } = self.state {
            if horizon > by {
                self.state = State::Asleep;
            }
        }
        if self.state == State::Awake
            && self.req.is_empty()
            && horizon > self.last_activity + P3_MAX
        {
            self.state = State::Asleep; // P3max expired: session over
        }
        self.try_complete(horizon, true);
        // 5-baud address: a falling edge, then 10 bits of 200 ms.
        if self.state == State::Asleep && self.protocol_five_baud() {
            // Pulses much shorter than a 5-baud bit (a fast-init wake-up, glitches) cannot
            // start an address byte: drop them, and any leading release edge.
            loop {
                match self.edges.as_slice() {
                    [(_, false), ..] => {
                        self.edges.remove(0);
                    }
                    [(t0, true), (t1, false), ..]
                        if *t1 - *t0 < Duration(FIVE_BAUD_BIT.0 * 9 / 10) =>
                    {
                        self.edges.drain(..2);
                    }
                    _ => break,
                }
            }
            if let Some(&(t0, true)) = self.edges.first() {
                let end = t0 + Duration(FIVE_BAUD_BIT.0 * 10);
                if horizon >= end {
                    let bit = |i: u64| {
                        let mid = t0 + Duration(FIVE_BAUD_BIT.0 * i + FIVE_BAUD_BIT.0 / 2);
                        !self.level_at(mid)
                    };
                    let start_ok = !bit(0);
                    let stop_ok = bit(9);
                    let addr = (1..=8).fold(0u8, |a, i| a | (u8::from(bit(i)) << (i - 1)));
                    self.edges.clear();
                    if start_ok && stop_ok && addr == 0x33 {
                        self.send_key_bytes(end);
                    }
                }
            }
        } else if self.state == State::Asleep && self.edges.len() > 16 {
            self.edges.drain(..self.edges.len() - 4);
        }
    }

    fn protocol_five_baud(&self) -> bool {
        matches!(self.protocol, Protocol::Iso9141_2 | Protocol::Kwp5Baud)
    }

    fn send_key_bytes(&mut self, end: Instant) {
        let (kb1, kb2) = if self.protocol == Protocol::Iso9141_2 {
            (0x08, 0x08)
        } else {
            (0xE9, 0x8F)
        };
        let bt = byte_time(BAUD);
        let t_sync = end + W1 + bt;
        let t_kb1 = t_sync + W2 + bt;
        let t_kb2 = t_kb1 + W3 + bt;
        self.ecu_byte(0x55, t_sync);
        self.ecu_byte(kb1, t_kb1);
        self.ecu_byte(kb2, t_kb2);
        self.state = State::KeyBytes {
            kb2,
            by: t_kb2 + Duration::from_millis(1000),
        };
    }

    fn check_wakeup(&mut self, first_byte_start: Instant) {
        if self.protocol != Protocol::KwpFast || self.state == State::Awake {
            return;
        }
        // The last low pulse: falling then rising edge.
        let n = self.edges.len();
        if n >= 2 {
            let (t_fall, low) = self.edges[n - 2];
            let (t_rise, high) = self.edges[n - 1];
            let low_ms = (t_rise - t_fall).as_micros();
            let high_ms = (first_byte_start - t_rise).as_micros();
            if low
                && !high
                && (24_000..=26_000).contains(&low_ms)
                && (24_000..=30_000).contains(&high_ms)
            {
                self.state = State::WokenUp;
            }
        }
        self.edges.clear();
    }

    fn on_tester_byte(&mut self, b: u8, at: Instant) {
        if !self.baud_ok() {
            return;
        }
        if let State::KeyBytes { kb2, .. } = self.state {
            if b == !kb2 {
                self.ecu_byte(!0x33, at + W4 + byte_time(BAUD));
                self.state = State::Awake;
                self.last_activity = at;
            } else {
                self.state = State::Asleep;
            }
            return;
        }
        // A gap longer than P4max starts a new message.
        if let Some(last) = self.req.last() {
            if at - last.at > MSG_GAP + byte_time(BAUD) {
                self.req.clear();
                self.req_ignored = false;
            }
        }
        self.req.push(KByte { byte: b, at });
    }

    /// Complete the buffered request if its length (KWP) or the end-of-message gap says so.
    fn try_complete(&mut self, horizon: Instant, by_gap: bool) {
        let Some(last) = self.req.last().copied() else {
            return;
        };
        let bytes: Vec<u8> = self.req.iter().map(|b| b.byte).collect();
        let kwp_len = kwp_total_len(&bytes);
        let complete = kwp_len == Some(bytes.len())
            || (by_gap && horizon >= last.at + MSG_GAP)
            || bytes.len() > 260;
        if !complete {
            return;
        }
        self.req.clear();
        let ignored = std::mem::take(&mut self.req_ignored);
        if ignored || !matches!(self.state, State::Awake | State::WokenUp) {
            return;
        }
        self.on_message(&bytes, last.at);
    }

    fn on_message(&mut self, m: &[u8], end: Instant) {
        let Some((addressing, target, data)) = self.parse(m) else {
            return; // bad header or checksum: ECUs ignore it
        };
        let t = end.as_micros() as f64 / 1e6 + self.car_offset_s;
        self.car.advance_to(t);
        let mut next_start = end;
        for (i, ecu) in EcuKind::ALL.into_iter().enumerate() {
            if addressing == Addressing::Physical && target != ecu.address() {
                continue;
            }
            let p2 = Duration(self.rng.range_u64(25_000, 35_000));
            let msgs = if self.state == State::WokenUp || data == [0x81] {
                // Only the engine ECU answers StartCommunication; the others listen silently
                // and answer requests once the session is up (as obd-kline's virtual line).
                if self.protocol != Protocol::KwpFast || data != [0x81] || ecu != EcuKind::Engine {
                    continue;
                }
                vec![(next_start + p2, vec![0xC1, 0xE9, 0x8F])]
            } else {
                let inc = Incoming {
                    ecu,
                    framing: Framing::KLine,
                    addressing,
                    req: &data,
                    ready: end + p2,
                };
                plan(&mut self.car, inc, &self.faults, &mut self.fault_state[i])
            };
            for (ready, msg) in msgs {
                let start = ready.max(next_start + p2);
                next_start = self.send_message(ecu, &msg, start);
            }
        }
        if self.state == State::WokenUp && data == [0x81] {
            self.state = State::Awake;
        }
    }

    /// Frame and send one ECU message starting at `start`; returns the end of its last byte.
    fn send_message(&mut self, ecu: EcuKind, data: &[u8], start: Instant) -> Instant {
        let faulty = self.faults.applies(ecu);
        if faulty && self.faults.drop_rate > 0.0 && self.rng.chance(self.faults.drop_rate) {
            return start;
        }
        let mut frame = match self.protocol {
            Protocol::Iso9141_2 => vec![0x48, 0x6B, ecu.address()],
            _ => vec![0x80 | data.len().min(0x3F) as u8, 0xF1, ecu.address()],
        };
        frame.extend(data);
        let mut cs = checksum(&frame);
        if faulty && self.faults.corrupt_rate > 0.0 && self.rng.chance(self.faults.corrupt_rate) {
            cs = cs.wrapping_add(1);
        }
        frame.push(cs);
        let bt = byte_time(BAUD);
        let mut t = start;
        for b in frame {
            t += bt;
            self.ecu_byte(b, t);
            t += P1;
        }
        t
    }

    fn parse(&self, m: &[u8]) -> Option<(Addressing, u8, Vec<u8>)> {
        let (&cs, body) = m.split_last()?;
        if checksum(body) != cs {
            return None;
        }
        match self.protocol {
            Protocol::Iso9141_2 => {
                if body.len() < 4 || body.len() > 10 || body[..3] != [0x68, 0x6A, 0xF1] {
                    return None;
                }
                Some((Addressing::Functional, 0x33, body[3..].to_vec()))
            }
            _ => {
                let fmt = *body.first()?;
                let (hdr, len) = match fmt & 0x3F {
                    0 => (4, *body.get(3)? as usize),
                    n => (3, n as usize),
                };
                if body.len() != hdr + len || body.get(2) != Some(&0xF1) {
                    return None;
                }
                let target = body[1];
                let addressing = match fmt >> 6 {
                    0b11 if target == 0x33 => Addressing::Functional,
                    0b10 => Addressing::Physical,
                    _ => return None,
                };
                Some((addressing, target, body[hdr..].to_vec()))
            }
        }
    }
}

/// Total length of a KWP2000 message from its format (and length) byte, checksum included.
fn kwp_total_len(b: &[u8]) -> Option<usize> {
    let fmt = *b.first()?;
    if fmt & 0x80 == 0 {
        return None;
    }
    match fmt & 0x3F {
        0 => Some(4 + *b.get(3)? as usize + 1),
        n => Some(3 + n as usize + 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clock::VirtualClock;
    use crate::scenario::Scenario;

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
        assert_eq!(sync.at, t_end + W1 + byte_time(BAUD));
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
        k.set_break(true);
        clock.wait_until(clock.now() + Duration::from_millis(25));
        k.set_break(false);
        clock.wait_until(clock.now() + Duration::from_millis(25));
        let sc = [0xC1, 0x33, 0xF1, 0x81];
        let mut m = sc.to_vec();
        m.push(checksum(&sc));
        k.write(&m);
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
        k.set_break(true);
        clock.wait_until(clock.now() + Duration::from_millis(40));
        k.set_break(false);
        clock.wait_until(clock.now() + Duration::from_millis(25));
        let sc = [0xC1, 0x33, 0xF1, 0x81];
        let mut m = sc.to_vec();
        m.push(checksum(&sc));
        k.write(&m);
        let got = read_all(&mut k, &clock, 60);
        assert_eq!(got.len(), 5); // echo only
    }
}
