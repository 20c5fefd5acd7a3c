//! Test buses for the dongle's K-line tests.

use dongle::{CanFault, CanPort};
use obd_wire::{CanFrame, Instant};

/// A CAN bus with no other node on it: nothing acknowledges, so every transmission fails
/// with an error (ISO 11898-1 §12: ACK error), as on a car without CAN.
#[derive(Debug, Default)]
pub struct NoCanNode {
    /// How many times the dongle opened the controller.
    pub opened: u32,
}

impl CanPort for NoCanNode {
    fn open(&mut self, _bitrate: u32, _now: Instant) -> Result<(), CanFault> {
        self.opened += 1;
        Ok(())
    }
    fn close(&mut self) {}
    fn transmit(&mut self, _frame: &CanFrame, _now: Instant) -> Result<(), CanFault> {
        Err(CanFault::BusError)
    }
    fn receive(&mut self, _now: Instant) -> Option<CanFrame> {
        None
    }
}
