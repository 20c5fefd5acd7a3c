//! bxCAN (PA11 RX, PA12 TX) through an SN65HVD230 as a `dongle::CanPort`, with the
//! transceiver's Rs pin on PB0 (high = standby: receiver off, driver off, nothing
//! acknowledged).
//!
//! Bit timing for the 36 MHz APB1 clock (RM0008 §24.7.7, BTR = SJW | TS2 | TS1 | BRP, each
//! minus one), sample point near ISO 15765-4 / SAE J2284's 87.5 %:
//!
//! | bit rate | BRP | tq/bit | TS1 | TS2 | sample point | BTR |
//! |---|---|---|---|---|---|---|
//! | 500 kbit/s | 4 | 18 | 15 | 2 | 88.9 % | `0x001E_0003` |
//! | 250 kbit/s | 9 | 16 | 13 | 2 | 87.5 % | `0x001C_0008` |
//! | 125 kbit/s | 18 | 16 | 13 | 2 | 87.5 % | `0x001C_0011` |
//! | 50 kbit/s | 45 | 16 | 13 | 2 | 87.5 % | `0x001C_002C` |
//!
//! Filters (RM0008 §24.7.4, 32-bit mask mode, both into FIFO 0): bank 0 accepts 11-bit
//! identifiers 7E8-7EF (mask 7F8), bank 1 29-bit identifiers 18DAF1xx (mask 1FFFFF00), the
//! ISO 15765-4 §6.3.2 physical response identifiers to the tester F1.

use bxcan::filter::Mask32;
use bxcan::{ExtendedId, Fifo, Frame, Id, StandardId};
use core::sync::atomic::{AtomicU32, Ordering};
use dongle::{CanFault, CanPort};
use obd_wire::{CanFrame, CanId, Duration, Instant};
use stm32f1xx_hal::can::Can;
use stm32f1xx_hal::gpio::{Output, PB0, PushPull};
use stm32f1xx_hal::pac;

use crate::clock;

/// The HAL's CAN peripheral wrapper under bxcan's driver.
pub type BxCan = bxcan::Can<Can<pac::CAN>>;

/// Received frames lost because FIFO 0 overflowed (three frames deep).
pub static RX_OVERRUNS: AtomicU32 = AtomicU32::new(0);

/// Queued frames pushed out of the mailboxes by a higher-priority one.
pub static TX_REPLACED: AtomicU32 = AtomicU32::new(0);

/// How long `open` waits for the controller to synchronise on the bus (11 recessive bits;
/// a bus held dominant never lets it).
const SYNC_TIMEOUT: Duration = Duration::from_millis(5);

/// The BTR value for `bitrate` on the 36 MHz APB1 clock, per the table above
/// (`dongle::bxcan_timing`, checked by host tests).
pub fn bit_timing(bitrate: u32) -> Option<u32> {
    dongle::bxcan_timing::btr(bitrate)
}

/// The board's CAN port.
pub struct BxCanPort {
    can: BxCan,
    standby: PB0<Output<PushPull>>,
    open: bool,
}

impl BxCanPort {
    /// Takes the (disabled) controller and the standby pin, installs the filters and leaves
    /// the transceiver in standby.
    pub fn new(mut can: BxCan, mut standby: PB0<Output<PushPull>>) -> Self {
        standby.set_high();
        {
            let mut filters = can.modify_filters();
            if let (Some(id), Some(mask)) = (StandardId::new(0x7E8), StandardId::new(0x7F8)) {
                filters.enable_bank(0, Fifo::Fifo0, Mask32::frames_with_std_id(id, mask));
            }
            if let (Some(id), Some(mask)) =
                (ExtendedId::new(0x18DA_F100), ExtendedId::new(0x1FFF_FF00))
            {
                filters.enable_bank(1, Fifo::Fifo0, Mask32::frames_with_ext_id(id, mask));
            }
        }
        BxCanPort {
            can,
            standby,
            open: false,
        }
    }

    fn bus_error(&self) -> bool {
        // SAFETY: a read of CAN1's error status register, no side effects.
        let esr = unsafe { &*pac::CAN::ptr() }.esr().read();
        esr.boff().bit_is_set() || esr.epvf().bit_is_set()
    }
}

/// Puts the controller into initialisation mode (it stops taking part in the bus; its TX
/// pin goes recessive) without the driver: the panic path's CAN half, with PB0 set high.
pub fn force_idle() {
    // SAFETY: single register writes to CAN1 and GPIOB from the panic path, where no other
    // code runs any more.
    let (can, gpiob) = unsafe { (&*pac::CAN::ptr(), &*pac::GPIOB::ptr()) };
    gpiob.bsrr().write(|w| w.bs0().set_bit());
    can.mcr().modify(|_, w| w.inrq().set_bit());
}

fn to_bxcan(f: &CanFrame) -> Option<Frame> {
    let id: Id = match f.id() {
        CanId::Standard(id) => StandardId::new(id)?.into(),
        CanId::Extended(id) => ExtendedId::new(id)?.into(),
    };
    let data = bxcan::Data::new(f.data())?;
    Some(Frame::new_data(id, data))
}

fn from_bxcan(f: &Frame) -> Option<CanFrame> {
    let id = match f.id() {
        Id::Standard(id) => CanId::standard(id.as_raw())?,
        Id::Extended(id) => CanId::extended(id.as_raw())?,
    };
    // Remote frames carry no data; OBD never uses them.
    let data = f.data()?;
    CanFrame::new(id, data).ok()
}

impl CanPort for BxCanPort {
    fn open(&mut self, bitrate: u32, _now: Instant) -> Result<(), CanFault> {
        let btr = bit_timing(bitrate).ok_or(CanFault::UnsupportedBitrate)?;
        self.can
            .modify_config()
            .set_bit_timing(btr)
            .set_loopback(false)
            .set_silent(false)
            .set_automatic_retransmit(true)
            .leave_disabled();
        self.standby.set_low();
        let until = clock::now() + SYNC_TIMEOUT;
        loop {
            if self.can.enable_non_blocking().is_ok() {
                self.open = true;
                return Ok(());
            }
            if clock::now() >= until {
                self.close();
                return Err(CanFault::BusError);
            }
        }
    }

    fn close(&mut self) {
        for m in [
            bxcan::Mailbox::Mailbox0,
            bxcan::Mailbox::Mailbox1,
            bxcan::Mailbox::Mailbox2,
        ] {
            self.can.abort(m);
        }
        self.can.modify_config().leave_disabled();
        self.standby.set_high();
        self.open = false;
    }

    fn transmit(&mut self, frame: &CanFrame, _now: Instant) -> Result<(), CanFault> {
        if !self.open || self.bus_error() {
            // Error passive or bus off: nobody acknowledges (ISO 11898-1 §12).
            return Err(CanFault::BusError);
        }
        let f = to_bxcan(frame).ok_or(CanFault::BusError)?;
        match self.can.transmit(&f) {
            Ok(status) => {
                // This frame is queued; a lower-priority one it pushed out of the full
                // mailboxes is lost and counted.
                if status.dequeued_frame().is_some() {
                    let n = TX_REPLACED.load(Ordering::Relaxed);
                    TX_REPLACED.store(n.saturating_add(1), Ordering::Relaxed);
                }
                Ok(())
            }
            Err(nb::Error::WouldBlock) => Err(CanFault::Busy),
            Err(nb::Error::Other(never)) => match never {},
        }
    }

    fn receive(&mut self, _now: Instant) -> Option<CanFrame> {
        if !self.open {
            return None;
        }
        for _ in 0..4 {
            match self.can.receive() {
                Ok(f) => {
                    if let Some(f) = from_bxcan(&f) {
                        return Some(f);
                    }
                }
                Err(nb::Error::WouldBlock) => return None,
                Err(nb::Error::Other(_overrun)) => {
                    let n = RX_OVERRUNS.load(Ordering::Relaxed);
                    RX_OVERRUNS.store(n.saturating_add(1), Ordering::Relaxed);
                }
            }
        }
        None
    }
}
