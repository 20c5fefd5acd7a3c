//! The tester side of one ISO 15765-4 OBD request: one functional or physical request,
//! responses from several ECUs reassembled separately, P2CAN / P2*CAN response timing
//! (ISO 15765-4 §6.3.2, SAE J1979 §5.2 timing).

use heapless::Vec;
use obd_wire::{CanFrame, CanId, Instant};

use crate::addressing::Addressing;
use crate::config::Config;
use crate::event::{Error, Event, SendError};
use crate::receiver::Receiver;
use crate::sender::Sender;
use crate::timing::{P2_CAN, P2_STAR_CAN};

/// Largest request this machine sends: one CAN FD single frame, or a short multi-frame
/// physical request. SAE J1979 requests are at most 7 bytes.
pub const REQUEST_MAX: usize = 64;

/// Negative response service ID (ISO 14229-1 / SAE J1979 §7.1.5).
pub const NEGATIVE_RESPONSE: u8 = 0x7F;
/// NRC requestCorrectlyReceived-ResponsePending (SAE J1979, ISO 15765-4 P2*CAN).
pub const NRC_RESPONSE_PENDING: u8 = 0x78;

/// Who the request goes to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// All OBD ECUs (functional ID 0x7DF / 0x18DB33F1); single frame only.
    Functional,
    /// One ECU by its address ([`Addressing`]); only its responses are accepted.
    Physical(u8),
}

/// Why a request could not be started or sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RequestError {
    /// The request could not be queued.
    Send(SendError),
    /// The request's own transfer failed (e.g. N_As, N_Bs, FC.OVFLW on a physical request).
    Transfer(Error),
    /// The physical target has no ID in this addressing scheme (11-bit index above 7).
    NoSuchEcu(u8),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SlotState {
    /// Frames arrive; no final response yet.
    Open,
    /// The ECU answered 0x7F xx 0x78 and owes a final response within P2*CAN.
    Pending,
    /// A final response is in the receiver's buffer.
    Done,
}

#[derive(Debug)]
struct Slot<const N: usize> {
    ecu: u8,
    response_id: CanId,
    receiver: Receiver<N>,
    state: SlotState,
    /// End of P2*CAN after this ECU's last response-pending.
    pending_until: Instant,
    error: Option<Error>,
}

/// One ECU's answer to the request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EcuResponse<'a> {
    /// The ECU address ([`Addressing`]).
    pub ecu: u8,
    /// The CAN ID it answered on.
    pub response_id: CanId,
    /// The final response message, or the error that ended its last reception when no
    /// final response arrived.
    pub result: Result<&'a [u8], Error>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Sending,
    Waiting { deadline: Instant },
    Finished,
}

/// One OBD request and its responses from up to `E` ECUs of up to `N` bytes each.
///
/// The request is sent at the first [`ObdRequest::poll`]. After it is sent the machine
/// waits P2CAN (50 ms) after the request, and after every frame received, for further
/// responses; a response-pending NRC 0x78 extends that ECU's wait to P2*CAN (5 s). Each ECU
/// gets its own [`Receiver`], whose flow control goes to that ECU's physical request ID
/// (also after a functional request, ISO 15765-4 §6.3.2.2). Frames from a `E+1`-th ECU are
/// counted in [`ObdRequest::ignored_frames`].
#[derive(Debug)]
pub struct ObdRequest<const E: usize, const N: usize> {
    config: Config,
    addressing: Addressing,
    target: Target,
    sender: Sender<REQUEST_MAX>,
    slots: Vec<Slot<N>, E>,
    phase: Phase,
    failure: Option<RequestError>,
    ignored: u32,
    /// The request's service ID, to match response-pending NRCs against.
    sid: u8,
    /// Which slot produced the last frame from `poll` (`None`: the request sender).
    last_tx: Option<usize>,
    /// ECUs whose final responses end the window early ([`ObdRequest::expect`]).
    expected: Vec<u8, E>,
}

impl<const E: usize, const N: usize> ObdRequest<E, N> {
    /// Prepares `payload` (e.g. `[0x01, 0x00]`) for `target`. Functional requests must fit
    /// one single frame (ISO 15765-4 §6.3.2.2).
    pub fn new(
        config: Config,
        addressing: Addressing,
        target: Target,
        payload: &[u8],
    ) -> Result<Self, RequestError> {
        let (tx_id, functional) = match target {
            Target::Functional => (addressing.functional_request_id(), true),
            Target::Physical(ecu) => (
                addressing
                    .physical_request_id(ecu)
                    .ok_or(RequestError::NoSuchEcu(ecu))?,
                false,
            ),
        };
        let mut sender = Sender::new(config, tx_id);
        let queued = if functional {
            sender.send_functional(payload)
        } else {
            sender.send(payload)
        };
        queued.map_err(RequestError::Send)?;
        Ok(ObdRequest {
            config,
            addressing,
            target,
            sender,
            slots: Vec::new(),
            phase: Phase::Sending,
            failure: None,
            ignored: 0,
            sid: payload.first().copied().unwrap_or(0),
            last_tx: None,
            expected: Vec::new(),
        })
    }

    /// Close the response window as soon as each of `ecus` (addresses as
    /// [`Addressing::ecu_of_response`] gives them) has sent its final response, no other
    /// ECU's reception is in progress and none owes an answer after response-pending,
    /// instead of waiting P2CAN after the last frame for ECUs that may still answer (for a
    /// caller that knows who answers, e.g. from the supported-PID answers). An expected
    /// ECU that stays silent costs the usual window; ECUs beyond `E` are not expected.
    /// An empty list (the default) keeps the full window.
    pub fn expect(&mut self, ecus: &[u8]) {
        self.expected.clear();
        for &e in ecus {
            if !self.expected.contains(&e) {
                let _ = self.expected.push(e);
            }
        }
    }

    /// Every expected ECU has its final response and nothing else is under way.
    fn expected_complete(&self) -> bool {
        !self.expected.is_empty()
            && self.expected.iter().all(|e| {
                self.slots
                    .iter()
                    .any(|s| s.ecu == *e && s.state == SlotState::Done)
            })
            && self
                .slots
                .iter()
                .all(|s| !s.receiver.is_busy() && s.state != SlotState::Pending)
    }

    /// True once the response window has closed (or the request failed).
    pub fn is_finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    /// The request's own failure, if it could not be sent.
    pub fn failure(&self) -> Option<RequestError> {
        self.failure
    }

    /// Frames from ECUs beyond the `E` this machine tracks.
    pub fn ignored_frames(&self) -> u32 {
        self.ignored
    }

    /// The answers so far, one per ECU in order of first frame: its final message, or the
    /// error of its last failed reception. An ECU that only sent response-pending is not
    /// listed (see [`ObdRequest::still_pending`]).
    pub fn responses(&self) -> impl Iterator<Item = EcuResponse<'_>> {
        self.slots.iter().filter_map(|slot| {
            let result = match (slot.state, slot.receiver.message(), slot.error) {
                (SlotState::Done, Some(msg), _) => Ok(msg),
                (_, _, Some(e)) => Err(e),
                _ => return None,
            };
            Some(EcuResponse {
                ecu: slot.ecu,
                response_id: slot.response_id,
                result,
            })
        })
    }

    /// ECUs that sent response-pending (0x78) and never a final response.
    pub fn still_pending(&self) -> impl Iterator<Item = u8> + '_ {
        self.slots
            .iter()
            .filter(|s| s.state == SlotState::Pending)
            .map(|s| s.ecu)
    }

    /// When to call [`ObdRequest::poll`] next.
    pub fn next_deadline(&self) -> Option<Instant> {
        let mut next = match self.phase {
            Phase::Finished => return None,
            Phase::Sending => self.sender.next_deadline(),
            Phase::Waiting { deadline } => Some(self.window_end(deadline)),
        };
        for slot in &self.slots {
            if let Some(d) = slot.receiver.next_deadline() {
                next = Some(next.map_or(d, |n| n.min(d)));
            }
        }
        next
    }

    /// The response window's end: P2CAN after the last frame, or later while an ECU owes a
    /// final response after response-pending (its own P2*CAN).
    fn window_end(&self, deadline: Instant) -> Instant {
        self.slots
            .iter()
            .filter(|s| s.state == SlotState::Pending)
            .map(|s| s.pending_until)
            .fold(deadline, Instant::max)
    }

    /// The next frame to transmit (the request, or a flow control to an ECU); also closes
    /// the response window when its deadline is `<= now` and no reception is in progress.
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        if self.phase == Phase::Sending {
            let out = self.sender.poll(now);
            self.drain_sender(now);
            if out.is_some() {
                self.last_tx = None;
                return out;
            }
        }
        // One frame per call: slots after the one that produced a frame are polled on the
        // next call, which next_deadline() asks for at once.
        let mut out = None;
        let sid = self.sid;
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if out.is_none() {
                out = slot.receiver.poll(now);
                if out.is_some() {
                    self.last_tx = Some(i);
                }
            }
            Self::drain_slot(slot, now, sid);
        }
        if let Phase::Waiting { deadline } = self.phase {
            let busy = self.slots.iter().any(|s| s.receiver.is_busy());
            if (!busy && now >= self.window_end(deadline)) || self.expected_complete() {
                self.phase = Phase::Finished;
            }
        }
        out
    }

    /// Reports that the last frame from [`ObdRequest::poll`] is on the bus (only needed
    /// with [`Config::tx_confirm`]).
    pub fn on_tx_done(&mut self, now: Instant) {
        match self.last_tx {
            None => {
                self.sender.on_tx_done(now);
                self.drain_sender(now);
            }
            Some(i) => {
                if let Some(slot) = self.slots.get_mut(i) {
                    slot.receiver.on_tx_done(now);
                }
            }
        }
    }

    fn drain_sender(&mut self, now: Instant) {
        while let Some(event) = self.sender.next_event() {
            match event {
                Event::Sent => {
                    self.phase = Phase::Waiting {
                        deadline: now + P2_CAN,
                    }
                }
                Event::Error(e) => {
                    self.failure = Some(RequestError::Transfer(e));
                    self.phase = Phase::Finished;
                }
                _ => {}
            }
        }
    }

    fn drain_slot(slot: &mut Slot<N>, now: Instant, sid: u8) {
        while let Some(event) = slot.receiver.next_event() {
            match event {
                Event::Received { .. } => {
                    let msg = slot.receiver.message().unwrap_or(&[]);
                    if msg.len() >= 3
                        && msg[0] == NEGATIVE_RESPONSE
                        && msg[1] == sid
                        && msg[2] == NRC_RESPONSE_PENDING
                    {
                        slot.state = SlotState::Pending;
                        slot.pending_until = now + P2_STAR_CAN;
                    } else {
                        slot.state = SlotState::Done;
                        slot.error = None;
                    }
                }
                Event::Error(Error::UnexpectedPdu) => {}
                Event::Error(e) => slot.error = Some(e),
                _ => {}
            }
        }
    }

    /// Handles a frame from the bus: responses from OBD response IDs (only the target's
    /// after a physical request), flow control for a multi-frame physical request.
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) {
        if self.phase == Phase::Finished {
            return;
        }
        let Some(ecu) = self.addressing.ecu_of_response(frame.id()) else {
            return;
        };
        if let Target::Physical(t) = self.target {
            if t != ecu {
                return;
            }
            if self.phase == Phase::Sending {
                self.sender.on_frame(now, frame);
                self.drain_sender(now);
                return;
            }
        }
        let index = match self.slots.iter().position(|s| s.ecu == ecu) {
            Some(i) => i,
            None => {
                let Some(fc_id) = self.addressing.physical_request_id(ecu) else {
                    return;
                };
                let slot = Slot {
                    ecu,
                    response_id: frame.id(),
                    receiver: Receiver::new(self.config, fc_id),
                    state: SlotState::Open,
                    pending_until: now,
                    error: None,
                };
                if self.slots.push(slot).is_err() {
                    self.ignored = self.ignored.saturating_add(1);
                    return;
                }
                self.slots.len() - 1
            }
        };
        let slot = &mut self.slots[index];
        if slot.state == SlotState::Done {
            return;
        }
        slot.receiver.on_frame(now, frame);
        Self::drain_slot(slot, now, self.sid);
        // Every frame from an ECU keeps the window open for another P2CAN, unless it was
        // the last one expected.
        if let Phase::Waiting { deadline } = self.phase {
            self.phase = if self.expected_complete() {
                Phase::Finished
            } else {
                Phase::Waiting {
                    deadline: deadline.max(now + P2_CAN),
                }
            };
        }
    }
}

#[cfg(test)]
mod expect_tests {
    use super::*;
    use obd_wire::Duration;

    fn frame(id: u16, bytes: &[u8]) -> CanFrame {
        let mut data = [0xAA; 8];
        data[..bytes.len()].copy_from_slice(bytes);
        CanFrame::new(CanId::Standard(id), &data).unwrap()
    }

    fn at(ms: u64) -> Instant {
        Instant(1_000_000) + Duration::from_millis(ms)
    }

    fn sent(expect: &[u8]) -> ObdRequest<8, 64> {
        let mut r = ObdRequest::new(
            Config::OBD,
            Addressing::Standard11,
            Target::Functional,
            &[0x01, 0x0C, 0x0D],
        )
        .unwrap();
        r.expect(expect);
        assert!(r.poll(at(0)).is_some());
        r
    }

    #[test]
    fn the_window_closes_when_every_expected_ecu_answered() {
        let mut r = sent(&[0, 1]);
        r.on_frame(at(5), &frame(0x7E8, &[0x04, 0x41, 0x0C, 0x1A, 0xF8]));
        assert!(!r.is_finished(), "the transmission has not answered yet");
        r.on_frame(at(9), &frame(0x7E9, &[0x03, 0x41, 0x0D, 0x20]));
        assert!(r.is_finished());
        assert_eq!(r.responses().count(), 2);
    }

    #[test]
    fn an_unexpected_reception_in_progress_keeps_it_open() {
        let mut r = sent(&[0]);
        r.on_frame(
            at(4),
            &frame(0x7E9, &[0x10, 0x0A, 0x41, 0x0D, 0x20, 1, 2, 3]),
        );
        assert!(r.poll(at(4)).is_some(), "flow control to 7E1");
        r.on_frame(at(5), &frame(0x7E8, &[0x04, 0x41, 0x0C, 0x1A, 0xF8]));
        assert!(!r.is_finished());
        r.on_frame(at(6), &frame(0x7E9, &[0x21, 4, 5, 6, 7]));
        assert!(r.is_finished());
        assert_eq!(r.responses().count(), 2);
    }

    #[test]
    fn a_silent_expected_ecu_costs_the_usual_window() {
        let mut r = sent(&[0, 1]);
        r.on_frame(at(5), &frame(0x7E8, &[0x04, 0x41, 0x0C, 0x1A, 0xF8]));
        let _ = r.poll(at(54));
        assert!(!r.is_finished());
        let _ = r.poll(at(55));
        assert!(r.is_finished());
    }

    #[test]
    fn response_pending_keeps_it_open() {
        let mut r = sent(&[0]);
        r.on_frame(at(5), &frame(0x7E8, &[0x03, 0x7F, 0x01, 0x78]));
        assert!(!r.is_finished());
        r.on_frame(at(900), &frame(0x7E8, &[0x04, 0x41, 0x0C, 0x1A, 0xF8]));
        assert!(r.is_finished());
    }

    #[test]
    fn without_expectations_the_window_runs_to_p2() {
        let mut r = sent(&[]);
        r.on_frame(at(5), &frame(0x7E8, &[0x04, 0x41, 0x0C, 0x1A, 0xF8]));
        r.on_frame(at(9), &frame(0x7E9, &[0x03, 0x41, 0x0D, 0x20]));
        let _ = r.poll(at(10));
        assert!(!r.is_finished());
        let _ = r.poll(at(59));
        assert!(r.is_finished());
    }
}
