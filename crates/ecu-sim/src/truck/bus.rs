//! The simulated truck's J1939 bus: 29-bit CAN at 250 kbit/s (SAE J1939-11 / -15), the
//! engine ECU and the tester as its two nodes. Each frame occupies the bus for its exact bit
//! time ([`crate::can_timing::frame_time`]); when both nodes wait, the lower identifier wins
//! arbitration ([`crate::can_bus::arbitration_key`]). The same shape as
//! [`crate::can_bus::SimCan`]: the tester calls [`SimJ1939Bus::send`] and
//! [`SimJ1939Bus::recv`], and the bus runs the engine's timers in time order in between.

use std::collections::VecDeque;
use std::sync::Arc;

use obd_wire::{CanFrame, Instant};

use super::codes::TruckScenario;
use super::engine::{ENGINE_TP, TruckEngine};
use crate::can_bus::{BusError, Received, arbitration_key};
use crate::can_timing::frame_time;
use crate::clock::Clock;

/// The J1939 bit rate, 250 kbit/s (SAE J1939-11).
pub const J1939_BITRATE: u32 = 250_000;

/// The truck's bus with its engine ECU, driven by tester calls.
pub struct SimJ1939Bus {
    clock: Arc<dyn Clock>,
    engine: TruckEngine,
    tester_bitrate: u32,
    busy_until: Instant,
    engine_time: Instant,
    staged: VecDeque<(Instant, CanFrame)>,
    tester_tx: VecDeque<(Instant, CanFrame)>,
    rx: VecDeque<Received>,
    frames_on_bus: u64,
}

impl SimJ1939Bus {
    /// A truck running `scenario` on `clock`, its engine's transport timed by
    /// [`ENGINE_TP`]; the tester's controller starts at 250 kbit/s.
    pub fn new(clock: Arc<dyn Clock>, scenario: TruckScenario, seed: u64) -> Self {
        Self::with_engine(clock, TruckEngine::new(scenario, ENGINE_TP, seed))
    }

    /// A bus around a given engine (tests: other TP timing).
    pub fn with_engine(clock: Arc<dyn Clock>, engine: TruckEngine) -> Self {
        let now = clock.now();
        SimJ1939Bus {
            clock,
            engine,
            tester_bitrate: J1939_BITRATE,
            busy_until: Instant::ZERO,
            engine_time: now,
            staged: VecDeque::new(),
            tester_tx: VecDeque::new(),
            rx: VecDeque::new(),
            frames_on_bus: 0,
        }
    }

    /// The clock the bus runs on.
    pub fn clock(&self) -> &Arc<dyn Clock> {
        &self.clock
    }

    /// The engine ECU (to inspect it in tests).
    pub fn engine(&self) -> &TruckEngine {
        &self.engine
    }

    /// The engine ECU, mutably.
    pub fn engine_mut(&mut self) -> &mut TruckEngine {
        &mut self.engine
    }

    /// The bit rate the tester's controller is set to; at any rate but 250 kbit/s the
    /// tester neither reaches the engine nor hears it.
    pub fn set_tester_bitrate(&mut self, bitrate: u32) {
        self.tester_bitrate = bitrate;
    }

    /// The tester's bit rate.
    pub fn tester_bitrate(&self) -> u32 {
        self.tester_bitrate
    }

    /// Frames transmitted on the bus so far.
    pub fn frames_on_bus(&self) -> u64 {
        self.frames_on_bus
    }

    fn bitrate_ok(&self) -> bool {
        self.tester_bitrate == J1939_BITRATE
    }

    /// The tester queues `frame` for transmission now.
    pub fn send(&mut self, frame: CanFrame) -> Result<(), BusError> {
        if frame.is_fd() {
            return Err(BusError::FdNotSupported);
        }
        let now = self.clock.now();
        self.tester_tx.push_back((now, frame));
        Ok(())
    }

    /// The next frame the tester receives, waiting on the clock until `deadline` at most.
    pub fn recv(&mut self, deadline: Instant) -> Option<Received> {
        loop {
            if let Some(r) = self.rx.pop_front() {
                return Some(r);
            }
            if !self.transmit_next(deadline) {
                self.clock.wait_until(deadline);
                return None;
            }
        }
    }

    /// Run the bus up to `t`; what the tester would receive stays queued for `recv`.
    pub fn run_until(&mut self, t: Instant) {
        while self.transmit_next(t) {}
        self.clock.wait_until(t);
    }

    /// Put the next frame on the bus if it ends by `limit`; false if none does. The
    /// engine's timers that fall before the next transmission run first.
    fn transmit_next(&mut self, limit: Instant) -> bool {
        for _ in 0..10_000 {
            let tester = self.tester_tx.front().copied();
            let ecu = self.staged.front().copied();
            let start = [tester.map(|c| c.0), ecu.map(|c| c.0)]
                .into_iter()
                .flatten()
                .min()
                .map(|t| t.max(self.busy_until));
            if let Some(d) = self.engine.next_deadline() {
                // The engine acts in time order; a deadline already passed means "now".
                let t = d.max(self.engine_time);
                if start.is_none_or(|s| t < s) && t <= limit {
                    self.engine_time = t;
                    while let Some(f) = self.engine.poll(t) {
                        self.staged.push_back((t, f));
                    }
                    continue;
                }
            }
            let Some(start) = start else {
                return false;
            };
            let (frame, from_tester) = match (tester, ecu) {
                (Some(a), Some(b)) if a.0 <= start && b.0 <= start => {
                    if arbitration_key(a.1.id()) <= arbitration_key(b.1.id()) {
                        (a.1, true)
                    } else {
                        (b.1, false)
                    }
                }
                (Some(a), _) if a.0 <= start => (a.1, true),
                (_, Some(b)) => (b.1, false),
                (Some(a), None) => (a.1, true),
                (None, None) => return false,
            };
            let end = start + frame_time(&frame, J1939_BITRATE);
            if end > limit {
                return false;
            }
            self.clock.wait_until(end);
            self.busy_until = end;
            self.frames_on_bus += 1;
            if from_tester {
                self.tester_tx.pop_front();
                self.engine_time = self.engine_time.max(end);
                if self.bitrate_ok() {
                    self.engine.on_frame(end, &frame);
                }
            } else {
                self.staged.pop_front();
                if self.bitrate_ok() {
                    self.rx.push_back(Received { frame, at: end });
                }
            }
            return true;
        }
        false
    }
}
