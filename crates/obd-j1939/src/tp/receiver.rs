//! The receiving side of the transport protocol: reassembly of BAM broadcasts from any
//! sender and of RTS/CTS transfers addressed to this node, several at once
//! (SAE J1939-21 §5.10.2.3, §5.10.3.5).

use heapless::{Deque, Vec};
use obd_wire::{CanFrame, Instant};

use super::{
    AbortReason, BYTES_PER_PACKET, ConnectionManagement, MAX_MESSAGE, MIN_MESSAGE, TpConfig,
    packet_count,
};
use crate::id::{Address, GLOBAL, Pgn, split};

/// How a message arrived.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Transfer {
    /// Broadcast announce message (SAE J1939-21 §5.10.3.5).
    Bam,
    /// Connection mode RTS/CTS (SAE J1939-21 §5.10.2.3).
    RtsCts,
}

/// A reassembled message, borrowed from the receiver until its next call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Message<'a> {
    /// The PGN the announcement named (SAE J1939-21 §5.10.3).
    pub pgn: Pgn,
    /// The sender.
    pub source: Address,
    /// This node's address (RTS/CTS) or [`GLOBAL`] (BAM).
    pub destination: Address,
    /// BAM or RTS/CTS.
    pub transfer: Transfer,
    /// The message bytes (the padding of the last packet removed).
    pub data: &'a [u8],
}

/// Why a reception ended without a message (SAE J1939-21 §5.10.2.4, §5.10.3.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RxError {
    /// No packet within T1 (or T2 after a CTS). RTS/CTS: TP.Conn_Abort reason 3 was sent.
    Timeout,
    /// A packet out of order. RTS/CTS: aborted with reason 7; BAM: the message is dropped.
    BadSequence {
        /// The sequence number expected.
        expected: u8,
        /// The sequence number received.
        got: u8,
    },
    /// A packet repeated. RTS/CTS: aborted with reason 8. BAM: reported, the packet is
    /// ignored and the reception goes on.
    Duplicate {
        /// The repeated sequence number.
        seq: u8,
    },
    /// The sender aborted the connection.
    PeerAborted(AbortReason),
    /// The same sender announced a new message before this one was complete; the old one
    /// was dropped (SAE J1939-21 §5.10.3: one BAM and one RTS/CTS session per sender and
    /// destination).
    Replaced,
    /// The announced message is larger than 1785 bytes (RTS: aborted with reason 9) or than
    /// this receiver's buffer (RTS: aborted with reason 2). BAM: ignored.
    TooLarge {
        /// The announced size.
        size: u16,
    },
    /// Every session slot is in use (RTS: aborted with reason 1; BAM: ignored).
    NoFreeSession,
    /// The announcement is inconsistent: under 9 bytes, or a packet count that does not
    /// match the size (RTS: aborted with reason 250; BAM: ignored).
    InvalidAnnouncement {
        /// The announced size.
        size: u16,
        /// The announced packet count.
        packets: u8,
    },
}

/// What a [`TpReceiver`] reports besides messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RxEvent {
    /// The sender of the failed message.
    pub source: Address,
    /// This node (RTS/CTS) or [`GLOBAL`] (BAM).
    pub destination: Address,
    /// The PGN the announcement named.
    pub pgn: Pgn,
    /// What went wrong.
    pub error: RxError,
}

/// `the multi-packet PGN <pgn> from <source> failed: <error>`, the words every tool's error
/// gives a failed reception.
impl core::fmt::Display for RxEvent {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the multi-packet PGN {} from {:02X} failed: {:?}",
            self.pgn.raw(),
            self.source,
            self.error
        )
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Free,
    Bam,
    Cmdt,
}

#[derive(Debug)]
struct Session<const N: usize> {
    kind: Kind,
    source: Address,
    destination: Address,
    pgn: Pgn,
    size: usize,
    packets: u8,
    max_per_cts: u8,
    /// The next sequence number expected.
    next: u8,
    /// RTS/CTS: the last packet of the block the last CTS asked for.
    block_end: u8,
    deadline: Instant,
    buf: Vec<u8, N>,
}

impl<const N: usize> Session<N> {
    const fn free() -> Self {
        Session {
            kind: Kind::Free,
            source: 0,
            destination: 0,
            pgn: Pgn::DM1,
            size: 0,
            packets: 0,
            max_per_cts: 0,
            next: 0,
            block_end: 0,
            deadline: Instant::ZERO,
            buf: Vec::new(),
        }
    }
}

/// Reassembles up to `S` messages at once of up to `N` bytes each (`N` <= 1785): BAM from
/// any sender and RTS/CTS addressed to `address` (SAE J1939-21 §5.10).
///
/// The caller passes every TP.CM and TP.DT frame on the bus to [`TpReceiver::on_frame`]
/// (frames for other destinations are ignored), transmits what [`TpReceiver::poll`]
/// returns (CTS, EndOfMsgACK, Conn_Abort) and calls `poll` again at
/// [`TpReceiver::next_deadline`]. Failures are read from [`TpReceiver::next_event`].
#[derive(Debug)]
pub struct TpReceiver<const S: usize, const N: usize> {
    config: TpConfig,
    address: Address,
    sessions: [Session<N>; S],
    out: Deque<CanFrame, 16>,
    events: Deque<RxEvent, 16>,
}

impl<const S: usize, const N: usize> TpReceiver<S, N> {
    /// A receiver for the node at `address` (its CTS, EndOfMsgACK and aborts come from it).
    pub fn new(config: TpConfig, address: Address) -> Self {
        TpReceiver {
            config,
            address,
            sessions: core::array::from_fn(|_| Session::free()),
            out: Deque::new(),
            events: Deque::new(),
        }
    }

    /// This node's address.
    pub const fn address(&self) -> Address {
        self.address
    }

    /// Number of receptions in progress.
    pub fn active(&self) -> usize {
        self.sessions
            .iter()
            .filter(|s| s.kind != Kind::Free)
            .count()
    }

    /// The next failure.
    pub fn next_event(&mut self) -> Option<RxEvent> {
        self.events.pop_front()
    }

    /// When to call [`TpReceiver::poll`] next: at once if a frame is waiting, else the
    /// earliest T1/T2 deadline; `None` when idle.
    pub fn next_deadline(&self) -> Option<Instant> {
        if !self.out.is_empty() {
            return Some(Instant::ZERO);
        }
        self.sessions
            .iter()
            .filter(|s| s.kind != Kind::Free)
            .map(|s| s.deadline)
            .min()
    }

    /// Fires the T1 / T2 timeouts due by `now` (an RTS/CTS timeout queues TP.Conn_Abort
    /// reason 3, SAE J1939-21 §5.10.2.4) and returns the next frame to transmit. Call again
    /// while it returns frames.
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        for i in 0..S {
            let s = &self.sessions[i];
            if s.kind != Kind::Free && now >= s.deadline {
                self.fail(i, RxError::Timeout, Some(AbortReason::Timeout));
            }
        }
        self.out.pop_front()
    }

    fn send(&mut self, frame: CanFrame) {
        // A full queue drops the new frame: the peer then times out (never a panic).
        let _ = self.out.push_back(frame);
    }

    fn report(&mut self, e: RxEvent) {
        if self.events.is_full() {
            self.events.pop_front();
        }
        let _ = self.events.push_back(e);
    }

    /// Ends session `i` with `error`; for RTS/CTS sends TP.Conn_Abort with `abort`.
    fn fail(&mut self, i: usize, error: RxError, abort: Option<AbortReason>) {
        let s = &mut self.sessions[i];
        let (kind, source, destination, pgn) = (s.kind, s.source, s.destination, s.pgn);
        s.kind = Kind::Free;
        if let (Kind::Cmdt, Some(reason)) = (kind, abort) {
            self.send(ConnectionManagement::Abort { reason, pgn }.frame(self.address, source));
        }
        self.report(RxEvent {
            source,
            destination,
            pgn,
            error,
        });
    }

    fn find(&self, source: Address, destination: Address) -> Option<usize> {
        self.sessions.iter().position(|s| {
            s.kind != Kind::Free && s.source == source && s.destination == destination
        })
    }

    /// Handles one frame. TP.CM_BAM and TP.CM_RTS to this node open a session, TP.DT feed
    /// it, TP.Conn_Abort from the sender closes it; a completed message is returned
    /// (SAE J1939-21 §5.10.2.3, §5.10.3.5). Malformed frames and frames for other nodes are
    /// ignored; nothing panics.
    pub fn on_frame(&mut self, now: Instant, frame: &CanFrame) -> Option<Message<'_>> {
        let (id, data) = split(frame)?;
        let destination = id.destination();
        if destination != GLOBAL && destination != self.address {
            return None;
        }
        let pgn = id.pgn();
        if pgn == Pgn::TP_CM {
            let cm = ConnectionManagement::parse(data).ok()?;
            self.on_cm(now, id.sa, destination, cm);
            None
        } else if pgn == Pgn::TP_DT {
            let i = self.find(id.sa, destination)?;
            self.on_dt(now, i, data)
        } else {
            None
        }
    }

    fn on_cm(
        &mut self,
        now: Instant,
        source: Address,
        destination: Address,
        cm: ConnectionManagement,
    ) {
        match cm {
            ConnectionManagement::Bam { size, packets, pgn } if destination == GLOBAL => self.open(
                now,
                Kind::Bam,
                source,
                destination,
                size,
                packets,
                0xFF,
                pgn,
            ),
            ConnectionManagement::RequestToSend {
                size,
                packets,
                max_per_cts,
                pgn,
            } if destination == self.address => self.open(
                now,
                Kind::Cmdt,
                source,
                destination,
                size,
                packets,
                max_per_cts,
                pgn,
            ),
            ConnectionManagement::Abort { reason, pgn } if destination == self.address => {
                if let Some(i) = self.find(source, destination)
                    && self.sessions[i].pgn == pgn
                {
                    self.fail(i, RxError::PeerAborted(reason), None);
                }
            }
            // CTS and EndOfMsgACK are for senders.
            _ => {}
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn open(
        &mut self,
        now: Instant,
        kind: Kind,
        source: Address,
        destination: Address,
        size: u16,
        packets: u8,
        max_per_cts: u8,
        pgn: Pgn,
    ) {
        if let Some(i) = self.find(source, destination) {
            // A new announcement from the same sender replaces the old reception; no abort
            // is sent for it, the sender has already moved on.
            self.fail(i, RxError::Replaced, None);
        }
        let refuse = |this: &mut Self, error: RxError, reason: AbortReason| {
            if kind == Kind::Cmdt {
                this.send(ConnectionManagement::Abort { reason, pgn }.frame(this.address, source));
            }
            this.report(RxEvent {
                source,
                destination,
                pgn,
                error,
            });
        };
        let len = usize::from(size);
        if len > MAX_MESSAGE {
            return refuse(self, RxError::TooLarge { size }, AbortReason::TooLarge);
        }
        if len < MIN_MESSAGE || packet_count(len) != usize::from(packets) {
            return refuse(
                self,
                RxError::InvalidAnnouncement { size, packets },
                AbortReason::Other,
            );
        }
        if len > N {
            return refuse(self, RxError::TooLarge { size }, AbortReason::Resources);
        }
        let Some(i) = self.sessions.iter().position(|s| s.kind == Kind::Free) else {
            return refuse(self, RxError::NoFreeSession, AbortReason::Busy);
        };
        let s = &mut self.sessions[i];
        s.kind = kind;
        s.source = source;
        s.destination = destination;
        s.pgn = pgn;
        s.size = len;
        s.packets = packets;
        s.max_per_cts = max_per_cts;
        s.next = 1;
        s.buf.clear();
        match kind {
            Kind::Bam => s.deadline = now + self.config.timeouts.t1,
            _ => self.clear_to_send(now, i),
        }
    }

    /// Queues the CTS for the next block of session `i` and waits T2 for its first packet.
    fn clear_to_send(&mut self, now: Instant, i: usize) {
        let own = self.config.packets_per_cts.max(1);
        let s = &mut self.sessions[i];
        let remaining = s.packets - (s.next - 1);
        let count = own.min(s.max_per_cts.max(1)).min(remaining);
        s.block_end = s.next + (count - 1);
        s.deadline = now + self.config.timeouts.t2;
        let cts = ConnectionManagement::ClearToSend {
            packets: count,
            next: s.next,
            pgn: s.pgn,
        };
        let f = cts.frame(self.address, s.source);
        self.send(f);
    }

    fn on_dt(&mut self, now: Instant, i: usize, data: &[u8]) -> Option<Message<'_>> {
        let (&seq, bytes) = data.split_first()?;
        let s = &self.sessions[i];
        let remaining = s.size - s.buf.len();
        // Every packet holds 7 bytes; the last may be cut to what is left. Shorter frames
        // are malformed and ignored.
        if bytes.len() < BYTES_PER_PACKET.min(remaining) {
            return None;
        }
        let cmdt = s.kind == Kind::Cmdt;
        if seq != s.next {
            let expected = s.next;
            if seq != 0 && seq < expected {
                if cmdt {
                    self.fail(
                        i,
                        RxError::Duplicate { seq },
                        Some(AbortReason::DuplicateSequence),
                    );
                } else {
                    let (source, destination, pgn) = (s.source, s.destination, s.pgn);
                    self.report(RxEvent {
                        source,
                        destination,
                        pgn,
                        error: RxError::Duplicate { seq },
                    });
                }
            } else {
                self.fail(
                    i,
                    RxError::BadSequence { expected, got: seq },
                    Some(AbortReason::BadSequence),
                );
            }
            return None;
        }
        let s = &mut self.sessions[i];
        let take = remaining.min(BYTES_PER_PACKET);
        let _ = s.buf.extend_from_slice(&bytes[..take]);
        if s.buf.len() == s.size {
            s.kind = Kind::Free;
            let transfer = if cmdt {
                let ack = ConnectionManagement::EndOfMsgAck {
                    size: s.size as u16,
                    packets: s.packets,
                    pgn: s.pgn,
                };
                let f = ack.frame(self.address, s.source);
                let _ = self.out.push_back(f);
                Transfer::RtsCts
            } else {
                Transfer::Bam
            };
            let s = &self.sessions[i];
            return Some(Message {
                pgn: s.pgn,
                source: s.source,
                destination: s.destination,
                transfer,
                data: &s.buf,
            });
        }
        s.next += 1;
        if cmdt && seq == s.block_end {
            self.clear_to_send(now, i);
        } else {
            s.deadline = now + self.config.timeouts.t1;
        }
        None
    }
}

#[cfg(test)]
mod display_tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn a_failed_reception_says_which_pgn_from_whom_and_why() {
        let e = RxEvent {
            source: 0x0A,
            destination: GLOBAL,
            pgn: Pgn::DM1,
            error: RxError::Timeout,
        };
        assert_eq!(
            e.to_string(),
            "the multi-packet PGN 65226 from 0A failed: Timeout"
        );
    }
}
