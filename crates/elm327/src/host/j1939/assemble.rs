//! The lines of an ELM327's protocol A reply or monitor (`00FECA`, `AT MP`, `AT DM1`, headers
//! on) turned into J1939 messages: single frames as they are, multi-packet ones (the TP.CM
//! announcement and the TP.DT packets the ELM327 prints as they arrive, ELM327 data sheet
//! "Using J1939") reassembled by `obd_j1939`'s [`TpReceiver`] (SAE J1939-21 §5.10). The
//! adapter answers the RTS/CTS handshake itself: the receiver's own CTS and EndOfMsgACK
//! frames are not sent anywhere, and no clock is needed (the caller bounds every wait).

use obd_j1939::tp::{MAX_MESSAGE, RxEvent};
use obd_j1939::{Address, Pgn, TpConfig, TpReceiver};
use obd_wire::Instant;

use super::line::{LineError, parse_line};
use crate::reply::{AdapterError, Line, classify};

/// One J1939 message read off the adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Received<'a> {
    /// Its PGN.
    pub pgn: Pgn,
    /// The sender.
    pub source: Address,
    /// The destination (the global address for broadcasts and PDU2 PGNs).
    pub destination: Address,
    /// The data: one frame's bytes, or the reassembled multi-packet message.
    pub data: &'a [u8],
    /// True when it came by the transport protocol.
    pub multi_packet: bool,
}

/// What one line of a reply was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event<'a> {
    /// A message (a frame, or the last packet of a transfer).
    Message(Received<'a>),
    /// A transport frame of a transfer still under way, or an informational line
    /// (`OK`, `SEARCHING...`).
    Nothing,
}

/// Why a reply line could not be used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplyLineError {
    /// The adapter printed an error message (`NO DATA`, `CAN ERROR`, `?`, `STOPPED`...).
    Adapter(AdapterError),
    /// A line that is not a J1939 frame.
    Line(LineError),
}

impl core::fmt::Display for ReplyLineError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReplyLineError::Adapter(e) => write!(f, "the adapter answered {}", e.text()),
            ReplyLineError::Line(e) => write!(f, "{e}"),
        }
    }
}

/// Reassembles the multi-packet messages of one reply or monitor (up to four senders at
/// once, 1785 bytes each, SAE J1939-21 §5.10).
#[derive(Debug)]
pub struct Assembler {
    rx: TpReceiver<4, MAX_MESSAGE>,
    single: [u8; 8],
}

impl Assembler {
    /// An assembler for the adapter at `tool` (the source address of its requests, `F9` by
    /// default): RTS/CTS transfers to it are reassembled, as are BAM broadcasts.
    pub fn new(tool: Address) -> Self {
        let config = TpConfig {
            packets_per_cts: 0xFF,
            ..TpConfig::DEFAULT
        };
        Assembler {
            rx: TpReceiver::new(config, tool),
            single: [0; 8],
        }
    }

    /// True while a transfer is under way.
    pub fn in_transfer(&self) -> bool {
        self.rx.active() > 0
    }

    /// A transfer that failed (a packet out of sequence, an abort by the sender).
    pub fn next_failure(&mut self) -> Option<RxEvent> {
        self.rx.next_event()
    }

    /// One line of the reply (without its CR).
    pub fn on_line(&mut self, line: &[u8]) -> Result<Event<'_>, ReplyLineError> {
        match classify(line) {
            Line::Ok | Line::Searching | Line::BusInit | Line::BusInitOk => {
                return Ok(Event::Nothing);
            }
            Line::Error(e) => return Err(ReplyLineError::Adapter(e)),
            Line::Other(b"") => return Ok(Event::Nothing),
            Line::Other(_) => {}
        }
        let frame = parse_line(line).map_err(ReplyLineError::Line)?;
        let (id, data) = match obd_j1939::id::split(&frame) {
            Some(s) => s,
            None => return Ok(Event::Nothing),
        };
        let pgn = id.pgn();
        if pgn == Pgn::TP_CM || pgn == Pgn::TP_DT {
            // The receiver's CTS / EndOfMsgACK frames are dropped (the adapter sends its
            // own). No clock: the adapter's and the caller's timeouts bound the transfer.
            while self.rx.poll(Instant::ZERO).is_some() {}
            let m = self.rx.on_frame(Instant::ZERO, &frame);
            return Ok(match m {
                Some(m) => Event::Message(Received {
                    pgn: m.pgn,
                    source: m.source,
                    destination: m.destination,
                    data: m.data,
                    multi_packet: true,
                }),
                None => Event::Nothing,
            });
        }
        let n = data.len();
        self.single[..n].copy_from_slice(data);
        Ok(Event::Message(Received {
            pgn,
            source: id.sa,
            destination: id.destination(),
            data: &self.single[..n],
            multi_packet: false,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_j1939::DiagnosticMessage;

    /// A DM1 with three codes as the ELM327 prints its BAM with headers on.
    const BAM_DM1: [&[u8]; 3] = [
        b"7 0ECFF 00 20 0E 00 02 FF CA FE 00",
        b"7 0EBFF 00 01 44 FF 64 00 01 05 6E",
        b"7 0EBFF 00 02 00 00 01 BE 00 02 01",
    ];

    fn messages(lines: &[&[u8]]) -> usize {
        let mut a = Assembler::new(0xF9);
        let mut n = 0;
        for l in lines {
            if let Ok(Event::Message(m)) = a.on_line(l) {
                assert_eq!(m.pgn, Pgn::DM1);
                n += DiagnosticMessage::parse(m.data).unwrap().dtcs().count();
            }
        }
        n
    }

    #[test]
    fn a_bam_is_reassembled() {
        assert_eq!(messages(&BAM_DM1), 3);
        // Without its last packet no message comes out.
        assert_eq!(messages(&BAM_DM1[..2]), 0);
        // Packets out of order lose the message.
        assert_eq!(messages(&[BAM_DM1[0], BAM_DM1[2], BAM_DM1[1]]), 0);
    }

    #[test]
    fn an_rts_cts_transfer_to_the_tool_is_reassembled() {
        let mut a = Assembler::new(0xF9);
        assert_eq!(
            a.on_line(b"7 0ECF9 00 10 0E 00 02 FF CA FE 00"),
            Ok(Event::Nothing)
        );
        assert!(a.in_transfer());
        assert_eq!(
            a.on_line(b"7 0EBF9 00 01 44 FF 64 00 01 05 6E"),
            Ok(Event::Nothing)
        );
        let Ok(Event::Message(m)) = a.on_line(b"7 0EBF9 00 02 00 00 01 BE 00 02 01") else {
            panic!()
        };
        assert!(m.multi_packet && m.destination == 0xF9 && m.data.len() == 14);
    }

    #[test]
    fn single_frames_and_adapter_lines() {
        let mut a = Assembler::new(0xF9);
        let Ok(Event::Message(m)) = a.on_line(b"3 0F004 00 F0 7D 7D 00 2E 00 F0 FF") else {
            panic!()
        };
        assert_eq!((m.pgn, m.source, m.data.len()), (Pgn::EEC1, 0, 8));
        assert_eq!(
            a.on_line(b"NO DATA"),
            Err(ReplyLineError::Adapter(AdapterError::NoData))
        );
        assert_eq!(a.on_line(b"OK"), Ok(Event::Nothing));
        assert_eq!(
            a.on_line(b"3 0F0"),
            Err(ReplyLineError::Line(LineError::Truncated { digits: 4 }))
        );
    }
}
