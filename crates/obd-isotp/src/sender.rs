//! The sending half of an ISO-TP channel: segmentation, flow control, STmin and BS
//! (ISO 15765-2 §9.6, §9.7, §9.8).

use heapless::Vec;
use obd_wire::{CanFrame, CanId, Duration, Instant};

use crate::config::Config;
use crate::event::{Error, Event, Events, SendError};
use crate::frame;
use crate::pci::{FF_DL_12BIT_MAX, FlowStatus, Frame, PciError, PciType, Repr};

/// What happens once a frame is on the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum After {
    /// The message is complete.
    Done,
    /// Wait for a flow control (after FF or the last CF of a block).
    AwaitFc,
    /// Send the next CF after STmin.
    NextCf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    /// SF or FF to send at the next poll.
    Start,
    /// A frame was handed out; waiting for `on_tx_done` until the deadline (N_As).
    Confirm {
        deadline: Instant,
        then: After,
    },
    /// Waiting for a flow control until the deadline (N_Bs).
    AwaitFc {
        deadline: Instant,
    },
    /// Next CF may go at `at`.
    SendCf {
        at: Instant,
    },
}

/// Segments one message at a time into SF, or FF + CFs, for a peer that answers with flow
/// control (ISO 15765-2 §9.6-§9.8). Holds a copy of the message (up to `N` bytes).
///
/// Drive it with [`Sender::poll`] (frames to transmit), [`Sender::on_frame`] (flow control
/// frames from the peer; the caller filters by CAN ID), and call again at
/// [`Sender::next_deadline`].
#[derive(Debug)]
pub struct Sender<const N: usize> {
    config: Config,
    tx_id: CanId,
    buf: Vec<u8, N>,
    offset: usize,
    sn: u8,
    state: State,
    waits: u16,
    block_size: u8,
    block_left: u8,
    st_min: Duration,
    events: Events,
}

impl<const N: usize> Sender<N> {
    /// A sender that transmits on `tx_id`.
    pub fn new(config: Config, tx_id: CanId) -> Self {
        Sender {
            config,
            tx_id,
            buf: Vec::new(),
            offset: 0,
            sn: 0,
            state: State::Idle,
            waits: 0,
            block_size: 0,
            block_left: 0,
            st_min: Duration::ZERO,
            events: Events::default(),
        }
    }

    /// The CAN ID frames go out on.
    pub const fn tx_id(&self) -> CanId {
        self.tx_id
    }

    /// True while a message is being sent.
    pub fn is_busy(&self) -> bool {
        self.state != State::Idle
    }

    /// Starts sending `payload` (N_USData.request, ISO 15765-2 §8.2.1). The first frame goes
    /// out at the next [`Sender::poll`].
    pub fn send(&mut self, payload: &[u8]) -> Result<(), SendError> {
        self.start(payload, false)
    }

    /// Like [`Sender::send`] for a functionally addressed message, which must fit one
    /// single frame (ISO 15765-2 §9.2.2, ISO 15765-4 functional requests).
    pub fn send_functional(&mut self, payload: &[u8]) -> Result<(), SendError> {
        self.start(payload, true)
    }

    fn start(&mut self, payload: &[u8], functional: bool) -> Result<(), SendError> {
        if self.is_busy() {
            return Err(SendError::Busy);
        }
        if payload.is_empty() {
            return Err(SendError::Empty);
        }
        if functional && payload.len() > self.config.single_frame_capacity() {
            return Err(SendError::NeedsSegmentation);
        }
        if payload.len() > N || payload.len() as u64 > u64::from(u32::MAX) {
            return Err(SendError::TooLong {
                len: payload.len(),
                max: N,
            });
        }
        self.buf.clear();
        // Cannot fail: checked against N above.
        let _ = self.buf.extend_from_slice(payload);
        self.offset = 0;
        self.sn = 0;
        self.waits = 0;
        self.state = State::Start;
        Ok(())
    }

    /// Abandons the current message without an event.
    pub fn abort(&mut self) {
        self.state = State::Idle;
    }

    /// The next event (message sent, or an error that ended the transfer).
    pub fn next_event(&mut self) -> Option<Event> {
        self.events.pop()
    }

    /// When to call [`Sender::poll`] next: now for a pending frame, the next CF time
    /// (last CF + STmin), or the N_As / N_Bs timeout. `None` when idle.
    pub fn next_deadline(&self) -> Option<Instant> {
        match self.state {
            State::Idle => None,
            State::Start => Some(Instant::ZERO),
            State::Confirm { deadline, .. } | State::AwaitFc { deadline } => Some(deadline),
            State::SendCf { at } => Some(at),
        }
    }

    /// Returns the frame to transmit now, if any, and fires N_As / N_Bs timeouts whose
    /// deadline is `<= now` (ISO 15765-2 §9.7, Table 16).
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        match self.state {
            State::Idle => None,
            State::Start => self.send_first(now),
            State::Confirm { deadline, .. } => {
                if now >= deadline {
                    self.fail(Error::TimeoutAs);
                }
                None
            }
            State::AwaitFc { deadline } => {
                if now >= deadline {
                    self.fail(Error::TimeoutBs);
                }
                None
            }
            State::SendCf { at } if now >= at => self.send_cf(now),
            State::SendCf { .. } => None,
        }
    }

    /// The caller reports that the last frame from [`Sender::poll`] is on the bus
    /// (L_Data.confirm). Only meaningful with [`Config::tx_confirm`].
    pub fn on_tx_done(&mut self, now: Instant) {
        if let State::Confirm { then, .. } = self.state {
            self.transmitted(now, then);
        }
    }

    /// Handles a frame from the peer. Only a flow control while one is awaited has an
    /// effect; everything else is ignored, as ISO 15765-2 §9.8.3 (Table 23) requires for
    /// a sender.
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) {
        // A flow control can only answer a frame that is on the bus: if the driver's
        // transmit confirmation is still outstanding, the FC implies it.
        if let State::Confirm {
            then: After::AwaitFc,
            ..
        } = self.state
        {
            self.transmitted(now, After::AwaitFc);
        }
        let State::AwaitFc { .. } = self.state else {
            return;
        };
        let data = frame.data();
        if self.config.require_full_dlc && data.len() < 8 {
            return;
        }
        let view = Frame::new_unchecked(data);
        match Repr::parse(&view) {
            Ok(Repr::FlowControl {
                status,
                block_size,
                st_min,
            }) => match status {
                FlowStatus::ContinueToSend => {
                    self.waits = 0;
                    self.block_size = block_size;
                    self.block_left = block_size;
                    self.st_min = st_min.duration();
                    self.state = State::SendCf { at: now };
                }
                FlowStatus::Wait => {
                    self.waits += 1;
                    if self.waits > self.config.max_wait_frames {
                        self.fail(Error::WaitLimitExceeded);
                    } else {
                        self.state = State::AwaitFc {
                            deadline: now + self.config.timeouts.n_bs,
                        };
                    }
                }
                FlowStatus::Overflow => self.fail(Error::PeerOverflow),
            },
            Err(PciError::InvalidFlowStatus(fs))
                if view.check_len().is_ok() && view.pci_type() == Ok(PciType::FlowControl) =>
            {
                self.fail(Error::InvalidFlowStatus(fs));
            }
            _ => {}
        }
    }

    fn fail(&mut self, error: Error) {
        self.state = State::Idle;
        self.events.push(Event::Error(error));
    }

    fn send_first(&mut self, now: Instant) -> Option<CanFrame> {
        let len = self.buf.len();
        let tx_dl = self.config.effective_tx_dl();
        let sf_cap = self.config.single_frame_capacity();
        let (repr, after) = if len <= sf_cap {
            self.offset = len;
            (Repr::SingleFrame { data: &self.buf }, After::Done)
        } else {
            let header = if len as u64 > u64::from(FF_DL_12BIT_MAX) {
                6
            } else {
                2
            };
            let take = tx_dl - header;
            self.offset = take;
            self.sn = 1;
            (
                Repr::FirstFrame {
                    total_len: len as u32,
                    data: &self.buf[..take],
                },
                After::AwaitFc,
            )
        };
        match frame::build(self.tx_id, &repr, &self.config) {
            Ok(f) => {
                self.transmitted_or_confirm(now, after);
                Some(f)
            }
            Err(_) => {
                // Unreachable with a validated payload; report rather than panic.
                self.state = State::Idle;
                None
            }
        }
    }

    fn send_cf(&mut self, now: Instant) -> Option<CanFrame> {
        let cap = self.config.effective_tx_dl() - 1;
        let end = (self.offset + cap).min(self.buf.len());
        let repr = Repr::ConsecutiveFrame {
            sequence_number: self.sn,
            data: &self.buf[self.offset..end],
        };
        let f = frame::build(self.tx_id, &repr, &self.config).ok()?;
        self.offset = end;
        self.sn = (self.sn + 1) & 0x0F;
        let after = if self.offset >= self.buf.len() {
            After::Done
        } else if self.block_size != 0 {
            self.block_left -= 1;
            if self.block_left == 0 {
                After::AwaitFc
            } else {
                After::NextCf
            }
        } else {
            After::NextCf
        };
        self.transmitted_or_confirm(now, after);
        Some(f)
    }

    fn transmitted_or_confirm(&mut self, now: Instant, then: After) {
        if self.config.tx_confirm {
            self.state = State::Confirm {
                deadline: now + self.config.timeouts.n_as,
                then,
            };
        } else {
            self.transmitted(now, then);
        }
    }

    fn transmitted(&mut self, now: Instant, then: After) {
        self.state = match then {
            After::Done => {
                self.events.push(Event::Sent);
                State::Idle
            }
            After::AwaitFc => State::AwaitFc {
                deadline: now + self.config.timeouts.n_bs,
            },
            After::NextCf => State::SendCf {
                at: now + self.st_min,
            },
        };
    }
}
