//! The receiving half of an ISO-TP channel: reassembly, flow control, N_Cr and the
//! handling of unexpected N_PDUs (ISO 15765-2 §9.6, §9.7, §9.8.3).

use heapless::Vec;
use obd_wire::{CanFrame, CanId, Instant};

use crate::config::Config;
use crate::event::{Error, Event, Events};
use crate::frame;
use crate::pci::{FlowStatus, Frame, Repr};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum After {
    /// Wait for consecutive frames (after FC.CTS).
    AwaitCf,
    /// Nothing (after FC.OVFLW).
    Idle,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Idle,
    /// A flow control to send at the next poll.
    SendFc {
        status: FlowStatus,
        then: After,
    },
    /// Flow control handed out; waiting for `on_tx_done` until the deadline (N_Ar).
    Confirm {
        deadline: Instant,
        then: After,
    },
    /// Waiting for a consecutive frame until the deadline (N_Cr).
    AwaitCf {
        deadline: Instant,
    },
}

/// Reassembles one message at a time from SF, or FF + CFs, answering with flow control
/// on `fc_id` (ISO 15765-2 §9.6-§9.8). Holds up to `N` bytes; a longer message is refused
/// with FC.OVFLW.
///
/// The caller passes only frames addressed to this receiver ([`Receiver::on_frame`]),
/// transmits what [`Receiver::poll`] returns, and reads a message with
/// [`Receiver::message`] after [`Event::Received`]. The message stays readable until the
/// next SF or FF arrives.
#[derive(Debug)]
pub struct Receiver<const N: usize> {
    config: Config,
    fc_id: CanId,
    buf: Vec<u8, N>,
    expected: usize,
    sn: u8,
    rx_dl: usize,
    block_count: u8,
    complete: bool,
    state: State,
    events: Events,
}

impl<const N: usize> Receiver<N> {
    /// A receiver that sends its flow control frames on `fc_id`.
    pub fn new(config: Config, fc_id: CanId) -> Self {
        Receiver {
            config,
            fc_id,
            buf: Vec::new(),
            expected: 0,
            sn: 0,
            rx_dl: 8,
            block_count: 0,
            complete: false,
            state: State::Idle,
            events: Events::default(),
        }
    }

    /// The CAN ID flow control frames go out on.
    pub const fn fc_id(&self) -> CanId {
        self.fc_id
    }

    /// True while a segmented message is being received.
    pub fn is_busy(&self) -> bool {
        self.state != State::Idle
    }

    /// The last complete message, if one was received and no new one has started.
    pub fn message(&self) -> Option<&[u8]> {
        self.complete.then_some(&self.buf[..])
    }

    /// The next event (message received, first frame indication, error).
    pub fn next_event(&mut self) -> Option<Event> {
        self.events.pop()
    }

    /// Forgets any reception in progress, the last message and pending events.
    pub fn reset(&mut self) {
        self.state = State::Idle;
        self.complete = false;
        self.buf.clear();
        self.events.clear();
    }

    /// When to call [`Receiver::poll`] next: now for a pending flow control, else the
    /// N_Ar / N_Cr timeout. `None` when idle.
    pub fn next_deadline(&self) -> Option<Instant> {
        match self.state {
            State::Idle => None,
            State::SendFc { .. } => Some(Instant::ZERO),
            State::Confirm { deadline, .. } | State::AwaitCf { deadline } => Some(deadline),
        }
    }

    /// Returns a flow control to transmit now, if any, and fires N_Ar / N_Cr timeouts
    /// whose deadline is `<= now` (ISO 15765-2 §9.7).
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        match self.state {
            State::Idle => None,
            State::SendFc { status, then } => {
                let repr = Repr::FlowControl {
                    status,
                    block_size: self.config.block_size,
                    st_min: self.config.st_min,
                };
                let f = frame::build(self.fc_id, &repr, &self.config).ok()?;
                if self.config.tx_confirm {
                    self.state = State::Confirm {
                        deadline: now + self.config.timeouts.n_ar,
                        then,
                    };
                } else {
                    self.transmitted(now, then);
                }
                Some(f)
            }
            State::Confirm { deadline, .. } => {
                if now >= deadline {
                    self.fail(Error::TimeoutAr);
                }
                None
            }
            State::AwaitCf { deadline } => {
                if now >= deadline {
                    self.fail(Error::TimeoutCr);
                }
                None
            }
        }
    }

    /// The caller reports that the flow control from [`Receiver::poll`] is on the bus.
    pub fn on_tx_done(&mut self, now: Instant) {
        if let State::Confirm { then, .. } = self.state {
            self.transmitted(now, then);
        }
    }

    fn transmitted(&mut self, now: Instant, then: After) {
        self.state = match then {
            After::AwaitCf => State::AwaitCf {
                deadline: now + self.config.timeouts.n_cr,
            },
            After::Idle => State::Idle,
        };
    }

    fn fail(&mut self, error: Error) {
        self.state = State::Idle;
        self.buf.clear();
        self.events.push(Event::Error(error));
    }

    /// Handles one frame addressed to this receiver, per ISO 15765-2 §9.8.3 (Table 23):
    /// a SF or FF during a reception abandons it (N_UNEXP_PDU) and starts the new one;
    /// a CF outside a reception, any FC, unknown N_PCI types and malformed frames are
    /// ignored; a CF with the wrong SN aborts the reception (N_WRONG_SN, §9.6.4.3).
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) {
        let data = frame.data();
        if self.config.require_full_dlc && data.len() < 8 {
            return;
        }
        let view = Frame::new_unchecked(data);
        let Ok(repr) = Repr::parse(&view) else {
            return;
        };
        match repr {
            Repr::SingleFrame { data } => {
                self.interrupt();
                if data.len() > N {
                    self.events.push(Event::Error(Error::BufferOverflow {
                        len: data.len() as u32,
                    }));
                    return;
                }
                let _ = self.buf.extend_from_slice(data);
                self.complete = true;
                self.events.push(Event::Received { len: data.len() });
            }
            Repr::FirstFrame { total_len, data } => {
                self.interrupt();
                if total_len as u64 > N as u64 {
                    self.events
                        .push(Event::Error(Error::BufferOverflow { len: total_len }));
                    self.state = State::SendFc {
                        status: FlowStatus::Overflow,
                        then: After::Idle,
                    };
                    return;
                }
                let _ = self.buf.extend_from_slice(data);
                self.expected = total_len as usize;
                self.sn = 1;
                self.rx_dl = frame.data().len();
                self.block_count = 0;
                self.events
                    .push(Event::FirstFrameReceived { len: total_len });
                self.state = State::SendFc {
                    status: FlowStatus::ContinueToSend,
                    then: After::AwaitCf,
                };
            }
            Repr::ConsecutiveFrame {
                sequence_number,
                data,
            } => self.on_cf(now, sequence_number, data),
            Repr::FlowControl { .. } => {}
        }
    }

    /// Starts a new reception: a reception in progress is abandoned with N_UNEXP_PDU.
    fn interrupt(&mut self) {
        if self.is_busy() {
            self.events.push(Event::Error(Error::UnexpectedPdu));
        }
        self.state = State::Idle;
        self.complete = false;
        self.buf.clear();
    }

    fn on_cf(&mut self, now: Instant, sn: u8, data: &[u8]) {
        // A CF can only follow a flow control that is on the bus: an outstanding transmit
        // confirmation is implied by it.
        if let State::Confirm {
            then: After::AwaitCf,
            ..
        } = self.state
        {
            self.transmitted(now, After::AwaitCf);
        }
        let State::AwaitCf { .. } = self.state else {
            return;
        };
        let remaining = self.expected - self.buf.len();
        // Every CF but the last carries RX_DL bytes (ISO 15765-2 §9.6.4.2); shorter ones
        // are ignored.
        if data.len() < remaining && data.len() + 1 != self.rx_dl {
            return;
        }
        if sn != self.sn {
            self.fail(Error::WrongSequenceNumber {
                expected: self.sn,
                got: sn,
            });
            return;
        }
        let take = remaining.min(data.len());
        let _ = self.buf.extend_from_slice(&data[..take]);
        self.sn = (self.sn + 1) & 0x0F;
        if self.buf.len() == self.expected {
            self.state = State::Idle;
            self.complete = true;
            self.events.push(Event::Received { len: self.expected });
            return;
        }
        self.block_count = self.block_count.wrapping_add(1);
        if self.config.block_size != 0 && self.block_count == self.config.block_size {
            self.block_count = 0;
            self.state = State::SendFc {
                status: FlowStatus::ContinueToSend,
                then: After::AwaitCf,
            };
        } else {
            self.state = State::AwaitCf {
                deadline: now + self.config.timeouts.n_cr,
            };
        }
    }
}
