//! What a channel reports: received messages, completed transfers and errors
//! (the N_USData.indication / .confirm results of ISO 15765-2 §8.3, Table 2 N_Result).

use crate::pci::PciError;

/// Why a transfer or reception ended without success (ISO 15765-2 §8.3.7 N_Result).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// N_TIMEOUT_A: a frame was not confirmed as sent within N_As.
    TimeoutAs,
    /// N_TIMEOUT_A: our flow control was not confirmed as sent within N_Ar.
    TimeoutAr,
    /// N_TIMEOUT_Bs: no flow control within N_Bs.
    TimeoutBs,
    /// N_TIMEOUT_Cr: no consecutive frame within N_Cr.
    TimeoutCr,
    /// N_WRONG_SN: a consecutive frame had the wrong sequence number.
    WrongSequenceNumber {
        /// The SN we waited for.
        expected: u8,
        /// The SN that arrived.
        got: u8,
    },
    /// N_INVALID_FS: the flow control had a reserved flow status.
    InvalidFlowStatus(u8),
    /// N_UNEXP_PDU: a SF or FF arrived during a reception, which was abandoned for it.
    UnexpectedPdu,
    /// N_WFT_OVRN: more FC.WAIT in a row than N_WFTmax.
    WaitLimitExceeded,
    /// N_BUFFER_OVFLW: the peer's flow control said the message does not fit its buffer.
    PeerOverflow,
    /// N_BUFFER_OVFLW: an incoming message is larger than our buffer (FC.OVFLW was sent
    /// for a first frame; a single frame is dropped).
    BufferOverflow {
        /// The announced message length.
        len: u32,
    },
}

/// Why `send` refused a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SendError {
    /// A transfer is already in progress on this channel.
    Busy,
    /// ISO-TP cannot carry an empty message (SF_DL 0 is invalid, ISO 15765-2 §9.6.2.1).
    Empty,
    /// The message is larger than the sender's buffer.
    TooLong {
        /// The message length.
        len: usize,
        /// The buffer size.
        max: usize,
    },
    /// Functional addressing carries single frames only (ISO 15765-2 §9.2.2) and this
    /// message needs segmentation.
    NeedsSegmentation,
    /// The frame could not be encoded.
    Pci(PciError),
}

/// One thing a channel reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// N_USData.indication: a whole message of `len` bytes is in the receiver's buffer.
    Received {
        /// Message length.
        len: usize,
    },
    /// N_USDataFF.indication: a first frame announced a message of `len` bytes.
    FirstFrameReceived {
        /// Announced length.
        len: u32,
    },
    /// N_USData.confirm with N_OK: the whole message was sent.
    Sent,
    /// A transfer or reception ended with an error.
    Error(Error),
}

/// A small queue of events; when full, the oldest is dropped.
#[derive(Debug, Default)]
pub(crate) struct Events {
    queue: heapless::Deque<Event, 4>,
}

impl Events {
    pub(crate) fn push(&mut self, event: Event) {
        if self.queue.is_full() {
            self.queue.pop_front();
        }
        let _ = self.queue.push_back(event);
    }

    pub(crate) fn pop(&mut self) -> Option<Event> {
        self.queue.pop_front()
    }

    pub(crate) fn clear(&mut self) {
        self.queue.clear();
    }
}
