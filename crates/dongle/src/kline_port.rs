//! What the dongle needs from a board for the K-line (ISO 9141-2 §5.1 / ISO 14230-1 single
//! wire, half duplex): a UART at 10400 baud whose TX pin can be switched to GPIO for the
//! 5-baud address and the fast-init wake-up pattern, a receiver that time-stamps every byte
//! (its own echo included), and the clock the board keeps.
//!
//! The port performs the `obd_kline::LineAction`s the tester core returns; the tester
//! decides *when* (it asks to be polled at the end of every drive or byte). A port may also
//! place each level change `hold` after the previous one on its own time base (a timer-driven
//! pin, a simulated line), so that a late poll does not stretch the pattern.

use obd_kline::LineLevel;
use obd_wire::{Duration, Instant};

/// A K-line transceiver on a UART with GPIO control of its TX pin (L9637D on USART2 of the
/// STM32F103 board, the simulated line in host tests).
pub trait KLinePort {
    /// Now, on the port's clock (the board's monotonic clock, or a virtual one): the time
    /// callers pass to the K-line bus, which never reads a clock itself.
    fn now(&mut self) -> Instant;
    /// Set the UART to `baud` (ISO 9141-2 §5.2 / ISO 14230-4 §4.2: 10400).
    fn set_baud(&mut self, baud: u32);
    /// Take the TX pin from the UART and drive the line to `level` as a GPIO until the next
    /// `drive` or [`release`](Self::release): one run of the 5-baud address
    /// (ISO 9141-2 §5.2.2) or half of the fast-init wake-up (ISO 14230-2 §5.2.4.2.3). The
    /// tester holds the level for `hold` (it asks to be polled then); a port that times its
    /// own edges may place the next one `hold` after this one, however late it is called.
    fn drive(&mut self, level: LineLevel, hold: Duration);
    /// Give the TX pin back to the UART: the line returns to the idle (recessive high) level
    /// through its pull-up.
    fn release(&mut self);
    /// Start transmitting one byte now (the transceiver echoes it back to the receiver).
    fn send(&mut self, byte: u8);
    /// The oldest received byte with the time its stop bit ended, if any.
    fn receive(&mut self) -> Option<(Instant, u8)>;
    /// Block until `deadline` on the port's clock, or until a byte has been received,
    /// whichever comes first (it may also return early; callers loop).
    fn wait_until(&mut self, deadline: Instant);
}

/// The K-line type of a board that has no K-line (the QEMU image): it has no values, so a
/// `Dongle` with it never holds a K-line bus and every K-line protocol answers
/// `Unsupported` (the protocol search skips them).
#[derive(Debug)]
pub enum NoKLine {}

impl KLinePort for NoKLine {
    fn now(&mut self) -> Instant {
        match *self {}
    }
    fn set_baud(&mut self, _baud: u32) {
        match *self {}
    }
    fn drive(&mut self, _level: LineLevel, _hold: Duration) {
        match *self {}
    }
    fn release(&mut self) {
        match *self {}
    }
    fn send(&mut self, _byte: u8) {
        match *self {}
    }
    fn receive(&mut self) -> Option<(Instant, u8)> {
        match *self {}
    }
    fn wait_until(&mut self, _deadline: Instant) {
        match *self {}
    }
}
