//! The interpreter's [`ObdBus`] over the board's [`CanPort`]: ISO 15765-4 CAN protocols
//! (ELM327 protocols 6-9 and the user CAN ones). The ELM327 interpreter does the ISO 15765-2
//! framing itself (flow control, PCI display), as the real chip does; this layer only sets the
//! bit rate and moves frames. K-line and J1850 protocols answer `Unsupported`, so the
//! protocol search skips them on a CAN-only board.

use elm327::Protocol;
use elm327::dongle::{BusFault, ObdBus, TxFrame};
use obd_wire::Instant;

use crate::board::{CanFault, CanPort};

/// The CAN side of the dongle.
#[derive(Debug)]
pub struct CanObdBus<P> {
    port: P,
    open_at: Option<u32>,
}

impl<P: CanPort> CanObdBus<P> {
    /// The bus over `port`, closed.
    pub fn new(port: P) -> Self {
        CanObdBus {
            port,
            open_at: None,
        }
    }

    /// The port, for the shell's receive loop.
    pub fn port_mut(&mut self) -> &mut P {
        &mut self.port
    }

    /// The port.
    pub fn port(&self) -> &P {
        &self.port
    }

    fn ensure_open(&mut self, bitrate: u32, now: Instant) -> Result<(), BusFault> {
        if self.open_at == Some(bitrate) {
            return Ok(());
        }
        self.port.close();
        self.port.open(bitrate, now).map_err(fault)?;
        self.open_at = Some(bitrate);
        Ok(())
    }
}

fn fault(f: CanFault) -> BusFault {
    match f {
        CanFault::Busy => BusFault::Busy,
        CanFault::BusError => BusFault::CanError,
        CanFault::UnsupportedBitrate => BusFault::Unsupported,
    }
}

impl<P: CanPort> ObdBus for CanObdBus<P> {
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault> {
        let bitrate = protocol.can_bitrate().ok_or(BusFault::Unsupported)?;
        let TxFrame::Can(frame) = frame else {
            return Err(BusFault::Unsupported);
        };
        self.ensure_open(bitrate, now)?;
        self.port.transmit(&frame, now).map_err(fault)
    }

    fn init(&mut self, protocol: Protocol, now: Instant) -> Result<(), BusFault> {
        let bitrate = protocol.can_bitrate().ok_or(BusFault::Unsupported)?;
        self.ensure_open(bitrate, now)
    }

    fn close(&mut self) {
        self.port.close();
        self.open_at = None;
    }

    fn supply_millivolts(&mut self) -> Option<u32> {
        self.port.supply_millivolts()
    }
}
