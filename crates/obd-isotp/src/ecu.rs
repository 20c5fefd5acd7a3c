//! The ECU side of ISO 15765-4 OBD on CAN: listen on the functional and the own physical
//! request ID, answer from the own response ID (ISO 15765-4 §6.3.2.2).

use obd_wire::{CanFrame, CanId, Instant};

use crate::addressing::Addressing;
use crate::channel::Channel;
use crate::config::Config;
use crate::event::{Event, SendError};
use crate::pci::{Frame, PciType};

/// One emissions-related ECU's ISO-TP endpoint. Functional requests are accepted as single
/// frames only (ISO 15765-2 §9.2.2); physical requests may be segmented, and flow control
/// for our responses arrives on the physical request ID. Responses of up to `N` bytes.
#[derive(Debug)]
pub struct EcuEndpoint<const N: usize> {
    functional_id: CanId,
    response_id: CanId,
    channel: Channel<N, N>,
}

impl<const N: usize> EcuEndpoint<N> {
    /// The endpoint of ECU `ecu` ([`Addressing`] address), or `None` if that scheme has no
    /// IDs for it.
    pub fn new(config: Config, addressing: Addressing, ecu: u8) -> Option<Self> {
        let physical = addressing.physical_request_id(ecu)?;
        let response = addressing.response_id(ecu)?;
        Some(EcuEndpoint {
            functional_id: addressing.functional_request_id(),
            response_id: response,
            channel: Channel::new(config, response, physical),
        })
    }

    /// The ID this ECU answers from.
    pub const fn response_id(&self) -> CanId {
        self.response_id
    }

    /// Handles a frame from the bus (only the functional and own physical request IDs).
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) {
        if frame.id() == self.functional_id {
            let view = Frame::new_unchecked(frame.data());
            if view.check_len().is_ok() && view.pci_type() == Ok(PciType::SingleFrame) {
                self.channel.route(now, frame);
            }
        } else {
            self.channel.on_frame(now, frame);
        }
    }

    /// The last complete request.
    pub fn request(&self) -> Option<&[u8]> {
        self.channel.message()
    }

    /// Starts sending `response` from the response ID.
    pub fn respond(&mut self, response: &[u8]) -> Result<(), SendError> {
        self.channel.send(response)
    }

    /// The next frame to transmit ([`Channel::poll`]).
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        self.channel.poll(now)
    }

    /// Reports that the last frame from [`EcuEndpoint::poll`] is on the bus.
    pub fn on_tx_done(&mut self, now: Instant) {
        self.channel.on_tx_done(now);
    }

    /// When to call [`EcuEndpoint::poll`] next.
    pub fn next_deadline(&self) -> Option<Instant> {
        self.channel.next_deadline()
    }

    /// The next event: a request received, a response sent, or an error.
    pub fn next_event(&mut self) -> Option<Event> {
        self.channel.next_event()
    }
}
