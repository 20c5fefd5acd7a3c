//! What the interpreter needs from the vehicle bus: the caller's side of the sans-IO split.

use obd_wire::{CanFrame, Instant};

use crate::protocol::Protocol;

/// A frame the interpreter asks the bus to send.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TxFrame<'a> {
    /// A CAN frame (request with PCI byte and padding, or a flow control frame).
    Can(CanFrame),
    /// A J1850 / K-line message: header bytes and data; the bus appends the check byte.
    NonCan(&'a [u8]),
}

/// A frame the bus received, handed to [`Interpreter::on_frame`](super::Interpreter::on_frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RxFrame<'a> {
    /// A CAN frame as received.
    Can(CanFrame),
    /// A whole J1850 / K-line message: header bytes, data, check byte.
    NonCan(&'a [u8]),
}

/// Why the bus could not do what was asked; each maps onto an ELM327 error message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusFault {
    /// This hardware does not have the protocol (the search skips it).
    Unsupported,
    /// The K-line initialisation got no (or a wrong) answer: `BUS INIT: ...ERROR`.
    InitFailed,
    /// The CAN controller could not send (no acknowledge, bus off): `CAN ERROR`.
    CanError,
    /// The bus is too busy to send: `BUS BUSY`.
    Busy,
    /// A wiring or voltage fault: `BUS ERROR`.
    Wiring,
    /// What was sent did not read back on the line: `FB ERROR`.
    Feedback,
}

/// The vehicle bus as the interpreter sees it. Calls return at once: the bus queues the
/// frame; received frames come back later through `Interpreter::on_frame`.
pub trait ObdBus {
    /// Queue `frame` on `protocol`'s bus.
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault>;

    /// Initialise a K-line / J1850 protocol before its first request (ISO 9141-2 5-baud
    /// init, ISO 14230-2 fast init). Returns once the bus is initialised or failed.
    fn init(&mut self, protocol: Protocol, now: Instant) -> Result<(), BusFault>;

    /// Close the protocol (`AT PC`, a protocol change, a reset).
    fn close(&mut self);

    /// The supply voltage at the OBD connector (pin 16) in millivolts, for `AT RV`.
    fn supply_millivolts(&mut self) -> Option<u32>;
}
