//! The dongle on a K-line: ELM327 commands in, `obd_kline` ECUs on a simulated line with a
//! virtual clock (`dongle::sim::kline_line::SimKLine`), the dongle's K-line bus running the
//! `obd_kline` tester core through the `KLinePort` trait. Protocols 3, 4, 5 set directly and
//! found by the ATSP0 search when no CAN ECU answers.

use dongle::sim::car::SimCar;
use dongle::sim::kline_line::SimKLine;
use dongle::{CanFault, CanPort, Dongle, KLinePort};
use misfire::{Monitor, MonitorConfig, Wheel};
use obd_kline::{EcuConfig, Protocol as K};
use obd_wire::{CanFrame, Duration, Instant};

mod common;
use common::NoCanNode;

/// A CAN controller that queues every frame and never hears an answer (a controller in
/// automatic retransmission before it reaches error passive): each CAN protocol of the
/// search costs its whole response timeout.
#[derive(Debug, Default)]
struct SilentCan {
    sent: u32,
}

impl CanPort for SilentCan {
    fn open(&mut self, _bitrate: u32, _now: Instant) -> Result<(), CanFault> {
        Ok(())
    }
    fn close(&mut self) {}
    fn transmit(&mut self, _frame: &CanFrame, _now: Instant) -> Result<(), CanFault> {
        self.sent += 1;
        Ok(())
    }
    fn receive(&mut self, _now: Instant) -> Option<CanFrame> {
        None
    }
}

struct Bench<P: CanPort> {
    dongle: Dongle<P, 4, SimKLine<2>>,
}

fn monitor() -> Monitor<4> {
    let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
    Monitor::new(cfg).expect("valid monitor config")
}

impl<P: CanPort> Bench<P> {
    fn new(can: P, ecus: &[EcuConfig]) -> Self {
        let mut line = SimKLine::<2>::new(Instant(1_000));
        for e in ecus {
            line.add_ecu(*e).expect("room for the ECU");
        }
        let mut b = Bench {
            dongle: Dongle::with_kline(can, line, monitor()),
        };
        let banner = b.drain_until_prompt(Duration::from_millis(10));
        assert!(banner.contains("ELM327 v1.5"), "{banner:?}");
        b
    }

    fn line(&mut self) -> &mut SimKLine<2> {
        self.dongle.kline_port_mut().expect("a K-line board")
    }

    fn now(&mut self) -> Instant {
        self.line().now()
    }

    /// Polls the dongle on the line's clock, 1 ms at a time, until the prompt.
    fn drain_until_prompt(&mut self, limit: Duration) -> String {
        let end = self.now() + limit;
        let mut out = Vec::new();
        let mut buf = [0u8; 256];
        loop {
            let now = self.now();
            self.dongle.poll(now);
            loop {
                let n = self.dongle.read_output(&mut buf);
                if n == 0 {
                    break;
                }
                out.extend_from_slice(&buf[..n]);
            }
            if out.last() == Some(&b'>') || now >= end {
                break;
            }
            self.line().advance_to(now + Duration::from_millis(1));
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    fn command(&mut self, line: &str) -> String {
        let now = self.now();
        self.dongle.on_host_bytes(line.as_bytes(), now);
        let now = self.now();
        self.dongle.on_host_bytes(b"\r", now);
        self.drain_until_prompt(Duration::from_secs(10))
    }

    /// Polls without a command for `d` of virtual time (the keep-alive runs meanwhile).
    fn idle(&mut self, d: Duration) {
        let end = self.now() + d;
        while self.now() < end {
            let now = self.now();
            let next = self.dongle.poll(now).unwrap_or(end).min(end);
            let step = if next > now {
                next
            } else {
                now + Duration::from_micros(100)
            };
            self.line()
                .advance_to(step.min(now + Duration::from_millis(5)));
        }
    }
}

fn iso9141() -> EcuConfig {
    EcuConfig::new(K::Iso9141, 0x10)
}

/// The dongle on the K-line with one ISO 9141-2 engine ECU, protocol 3 set.
fn on_iso9141() -> Bench<NoCanNode> {
    let mut b = Bench::new(NoCanNode::default(), &[iso9141()]);
    assert!(b.command("ATSP3").contains("OK"));
    b
}

#[test]
fn atsp3_0100_gives_the_iso9141_ecus_answer_in_elm327_format() {
    let mut b = Bench::new(NoCanNode::default(), &[iso9141()]);
    assert!(b.command("ATE0").contains("OK"));
    assert!(b.command("ATSP3").contains("OK"));
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
    assert_eq!(b.line().baud(), Some(10_400));
    // 5-baud address 0x33: the start bit, then runs of equal bits, then the stop bit.
    assert!(b.line().drives() >= 4, "{}", b.line().drives());
    // The session is open: the next request goes out without a new init.
    let out = b.command("010C");
    assert!(!out.contains("BUS INIT"), "{out:?}");
    assert!(out.contains("41 0C 0C 80"), "{out:?}");
    // With headers: the ISO 9141-2 response header 48 6B 10 and the checksum byte.
    assert!(b.command("ATH1").contains("OK"));
    let out = b.command("010D");
    // 48+6B+10+41+0D+00 = 0x111 -> 0x11.
    assert!(out.contains("48 6B 10 41 0D 00 11"), "{out:?}");
    assert!(b.command("ATDPN").contains('3'));
}

#[test]
fn atsp5_fast_init_and_atsp4_five_baud_kwp() {
    let mut b = Bench::new(NoCanNode::default(), &[EcuConfig::new(K::KwpFast, 0x10)]);
    assert!(b.command("ATSP5").contains("OK"));
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
    // Fast init is one low and one high drive (25 ms each), not 5-baud bits.
    assert_eq!(b.line().drives(), 2);
    assert!(b.command("ATH1").contains("OK"));
    let out = b.command("010D");
    // ISO 14230-4 response header: format 0x83, target F1, source 10.
    assert!(out.contains("83 F1 10 41 0D 00 D2"), "{out:?}");

    let mut b = Bench::new(NoCanNode::default(), &[EcuConfig::new(K::Kwp5Baud, 0x10)]);
    assert!(b.command("ATSP4").contains("OK"));
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
}

#[test]
fn atsp0_search_finds_the_kline_when_no_can_ecu_answers() {
    for (ecu, digit) in [
        (iso9141(), "A3"),
        (EcuConfig::new(K::Kwp5Baud, 0x10), "A4"),
        (EcuConfig::new(K::KwpFast, 0x10), "A5"),
    ] {
        let mut b = Bench::new(NoCanNode::default(), &[ecu]);
        assert!(b.command("ATSP0").contains("OK"));
        let out = b.command("0100");
        assert!(out.contains("SEARCHING..."), "{out:?}");
        assert!(out.contains("41 00 98 18 00 00"), "{digit}: {out:?}");
        let dpn = b.command("ATDPN");
        assert!(dpn.contains(digit), "{digit}: {dpn:?}");
        // CAN was tried first: all four ISO 15765-4 protocols opened the controller.
        assert!(b.dongle.port_mut().opened >= 1);
    }
}

#[test]
fn the_search_times_out_through_silent_can_and_then_finds_the_kline() {
    let mut b = Bench::new(SilentCan::default(), &[EcuConfig::new(K::KwpFast, 0x10)]);
    let out = b.command("0100");
    assert!(out.contains("SEARCHING..."), "{out:?}");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
    // One request on each of the four ISO 15765-4 protocols before the K-line.
    assert_eq!(b.dongle.port_mut().sent, 4);
    assert!(b.command("ATDPN").contains("A5"));
}

#[test]
fn a_kwp_ecu_found_by_the_iso9141_try_is_not_initialised_twice() {
    let mut b = Bench::new(NoCanNode::default(), &[EcuConfig::new(K::Kwp5Baud, 0x10)]);
    let before = b.now();
    let out = b.command("0100");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
    // One 5-baud init (W5 300 ms + 2 s address + W1..W4) plus one request: well under two
    // inits on the virtual clock.
    let took = b.now() - before;
    assert!(took < Duration::from_millis(4_000), "{took:?}");
    assert!(b.command("ATDPN").contains("A4"));
}

#[test]
fn can_is_tried_before_the_kline() {
    let mut b = Bench::new(SimCar::new(), &[iso9141()]);
    let out = b.command("0100");
    assert!(out.contains("41 00 98 18 00 00"), "{out:?}");
    assert!(b.command("ATDPN").contains("A6"));
    // The K-line ECU never saw an initialisation.
    assert!(!b.line().ecu(0).expect("ecu").in_session());
    assert!(b.dongle.kline().expect("kline").session().is_none());
}

#[test]
fn no_kline_ecu_fails_the_init_and_the_search_in_bounded_time() {
    let mut b = Bench::new(NoCanNode::default(), &[]);
    assert!(b.command("ATSP3").contains("OK"));
    let before = b.now();
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...ERROR"), "{out:?}");
    assert!(b.now() - before < Duration::from_secs(5));
    assert!(b.command("ATSP0").contains("OK"));
    let before = b.now();
    let out = b.command("0100");
    assert!(out.contains("UNABLE TO CONNECT"), "{out:?}");
    // One 5-baud initialisation serves protocols 3 and 4, then one fast init for 5.
    let took = b.now() - before;
    assert!(took < Duration::from_millis(3_600), "{took:?}");
    // A protocol set by hand tries its own initialisation again.
    assert!(b.command("ATSP4").contains("OK"));
    let before = b.now();
    assert!(b.command("0100").contains("BUS INIT: ...ERROR"));
    assert!(b.now() - before > Duration::from_secs(2));
}

#[test]
fn the_keep_alive_holds_the_session_between_requests() {
    let mut b = on_iso9141();
    assert!(b.command("0100").contains("41 00"));
    // Longer than P3 max (5 s): without the keep-alive the ECU would drop the session.
    b.idle(Duration::from_secs(12));
    assert!(b.line().ecu(0).expect("ecu").in_session());
    let out = b.command("010C");
    assert!(!out.contains("BUS INIT"), "{out:?}");
    assert!(out.contains("41 0C"), "{out:?}");
}

#[test]
fn a_lost_session_is_initialised_again_on_the_next_request() {
    let mut b = on_iso9141();
    assert!(b.command("0100").contains("41 00"));
    b.line().ecu_mut(0).expect("ecu").set_silent(true);
    b.idle(Duration::from_secs(6));
    assert!(b.dongle.kline().expect("kline").session().is_none());
    b.line().ecu_mut(0).expect("ecu").set_silent(false);
    // Let the ECU's own P3 max run out so it waits for a new init.
    b.idle(Duration::from_secs(6));
    let out = b.command("010C");
    // The dongle initialises again, without blocking, and says so as an ELM327 does.
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 0C"), "{out:?}");
}

#[test]
fn a_character_during_the_kline_init_stops_it_and_releases_the_line() {
    let mut b = on_iso9141();
    let now = b.now();
    b.dongle.on_host_bytes(b"0100\r", now);
    // One second into the 5-baud address: the dongle keeps answering its host link.
    let first = b.drain_until_prompt(Duration::from_millis(1_000));
    assert!(
        first.contains("BUS INIT: .") && !first.contains('>'),
        "{first:?}"
    );
    assert!(b.dongle.kline().expect("kline").initialising());
    let now = b.now();
    b.dongle.on_host_bytes(b"X", now);
    let out = first + &b.drain_until_prompt(Duration::from_millis(100));
    assert!(out.ends_with("BUS INIT: ...STOPPED\r\r>"), "{out:?}");
    let k = b.dongle.kline().expect("kline");
    assert!(!k.initialising() && k.session().is_none());
    // After W5 the next request initialises from scratch and is answered.
    b.idle(Duration::from_secs(3));
    let out = b.command("0100");
    assert!(out.contains("BUS INIT: ...OK"), "{out:?}");
    assert!(out.contains("41 00"), "{out:?}");
}

#[test]
fn an_unanswered_pid_is_no_data() {
    let mut b = on_iso9141();
    assert!(b.command("0100").contains("41 00"));
    let out = b.command("0142");
    assert!(out.contains("NO DATA"), "{out:?}");
}

#[test]
fn two_ecus_answer_on_two_lines() {
    let mut tcm = EcuConfig::new(K::Iso9141, 0x18);
    tcm.answers_init = false;
    tcm.timing.p2 = Duration::from_millis(45);
    let mut b = Bench::new(NoCanNode::default(), &[iso9141(), tcm]);
    assert!(b.command("ATSP3").contains("OK"));
    assert!(b.command("ATH1").contains("OK"));
    let out = b.command("0100");
    assert!(out.contains("48 6B 10 41 00 98 18 00 00"), "{out:?}");
    assert!(out.contains("48 6B 18 41 00 98 18 00 00"), "{out:?}");
    assert!(b.line().ecu(1).expect("tcm").in_session());
}
