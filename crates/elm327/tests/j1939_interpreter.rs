//! The dongle interpreter on protocol A (SAE J1939), ELM327 data sheet "Using J1939": what
//! goes on the bus for a typed PGN request (JE: reversed; JS: as typed), the CTS and
//! EndOfMsgACK it answers an RTS with, `AT MP hhhh n` stopping after n whole messages,
//! `AT DM1` refused outside protocol A, and the host's line parser reading what it prints.

use elm327::Protocol;
use elm327::dongle::{BusFault, Interpreter, ObdBus, RxFrame, TxFrame};
use elm327::host::j1939::{Assembler, Event};
use elm327::tap::TapSource;
use obd_j1939::tp::{ConnectionManagement, data_frame};
use obd_j1939::{DiagnosticMessage, GLOBAL, J1939Id, Pgn};
use obd_wire::{CanFrame, Duration, Instant};

#[derive(Default)]
struct Bus {
    sent: Vec<CanFrame>,
}

impl TapSource for Bus {}

impl ObdBus for Bus {
    fn transmit(&mut self, p: Protocol, f: TxFrame<'_>, _now: Instant) -> Result<(), BusFault> {
        assert_eq!(p, Protocol::J1939);
        match f {
            TxFrame::Can(c) => self.sent.push(c),
            TxFrame::NonCan(_) => return Err(BusFault::Unsupported),
        }
        Ok(())
    }
    fn init(&mut self, _p: Protocol, _now: Instant) -> Result<(), BusFault> {
        Ok(())
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        Some(12_600)
    }
}

fn out(i: &mut Interpreter) -> String {
    let mut s = Vec::new();
    let mut b = [0u8; 256];
    loop {
        let n = i.read_output(&mut b);
        if n == 0 {
            return String::from_utf8_lossy(&s).into_owned();
        }
        s.extend_from_slice(&b[..n]);
    }
}

fn ask(i: &mut Interpreter, bus: &mut Bus, now: Instant, cmd: &str) -> String {
    i.receive(cmd.as_bytes(), now, bus);
    i.receive(b"\r", now, bus);
    out(i)
}

fn setup() -> (Interpreter, Bus) {
    let mut i = Interpreter::new();
    let mut bus = Bus::default();
    for c in ["ATE0", "ATSPA", "ATH1"] {
        assert!(
            ask(&mut i, &mut bus, Instant::ZERO, c).contains("OK"),
            "{c}"
        );
    }
    (i, bus)
}

/// A 40-code DM1 (162 bytes).
fn dm1_40() -> Vec<u8> {
    let mut d = vec![0x44, 0xFF];
    for k in 0..40u32 {
        let spn = 100 + k;
        d.extend_from_slice(&[
            spn as u8,
            (spn >> 8) as u8,
            ((spn >> 11) as u8 & 0xE0) | 1,
            1,
        ]);
    }
    d
}

fn lines_to_messages(text: &str) -> Vec<(Pgn, Vec<u8>)> {
    let mut a = Assembler::new(0xF9);
    let mut got = Vec::new();
    for l in text.split('\r') {
        if let Ok(Event::Message(m)) = a.on_line(l.as_bytes()) {
            got.push((m.pgn, m.data.to_vec()));
        }
    }
    got
}

#[test]
fn a_typed_pgn_goes_out_reversed_unless_js() {
    let (mut i, mut bus) = setup();
    i.receive(b"00FECA\r", Instant::ZERO, &mut bus);
    let f = bus.sent.pop().unwrap();
    assert_eq!(f.id().raw(), 0x18EA_FFF9);
    assert_eq!(f.data(), &[0xCA, 0xFE, 0x00]);
    i.poll(Instant::ZERO + Duration::from_secs(2), &mut bus);
    assert!(out(&mut i).contains("NO DATA"));
    ask(&mut i, &mut bus, Instant::ZERO, "ATSHEA00F9");
    ask(&mut i, &mut bus, Instant::ZERO, "ATJS");
    i.receive(b"CAFE00\r", Instant::ZERO, &mut bus);
    let f = bus.sent.pop().unwrap();
    assert_eq!(f.id().raw(), 0x18EA_00F9);
    assert_eq!(f.data(), &[0xCA, 0xFE, 0x00]);
}

#[test]
fn an_rts_answer_is_cleared_to_send_acknowledged_and_printed() {
    let (mut i, mut bus) = setup();
    ask(&mut i, &mut bus, Instant::ZERO, "ATSHEA00F9");
    let mut now = Instant::ZERO;
    i.receive(b"00FECA1\r", now, &mut bus);
    bus.sent.clear();
    let dm1 = dm1_40();
    let rts = ConnectionManagement::RequestToSend {
        size: dm1.len() as u16,
        packets: 24,
        max_per_cts: 16,
        pgn: Pgn::DM1,
    };
    now += Duration::from_millis(5);
    i.on_frame(RxFrame::Can(rts.frame(0, 0xF9)), now, &mut bus);
    for (k, chunk) in dm1.chunks(7).enumerate() {
        now += Duration::from_millis(1);
        let f = data_frame(0, 0xF9, k as u8 + 1, chunk);
        i.on_frame(RxFrame::Can(f), now, &mut bus);
    }
    let cms: Vec<ConnectionManagement> = bus
        .sent
        .iter()
        .map(|f| ConnectionManagement::parse(f.data()).unwrap())
        .collect();
    assert_eq!(
        cms,
        vec![
            ConnectionManagement::ClearToSend {
                packets: 16,
                next: 1,
                pgn: Pgn::DM1
            },
            ConnectionManagement::ClearToSend {
                packets: 8,
                next: 17,
                pgn: Pgn::DM1
            },
            ConnectionManagement::EndOfMsgAck {
                size: 162,
                packets: 24,
                pgn: Pgn::DM1
            },
        ]
    );
    // The response count (1) ends the reply at the last packet.
    let text = out(&mut i);
    assert!(text.ends_with("\r\r>"), "{text}");
    let got = lines_to_messages(&text);
    assert_eq!(got.len(), 1);
    assert_eq!(
        DiagnosticMessage::parse(&got[0].1).unwrap().dtcs().count(),
        40
    );
}

#[test]
fn monitors_stop_after_their_count_and_need_protocol_a() {
    let (mut i, mut bus) = setup();
    assert!(ask(&mut i, &mut bus, Instant::ZERO, "ATMPF0042").is_empty());
    let eec1 = J1939Id::new(3, Pgn::EEC1, 0, None)
        .unwrap()
        .frame(&[0xF0, 0x7D, 0x7D, 0, 0x2E, 0, 0xF0, 0xFF]);
    let et1 = J1939Id::new(6, Pgn::ET1, 0, None)
        .unwrap()
        .frame(&[0x75; 8]);
    i.on_frame(RxFrame::Can(et1), Instant::ZERO, &mut bus);
    i.on_frame(RxFrame::Can(eec1), Instant::ZERO, &mut bus);
    // ET1 is not shown; one EEC1 is, without the prompt yet.
    assert_eq!(out(&mut i), "3 0F004 00 F0 7D 7D 00 2E 00 F0 FF\r");
    i.on_frame(RxFrame::Can(eec1), Instant::ZERO, &mut bus);
    assert_eq!(out(&mut i), "3 0F004 00 F0 7D 7D 00 2E 00 F0 FF\r\r>");
    // After the prompt, frames are not shown.
    i.on_frame(RxFrame::Can(eec1), Instant::ZERO, &mut bus);
    assert_eq!(out(&mut i), "");
    // AT DM1 follows a BAM and goes on until a character stops it.
    assert!(ask(&mut i, &mut bus, Instant::ZERO, "ATDM1").is_empty());
    let dm1 = dm1_40();
    let bam = ConnectionManagement::Bam {
        size: 162,
        packets: 24,
        pgn: Pgn::DM1,
    };
    i.on_frame(RxFrame::Can(bam.frame(0, GLOBAL)), Instant::ZERO, &mut bus);
    for (k, chunk) in dm1.chunks(7).enumerate() {
        i.on_frame(
            RxFrame::Can(data_frame(0, GLOBAL, k as u8 + 1, chunk)),
            Instant::ZERO,
            &mut bus,
        );
    }
    i.receive(b" ", Instant::ZERO, &mut bus);
    let text = out(&mut i);
    assert_eq!(text.matches("7 0EBFF 00").count(), 24, "{text}");
    assert_eq!(lines_to_messages(&text)[0].1, dm1);
    assert!(text.ends_with('>'));
    // Not on protocol A: `?`.
    ask(&mut i, &mut bus, Instant::ZERO, "ATSP6");
    assert!(ask(&mut i, &mut bus, Instant::ZERO, "ATDM1").contains('?'));
    assert!(ask(&mut i, &mut bus, Instant::ZERO, "ATMPFECA").contains('?'));
}
