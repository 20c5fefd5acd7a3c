//! The dongle's main loop body: one [`Dongle`] owns the interpreter, the CAN side, the
//! K-line side (on boards that have one) and the tap, and the board shell calls it with
//! whatever happened (host bytes, tooth events, time). The body itself is [`Env::poll`],
//! which serves any interpreter, so a host that gives several clients their own adapter on
//! one car (the virtual dongle's TCP server) runs the same application code.

use elm327::Protocol;
use elm327::dongle::{BusFault, InitStart, Interpreter, ObdBus, RxFrame, TxFrame, TxStatus};
use elm327::tap::{CylinderRecord, TapEdge, TapSource, ToothRecord, VerdictRecord};
use misfire::ToothEvent;
use misfire::monitor::Monitor;
use obd_wire::Instant;

use crate::board::CanPort;
use crate::can_bus::CanObdBus;
use crate::kline_bus::KLineObdBus;
use crate::kline_port::{KLinePort, NoKLine};
use crate::tap::Tap;

/// What the interpreter talks to: the CAN bus, the K-line (if the board has one) and the
/// misfire tap (`T`: the dongle's own [`Tap`] on a board; any [`AppTap`] elsewhere, e.g. a
/// simulated engine on the host).
#[derive(Debug)]
pub struct Env<P, K = NoKLine, T = NoTap> {
    /// The vehicle bus.
    pub bus: CanObdBus<P>,
    /// The K-line (ELM327 protocols 3-5), on boards that have one.
    pub kline: Option<KLineObdBus<K>>,
    /// The misfire tap.
    pub tap: T,
}

/// A misfire tap the application serves through the interpreter's `OBK` commands
/// ([`TapSource`]), with the timeouts of its monitor, if it runs one.
pub trait AppTap: TapSource {
    /// When the tap's monitor wants [`on_timeout`](Self::on_timeout), if ever.
    fn poll_at(&self) -> Option<Instant> {
        None
    }
    /// The monitor's timeout is due at `now` (e.g. the engine stopped turning).
    fn on_timeout(&mut self, now: Instant) {
        let _ = now;
    }
}

impl<const N: usize> AppTap for Tap<N> {
    fn poll_at(&self) -> Option<Instant> {
        self.monitor().poll_at()
    }
    fn on_timeout(&mut self, now: Instant) {
        Tap::on_timeout(self, now);
    }
}

/// No misfire tap: every `OBK` record request answers `NO DATA`.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTap;

impl TapSource for NoTap {
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        None
    }
    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        None
    }
}

impl AppTap for NoTap {}

/// The CAN and K-line buses as one [`ObdBus`]: each ELM327 protocol goes to the bus that
/// carries it (J1850 answers `Unsupported`), so the interpreter's search order
/// (`elm327::protocol::SEARCH_ORDER`: CAN 6-9, then K-line 3-5) tries CAN first. Only one
/// bus is active at a time: a K-line initialisation puts the CAN transceiver in standby
/// first, and opening CAN releases the K-line.
impl<P: CanPort, K: KLinePort, T> ObdBus for Env<P, K, T> {
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault> {
        if protocol.can_bitrate().is_some() {
            return self.bus.transmit(protocol, frame, now);
        }
        match &mut self.kline {
            Some(k) if protocol.needs_init() => k.transmit(protocol, frame, now),
            _ => Err(BusFault::Unsupported),
        }
    }
    fn transmit_request(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<TxStatus, BusFault> {
        if protocol.can_bitrate().is_some() {
            return self.bus.transmit_request(protocol, frame, now);
        }
        match &mut self.kline {
            Some(k) if protocol.needs_init() => k.transmit_request(protocol, frame, now),
            _ => Err(BusFault::Unsupported),
        }
    }
    fn start_init(&mut self, protocol: Protocol, now: Instant) -> Result<InitStart, BusFault> {
        if protocol.can_bitrate().is_some() {
            if let Some(k) = &mut self.kline {
                k.close();
            }
            return self.bus.start_init(protocol, now);
        }
        match &mut self.kline {
            Some(k) if protocol.needs_init() => {
                self.bus.close();
                k.start_init(protocol, now)
            }
            _ => Err(BusFault::Unsupported),
        }
    }
    fn close(&mut self) {
        self.bus.close();
        if let Some(k) = &mut self.kline {
            k.close();
        }
    }
    fn supply_millivolts(&mut self) -> Option<u32> {
        self.bus.supply_millivolts()
    }
}

impl<P, K, T: TapSource> TapSource for Env<P, K, T> {
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        self.tap.next_tooth()
    }
    fn next_edge(&mut self) -> Option<TapEdge> {
        self.tap.next_edge()
    }
    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        self.tap.next_cylinder()
    }
    fn verdict(&mut self) -> Option<VerdictRecord> {
        self.tap.verdict()
    }
}

impl<P: CanPort, K: KLinePort, T: AppTap> Env<P, K, T> {
    /// The application's main-loop body for `interp` (the dongle's interpreter, or one of
    /// several sharing these buses): moves received CAN frames and K-line frames into it,
    /// hands it a K-line initialisation's result, the time its queued request went on the
    /// line, an ECU's response-pending (ISO 14230-3 NRC 0x78) and an exchange's failure,
    /// and runs its and the tap's timeouts. Returns when to be called next at the latest
    /// (new host bytes, frames or edges may come sooner).
    pub fn poll(&mut self, interp: &mut Interpreter, now: Instant) -> Option<Instant> {
        for _ in 0..FRAMES_PER_POLL {
            let Some((at, f)) = self.bus.port_mut().receive_at(now) else {
                break;
            };
            interp.on_frame(RxFrame::Can(f), at.min(now), self);
        }
        let mut kline_at = None;
        if let Some(k) = &mut self.kline {
            kline_at = k.service(now);
            // A K-line initialisation ended: the interpreter sends its request now.
            if let Some(result) = k.take_init_result() {
                interp.on_bus_init(result, now, self);
            }
        }
        // The queued K-line request went on the line: its response timeout starts.
        if let Some(at) = self.kline.as_mut().and_then(|k| k.take_request_sent()) {
            interp.on_request_sent(at);
        }
        for _ in 0..crate::kline_bus::RX_FRAMES {
            let Some(f) = self.kline.as_mut().and_then(|k| k.next_frame()) else {
                break;
            };
            interp.on_frame(RxFrame::NonCan(&f), now, self);
        }
        // An ECU asked for more time (`7F sid 78`, or `7F sid 21` before the repeat): the
        // response timer becomes P2*max (after the frames: another ECU's answer restarts it).
        if let Some(at) = self.kline.as_mut().and_then(|k| k.take_response_pending()) {
            interp.on_response_pending(at);
        }
        if let Some(fault) = self.kline.as_mut().and_then(|k| k.take_request_failure()) {
            interp.on_request_failed(fault, now, self);
        }
        if interp.poll_at().is_some_and(|t| t <= now) {
            interp.poll(now, self);
        }
        if self.tap.poll_at().is_some_and(|t| t <= now) {
            self.tap.on_timeout(now);
        }
        [
            interp.poll_at(),
            self.bus.port().poll_at(),
            self.tap.poll_at(),
            kline_at,
        ]
        .into_iter()
        .flatten()
        .min()
    }
}

/// The dongle application for up to `N` cylinders, on CAN port `P` and K-line port `K`
/// (none by default).
#[derive(Debug)]
pub struct Dongle<P, const N: usize, K = NoKLine> {
    interp: Interpreter,
    env: Env<P, K, Tap<N>>,
}

/// Received CAN frames handled per [`Dongle::poll`] call, so one call stays short.
pub const FRAMES_PER_POLL: usize = 16;

impl<P: CanPort, const N: usize> Dongle<P, N> {
    /// A CAN-only dongle on `port` with a configured misfire monitor; the power-on banner is
    /// queued.
    pub fn new(port: P, monitor: Monitor<N>) -> Self {
        Self::build(port, None, monitor)
    }
}

impl<P: CanPort, const N: usize, K: KLinePort> Dongle<P, N, K> {
    /// A dongle with a CAN port and a K-line port; the power-on banner is queued.
    pub fn with_kline(port: P, kline: K, monitor: Monitor<N>) -> Self {
        Self::build(port, Some(KLineObdBus::new(kline)), monitor)
    }

    fn build(port: P, kline: Option<KLineObdBus<K>>, monitor: Monitor<N>) -> Self {
        let mut interp = Interpreter::new();
        interp.power_on();
        Dongle {
            interp,
            env: Env {
                bus: CanObdBus::new(port),
                kline,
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

    /// Moves received frames into the interpreter and runs its timeouts ([`Env::poll`]).
    /// Returns when to be called next at the latest (new host bytes, frames or edges may
    /// come sooner).
    pub fn poll(&mut self, now: Instant) -> Option<Instant> {
        self.env.poll(&mut self.interp, now)
    }

    /// A supply brown-out (ELM327 data sheet, low-voltage reset): `LV RESET`, every
    /// setting back to its default.
    pub fn brown_out(&mut self) {
        self.interp.brown_out(&mut self.env);
    }

    /// Output for the host link; returns how many bytes were written into `buf`.
    pub fn read_output(&mut self, buf: &mut [u8]) -> usize {
        self.interp.read_output(buf)
    }

    /// A host link rate change (`AT BRD`, `AT Z`), once the output before it has been read:
    /// let those bytes leave the UART, set it to the returned baud rate, then go on
    /// (`Interpreter::take_baud_change`).
    pub fn take_baud_change(&mut self, now: Instant) -> Option<u32> {
        self.interp.take_baud_change(now)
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

    /// The K-line bus, if the board has one.
    pub fn kline(&self) -> Option<&KLineObdBus<K>> {
        self.env.kline.as_ref()
    }

    /// The K-line port, if the board has one (the host tests' virtual clock lives there).
    pub fn kline_port_mut(&mut self) -> Option<&mut K> {
        self.env.kline.as_mut().map(|k| k.port_mut())
    }
}
