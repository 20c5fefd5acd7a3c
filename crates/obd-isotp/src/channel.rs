//! A full-duplex ISO-TP channel: one [`Sender`] and one [`Receiver`] on a CAN ID pair
//! (ISO 15765-2 §9.8.3, Table 23, full-duplex column).

use obd_wire::{CanFrame, CanId, Instant};

use crate::config::Config;
use crate::event::{Event, SendError};
use crate::pci::{Frame, PciType};
use crate::receiver::Receiver;
use crate::sender::Sender;

/// Sends on `tx_id`, receives on `rx_id`; flow control frames on `rx_id` go to the sender,
/// SF / FF / CF to the receiver, and the receiver's flow control goes out on `tx_id`.
/// `TX` and `RX` are the two message buffer sizes.
#[derive(Debug)]
pub struct Channel<const TX: usize, const RX: usize> {
    rx_id: CanId,
    sender: Sender<TX>,
    receiver: Receiver<RX>,
    /// True if the last frame from `poll` was the receiver's flow control.
    last_was_fc: bool,
}

impl<const TX: usize, const RX: usize> Channel<TX, RX> {
    /// A channel transmitting on `tx_id` and listening on `rx_id`.
    pub fn new(config: Config, tx_id: CanId, rx_id: CanId) -> Self {
        Channel {
            rx_id,
            sender: Sender::new(config, tx_id),
            receiver: Receiver::new(config, tx_id),
            last_was_fc: false,
        }
    }

    /// The CAN ID this channel listens on.
    pub const fn rx_id(&self) -> CanId {
        self.rx_id
    }

    /// The sending half.
    pub fn sender(&mut self) -> &mut Sender<TX> {
        &mut self.sender
    }

    /// The receiving half.
    pub fn receiver(&mut self) -> &mut Receiver<RX> {
        &mut self.receiver
    }

    /// Starts sending `payload` ([`Sender::send`]).
    pub fn send(&mut self, payload: &[u8]) -> Result<(), SendError> {
        self.sender.send(payload)
    }

    /// The last received message ([`Receiver::message`]).
    pub fn message(&self) -> Option<&[u8]> {
        self.receiver.message()
    }

    /// Routes a frame: ignored unless its ID is `rx_id`; FC to the sender, the rest to
    /// the receiver.
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) {
        if frame.id() != self.rx_id {
            return;
        }
        self.route(now, frame);
    }

    /// Like [`Channel::on_frame`] without the ID check (for frames the caller has already
    /// matched, e.g. a functional request ID).
    pub fn route(&mut self, now: Instant, frame: &CanFrame) {
        let view = Frame::new_unchecked(frame.data());
        let is_fc = view.check_len().is_ok() && view.pci_type() == Ok(PciType::FlowControl);
        if is_fc {
            self.sender.on_frame(now, frame);
        } else {
            self.receiver.on_frame(now, frame);
        }
    }

    /// The next frame to transmit: the receiver's flow control first, then the sender's.
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        if let Some(fc) = self.receiver.poll(now) {
            self.last_was_fc = true;
            return Some(fc);
        }
        let frame = self.sender.poll(now);
        if frame.is_some() {
            self.last_was_fc = false;
        }
        frame
    }

    /// Reports that the last frame from [`Channel::poll`] is on the bus (only needed with
    /// [`Config::tx_confirm`]); it is routed to the half that produced that frame.
    pub fn on_tx_done(&mut self, now: Instant) {
        if self.last_was_fc {
            self.receiver.on_tx_done(now);
        } else {
            self.sender.on_tx_done(now);
        }
    }

    /// The earlier of the two halves' deadlines.
    pub fn next_deadline(&self) -> Option<Instant> {
        match (self.receiver.next_deadline(), self.sender.next_deadline()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The next event of either half (receiver first).
    pub fn next_event(&mut self) -> Option<Event> {
        self.receiver
            .next_event()
            .or_else(|| self.sender.next_event())
    }
}
