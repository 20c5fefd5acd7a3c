//! A simulated K-line with its own virtual clock, as a [`KLinePort`]: the dongle's tester on
//! one end, up to `E` `obd_kline` ECUs ([`EcuResponder`]) on the other, answering SAE J1979
//! requests from the built-in engine's state ([`super::server::respond`]).
//!
//! The wire follows `obd_kline::virtual_line`: a byte takes `BYTE_TIME` (10 bits at
//! 10400 baud) and reaches every node, the sender included (ISO 9141-2 §5.1 half-duplex
//! echo); two bytes on the line at once are wired-AND; the levels the tester drives reach
//! every ECU as edges. Time only moves inside [`KLinePort::wait_until`] (and
//! [`SimKLine::advance_to`]), so a blocking K-line initialisation runs in virtual time.

use heapless::{Deque, Vec};
use obd_kline::timing::BYTE_TIME;
use obd_kline::{EcuConfig, EcuEvent, EcuResponder, LineAction, LineLevel};
use obd_wire::{Duration, Instant};

use super::server::{EngineState, respond};
use crate::kline_port::KLinePort;

/// Received bytes the simulated UART holds for the tester (an overflow drops the byte, as a
/// UART overrun would).
pub const RX_SLOTS: usize = 64;

/// The simulated K-line and its ECUs.
pub struct SimKLine<const E: usize> {
    now: Instant,
    ecus: Vec<EcuResponder, E>,
    /// The engine's values the ECUs answer from.
    pub state: EngineState,
    /// Fault injection: when set, every ECU first answers `7F sid 78` (response pending,
    /// ISO 14230-4 §6.4) and sends its real answer this long after that frame.
    pub response_pending: Option<Duration>,
    level: LineLevel,
    wire: Option<(Instant, u8)>,
    rx: Deque<(Instant, u8), RX_SLOTS>,
    baud: Option<u32>,
    overruns: u32,
    drives: u32,
    sent: u32,
}

impl<const E: usize> core::fmt::Debug for SimKLine<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SimKLine")
            .field("now", &self.now)
            .field("ecus", &self.ecus.len())
            .finish()
    }
}

impl<const E: usize> SimKLine<E> {
    /// A quiet line (no ECU) at virtual time `start`.
    pub fn new(start: Instant) -> Self {
        SimKLine {
            now: start,
            ecus: Vec::new(),
            state: EngineState::default(),
            response_pending: None,
            level: LineLevel::High,
            wire: None,
            rx: Deque::new(),
            baud: None,
            overruns: 0,
            drives: 0,
            sent: 0,
        }
    }

    /// Connects an ECU; its index, or `None` if `E` are connected already.
    pub fn add_ecu(&mut self, config: EcuConfig) -> Option<usize> {
        self.ecus.push(EcuResponder::new(config)).ok()?;
        Some(self.ecus.len() - 1)
    }

    /// The ECU at `index`.
    pub fn ecu(&self, index: usize) -> Option<&EcuResponder> {
        self.ecus.get(index)
    }

    /// The ECU at `index`, to inject faults (`set_silent`).
    pub fn ecu_mut(&mut self, index: usize) -> Option<&mut EcuResponder> {
        self.ecus.get_mut(index)
    }

    /// Bytes the tester has sent since the line was made (its requests and keep-alives).
    pub fn tester_bytes(&self) -> u32 {
        self.sent
    }

    /// The baud rate the tester set last.
    pub fn baud(&self) -> Option<u32> {
        self.baud
    }

    /// How many times the tester took the line as a GPIO (5-baud bits, wake-up halves).
    pub fn drives(&self) -> u32 {
        self.drives
    }

    /// Bytes lost because the receive buffer was full.
    pub fn overruns(&self) -> u32 {
        self.overruns
    }

    /// Runs the line until `t`, whatever arrives on the way (bytes queue for the tester).
    pub fn advance_to(&mut self, t: Instant) {
        for _ in 0..1_000_000 {
            if self.now >= t {
                return;
            }
            self.wait_until(t);
        }
    }

    fn put_on_wire(&mut self, b: u8) {
        let arrival = self.now + BYTE_TIME;
        self.wire = Some(match self.wire {
            Some((t, old)) => (t.max(arrival), old & b),
            None => (arrival, b),
        });
    }

    /// ECU actions and events due now; true if any happened.
    fn run_ecus(&mut self) -> bool {
        let at = self.now;
        let mut any = false;
        for i in 0..self.ecus.len() {
            while let Some(a) = self.ecus[i].poll(at) {
                any = true;
                if let LineAction::Send(b) = a {
                    self.put_on_wire(b);
                }
            }
            while let Some(ev) = self.ecus[i].poll_event() {
                any = true;
                if let EcuEvent::Request { data } = ev {
                    if let Some(resp) = respond(&mut self.state, &data) {
                        match (self.response_pending, data.first()) {
                            (Some(delay), Some(&sid)) => {
                                let _ = self.ecus[i].respond_negative(sid, 0x78);
                                let _ = self.ecus[i].respond_after(&resp, delay);
                            }
                            _ => {
                                let _ = self.ecus[i].respond(&resp);
                            }
                        }
                    }
                }
            }
        }
        any
    }
}

impl<const E: usize> KLinePort for SimKLine<E> {
    fn now(&mut self) -> Instant {
        self.now
    }

    fn set_baud(&mut self, baud: u32) {
        self.baud = Some(baud);
    }

    fn drive(&mut self, level: LineLevel, _hold: Duration) {
        self.drives = self.drives.saturating_add(1);
        if level != self.level {
            self.level = level;
            for e in self.ecus.iter_mut() {
                e.on_line_level(self.now, level);
            }
        }
    }

    fn release(&mut self) {
        if self.level != LineLevel::High {
            self.level = LineLevel::High;
            for e in self.ecus.iter_mut() {
                e.on_line_level(self.now, LineLevel::High);
            }
        }
    }

    fn send(&mut self, byte: u8) {
        self.sent = self.sent.saturating_add(1);
        self.put_on_wire(byte);
    }

    fn receive(&mut self) -> Option<(Instant, u8)> {
        self.rx.pop_front()
    }

    fn wait_until(&mut self, deadline: Instant) {
        for _ in 0..100_000 {
            if self.run_ecus() {
                continue;
            }
            let at = self.now;
            if let Some((t, byte)) = self.wire {
                if t <= at {
                    self.wire = None;
                    for e in self.ecus.iter_mut() {
                        e.on_byte(at, byte);
                    }
                    if self.rx.push_back((at, byte)).is_err() {
                        self.overruns = self.overruns.saturating_add(1);
                    }
                    return;
                }
            }
            if at >= deadline {
                return;
            }
            let mut next = self.wire.map(|(t, _)| t);
            for e in &self.ecus {
                if let Some(d) = e.next_deadline() {
                    next = Some(next.map_or(d, |n| n.min(d)));
                }
            }
            let t = next.map_or(deadline, |t| t.max(at + Duration::from_micros(1)));
            self.now = t.min(deadline);
        }
    }
}
