//! What the dongle needs from a board: a CAN controller. The host link is any byte stream
//! the board shell reads and writes ([`crate::Dongle::on_host_bytes`] /
//! [`crate::Dongle::read_output`]); the crank capture hands tooth events to
//! [`crate::Dongle::on_tooth`] through [`crate::crank_queue`].

use obd_wire::{CanFrame, Instant};

/// Why the CAN controller could not send.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanFault {
    /// The transmit mailboxes are full.
    Busy,
    /// No acknowledge, error passive or bus off (ISO 11898-1 §12).
    BusError,
    /// The bit rate is not one the controller can do.
    UnsupportedBitrate,
}

/// A CAN controller (bxCAN on the STM32, the simulated car on QEMU and in tests).
pub trait CanPort {
    /// Configure the bit rate (ISO 15765-4: 500 000 or 250 000 bit/s) and go on the bus.
    fn open(&mut self, bitrate: u32, now: Instant) -> Result<(), CanFault>;
    /// Leave the bus: the transceiver goes silent (standby) and nothing is acknowledged.
    fn close(&mut self);
    /// Queue one frame for transmission.
    fn transmit(&mut self, frame: &CanFrame, now: Instant) -> Result<(), CanFault>;
    /// The next received frame, if one is waiting.
    fn receive(&mut self, now: Instant) -> Option<CanFrame>;
    /// The next received frame with the time its transmission ended, if one is waiting. The
    /// default stamps it `now`; a controller that time-stamps its frames (a simulated bus,
    /// a timestamping CAN controller) gives the frame's own time, so the interpreter's
    /// response timers (ELM327 `AT ST`, ISO 15765-4 P2) run from the frame, not from when
    /// the main loop got to it.
    fn receive_at(&mut self, now: Instant) -> Option<(Instant, CanFrame)> {
        self.receive(now).map(|f| (now, f))
    }
    /// When the port wants to be asked again (a simulated peer's reply time), if ever.
    fn poll_at(&self) -> Option<Instant> {
        None
    }
    /// Supply voltage at OBD pin 16 in millivolts, if the board measures it.
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}
