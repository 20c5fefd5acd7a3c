//! The simulated vehicle (`ecu-sim`) as the dongle application's hardware: its CAN bus as
//! a [`CanPort`] ([`SimCanPort`]) and its K-line as a [`KLinePort`] ([`SimKLinePort`]),
//! both on the vehicle's clock, real or virtual. The two ports and the misfire tap
//! ([`super::sim_tap::SimTap`]) share the car ([`SharedBuses`]): the tap reads the engine
//! behind whichever bus the car speaks on.
//!
//! CAN (ISO 15765-4): a frame goes on the bus at the bit rate the dongle opened (an ECU
//! hears nothing at the wrong rate, ISO 15765-4 §6.3); frames come back at the end of their
//! transmission. K-line (ISO 9141-2 §5.1, ISO 14230-1): bytes at the UART's baud rate with
//! the half-duplex echo, each time-stamped with the end of its stop bit; the levels of the
//! 5-baud address and the fast-init wake-up are timed on the line, each edge `hold` after
//! the one before it, as a timer-driven pin makes them, even when the host thread comes late
//! (the wake-up's TiniL must hold 25 ms ± 1 ms, ISO 14230-2 §5.2.4.2.3).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};

use dongle::{CanFault, CanPort, KLinePort};
use ecu_sim::Clock;
use ecu_sim::can_bus::SimCan;
use ecu_sim::kline_bus::{KByte, SimKLine};
use ecu_sim::truck::SimJ1939Bus;
use obd_kline::LineLevel;
use obd_wire::{CanFrame, Duration, Instant};

/// The supply voltage the simulated car shows at pin 16 (`AT RV`), millivolts.
pub const SUPPLY_MV: u32 = 13_800;

/// The simulated car's two buses.
pub struct Buses {
    /// Its CAN bus (ECUs present when the car speaks a CAN protocol).
    pub can: SimCan,
    /// Its K-line (ECUs present when the car speaks a K-line protocol).
    pub kline: SimKLine,
    /// The J1939 truck's bus, which replaces the CAN bus when present.
    pub truck: Option<SimJ1939Bus>,
}

impl Buses {
    fn can_recv(&mut self, deadline: Instant) -> Option<ecu_sim::can_bus::Received> {
        match &mut self.truck {
            Some(t) => t.recv(deadline),
            None => self.can.recv(deadline),
        }
    }
}

/// The car's buses, shared by the dongle's ports and its tap (one thread at a time).
#[derive(Clone)]
pub struct SharedBuses(Arc<Mutex<Buses>>);

impl SharedBuses {
    /// The buses of `vehicle`, and the clock they run on.
    pub fn new(vehicle: ecu_sim::SimVehicle) -> (Self, Arc<dyn Clock + Send + Sync>) {
        let clock = vehicle.clock().clone();
        let (can, kline) = vehicle.into_buses();
        (
            SharedBuses(Arc::new(Mutex::new(Buses {
                can,
                kline,
                truck: None,
            }))),
            clock,
        )
    }

    /// The simulated truck's bus in place of `vehicle`'s CAN bus (the two share the
    /// vehicle's clock); `vehicle`'s K-line stays, without ECUs when it is a CAN car.
    pub fn with_truck(
        vehicle: ecu_sim::SimVehicle,
        truck: impl FnOnce(Arc<dyn Clock + Send + Sync>) -> SimJ1939Bus,
    ) -> (Self, Arc<dyn Clock + Send + Sync>) {
        let (buses, clock) = Self::new(vehicle);
        buses.lock().truck = Some(truck(clock.clone()));
        (buses, clock)
    }

    /// The buses, for one call (a thread that panicked left them usable).
    pub fn lock(&self) -> MutexGuard<'_, Buses> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The simulated CAN bus as the dongle's CAN controller.
pub struct SimCanPort {
    buses: SharedBuses,
    /// A frame [`wait_until`](Self::wait_until) received, for the next `receive`, with the
    /// end of its transmission.
    rx: Option<(Instant, CanFrame)>,
}

impl SimCanPort {
    /// The CAN controller on `buses`' CAN bus.
    pub fn new(buses: SharedBuses) -> Self {
        SimCanPort { buses, rx: None }
    }

    /// Waits on the bus clock until `deadline` or until a frame has been received (kept
    /// for the next [`CanPort::receive`]), whichever comes first; the clock then stands at
    /// the end of that frame.
    pub fn wait_until(&mut self, deadline: Instant) {
        if self.rx.is_some() {
            return;
        }
        let mut b = self.buses.lock();
        if let Some(r) = b.can_recv(deadline) {
            b.can.clock().wait_until(r.at);
            self.rx = Some((r.at, r.frame));
        }
    }
}

impl CanPort for SimCanPort {
    fn open(&mut self, bitrate: u32, _now: Instant) -> Result<(), CanFault> {
        let mut b = self.buses.lock();
        match &mut b.truck {
            Some(t) => t.set_tester_bitrate(bitrate),
            None => b.can.set_tester_bitrate(bitrate),
        }
        Ok(())
    }

    fn close(&mut self) {
        self.rx = None;
    }

    fn transmit(&mut self, frame: &CanFrame, _now: Instant) -> Result<(), CanFault> {
        let mut b = self.buses.lock();
        match &mut b.truck {
            Some(t) => t.send(*frame),
            None => b.can.send(*frame),
        }
        .map_err(|_| CanFault::BusError)
    }

    fn receive(&mut self, now: Instant) -> Option<CanFrame> {
        self.receive_at(now).map(|(_, f)| f)
    }

    /// The frame with the end of its transmission: frames that ended while the host wrote
    /// its serial output keep their own time.
    fn receive_at(&mut self, now: Instant) -> Option<(Instant, CanFrame)> {
        if let Some(r) = self.rx.take() {
            return Some(r);
        }
        self.buses
            .lock()
            .can_recv(now)
            .map(|r| (r.at.min(now), r.frame))
    }

    fn supply_millivolts(&mut self) -> Option<u32> {
        Some(SUPPLY_MV)
    }
}

/// The simulated K-line as the dongle's K-line transceiver.
pub struct SimKLinePort {
    buses: SharedBuses,
    clock: Arc<dyn Clock + Send + Sync>,
    /// Bytes [`KLinePort::wait_until`] received, for `receive`.
    rx: VecDeque<KByte>,
    /// While the tester holds a level: when its next edge is due.
    edge_due: Option<Instant>,
}

impl SimKLinePort {
    /// The K-line transceiver on `buses`' K-line, on `clock`.
    pub fn new(buses: SharedBuses, clock: Arc<dyn Clock + Send + Sync>) -> Self {
        SimKLinePort {
            buses,
            clock,
            rx: VecDeque::new(),
            edge_due: None,
        }
    }

    /// Where the next level change belongs on the line: the due time of the level held
    /// last, if that has passed; else now.
    fn edge_at(&self) -> Instant {
        let now = self.clock.now();
        self.edge_due.filter(|due| *due <= now).unwrap_or(now)
    }
}

impl KLinePort for SimKLinePort {
    fn now(&mut self) -> Instant {
        self.clock.now()
    }

    fn set_baud(&mut self, baud: u32) {
        self.buses.lock().kline.set_baud(baud);
    }

    fn drive(&mut self, level: LineLevel, hold: Duration) {
        let at = self.edge_at();
        self.buses
            .lock()
            .kline
            .set_break_at(level == LineLevel::Low, at);
        self.edge_due = Some(at + hold);
    }

    fn release(&mut self) {
        let at = self.edge_at();
        self.edge_due = None;
        self.buses.lock().kline.set_break_at(false, at);
    }

    fn send(&mut self, byte: u8) {
        self.buses.lock().kline.write(&[byte]);
    }

    fn receive(&mut self) -> Option<(Instant, u8)> {
        let b = match self.rx.pop_front() {
            Some(b) => b,
            None => {
                let now = self.clock.now();
                self.buses.lock().kline.read(now)?
            }
        };
        Some((b.at, b.byte))
    }

    fn wait_until(&mut self, deadline: Instant) {
        if !self.rx.is_empty() {
            return;
        }
        if let Some(b) = self.buses.lock().kline.read(deadline) {
            self.rx.push_back(b);
        }
    }
}
