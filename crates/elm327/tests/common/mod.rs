//! Test harness: the dongle interpreter on a fake bus that answers fixed J1979 bytes, an
//! in-memory link the host driver talks through, and a virtual clock.
#![allow(dead_code)]

use std::cell::Cell;
use std::collections::{HashMap, VecDeque};
use std::io::{self, Read, Write};
use std::rc::Rc;

use elm327::Protocol;
use elm327::blocking::Clock;
use elm327::dongle::{BusFault, Interpreter, ObdBus, RxFrame, TxFrame};
use elm327::tap::TapSource;
use obd_wire::{CanFrame, CanId, Duration, Instant};

pub mod bench;
pub mod gatt;

/// One fake ECU: its response address and its fixed answers (request → response).
pub struct FakeEcu {
    /// CAN response ID (0x7E8, 0x18DAF110) on CAN.
    pub can_id: u32,
    /// Source address on K-line / J1850.
    pub node: u8,
    /// Fixed J1979 answers.
    pub answers: HashMap<Vec<u8>, Vec<u8>>,
    /// On CAN: this many `7F sid 78` (response pending), `gap` apart, before the next
    /// answer, the answer `gap` after the last of them (once).
    pub pending: Option<(u8, Duration)>,
    /// On CAN: the next this-many requests are answered `7F sid 21` (busy, repeat).
    pub busy_left: u8,
}

pub const VIN: &[u8] = b"1D4GP00R55B123456";

impl FakeEcu {
    /// The engine ECU: PIDs 00, 20, 04, 05, 0B, 0C, 0D, 0F, 11, VIN, one DTC.
    pub fn engine(can_id: u32) -> Self {
        let mut a: HashMap<Vec<u8>, Vec<u8>> = HashMap::new();
        a.insert(vec![1, 0x00], vec![0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13]);
        a.insert(vec![1, 0x20], vec![0x41, 0x20, 0x90, 0x15, 0xB0, 0x14]);
        a.insert(vec![1, 0x04], vec![0x41, 0x04, 0x7F]);
        a.insert(vec![1, 0x05], vec![0x41, 0x05, 0x7B]);
        a.insert(vec![1, 0x0B], vec![0x41, 0x0B, 0x65]);
        a.insert(vec![1, 0x0C], vec![0x41, 0x0C, 0x1A, 0xF8]);
        a.insert(vec![1, 0x0D], vec![0x41, 0x0D, 0x32]);
        a.insert(vec![1, 0x0F], vec![0x41, 0x0F, 0x44]);
        a.insert(vec![1, 0x11], vec![0x41, 0x11, 0x26]);
        let mut vin = vec![0x49, 0x02, 0x01];
        vin.extend_from_slice(VIN);
        a.insert(vec![9, 0x02], vin);
        a.insert(vec![3], vec![0x43, 0x01, 0x03, 0x00]);
        FakeEcu {
            can_id,
            node: 0x10,
            answers: a,
            pending: None,
            busy_left: 0,
        }
    }

    /// A transmission ECU that only answers PID 00.
    pub fn transmission(can_id: u32) -> Self {
        let mut a = HashMap::new();
        a.insert(vec![1, 0x00], vec![0x41, 0x00, 0x98, 0x18, 0x00, 0x00]);
        FakeEcu {
            can_id,
            node: 0x18,
            answers: a,
            pending: None,
            busy_left: 0,
        }
    }

    fn answer(&self, req: &[u8]) -> Option<Vec<u8>> {
        if req.first() == Some(&1) && req.len() > 2 {
            let mut out = vec![0x41];
            for pid in &req[1..] {
                if let Some(a) = self.answers.get(&vec![1, *pid]) {
                    out.extend_from_slice(&a[1..]);
                }
            }
            return (out.len() > 1).then_some(out);
        }
        self.answers.get(req).cloned()
    }

    fn request_id(&self) -> u32 {
        if self.can_id <= 0x7FF {
            self.can_id - 8
        } else {
            0x18DA_0000 | (self.can_id & 0xFF) << 8 | 0xF1
        }
    }
}

enum Pending {
    Can(CanFrame),
    NonCan(Vec<u8>),
}

/// A bus with fixed answers and a fixed ECU latency.
pub struct FakeBus {
    pub vehicle: Protocol,
    pub ecus: Vec<FakeEcu>,
    pub latency: Duration,
    queue: Vec<(Instant, Pending)>,
    held: Vec<(u32, Vec<CanFrame>)>,
    /// Every frame the interpreter transmitted.
    pub sent: Vec<(Protocol, Vec<u8>, Option<CanId>)>,
    pub voltage: Option<u32>,
    /// True: nothing answers (a pulled OBD cable).
    pub silent: bool,
    pub closes: u32,
}

impl FakeBus {
    pub fn new(vehicle: Protocol, ecus: Vec<FakeEcu>) -> Self {
        FakeBus {
            vehicle,
            ecus,
            latency: Duration::from_millis(8),
            queue: Vec::new(),
            held: Vec::new(),
            sent: Vec::new(),
            voltage: Some(12_640),
            silent: false,
            closes: 0,
        }
    }

    fn push(&mut self, t: Instant, p: Pending) {
        self.queue.push((t, p));
        self.queue.sort_by_key(|(t, _)| *t);
    }

    fn next_time(&self) -> Option<Instant> {
        self.queue.first().map(|(t, _)| *t)
    }
}

impl TapSource for FakeBus {}

impl ObdBus for FakeBus {
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault> {
        match frame {
            TxFrame::Can(f) => self.sent.push((protocol, f.data().to_vec(), Some(f.id()))),
            TxFrame::NonCan(b) => self.sent.push((protocol, b.to_vec(), None)),
        }
        if self.silent || protocol != self.vehicle {
            return Ok(());
        }
        let at = now + self.latency;
        match frame {
            TxFrame::Can(f) => {
                let d = f.data();
                if d.first().is_some_and(|p| p >> 4 == 3) {
                    let target = f.id().raw();
                    if let Some(i) = self.held.iter().position(|(rq, _)| *rq == target) {
                        let (_, cfs) = self.held.remove(i);
                        for (k, cf) in cfs.into_iter().enumerate() {
                            self.push(at + Duration::from_millis(k as u64), Pending::Can(cf));
                        }
                    }
                    return Ok(());
                }
                let len = (d[0] & 0x0F) as usize;
                let req = d[1..1 + len.min(d.len() - 1)].to_vec();
                let functional = matches!(f.id().raw(), 0x7DF | 0x18DB_33F1);
                let mut answers = Vec::new();
                for e in &mut self.ecus {
                    if functional || f.id().raw() == e.request_id() {
                        if let Some(p) = e.answer(&req) {
                            let (id, rq) = (e.can_id, e.request_id());
                            if e.busy_left > 0 {
                                e.busy_left -= 1;
                                answers.push((id, rq, vec![0x7F, req[0], 0x21], Duration(0)));
                                continue;
                            }
                            let mut delay = Duration(0);
                            if let Some((n, gap)) = e.pending.take() {
                                for _ in 0..n {
                                    answers.push((id, rq, vec![0x7F, req[0], 0x78], delay));
                                    delay = delay + gap;
                                }
                            }
                            answers.push((id, rq, p, delay));
                        }
                    }
                }
                for (k, (id, rq, p, delay)) in answers.into_iter().enumerate() {
                    let cid = if id <= 0x7FF {
                        CanId::Standard(id as u16)
                    } else {
                        CanId::Extended(id)
                    };
                    let t = at + delay + Duration::from_micros(300 * k as u64);
                    if p.len() <= 7 {
                        let mut b = vec![p.len() as u8];
                        b.extend_from_slice(&p);
                        b.resize(8, 0x55);
                        self.push(t, Pending::Can(CanFrame::new(cid, &b).unwrap()));
                    } else {
                        let mut b = vec![0x10 | (p.len() >> 8) as u8, p.len() as u8];
                        b.extend_from_slice(&p[..6]);
                        self.push(t, Pending::Can(CanFrame::new(cid, &b).unwrap()));
                        let mut cfs = Vec::new();
                        for (n, chunk) in p[6..].chunks(7).enumerate() {
                            let mut c = vec![0x20 | ((n + 1) & 0x0F) as u8];
                            c.extend_from_slice(chunk);
                            c.resize(8, 0x55);
                            cfs.push(CanFrame::new(cid, &c).unwrap());
                        }
                        self.held.push((rq, cfs));
                    }
                }
            }
            TxFrame::NonCan(b) => {
                let req = b[3..].to_vec();
                let mut msgs = Vec::new();
                for e in &self.ecus {
                    if let Some(p) = e.answer(&req) {
                        let mut m = vec![0x48, 0x6B, e.node];
                        m.extend_from_slice(&p);
                        let sum = m.iter().fold(0u8, |a, x| a.wrapping_add(*x));
                        m.push(sum);
                        msgs.push(m);
                    }
                }
                for (k, m) in msgs.into_iter().enumerate() {
                    self.push(at + Duration::from_millis(5 * k as u64), Pending::NonCan(m));
                }
            }
        }
        Ok(())
    }

    fn init(&mut self, protocol: Protocol, _now: Instant) -> Result<(), BusFault> {
        if protocol == self.vehicle && !self.silent {
            Ok(())
        } else {
            Err(BusFault::InitFailed)
        }
    }

    fn close(&mut self) {
        self.closes += 1;
    }

    fn supply_millivolts(&mut self) -> Option<u32> {
        self.voltage
    }
}

/// The interpreter and its fake bus on a virtual clock.
pub struct Dongle {
    pub interp: Interpreter,
    pub bus: FakeBus,
    pub clock: Rc<Cell<u64>>,
}

impl Dongle {
    pub fn new(bus: FakeBus) -> Self {
        Dongle {
            interp: Interpreter::new(),
            bus,
            clock: Rc::new(Cell::new(0)),
        }
    }

    pub fn now(&self) -> Instant {
        Instant(self.clock.get())
    }

    /// Move the clock to the next bus frame or interpreter deadline and handle it.
    pub fn advance(&mut self) -> bool {
        self.advance_by(Duration(u64::MAX))
    }

    /// Like [`advance`](Self::advance), but move the clock by at most `max`.
    pub fn advance_by(&mut self, max: Duration) -> bool {
        let next = match (self.bus.next_time(), self.interp.poll_at()) {
            (Some(a), Some(b)) => a.min(b),
            (a, b) => match a.or(b) {
                Some(t) => t,
                None => return false,
            },
        };
        let next = next.min(self.now() + max);
        if next.0 > self.clock.get() {
            self.clock.set(next.0);
        }
        let now = self.now();
        while self.bus.next_time().is_some_and(|t| t <= now) {
            let (_, p) = self.bus.queue.remove(0);
            match p {
                Pending::Can(f) => self.interp.on_frame(RxFrame::Can(f), now, &mut self.bus),
                Pending::NonCan(m) => self
                    .interp
                    .on_frame(RxFrame::NonCan(&m), now, &mut self.bus),
            }
        }
        self.interp.poll(now, &mut self.bus);
        true
    }

    /// Type `input` and run until the interpreter is idle again; the output as text.
    pub fn send(&mut self, input: &str) -> String {
        let now = self.now();
        self.interp.receive(input.as_bytes(), now, &mut self.bus);
        let mut guard = 0;
        while !self.interp.is_idle() && guard < 10_000 {
            if !self.advance() {
                break;
            }
            guard += 1;
        }
        self.take_output()
    }

    pub fn take_output(&mut self) -> String {
        let mut buf = [0u8; 4096];
        let mut s = Vec::new();
        loop {
            let n = self.interp.read_output(&mut buf);
            if n == 0 {
                break;
            }
            s.extend_from_slice(&buf[..n]);
        }
        String::from_utf8_lossy(&s).into_owned()
    }
}

/// Clone behaviours the link imitates in front of the interpreter.
#[derive(Default, Clone)]
pub struct CloneQuirks {
    /// Echo every command even after `AT E0`.
    pub echo_always: bool,
    /// Commands answered `?` (compared without spaces, upper case).
    pub refuse: Vec<&'static str>,
    /// Requests with a response-count digit answered `?`.
    pub refuse_count_suffix: bool,
    /// A bare CR answered `?`.
    pub refuse_bare_cr: bool,
    /// A response-count digit after several PIDs answered `?` (one PID and the digit is
    /// taken), as ELM327-emulator 4.0 does.
    pub refuse_count_after_multi_pid: bool,
    /// Remove every space from replies (a clone that ignores `AT S1`).
    pub strip_spaces: bool,
}

/// The in-memory serial link from the host driver to the dongle.
pub struct MemLink {
    pub dongle: Dongle,
    pending: VecDeque<u8>,
    line: Vec<u8>,
    /// Bytes on the link cost 10 bit times at this rate (None: free).
    pub baud: Option<u32>,
    /// A pulled cable: writes vanish, reads never return data.
    pub cut: bool,
    /// The link is closed: reads return end of file.
    pub eof: bool,
    pub quirks: CloneQuirks,
    /// Every command line the host sent (without CR), in order.
    pub lines: Vec<String>,
    /// Bytes put on the link right after the next command line, before the adapter's
    /// reply (a stray prompt, a late reply), then cleared.
    pub inject: Vec<u8>,
}

impl MemLink {
    pub fn new(bus: FakeBus) -> Self {
        MemLink {
            dongle: Dongle::new(bus),
            pending: VecDeque::new(),
            line: Vec::new(),
            baud: None,
            cut: false,
            eof: false,
            quirks: CloneQuirks::default(),
            lines: Vec::new(),
            inject: Vec::new(),
        }
    }

    pub fn clock(&self) -> VirtualClock {
        VirtualClock(self.dongle.clock.clone())
    }

    fn byte_time(&self, n: usize) {
        if let Some(b) = self.baud {
            let us = n as u64 * 10 * 1_000_000 / b as u64;
            self.dongle.clock.set(self.dongle.clock.get() + us);
        }
    }

    fn collect(&mut self) {
        let out = self.dongle.take_output();
        let out = if self.quirks.strip_spaces {
            // Only hex data lines lose their spaces (as on clones that ignore AT S1).
            out.split('\r')
                .map(|l| {
                    if l.chars()
                        .all(|c| c.is_ascii_hexdigit() || c == ' ' || c == ':')
                    {
                        l.replace(' ', "")
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\r")
        } else {
            out
        };
        self.pending.extend(out.bytes());
    }

    fn refused(&self, line: &str) -> bool {
        let norm: String = line
            .chars()
            .filter(|c| *c != ' ')
            .collect::<String>()
            .to_uppercase();
        let q = &self.quirks;
        if norm.is_empty() {
            return q.refuse_bare_cr;
        }
        let hex = norm.chars().all(|c| c.is_ascii_hexdigit());
        q.refuse.iter().any(|r| *r == norm)
            || (q.refuse_count_suffix && hex && norm.len() % 2 == 1)
            || (q.refuse_count_after_multi_pid && hex && norm.len() % 2 == 1 && norm.len() > 5)
    }
}

impl Write for MemLink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.byte_time(buf.len());
        if self.cut {
            return Ok(buf.len());
        }
        for &b in buf {
            if b == b' ' && self.line.is_empty() && !self.dongle.interp.is_idle() {
                let now = self.dongle.now();
                self.dongle.interp.receive(b" ", now, &mut self.dongle.bus);
                self.collect();
                continue;
            }
            if b != b'\r' {
                self.line.push(b);
                continue;
            }
            let line = String::from_utf8_lossy(&self.line).into_owned();
            self.line.clear();
            self.lines.push(line.clone());
            let stray = std::mem::take(&mut self.inject);
            self.pending.extend(stray);
            let echo_added = self.quirks.echo_always && !self.dongle.interp.settings().echo;
            if echo_added {
                self.pending.extend(line.bytes());
                self.pending.push_back(b'\r');
            }
            if self.refused(&line) && self.dongle.interp.is_idle() {
                self.pending.extend(b"?\r\r>");
                continue;
            }
            let mut full = line.into_bytes();
            full.push(b'\r');
            let now = self.dongle.now();
            self.dongle.interp.receive(&full, now, &mut self.dongle.bus);
            self.collect();
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Read for MemLink {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.eof {
            return Ok(0);
        }
        if self.cut {
            return Err(io::ErrorKind::TimedOut.into());
        }
        self.collect();
        // Time passes by at most 1 ms per read, so the host's deadlines stay meaningful.
        if self.pending.is_empty() && !self.dongle.interp.is_idle() {
            self.dongle.advance_by(Duration::from_millis(1));
            self.collect();
        }
        if self.pending.is_empty() {
            return Err(io::ErrorKind::WouldBlock.into());
        }
        let n = buf.len().min(self.pending.len());
        for slot in buf[..n].iter_mut() {
            *slot = self.pending.pop_front().unwrap_or(0);
        }
        self.byte_time(n);
        Ok(n)
    }
}

/// The shared virtual clock (µs).
#[derive(Clone)]
pub struct VirtualClock(pub Rc<Cell<u64>>);

impl Clock for VirtualClock {
    fn now(&self) -> Instant {
        Instant(self.0.get())
    }
    fn wait_until(&self, deadline: Instant) {
        self.0.set(self.0.get().max(deadline.0));
    }
}

/// A CAN 11/500 vehicle with an engine (7E8) and a transmission (7E9) ECU.
pub fn can_vehicle() -> FakeBus {
    FakeBus::new(
        Protocol::Can11_500,
        vec![FakeEcu::engine(0x7E8), FakeEcu::transmission(0x7E9)],
    )
}

/// A single-ECU vehicle on `protocol`.
pub fn vehicle(protocol: Protocol) -> FakeBus {
    let id = match protocol.family() {
        elm327::protocol::Family::Can29 => 0x18DA_F110,
        _ => 0x7E8,
    };
    FakeBus::new(protocol, vec![FakeEcu::engine(id)])
}
