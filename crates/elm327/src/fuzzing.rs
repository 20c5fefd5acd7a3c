//! Entry points shared by the fuzz targets (`fuzz/fuzz_targets/elm327_*.rs`) and the
//! property tests: arbitrary bytes in, every invariant checked with a panic.

use obd_wire::{CanFrame, CanId, Duration, Instant};

use crate::at::AtCommand;
use crate::dongle::{BusFault, InitStart, Interpreter, ObdBus, RxFrame, TxFrame, TxStatus};
use crate::protocol::{ALL, Protocol};
use crate::reply::values::{parse_dp, parse_dpn, parse_identity, parse_voltage};
use crate::reply::{ReplyFormat, classify, lines, parse_response};
use crate::tap::{TapEdge, TapLine, TapSource, ToothRecord, edge_line, parse_tap_line, write_edge};

/// The reply grammar on arbitrary bytes: the first two bytes choose the session format,
/// the rest is the reply. Also checks that every line the AT grammar accepts survives an
/// encode / parse round trip.
pub fn reply(data: &[u8]) {
    let (fmt, body) = match data {
        [a, b, rest @ ..] => (
            ReplyFormat {
                protocol: ALL[*a as usize % ALL.len()],
                headers: b & 1 != 0,
                caf: b & 2 != 0,
                dlc: b & 4 != 0,
            },
            rest,
        ),
        _ => return,
    };
    if let Ok(r) = parse_response(body, &fmt) {
        assert!(!r.messages.is_empty());
    }
    for line in lines(body) {
        let _ = classify(line);
        let _ = parse_identity(line).map(|i| i.version_number());
        let _ = parse_voltage(line);
        let _ = parse_dpn(line);
        let _ = parse_dp(line);
        if let Some(l) = parse_tap_line(line) {
            tap_line_round_trip(l);
        }
        if let Ok(cmd) = AtCommand::parse(line) {
            assert_eq!(AtCommand::parse(cmd.encode().as_bytes()), Ok(cmd));
        }
    }
}

/// A parsed stream line written back by the dongle's writer parses to the same line.
fn tap_line_round_trip(l: TapLine) {
    let rec = |t: u32, n: u16| ToothRecord {
        time: Instant(u64::from(t)),
        tooth: n,
    };
    let edge = match l {
        TapLine::Tooth { time_low, tooth } => TapEdge::Crank(rec(time_low, tooth)),
        TapLine::Cam { time_low, edge } => TapEdge::Cam(rec(time_low, edge)),
        TapLine::Ignition { time_low, cylinder } => TapEdge::Ignition {
            time: Instant(u64::from(time_low)),
            cylinder,
        },
        TapLine::Cylinder(_) | TapLine::Verdict(_) => return,
    };
    assert_eq!(edge_line(&edge), l);
    let mut out = crate::dongle::output::Output::default();
    write_edge(&mut out, &edge);
    let mut buf = [0u8; 32];
    let n = out.drain_into(&mut buf);
    assert_eq!(parse_tap_line(&buf[..n]), Some(l));
}

/// A bus that accepts everything on CAN 11/500 and the K-line protocols and answers nothing
/// by itself.
struct FuzzBus;

impl TapSource for FuzzBus {}

impl ObdBus for FuzzBus {
    fn transmit(&mut self, p: Protocol, _: TxFrame<'_>, _: Instant) -> Result<(), BusFault> {
        if p == Protocol::Can11_500 || p.needs_init() {
            Ok(())
        } else {
            Err(BusFault::Unsupported)
        }
    }
    /// K-line requests wait for the line (reported through `on_request_sent` /
    /// `on_request_failed`, when the fuzz input says so); CAN goes out at once.
    fn transmit_request(
        &mut self,
        p: Protocol,
        f: TxFrame<'_>,
        now: Instant,
    ) -> Result<TxStatus, BusFault> {
        self.transmit(p, f, now)?;
        Ok(if p.needs_init() {
            TxStatus::Queued
        } else {
            TxStatus::Sent
        })
    }
    /// ISO 9141-2 initialises at once, the KWP protocols report later (through
    /// `on_bus_init`, when the fuzz input says so), the rest fail.
    fn start_init(&mut self, p: Protocol, _: Instant) -> Result<InitStart, BusFault> {
        match p {
            Protocol::Iso9141 => Ok(InitStart::Done),
            Protocol::Kwp5Baud | Protocol::KwpFast => Ok(InitStart::Pending),
            _ => Err(BusFault::InitFailed),
        }
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        Some(12_000)
    }
}

/// The interpreter on arbitrary bytes: each chunk is a control byte and up to 8 bytes that
/// go to the serial input, arrive as a CAN or K-line frame (an empty one: the bus reports
/// its initialisation, success if the control byte's top bit is set; a one-byte one: the
/// bus reports a queued request sent or failed), or let time pass. After every
/// step the output is drained and the interpreter must not ask to be polled in the past.
pub fn interpreter(data: &[u8]) {
    let mut i = Interpreter::new();
    let mut bus = FuzzBus;
    let mut now = Instant(0);
    let mut out = [0u8; 256];
    let mut rest = data;
    while let [c, tail @ ..] = rest {
        let n = ((*c >> 2) as usize % 9).min(tail.len());
        let (chunk, tail) = tail.split_at(n);
        rest = tail;
        match c & 3 {
            0 => i.receive(chunk, now, &mut bus),
            1 => {
                if let Ok(f) = CanFrame::new(CanId::Standard(0x7E8 | (*c as u16 >> 5)), chunk) {
                    i.on_frame(RxFrame::Can(f), now, &mut bus);
                }
            }
            // An empty K-line frame stands for the bus's init report instead.
            2 if chunk.is_empty() => {
                let r = if *c & 0x80 != 0 {
                    Ok(())
                } else {
                    Err(BusFault::InitFailed)
                };
                i.on_bus_init(r, now, &mut bus);
            }
            // A one-byte K-line frame stands for the bus's report on a queued request.
            2 if chunk.len() == 1 => match chunk[0] % 4 {
                0 => i.on_request_sent(now),
                1 => i.on_request_failed(BusFault::Feedback, now, &mut bus),
                2 => i.on_request_failed(BusFault::Busy, now, &mut bus),
                _ => i.on_request_failed(BusFault::InitFailed, now, &mut bus),
            },
            2 => i.on_frame(RxFrame::NonCan(chunk), now, &mut bus),
            _ => {
                now += Duration::from_millis(*c as u64);
                i.poll(now, &mut bus);
                assert!(i.poll_at().is_none_or(|t| t > now));
            }
        }
        while i.read_output(&mut out) > 0 {}
    }
    // Long after every deadline, nothing is left pending in the past.
    now += Duration::from_secs(60);
    for _ in 0..20 {
        i.poll(now, &mut bus);
        while i.read_output(&mut out) > 0 {}
    }
    assert!(i.poll_at().is_none_or(|t| t > now));
}

/// The protocol A (SAE J1939) line parser and reply assembler on arbitrary bytes: every
/// line either fails with a typed error or is a frame of at most 8 bytes that the dongle's
/// printer (`dongle::interpreter::j1939::print`, headers on) writes back to a line that
/// parses to the same frame; the assembler never yields more data than the transport
/// protocol's 1785 bytes.
pub fn j1939_lines(data: &[u8]) {
    use crate::dongle::interpreter::j1939::print;
    use crate::dongle::output::Output;
    use crate::host::j1939::{Assembler, Event, parse_line};

    let mut a = Assembler::new(0xF9);
    for line in lines(data) {
        if let Ok(frame) = parse_line(line) {
            assert!(frame.data().len() <= 8);
            assert!(frame.id().is_extended());
            let mut out = Output::default();
            print(&mut out, &frame, true);
            let mut text = [0u8; 96];
            let n = out.drain_into(&mut text);
            let again = parse_line(text[..n].strip_suffix(b"\r").unwrap_or(&text[..n]));
            assert_eq!(again, Ok(frame));
        }
        if let Ok(Event::Message(m)) = a.on_line(line) {
            assert!(m.data.len() <= obd_j1939::tp::MAX_MESSAGE);
        }
        while a.next_failure().is_some() {}
    }
}
