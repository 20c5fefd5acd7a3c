//! A fault-injecting wrapper around the truck's bus, for the transport-protocol
//! conformance tests: a rule sees every frame between the tester and the engine, in either
//! direction, and may pass, drop, repeat, hold back (so the next frame overtakes it) or
//! replace it (SAE J1939-21 §5.10 error cases: lost, duplicated and out-of-order packets,
//! garbage).

use std::collections::VecDeque;

use obd_wire::{CanFrame, Instant};

use super::bus::SimJ1939Bus;
use crate::can_bus::{BusError, Received};

/// Which way a frame goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the engine to the tester.
    ToTester,
    /// From the tester to the engine.
    ToEngine,
}

/// What a rule does with a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultAction {
    /// Deliver it.
    Pass,
    /// Lose it.
    Drop,
    /// Deliver it twice.
    Duplicate,
    /// Deliver it after the next frame in the same direction (to the tester only; a frame
    /// to the engine is passed).
    HoldBack,
    /// Deliver this frame instead.
    Replace(CanFrame),
}

/// A rule: called with the direction and the frame, in bus order.
pub type FaultRule = Box<dyn FnMut(Direction, &CanFrame) -> FaultAction + Send>;

/// [`SimJ1939Bus`] with a [`FaultRule`] between the tester and the bus.
pub struct FaultyJ1939Bus {
    /// The bus underneath.
    pub bus: SimJ1939Bus,
    rule: FaultRule,
    held: Option<Received>,
    ready: VecDeque<Received>,
}

impl FaultyJ1939Bus {
    /// `bus` behind `rule`.
    pub fn new(bus: SimJ1939Bus, rule: FaultRule) -> Self {
        FaultyJ1939Bus {
            bus,
            rule,
            held: None,
            ready: VecDeque::new(),
        }
    }

    /// The tester sends `frame`, which the rule may change first.
    pub fn send(&mut self, frame: CanFrame) -> Result<(), BusError> {
        match (self.rule)(Direction::ToEngine, &frame) {
            FaultAction::Drop => Ok(()),
            FaultAction::Duplicate => {
                self.bus.send(frame)?;
                self.bus.send(frame)
            }
            FaultAction::Replace(f) => self.bus.send(f),
            FaultAction::Pass | FaultAction::HoldBack => self.bus.send(frame),
        }
    }

    /// The next frame the tester receives, after the rule, waiting until `deadline` at
    /// most. A held-back frame comes after the next one, or at `deadline` if none follows.
    pub fn recv(&mut self, deadline: Instant) -> Option<Received> {
        loop {
            if let Some(r) = self.ready.pop_front() {
                return Some(r);
            }
            let Some(r) = self.bus.recv(deadline) else {
                return self.held.take();
            };
            match (self.rule)(Direction::ToTester, &r.frame) {
                FaultAction::Pass => self.ready.push_back(r),
                FaultAction::Drop => {}
                FaultAction::Duplicate => {
                    self.ready.push_back(r);
                    self.ready.push_back(r);
                }
                FaultAction::HoldBack => {
                    if let Some(h) = self.held.replace(r) {
                        self.ready.push_back(h);
                    }
                    continue;
                }
                FaultAction::Replace(frame) => self.ready.push_back(Received { frame, at: r.at }),
            }
            if let Some(h) = self.held.take() {
                self.ready.push_back(h);
            }
        }
    }
}
