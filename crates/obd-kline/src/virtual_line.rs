//! A tester and up to `N` ECUs wired to one simulated K-line on a virtual clock: bytes take
//! [`BYTE_TIME`] (10 bits at 10400 baud) and reach every node, the sender included
//! (ISO 9141-2 §5.1 half duplex); two bytes on the line at once are wired-AND (dominant
//! low); line levels the tester drives reach every ECU as edges.

use crate::action::{LineAction, LineLevel};
use crate::ecu::{EcuEvent, EcuResponder};
use crate::tester::{Event, Tester};
use crate::timing::BYTE_TIME;
use obd_wire::{Duration, Instant};

/// Who did something on the line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Party {
    /// The tester.
    Tester,
    /// The ECU at this index.
    Ecu(usize),
}

/// One thing that happened on the virtual line, in time order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Trace {
    /// A node performed a line action (for `Send`, `at` is the byte's start).
    Action {
        /// When.
        at: Instant,
        /// Who.
        party: Party,
        /// What.
        action: LineAction,
    },
    /// A byte finished arriving at every node.
    Byte {
        /// Its end on the line.
        at: Instant,
        /// The byte as received (wired-AND of colliding bytes).
        byte: u8,
    },
    /// The tester reported an event.
    Tester {
        /// When.
        at: Instant,
        /// What.
        event: Event,
    },
    /// An ECU reported an event.
    Ecu {
        /// When.
        at: Instant,
        /// Which ECU.
        index: usize,
        /// What.
        event: EcuEvent,
    },
}

/// The simulated line. Step it with [`VirtualLine::step`]; answer ECU requests between
/// steps through [`VirtualLine::ecu_mut`].
pub struct VirtualLine<const N: usize> {
    /// The tester on the line.
    pub tester: Tester,
    ecus: heapless::Vec<EcuResponder, N>,
    now: Instant,
    level: LineLevel,
    wire: Option<(Instant, u8)>,
}

impl<const N: usize> VirtualLine<N> {
    /// A line with `tester` and no ECUs, at time zero.
    pub fn new(tester: Tester) -> Self {
        VirtualLine {
            tester,
            ecus: heapless::Vec::new(),
            now: Instant::ZERO,
            level: LineLevel::High,
            wire: None,
        }
    }

    /// Connects an ECU; returns its index, or `None` if `N` are connected already.
    pub fn add_ecu(&mut self, ecu: EcuResponder) -> Option<usize> {
        self.ecus.push(ecu).ok()?;
        Some(self.ecus.len() - 1)
    }

    /// The ECU at `index`.
    pub fn ecu(&self, index: usize) -> Option<&EcuResponder> {
        self.ecus.get(index)
    }

    /// The ECU at `index`, to answer its requests or inject faults.
    pub fn ecu_mut(&mut self, index: usize) -> Option<&mut EcuResponder> {
        self.ecus.get_mut(index)
    }

    /// The virtual clock.
    pub fn now(&self) -> Instant {
        self.now
    }

    fn apply(&mut self, party: Party, action: LineAction) {
        let level = match action {
            LineAction::Send(b) => {
                let arrival = self.now + BYTE_TIME;
                self.wire = Some(match self.wire {
                    Some((t, old)) => (t.max(arrival), old & b),
                    None => (arrival, b),
                });
                return;
            }
            LineAction::SetBaud(_) => return,
            LineAction::Drive { level, .. } => level,
            LineAction::Release => LineLevel::High,
        };
        if level != self.level && party == Party::Tester {
            self.level = level;
            for e in self.ecus.iter_mut() {
                e.on_line_level(self.now, level);
            }
        }
    }

    /// Runs the line until one thing happens and returns it, or returns `None` (with the
    /// clock at `until`) if nothing happens before `until`.
    pub fn step(&mut self, until: Instant) -> Option<Trace> {
        loop {
            let at = self.now;
            if let Some(action) = self.tester.poll(at) {
                self.apply(Party::Tester, action);
                return Some(Trace::Action {
                    at,
                    party: Party::Tester,
                    action,
                });
            }
            for i in 0..self.ecus.len() {
                if let Some(action) = self.ecus[i].poll(at) {
                    self.apply(Party::Ecu(i), action);
                    return Some(Trace::Action {
                        at,
                        party: Party::Ecu(i),
                        action,
                    });
                }
            }
            if let Some(event) = self.tester.poll_event() {
                return Some(Trace::Tester { at, event });
            }
            for (index, e) in self.ecus.iter_mut().enumerate() {
                if let Some(event) = e.poll_event() {
                    return Some(Trace::Ecu { at, index, event });
                }
            }
            if let Some((t, byte)) = self.wire {
                if t <= at {
                    self.wire = None;
                    self.tester.on_byte(at, byte);
                    for e in self.ecus.iter_mut() {
                        e.on_byte(at, byte);
                    }
                    return Some(Trace::Byte { at, byte });
                }
            }
            let mut next = self.wire.map(|(t, _)| t);
            let mut consider = |d: Option<Instant>| {
                if let Some(d) = d {
                    next = Some(next.map_or(d, |n: Instant| n.min(d)));
                }
            };
            consider(self.tester.next_deadline());
            for e in &self.ecus {
                consider(e.next_deadline());
            }
            match next {
                Some(t) => {
                    let t = t.max(at + Duration::from_micros(1));
                    if t > until {
                        self.now = until.max(at);
                        return None;
                    }
                    self.now = t;
                }
                None => {
                    self.now = until.max(at);
                    return None;
                }
            }
        }
    }
}
