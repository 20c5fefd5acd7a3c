//! The dongle's main loop body: one [`Dongle`] owns the interpreter, the CAN side and the tap,
//! and the board shell calls it with whatever happened (host bytes, tooth events, time).

use elm327::Protocol;
use elm327::dongle::{BusFault, Interpreter, ObdBus, RxFrame, TxFrame};
use elm327::tap::{CylinderRecord, TapSource, ToothRecord};
use misfire::ToothEvent;
use misfire::monitor::Monitor;
use obd_wire::Instant;

use crate::board::CanPort;
use crate::can_bus::CanObdBus;
use crate::tap::Tap;

/// What the interpreter talks to: the CAN bus and the misfire tap.
#[derive(Debug)]
pub struct Env<P, const N: usize> {
    /// The vehicle bus.
    pub bus: CanObdBus<P>,
    /// The misfire tap.
    pub tap: Tap<N>,
}

impl<P: CanPort, const N: usize> ObdBus for Env<P, N> {
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault> {
        self.bus.transmit(protocol, frame, now)
    }
    fn init(&mut self, protocol: Protocol, now: Instant) -> Result<(), BusFault> {
        self.bus.init(protocol, now)
    }
    fn close(&mut self) {
        self.bus.close()
    }
    fn supply_millivolts(&mut self) -> Option<u32> {
        self.bus.supply_millivolts()
    }
}

impl<P, const N: usize> TapSource for Env<P, N> {
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        self.tap.next_tooth()
    }
    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        self.tap.next_cylinder()
    }
}

/// The dongle application for up to `N` cylinders.
#[derive(Debug)]
pub struct Dongle<P, const N: usize> {
    interp: Interpreter,
    env: Env<P, N>,
}

/// Received CAN frames handled per [`Dongle::poll`] call, so one call stays short.
pub const FRAMES_PER_POLL: usize = 16;

impl<P: CanPort, const N: usize> Dongle<P, N> {
    /// A dongle on `port` with a configured misfire monitor; the power-on banner is queued.
    pub fn new(port: P, monitor: Monitor<N>) -> Self {
        let mut interp = Interpreter::new();
        interp.power_on();
        Dongle {
            interp,
            env: Env {
                bus: CanObdBus::new(port),
                tap: Tap::new(monitor),
            },
        }
    }

    /// Bytes from the host link.
    pub fn on_host_bytes(&mut self, bytes: &[u8], now: Instant) {
        self.interp.receive(bytes, now, &mut self.env);
    }

    /// One edge from the crank / cam capture.
    pub fn on_tooth(&mut self, ev: ToothEvent) {
        let _ = self.env.tap.on_event(ev);
    }

    /// Moves received frames into the interpreter and runs its timeouts. Returns when to be
    /// called next at the latest (new host bytes, frames or edges may come sooner).
    pub fn poll(&mut self, now: Instant) -> Option<Instant> {
        for _ in 0..FRAMES_PER_POLL {
            let Some(f) = self.env.bus.port_mut().receive(now) else {
                break;
            };
            self.interp.on_frame(RxFrame::Can(f), now, &mut self.env);
        }
        if self.interp.poll_at().is_some_and(|t| t <= now) {
            self.interp.poll(now, &mut self.env);
        }
        if self.env.tap.monitor().poll_at().is_some_and(|t| t <= now) {
            self.env.tap.on_timeout(now);
        }
        [
            self.interp.poll_at(),
            self.env.bus.port().poll_at(),
            self.env.tap.monitor().poll_at(),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    /// Output for the host link; returns how many bytes were written into `buf`.
    pub fn read_output(&mut self, buf: &mut [u8]) -> usize {
        self.interp.read_output(buf)
    }

    /// True when output waits for the host link.
    pub fn has_output(&self) -> bool {
        self.interp.has_output()
    }

    /// The interpreter (settings, active protocol).
    pub fn interpreter(&self) -> &Interpreter {
        &self.interp
    }

    /// The misfire tap.
    pub fn tap(&self) -> &Tap<N> {
        &self.env.tap
    }

    /// The CAN port (e.g. to silence it from the panic path's last words).
    pub fn port_mut(&mut self) -> &mut P {
        self.env.bus.port_mut()
    }
}
