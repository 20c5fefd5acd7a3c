//! Protocol A, SAE J1939 (ELM327 data sheet, "Using J1939", "DM1", "MP hhhh", "JE"/"JS"):
//! which frames a PGN request (`00FECA`), `AT MP hhhh [n]` and `AT DM1` show, how the
//! multi-packet transport of SAE J1939-21 §5.10 is followed (BAM broadcasts; RTS/CTS to the
//! adapter, which sends the CTS and the EndOfMsgACK itself, as the chip does), and how a
//! J1939 line is printed. Fixed-size state, no clock: the interpreter passes what it needs.
//!
//! The printed form, headers on (`AT H1`): the priority as one digit, the data page bits
//! as one digit with PF and PS (five digits), the source address, then the data bytes,
//! e.g. `6 0FECA 00 00 FF 00 00 00 00 FF FF` (data sheet, "Using J1939"). Transport frames
//! are shown as they arrive (`7 0ECFF 00 20 A2 00 18 FF CA FE 00`, then the TP.DT lines).
//! Headers off: single frames show their data only; a multi-packet message shows its byte
//! count as three hex digits on the announcement's line, then each packet as its two-digit
//! sequence number, a colon and its seven bytes (data sheet, "Using J1939").
//!
//! Data on protocol A that is not a PGN request (three bytes to PGN 59904) goes on the bus
//! as typed, with the `AT SH` header; its answers are not followed (`NO DATA`).

use heapless::Vec;
use obd_j1939::id::J1939Id;
use obd_j1939::tp::{ConnectionManagement, packet_count};
use obd_j1939::{GLOBAL, Pgn};
use obd_wire::{CanFrame, CanId};

use super::super::output::Output;

/// Transport sessions one watch follows at once (one per sender).
pub const MAX_TP: usize = 4;
/// The adapter's own source address in J1939 requests by default (data sheet: requests go
/// out as `18 EA FF F9`, F9 being the off-board diagnostic tool).
pub const TOOL_ADDRESS: u8 = 0xF9;
/// The identifier of a PGN request when no `AT SH` was given: priority 6, PGN 59904 to the
/// global address, from F9 (data sheet, "Using J1939").
pub const DEFAULT_REQUEST_ID: u32 = 0x18EA_FFF9;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Track {
    source: u8,
    destination: u8,
    size: u16,
    packets: u8,
    /// The next sequence number expected.
    next: u8,
    /// The last packet the CTS sent for this block asked for (RTS/CTS only).
    block_end: u8,
    /// At most this many packets per CTS (RTS/CTS only).
    per_cts: u8,
    rts: bool,
}

/// What one frame meant to a [`Watch`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Seen {
    /// Print the frame.
    pub show: bool,
    /// A whole message (a single frame, the last packet, or a NACK to the request) ended.
    pub complete: bool,
    /// A TP.CM frame the adapter must send now (CTS or EndOfMsgACK).
    pub reply: Option<CanFrame>,
}

/// The frames of one PGN: what a request waits for or `AT MP` / `AT DM1` monitors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Watch {
    pgn: Pgn,
    /// Our address: RTS to it are answered (requests only), its NACKs are shown.
    tool: Option<u8>,
    tracks: Vec<Track, MAX_TP>,
}

impl Watch {
    /// A monitor for `pgn` (`AT MP`, `AT DM1`): quiet, it follows BAM broadcasts only.
    pub fn monitor(pgn: Pgn) -> Self {
        Watch {
            pgn,
            tool: None,
            tracks: Vec::new(),
        }
    }

    /// The answers to a request for `pgn` sent from `tool`: the PGN itself, its BAM or its
    /// RTS/CTS transfer to `tool` (answered), or an acknowledgement (PGN 59392) about it.
    pub fn request(pgn: Pgn, tool: u8) -> Self {
        Watch {
            pgn,
            tool: Some(tool),
            tracks: Vec::new(),
        }
    }

    /// The PGN watched.
    pub fn pgn(&self) -> Pgn {
        self.pgn
    }

    /// True while a multi-packet message is under way.
    pub fn in_transfer(&self) -> bool {
        !self.tracks.is_empty()
    }

    fn find(&self, source: u8, destination: u8) -> Option<usize> {
        self.tracks
            .iter()
            .position(|t| t.source == source && t.destination == destination)
    }

    /// One received frame.
    pub fn on_frame(&mut self, f: &CanFrame) -> Seen {
        let CanId::Extended(raw) = f.id() else {
            return Seen::default();
        };
        let id = J1939Id::from_raw(raw);
        let (data, pgn, dest) = (f.data(), id.pgn(), id.destination());
        if pgn == self.pgn {
            return Seen {
                show: true,
                complete: true,
                reply: None,
            };
        }
        if pgn == Pgn::ACKNOWLEDGEMENT {
            let about = data
                .get(5..8)
                .and_then(|b| Pgn::from_le_bytes([b[0], b[1], b[2]]));
            let ours = self.tool.is_some() && about == Some(self.pgn);
            return Seen {
                show: ours,
                complete: ours,
                reply: None,
            };
        }
        if pgn == Pgn::TP_CM {
            return self.on_cm(id.sa, dest, data);
        }
        if pgn == Pgn::TP_DT {
            return self.on_dt(id.sa, dest, data);
        }
        Seen::default()
    }

    fn on_cm(&mut self, source: u8, dest: u8, data: &[u8]) -> Seen {
        let Ok(cm) = ConnectionManagement::parse(data) else {
            return Seen::default();
        };
        let (size, packets, per_cts, rts) = match cm {
            ConnectionManagement::Bam { size, packets, pgn }
                if pgn == self.pgn && dest == GLOBAL =>
            {
                (size, packets, 0xFF, false)
            }
            ConnectionManagement::RequestToSend {
                size,
                packets,
                max_per_cts,
                pgn,
            } if pgn == self.pgn && self.tool == Some(dest) => (size, packets, max_per_cts, true),
            ConnectionManagement::Abort { pgn, .. } if pgn == self.pgn => {
                let known = self.find(source, dest);
                if let Some(i) = known {
                    self.tracks.remove(i);
                }
                return Seen {
                    show: known.is_some(),
                    ..Seen::default()
                };
            }
            _ => return Seen::default(),
        };
        // A count that does not fit the size is not a transfer this adapter can follow.
        if packets == 0 || packet_count(size as usize) != packets as usize {
            return Seen::default();
        }
        if let Some(i) = self.find(source, dest) {
            self.tracks.remove(i);
        }
        let per_cts = per_cts.max(1);
        let block_end = if rts { packets.min(per_cts) } else { packets };
        let track = Track {
            source,
            destination: dest,
            size,
            packets,
            next: 1,
            block_end,
            per_cts,
            rts,
        };
        if self.tracks.push(track).is_err() {
            return Seen::default();
        }
        let reply = rts.then(|| cts(self.pgn, &track, 1));
        Seen {
            show: true,
            complete: false,
            reply,
        }
    }

    fn on_dt(&mut self, source: u8, dest: u8, data: &[u8]) -> Seen {
        let Some(i) = self.find(source, dest) else {
            return Seen::default();
        };
        let Some(&seq) = data.first() else {
            return Seen::default();
        };
        let t = self.tracks[i];
        if seq != t.next {
            // Out of order: the transfer is lost (SAE J1939-21 §5.10.2.4).
            self.tracks.remove(i);
            return Seen::default();
        }
        if seq == t.packets {
            self.tracks.remove(i);
            let reply = t.rts.then(|| {
                let ack = ConnectionManagement::EndOfMsgAck {
                    size: t.size,
                    packets: t.packets,
                    pgn: self.pgn,
                };
                ack.frame(t.destination, t.source)
            });
            return Seen {
                show: true,
                complete: true,
                reply,
            };
        }
        let track = &mut self.tracks[i];
        track.next = seq + 1;
        let mut reply = None;
        if track.rts && seq == track.block_end {
            track.block_end = track.packets.min(seq.saturating_add(track.per_cts));
            reply = Some(cts(self.pgn, track, seq + 1));
        }
        Seen {
            show: true,
            complete: false,
            reply,
        }
    }
}

fn cts(pgn: Pgn, t: &Track, next: u8) -> CanFrame {
    let packets = t.block_end - next + 1;
    ConnectionManagement::ClearToSend { packets, next, pgn }.frame(t.destination, t.source)
}

/// The PGN a request line asks for: three data bytes to PGN 59904, least significant byte
/// first as they go on the bus (SAE J1939-21 §5.4.2).
pub fn requested_pgn(id: u32, data: &[u8]) -> Option<Pgn> {
    let id = J1939Id::from_raw(id);
    if id.pgn() != Pgn::REQUEST {
        return None;
    }
    match data {
        [a, b, c] => Pgn::from_le_bytes([*a, *b, *c]),
        _ => None,
    }
}

/// Prints one J1939 frame as the ELM327 does with protocol A (see the module comment).
pub fn print(out: &mut Output, f: &CanFrame, headers: bool) {
    let d = f.data();
    let CanId::Extended(raw) = f.id() else {
        return;
    };
    let id = J1939Id::from_raw(raw);
    if headers {
        out.digits(u32::from(id.priority), 1);
        let page = u32::from(id.edp) << 1 | u32::from(id.dp);
        out.digits(page << 16 | u32::from(id.pf) << 8 | u32::from(id.ps), 5);
        out.byte(id.sa);
        out.bytes(d);
        return out.eol();
    }
    let pgn = id.pgn();
    if pgn == Pgn::TP_CM {
        if let Ok(
            ConnectionManagement::Bam { size, .. }
            | ConnectionManagement::RequestToSend { size, .. },
        ) = ConnectionManagement::parse(d)
        {
            out.digits(u32::from(size), 3);
            return out.eol();
        }
    } else if pgn == Pgn::TP_DT
        && let Some((&seq, rest)) = d.split_first()
    {
        out.digits(u32::from(seq), 2);
        out.raw(b":");
        out.bytes(rest);
        return out.eol();
    }
    out.bytes(d);
    out.eol();
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_j1939::tp::data_frame;

    fn id(priority: u8, pgn: u32, sa: u8, da: Option<u8>) -> J1939Id {
        J1939Id::new(priority, Pgn::new(pgn).unwrap(), sa, da).unwrap()
    }

    extern crate std;

    fn text(f: &CanFrame, headers: bool) -> std::string::String {
        let mut o = Output::default();
        print(&mut o, f, headers);
        let mut b = [0u8; 128];
        let n = o.drain_into(&mut b);
        std::string::String::from_utf8_lossy(&b[..n]).into_owned()
    }

    #[test]
    fn the_data_sheet_line() {
        let f = id(6, 0xFECA, 0, None).frame(&[0, 0xFF, 0, 0, 0, 0, 0xFF, 0xFF]);
        assert_eq!(text(&f, true), "6 0FECA 00 00 FF 00 00 00 00 FF FF\r");
        assert_eq!(text(&f, false), "00 FF 00 00 00 00 FF FF\r");
    }

    #[test]
    fn a_bam_is_followed_to_its_last_packet() {
        let mut w = Watch::monitor(Pgn::DM1);
        let bam = ConnectionManagement::Bam {
            size: 18,
            packets: 3,
            pgn: Pgn::DM1,
        }
        .frame(0, GLOBAL);
        let s = w.on_frame(&bam);
        assert!(s.show && !s.complete && s.reply.is_none());
        assert_eq!(text(&bam, false), "012\r");
        for seq in 1..=3u8 {
            let s = w.on_frame(&data_frame(0, GLOBAL, seq, &[seq; 7]));
            assert!(s.show);
            assert_eq!(s.complete, seq == 3);
        }
        assert!(!w.in_transfer());
        // A packet nobody announced is not shown.
        assert!(!w.on_frame(&data_frame(0, GLOBAL, 1, &[0; 7])).show);
        assert_eq!(
            text(&data_frame(0, GLOBAL, 3, &[0x6D, 5, 3, 3]), false),
            "03: 6D 05 03 03 FF FF FF\r"
        );
    }

    #[test]
    fn an_rts_to_the_adapter_is_answered_block_by_block() {
        let mut w = Watch::request(Pgn::DM1, TOOL_ADDRESS);
        let rts = ConnectionManagement::RequestToSend {
            size: 30,
            packets: 5,
            max_per_cts: 2,
            pgn: Pgn::DM1,
        }
        .frame(0, TOOL_ADDRESS);
        let cts_of = |s: Seen| ConnectionManagement::parse(s.reply.unwrap().data()).unwrap();
        let first = cts_of(w.on_frame(&rts));
        assert_eq!(
            first,
            ConnectionManagement::ClearToSend {
                packets: 2,
                next: 1,
                pgn: Pgn::DM1
            }
        );
        assert!(
            w.on_frame(&data_frame(0, TOOL_ADDRESS, 1, &[1; 7]))
                .reply
                .is_none()
        );
        let second = cts_of(w.on_frame(&data_frame(0, TOOL_ADDRESS, 2, &[2; 7])));
        assert!(matches!(
            second,
            ConnectionManagement::ClearToSend {
                packets: 2,
                next: 3,
                ..
            }
        ));
        w.on_frame(&data_frame(0, TOOL_ADDRESS, 3, &[3; 7]));
        let third = cts_of(w.on_frame(&data_frame(0, TOOL_ADDRESS, 4, &[4; 7])));
        assert!(matches!(
            third,
            ConnectionManagement::ClearToSend {
                packets: 1,
                next: 5,
                ..
            }
        ));
        let end = w.on_frame(&data_frame(0, TOOL_ADDRESS, 5, &[5; 7]));
        assert!(end.complete);
        assert!(matches!(
            cts_of(end),
            ConnectionManagement::EndOfMsgAck {
                size: 30,
                packets: 5,
                ..
            }
        ));
        // A monitor does not answer an RTS.
        let mut m = Watch::monitor(Pgn::DM1);
        assert_eq!(m.on_frame(&rts), Seen::default());
    }

    #[test]
    fn a_request_line_names_its_pgn() {
        assert_eq!(
            requested_pgn(DEFAULT_REQUEST_ID, &[0xCA, 0xFE, 0x00]),
            Some(Pgn::DM1)
        );
        assert_eq!(requested_pgn(0x18FECA00, &[0xCA, 0xFE, 0x00]), None);
        assert_eq!(requested_pgn(DEFAULT_REQUEST_ID, &[0xCA, 0xFE]), None);
        let nack =
            id(6, 0xE800, 0, Some(GLOBAL)).frame(&[1, 0xFF, 0xFF, 0xFF, 0xF9, 0xCA, 0xFE, 0]);
        let mut w = Watch::request(Pgn::DM1, TOOL_ADDRESS);
        assert!(w.on_frame(&nack).complete);
        assert!(!Watch::monitor(Pgn::DM1).on_frame(&nack).show);
    }
}
