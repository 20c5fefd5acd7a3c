//! The simulated car as a [`CanPort`]: an engine ECU at 7E0/7E8 (ISO 15765-4 11-bit) behind
//! the ISO 15765-2 ECU endpoint of `obd-isotp`, answering after a realistic delay.

use heapless::Deque;
use obd_isotp::{Addressing, Config, EcuEndpoint, Event};
use obd_wire::{CanFrame, Duration, Instant};

use super::server::{EngineState, respond};
use crate::board::{CanFault, CanPort};

/// The car's only bus: 500 kbit/s, 11-bit identifiers.
pub const BITRATE: u32 = 500_000;
/// Time from the end of a request to the ECU's first response frame (a few ms on real
/// engine ECUs; ISO 15765-4 allows up to P2CAN = 50 ms).
pub const RESPONSE_DELAY: Duration = Duration::from_millis(8);
/// One 8-byte 11-bit frame at 500 kbit/s is about 0.25 ms on the wire.
pub const FRAME_TIME: Duration = Duration::from_micros(250);

/// The simulated car.
#[derive(Debug)]
pub struct SimCar {
    ecu: EcuEndpoint<32>,
    /// The engine's values and DTC memory.
    pub state: EngineState,
    open: Option<u32>,
    answer_at: Option<Instant>,
    next_frame_at: Instant,
    rx: Deque<CanFrame, 16>,
}

impl Default for SimCar {
    fn default() -> Self {
        Self::new()
    }
}

impl SimCar {
    /// A car with the default engine state (P0303 stored).
    pub fn new() -> Self {
        let ecu = EcuEndpoint::new(Config::OBD, Addressing::Standard11, 0)
            .expect("11-bit addressing has ECU 0 (7E0/7E8)");
        SimCar {
            ecu,
            state: EngineState::default(),
            open: None,
            answer_at: None,
            next_frame_at: Instant::ZERO,
            rx: Deque::new(),
        }
    }

    fn run(&mut self, now: Instant) {
        while let Some(ev) = self.ecu.next_event() {
            if let Event::Received { .. } = ev {
                self.answer_at = Some(now + RESPONSE_DELAY);
            }
        }
        if self.answer_at.is_some_and(|t| t <= now) {
            self.answer_at = None;
            let req: heapless::Vec<u8, 32> = self
                .ecu
                .request()
                .map(|r| r.iter().copied().collect())
                .unwrap_or_default();
            if let Some(resp) = respond(&mut self.state, &req) {
                let _ = self.ecu.respond(&resp);
            }
        }
        while now >= self.next_frame_at && !self.rx.is_full() {
            let Some(f) = self.ecu.poll(now) else { break };
            self.ecu.on_tx_done(now);
            let _ = self.rx.push_back(f);
            self.next_frame_at = now + FRAME_TIME;
        }
    }
}

impl CanPort for SimCar {
    fn open(&mut self, bitrate: u32, _now: Instant) -> Result<(), CanFault> {
        match bitrate {
            500_000 | 250_000 | 125_000 | 50_000 => {
                self.open = Some(bitrate);
                Ok(())
            }
            _ => Err(CanFault::UnsupportedBitrate),
        }
    }

    fn close(&mut self) {
        self.open = None;
        self.rx.clear();
    }

    fn transmit(&mut self, frame: &CanFrame, now: Instant) -> Result<(), CanFault> {
        match self.open {
            // At the wrong bit rate nobody acknowledges: the controller reports an error.
            Some(BITRATE) => {}
            Some(_) => return Err(CanFault::BusError),
            None => return Err(CanFault::BusError),
        }
        self.ecu.on_frame(now, frame);
        self.run(now);
        Ok(())
    }

    fn receive(&mut self, now: Instant) -> Option<CanFrame> {
        self.run(now);
        self.rx.pop_front()
    }

    fn poll_at(&self) -> Option<Instant> {
        let ecu = self.ecu.next_deadline();
        [
            self.answer_at,
            ecu,
            (!self.rx.is_empty()).then_some(self.next_frame_at),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    fn supply_millivolts(&mut self) -> Option<u32> {
        Some(13_900)
    }
}
