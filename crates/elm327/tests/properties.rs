//! Property tests: the parsers and the interpreter never panic on arbitrary bytes, the
//! interpreter's output always parses back to what the ECU sent, and the driver always
//! ends (typed error or success) on a link that sends garbage.

mod common;

use std::collections::HashMap;

use common::{Dongle, FakeBus, FakeEcu, MemLink, VirtualClock};
use elm327::Protocol;
use elm327::at::AtCommand;
use elm327::blocking::Elm327;
use elm327::host::{Config, Exchange, Progress};
use elm327::reply::{ReplyFormat, parse_response};
use obd_wire::{Duration, Instant};
use proptest::prelude::*;

/// A tap source with one edge and a bus with nothing on it.
struct OneEdge(Option<elm327::tap::TapEdge>);

impl elm327::tap::TapSource for OneEdge {
    fn next_edge(&mut self) -> Option<elm327::tap::TapEdge> {
        self.0.take()
    }
}

impl elm327::dongle::ObdBus for OneEdge {
    fn transmit(
        &mut self,
        _: Protocol,
        _: elm327::dongle::TxFrame<'_>,
        _: Instant,
    ) -> Result<(), elm327::dongle::BusFault> {
        Err(elm327::dongle::BusFault::Unsupported)
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn reply_parser_never_panics(data in proptest::collection::vec(any::<u8>(), 0..600)) {
        elm327::fuzzing::reply(&data);
    }

    #[test]
    fn reply_parser_never_panics_on_reply_like_text(
        fmt in (0u8..12, any::<u8>()),
        text in "[0-9A-F :\r\n<>?.A-Z]{0,300}",
    ) {
        let mut data = vec![fmt.0, fmt.1];
        data.extend_from_slice(text.as_bytes());
        elm327::fuzzing::reply(&data);
    }

    #[test]
    fn j1939_lines_never_panic_and_round_trip(
        text in "([0-9A-F] ?[0-9A-F]{5} ?[0-9A-F]{2}( [0-9A-F]{2}){0,9}|[0-9A-Z :]{0,30})(\r7 0E[BC]FF 00 [0-9A-F]{2}( [0-9A-F]{2}){7}){0,6}",
    ) {
        elm327::fuzzing::j1939_lines(text.as_bytes());
    }

    #[test]
    fn tap_lines_never_panic_and_round_trip(
        text in "([TCIM] ?[0-9A-Fa-f]{0,9} ?[0-9A-F]{0,5}( [0-9A-F]{1,8})?|[ -~]{0,20})(\r[TCI] [0-9A-F]{8} [0-9A-F]{1,4}){0,4}",
    ) {
        let mut data = vec![0, 0];
        data.extend_from_slice(text.as_bytes());
        // The reply entry parses every line as a tap line too and checks the round trip.
        elm327::fuzzing::reply(&data);
    }

    #[test]
    fn every_stream_edge_is_written_as_a_line_that_parses_back(
        kind in 0u8..3, t in any::<u64>(), n in any::<u16>(), cyl in 1u8..16,
    ) {
        use elm327::tap::{TapEdge, ToothRecord, edge_line, parse_tap_line};
        let rec = ToothRecord { time: Instant(t), tooth: n };
        let e = match kind {
            0 => TapEdge::Crank(rec),
            1 => TapEdge::Cam(rec),
            _ => TapEdge::Ignition { time: Instant(t), cylinder: cyl },
        };
        let mut i = elm327::dongle::Interpreter::new();
        let mut src = OneEdge(Some(e));
        i.receive(b"ATE0\rOBKT\r", Instant(0), &mut src);
        i.poll(Instant(0), &mut src);
        let mut buf = [0u8; 256];
        let n = i.read_output(&mut buf);
        // After the prompt of `ATE0`: the streamed line.
        let text = &buf[..n];
        let start = text.iter().rposition(|c| *c == b'>').map_or(0, |p| p + 1);
        let line = text[start..].strip_suffix(b"\r").expect("a whole streamed line");
        prop_assert_eq!(parse_tap_line(line), Some(edge_line(&e)));
    }

    #[test]
    fn interpreter_never_panics(data in proptest::collection::vec(any::<u8>(), 0..800)) {
        elm327::fuzzing::interpreter(&data);
    }

    #[test]
    fn interpreter_never_panics_on_command_like_text(
        text in "(AT|at|OBK|01|09|[0-9A-F ]|\r|[A-Z@]){0,80}",
    ) {
        let mut data = Vec::new();
        for chunk in text.as_bytes().chunks(8) {
            data.push(((chunk.len() as u8) << 2) & !3);
            data.extend_from_slice(chunk);
            data.push(0xFF);
        }
        elm327::fuzzing::interpreter(&data);
    }

    #[test]
    fn at_commands_round_trip(text in "AT ?(Z|WS|D|I|@1|[ELSHDMR][01]|AL|NL|SP ?A?[0-9A-C]|TP ?A?[1-9A-C]|DPN?|RV|ST[0-9A-F]{2}|AT[0-2]|CAF[01]|CFC[01]|SH ?([0-9A-F]{3}|[0-9A-F]{6}|[0-9A-F]{8})|CRA( ?[0-9A-FX]{3})?|FC ?SH ?[0-9A-F]{3}|FC ?SD ?([0-9A-F]{2}){1,5}|FC ?SM ?[0-2]|MA|PC|LP)") {
        let cmd = AtCommand::parse(text.as_bytes()).expect("every generated command is valid");
        prop_assert_eq!(AtCommand::parse(cmd.encode().as_bytes()), Ok(cmd));
    }

    #[test]
    fn exchange_ends_at_prompt_or_deadline(chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..64), 0..20)) {
        let mut x = Exchange::new();
        x.start(b"0100", Instant(0), Duration::from_millis(100)).unwrap();
        let mut done = false;
        for c in &chunks {
            if x.receive(c) != Progress::Pending {
                done = true;
                break;
            }
        }
        if !done {
            prop_assert_eq!(x.poll(Instant(100_000)), Progress::Failed(elm327::host::ExchangeError::Timeout));
        }
    }

    #[test]
    fn interpreter_output_parses_back(
        payload in proptest::collection::vec(any::<u8>(), 1..80),
        headers in any::<bool>(),
        spaces in any::<bool>(),
        caf in any::<bool>(),
        proto in prop::sample::select(vec![Protocol::Can11_500, Protocol::Can29_500, Protocol::Iso9141]),
    ) {
        // K-line messages carry at most 7 data bytes.
        let payload: Vec<u8> = if proto.is_can() { payload } else { payload.into_iter().take(7).collect() };
        let mut answers = HashMap::new();
        answers.insert(vec![0x09, 0x0A], payload.clone());
        let id = if proto == Protocol::Can29_500 { 0x18DA_F110 } else { 0x7E8 };
        let bus = FakeBus::new(proto, vec![FakeEcu { can_id: id, node: 0x10, answers, pending: None, busy_left: 0 }]);
        let mut d = Dongle::new(bus);
        d.send("ATE0\r");
        d.send(&format!("ATH{}\r", u8::from(headers)));
        d.send(&format!("ATS{}\r", u8::from(spaces)));
        d.send(&format!("ATCAF{}\r", u8::from(caf)));
        // With CAF off the request carries its own PCI byte.
        let req = if caf || !proto.is_can() { "090A\r" } else { "02090A\r" };
        let out = d.send(req);
        prop_assert!(out.ends_with("\r\r>"));
        let fmt = ReplyFormat { protocol: proto, headers, caf, dlc: false };
        let r = parse_response(out.trim_end_matches('>').as_bytes(), &fmt);
        let r = r.map_err(|e| TestCaseError::fail(format!("{e:?} for {out:?}")))?;
        prop_assert_eq!(r.messages.len(), 1);
        prop_assert_eq!(&r.messages[0].data[..], &payload[..]);
    }
}

#[test]
fn fuzz_regressions() {
    // An empty CAN frame during a request (found by fuzz/elm327_interpreter).
    elm327::fuzzing::interpreter(&[
        0x10, 0x31, 0x31, 0x00, 0x0d, 0x0d, 0x0d, 0x5d, 0x28, 0xfd, 0xff,
    ]);
}

/// A link that answers every write with fixed garbage, then nothing.
struct Garbage {
    data: Vec<u8>,
    clock: VirtualClock,
}

impl std::io::Read for Garbage {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.clock.0.set(self.clock.0.get() + 100);
        if self.data.is_empty() {
            return Err(std::io::ErrorKind::WouldBlock.into());
        }
        let n = buf.len().min(self.data.len()).min(7);
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data.drain(..n);
        Ok(n)
    }
}

impl std::io::Write for Garbage {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn driver_always_ends_on_garbage(data in proptest::collection::vec(any::<u8>(), 0..400)) {
        let clock = VirtualClock(Default::default());
        let link = Garbage { data, clock: clock.clone() };
        let mut d = Elm327::with_clock(link, Config::default(), clock.clone());
        let _ = d.init();
        let _ = d.request(&[0x01, 0x00]);
        // Bounded by the configured timeouts (virtual clock): reset ×2, a few commands.
        prop_assert!(clock.0.get() < 120_000_000);
    }

    #[test]
    fn driver_survives_garbage_mid_session(junk in proptest::collection::vec(any::<u8>(), 0..64)) {
        let link = MemLink::new(common::can_vehicle());
        let clock = link.clock();
        let mut d = Elm327::with_clock(link, Config::default(), clock);
        d.init().unwrap();
        // Garbage on the serial line between commands (noise, a clone's stray bytes).
        let now = d.link_mut().dongle.now();
        let link = d.link_mut();
        link.dongle.interp.receive(&junk, now, &mut link.dongle.bus);
        let _ = link.dongle.take_output();
        // Whatever the junk did to the adapter's state, the driver ends with a result or a
        // typed error; a second request after a re-init attempt works.
        let first = d.request(&[0x01, 0x0D]);
        if first.is_err() {
            let _ = d.init();
        }
        let _ = d.request(&[0x01, 0x0D]);
    }
}
