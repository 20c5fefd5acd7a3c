// The driver cases, included by tests/driver.rs once per link (the in-memory serial link
// and the Bluetooth LE GATT adapter at several MTUs); `Link` and `wrap` come from the
// including module.

use crate::common::{CloneQuirks, MemLink, VIN, VirtualClock, can_vehicle, vehicle};
use elm327::Protocol;
use elm327::blocking::{DriverError, Elm327};
use elm327::host::{Config, ExchangeError, InitError};
use obd_service::{EcuId, Framing, Transport, TransportError};
use obd_wire::CanId;
use obd_wire::Duration;

fn driver(link: MemLink, cfg: Config) -> Elm327<Link, VirtualClock> {
    let clock = link.clock();
    Elm327::with_clock(wrap(link), cfg, clock)
}

const SIX: [u8; 7] = [0x01, 0x04, 0x05, 0x0B, 0x0C, 0x0D, 0x11];

#[test]
fn init_detects_can11_and_every_speed_up() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    let s = d.init().unwrap().clone();
    assert_eq!(s.identity.as_str(), "ELM327 v1.5");
    assert_eq!(s.protocol, Protocol::Can11_500);
    assert!(s.headers);
    assert_eq!(s.ecus, 2);
    assert!(s.caps.count_suffix && s.caps.multi_pid && s.caps.repeat);
    assert_eq!(s.caps.adaptive, 1);
    assert_eq!(s.caps.timeout, Some(0x19));
    assert!(!s.quirks.echo_despite_e0);
    assert_eq!(d.framing(), Framing::Can);
    let st = d.link_mut().dongle.interp.settings().clone();
    assert!(!st.echo && !st.spaces && st.headers && st.timeout == 0x19);
}

#[test]
fn read_voltage_by_at_rv() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    let mv = d.read_voltage(Duration::from_millis(500)).unwrap();
    assert!(
        mv.is_some_and(|mv| (12_500..=12_700).contains(&mv)),
        "{mv:?}"
    );
    d.link_mut().dongle.bus.voltage = None;
    assert_eq!(d.read_voltage(Duration::from_millis(500)).unwrap(), None);
}

#[test]
fn requests_single_multi_frame_multi_ecu_and_multi_pid() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    let r = Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].ecu, EcuId::Can(CanId::Standard(0x7E8)));
    assert_eq!(r[0].data, vec![0x41, 0x0C, 0x1A, 0xF8]);
    let r = Transport::request(&mut d, &[0x01, 0x00]).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r[1].ecu, EcuId::Can(CanId::Standard(0x7E9)));
    let vin = Transport::request(&mut d, &[0x09, 0x02]).unwrap();
    assert_eq!(&vin[0].data[3..], VIN);
    let six = Transport::request(&mut d, &SIX).unwrap();
    assert_eq!(
        six[0].data,
        vec![
            0x41, 0x04, 0x7F, 0x05, 0x7B, 0x0B, 0x65, 0x0C, 0x1A, 0xF8, 0x0D, 0x32, 0x11, 0x26
        ]
    );
    // Repeating the same request line uses the bare CR (the second time the count digit
    // changed: only one ECU answers these PIDs).
    Transport::request(&mut d, &SIX).unwrap();
    let before = d.stats().bytes_written;
    Transport::request(&mut d, &SIX).unwrap();
    assert_eq!(d.stats().bytes_written - before, 1);
    assert_eq!(
        Transport::request(&mut d, &[0x01, 0x42]),
        Err(TransportError::NoResponse)
    );
}

#[test]
fn plain_session_gives_the_same_answers() {
    let mut fast = driver(MemLink::new(can_vehicle()), Config::default());
    let mut plain = driver(MemLink::new(can_vehicle()), Config::plain());
    let s = plain.init().unwrap();
    assert!(!s.caps.count_suffix && !s.caps.multi_pid && !s.caps.repeat);
    for req in [&SIX[..], &[0x09, 0x02], &[0x03], &[0x01, 0x00]] {
        assert_eq!(
            Transport::request(&mut fast, req).unwrap(),
            Transport::request(&mut plain, req).unwrap(),
            "{req:02X?}"
        );
    }
}

#[test]
fn other_protocols_are_detected() {
    for p in [Protocol::Iso9141, Protocol::Can29_500, Protocol::Can11_250] {
        let mut d = driver(MemLink::new(vehicle(p)), Config::default());
        let s = d.init().unwrap();
        assert_eq!(s.protocol, p);
        assert_eq!(s.caps.multi_pid, p.is_can(), "{p:?}");
        let r = Transport::request(&mut d, &[0x01, 0x0D]).unwrap();
        assert_eq!(r[0].data, vec![0x41, 0x0D, 0x32]);
        let want = if p.is_can() {
            EcuId::Can(if p == Protocol::Can29_500 {
                CanId::Extended(0x18DA_F110)
            } else {
                CanId::Standard(0x7E8)
            })
        } else {
            EcuId::KLine(0x10)
        };
        assert_eq!(r[0].ecu, want);
    }
}

#[test]
fn search_failure_falls_back_to_try_protocol_loop() {
    // A clone whose automatic search never succeeds: ATSP0 + 0100 answered UNABLE TO
    // CONNECT; the driver walks ATTPn + 0100.
    let mut link = MemLink::new(vehicle(Protocol::Can29_250));
    link.quirks = CloneQuirks {
        refuse: vec!["ATSP0"],
        ..CloneQuirks::default()
    };
    let mut d = driver(link, Config::default());
    assert_eq!(d.init(), Err(DriverError::Init(InitError::Refused)));
    let mut d = driver(
        MemLink::new(vehicle(Protocol::Can29_250)),
        Config::default(),
    );
    d.link_mut().quirks.refuse = vec!["0100"];
    // Every 0100 is refused: the whole TP loop runs and reports no vehicle.
    assert_eq!(
        d.init(),
        Err(DriverError::Init(InitError::NoVehicle(Some(
            elm327::reply::AdapterError::Unknown
        ))))
    );
}

#[test]
fn clone_quirks_fall_back() {
    let mut link = MemLink::new(can_vehicle());
    link.quirks = CloneQuirks {
        echo_always: true,
        refuse: vec!["ATS0", "ATDPN", "ATAT1"],
        refuse_count_suffix: true,
        refuse_bare_cr: true,
        strip_spaces: false,
        ..CloneQuirks::default()
    };
    let mut d = driver(link, Config::default());
    let s = d.init().unwrap().clone();
    assert!(s.quirks.echo_despite_e0 && s.quirks.spaces_forced && s.quirks.no_dpn);
    assert_eq!(s.protocol, Protocol::Can11_500);
    assert!(!s.caps.count_suffix && !s.caps.repeat);
    assert_eq!(s.caps.adaptive, 0);
    let r = Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    assert_eq!(r[0].data, vec![0x41, 0x0C, 0x1A, 0xF8]);
    let r = Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    assert_eq!(r[0].data, vec![0x41, 0x0C, 0x1A, 0xF8]);
}

#[test]
fn missing_spaces_clone_reads_the_same() {
    let mut link = MemLink::new(can_vehicle());
    link.quirks.strip_spaces = true;
    link.quirks.refuse = vec!["ATS0"];
    let mut d = driver(link, Config::default());
    d.init().unwrap();
    let vin = Transport::request(&mut d, &[0x09, 0x02]).unwrap();
    assert_eq!(&vin[0].data[3..], VIN);
}

#[test]
fn pulled_cable_ends_in_a_typed_timeout() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    d.link_mut().cut = true;
    let clock = d.link_mut().clock();
    let t0 = clock.0.get();
    assert_eq!(
        d.request(&[0x01, 0x0C]).unwrap_err(),
        DriverError::Exchange(ExchangeError::Timeout)
    );
    let waited = Duration(clock.0.get() - t0);
    // The stated timeout (virtual clock), plus at most one poll interval.
    assert!(waited >= Duration::from_secs(2) && waited <= Duration::from_millis(2_002));
    // The cable comes back: the driver drains, resynchronises and works again.
    d.link_mut().cut = false;
    let r = d.request(&[0x01, 0x0D]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0D, 0x32]);
    assert!(d.stats().resyncs >= 1);
}

#[test]
fn late_reply_after_a_host_timeout_is_not_taken_for_the_next() {
    let cfg = Config {
        command_timeout: Duration::from_millis(100),
        ..Config::default()
    };
    let mut d = driver(MemLink::new(can_vehicle()), cfg);
    d.init().unwrap();
    // The ECU is slow once: the adapter answers after the host gave up.
    d.link_mut().dongle.bus.latency = Duration::from_millis(150);
    assert_eq!(
        d.request(&[0x01, 0x0C]).unwrap_err(),
        DriverError::Exchange(ExchangeError::Timeout)
    );
    d.link_mut().dongle.bus.latency = Duration::from_millis(8);
    let r = d.request(&[0x01, 0x0D]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0D, 0x32]);
    assert_eq!(d.stats().resyncs, 1);
    assert_eq!(d.stats().stale_messages, 1, "the late 41 0C was dropped");
}

#[test]
fn answers_matches_request_and_negative_responses() {
    use elm327::blocking::driver::answers;
    assert!(answers(&[0x01, 0x0C], &[0x41, 0x0C, 0x1A, 0xF8]));
    assert!(!answers(&[0x01, 0x0D], &[0x41, 0x0C, 0x1A, 0xF8]));
    assert!(answers(&[0x03], &[0x43, 0x00]));
    assert!(answers(&[0x09, 0x02], &[0x7F, 0x09, 0x12]));
    assert!(!answers(&[0x09, 0x02], &[0x7F, 0x01, 0x12]));
    assert!(!answers(&[0x01, 0x00], &[]));
}

#[test]
fn closed_link_is_disconnected() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    d.link_mut().eof = true;
    assert_eq!(
        d.request(&[0x01, 0x0C]).unwrap_err(),
        DriverError::Disconnected
    );
}

#[test]
fn lv_reset_mid_session_reinitialises() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    let link: &mut MemLink = d.link_mut();
    link.dongle.interp.brown_out(&mut link.dongle.bus);
    let r = Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    assert_eq!(r[0].data, vec![0x41, 0x0C, 0x1A, 0xF8]);
    assert_eq!(d.stats().reinits, 1);
    assert!(
        !d.link_mut().dongle.interp.settings().echo,
        "re-init turned echo off again"
    );
}

#[test]
fn banner_mid_session_reinitialises() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    let link: &mut MemLink = d.link_mut();
    link.dongle.interp = elm327::dongle::Interpreter::new();
    link.dongle.interp.power_on();
    let r = Transport::request(&mut d, &[0x09, 0x02]).unwrap();
    assert_eq!(&r[0].data[3..], VIN);
    assert_eq!(d.stats().reinits, 1);
}

struct Endless;

impl std::io::Read for Endless {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let pattern = b"41 00 BE 3F A8 13\r";
        let n = buf.len().min(pattern.len());
        buf[..n].copy_from_slice(&pattern[..n]);
        Ok(n)
    }
}

impl std::io::Write for Endless {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn reply_that_never_ends_times_out() {
    let clock = VirtualClock(Default::default());
    // Every read takes 1 ms of virtual time.
    struct Slow(Endless, VirtualClock);
    impl std::io::Read for Slow {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            self.1.0.set(self.1.0.get() + 1_000);
            self.0.read(buf)
        }
    }
    impl std::io::Write for Slow {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut d = Elm327::with_clock(Slow(Endless, clock.clone()), Config::default(), clock);
    let e = d.command(b"0100", Duration::from_millis(500)).unwrap_err();
    assert!(matches!(
        e,
        DriverError::Exchange(ExchangeError::Timeout | ExchangeError::Overflow)
    ));
    assert_eq!(
        d.init().unwrap_err(),
        DriverError::Init(InitError::NoAdapter),
        "an endless stream is no adapter, and init ends"
    );
}

#[test]
fn count_suffix_learns_how_many_ecus_answer_each_pid() {
    // Two ECUs answer 01 00, only the engine answers 01 0C.
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    let clock = d.link_mut().clock();
    let t0 = clock.0.get();
    Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    let first = clock.0.get() - t0;
    let t1 = clock.0.get();
    Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    let second = clock.0.get() - t1;
    // First time the suffix is 2 and the adapter waits for a second answer (its adaptive
    // wait after the engine's); then the suffix is 1 and it returns at the first answer.
    assert!(second + 20_000 <= first, "{first} µs then {second} µs");
    assert_eq!(d.stats().stale_messages, 0);
}

#[test]
fn adapter_busy_at_connect_is_stopped_and_reset() {
    let mut link = MemLink::new(can_vehicle());
    // The adapter is in the middle of a protocol search when the host connects.
    link.dongle.bus.silent = true;
    let now = link.dongle.now();
    link.dongle
        .interp
        .receive(b"0100\r", now, &mut link.dongle.bus);
    let _ = link.dongle.take_output();
    link.dongle.bus.silent = false;
    let mut d = driver(link, Config::default());
    let s = d.init().unwrap().clone();
    assert_eq!(s.protocol, Protocol::Can11_500);
    assert_eq!(
        d.stats().resyncs,
        1,
        "the warm start met STOPPED, the link was drained before ATZ"
    );
}

#[test]
fn multi_pid_detected_without_pid_20() {
    let mut ecu = crate::common::FakeEcu::engine(0x7E8);
    ecu.answers
        .insert(vec![0x01, 0x00], vec![0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x12]);
    let bus = crate::common::FakeBus::new(Protocol::Can11_500, vec![ecu]);
    let mut d = driver(MemLink::new(bus), Config::default());
    assert!(d.init().unwrap().caps.multi_pid);
    let sent = &d.link_mut().dongle.bus.sent;
    assert!(
        sent.iter()
            .any(|(_, b, _)| b[..4] == [0x03, 0x01, 0x0C, 0x0D]),
        "tested with PIDs 0C and 0D"
    );
}

#[test]
fn a_count_digit_refused_after_several_pids_is_kept_for_single_pids() {
    let mut link = MemLink::new(can_vehicle());
    link.quirks.refuse_count_after_multi_pid = true;
    let mut d = driver(link, Config::default());
    let s = d.init().unwrap().clone();
    assert!(s.caps.count_suffix && s.caps.multi_pid && !s.caps.count_suffix_multi);
    let r = Transport::request(&mut d, &[0x01, 0x0C, 0x0D, 0x05]).unwrap();
    assert_eq!(
        r[0].data,
        vec![0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x32, 0x05, 0x7B]
    );
    let r = Transport::request(&mut d, &[0x01, 0x0C]).unwrap();
    assert_eq!(r[0].data, vec![0x41, 0x0C, 0x1A, 0xF8]);
    let lines = &d.link_mut().lines;
    assert!(lines.iter().any(|l| l == "010C0D05"), "{lines:?}");
    assert!(
        lines.iter().any(|l| l == "010C1" || l == "010C2"),
        "{lines:?}"
    );
    assert!(
        !lines
            .iter()
            .any(|l| l.starts_with("010C0D05") && l.len() == 9)
    );
}

#[test]
fn the_count_digit_comes_from_the_supported_pid_answers() {
    // Two ECUs answer 01 00; the transmission announces no PID 11, so after discovery
    // the first 01 11 already carries the count 1.
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    Transport::request(&mut d, &[0x01, 0x00]).unwrap();
    Transport::request(&mut d, &[0x01, 0x11]).unwrap();
    let lines = &d.link_mut().lines;
    assert_eq!(lines.last().map(String::as_str), Some("01111"), "{lines:?}");
}

/// The engine's answer to 01 00 after `n` "response pending" frames `gap` apart; the
/// transmission answers at once.
fn pending_engine(n: u8, gap: Duration) -> Elm327<Link, VirtualClock> {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    d.request(&[0x01, 0x00]).unwrap();
    d.link_mut().dongle.bus.ecus[0].pending = Some((n, gap));
    d
}

#[test]
fn response_pending_is_waited_for_and_not_returned() {
    let mut d = pending_engine(2, Duration::from_millis(300));
    let r = d.request(&[0x01, 0x00]).unwrap();
    let data: Vec<&[u8]> = r.messages.iter().map(|m| &m.data[..]).collect();
    assert_eq!(data.len(), 2, "{data:02X?}");
    assert!(data.contains(&&[0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13][..]));
    assert!(data.contains(&&[0x41, 0x00, 0x98, 0x18, 0x00, 0x00][..]));
    assert_eq!(d.stats().interim_rounds, 0, "the adapter waited P2* itself");
}

#[test]
fn an_answer_later_than_the_adapters_p2_star_is_asked_for_again_with_the_timer_held() {
    // Pending once, the answer 6 s later: past the adapter's P2*max, which ends the reply
    // with the pending frame only; asked again, the ECU answers at once.
    let mut d = pending_engine(1, Duration::from_secs(6));
    let first = d.link_mut().lines.len();
    let r = d.request(&[0x01, 0x00]).unwrap();
    let data: Vec<&[u8]> = r.messages.iter().map(|m| &m.data[..]).collect();
    assert_eq!(data.len(), 2, "{data:02X?}");
    assert!(data.contains(&&[0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13][..]));
    let lines = d.link_mut().lines[first..].to_vec();
    assert_eq!(
        lines,
        ["", "ATAT0", "ATSTFF", "0100", "ATST19", "ATAT1"],
        "the repeat holds the adapter's timer and restores it"
    );
    assert_eq!(d.stats().interim_rounds, 1);
}

#[test]
fn busy_repeat_request_is_repeated_and_other_ecus_are_kept() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    d.link_mut().dongle.bus.ecus[0].busy_left = 2;
    let r = d.request(&[0x01, 0x00]).unwrap();
    let data: Vec<&[u8]> = r.messages.iter().map(|m| &m.data[..]).collect();
    assert_eq!(data.len(), 2, "{data:02X?}");
    assert!(data.contains(&&[0x41, 0x00, 0xBE, 0x3F, 0xA8, 0x13][..]));
    assert_eq!(d.stats().interim_rounds, 2);
}

#[test]
fn an_ecu_busy_for_good_is_returned_with_its_negative_response() {
    let mut d = driver(MemLink::new(can_vehicle()), Config::default());
    d.init().unwrap();
    d.link_mut().dongle.bus.ecus[0].busy_left = 200;
    let r = d.request(&[0x01, 0x00]).unwrap();
    let data: Vec<&[u8]> = r.messages.iter().map(|m| &m.data[..]).collect();
    assert!(data.contains(&&[0x7F, 0x01, 0x21][..]), "{data:02X?}");
    assert!(data.contains(&&[0x41, 0x00, 0x98, 0x18, 0x00, 0x00][..]));
    assert_eq!(
        d.stats().interim_rounds,
        elm327::blocking::driver::MAX_INTERIM_ROUNDS
    );
}

#[test]
fn two_ecus_without_headers_that_answer_the_same_bytes_are_both_kept() {
    let mut bus = can_vehicle();
    let same = bus.ecus[0].answers[&vec![0x01, 0x00]].clone();
    bus.ecus[1].answers.insert(vec![0x01, 0x00], same.clone());
    let mut link = MemLink::new(bus);
    link.quirks = CloneQuirks {
        refuse: vec!["ATH1"],
        ..CloneQuirks::default()
    };
    let mut d = driver(link, Config::default());
    assert!(!d.init().unwrap().headers);
    let r = d.request(&[0x01, 0x00]).unwrap();
    assert_eq!(r.messages.len(), 2, "{:02X?}", r.messages);
    assert!(r.messages.iter().all(|m| m.data[..] == same[..]));
}

/// After an out-of-step moment, every one of these requests gets its own answer.
fn every_request_gets_its_own_answer(d: &mut Elm327<Link, VirtualClock>) {
    for _ in 0..2 {
        let r = d.request(&[0x01, 0x0D]).unwrap();
        assert_eq!(&r.messages[0].data[..], &[0x41, 0x0D, 0x32]);
        let r = d.request(&[0x01, 0x0C]).unwrap();
        assert_eq!(&r.messages[0].data[..], &[0x41, 0x0C, 0x1A, 0xF8]);
        let r = Transport::request(d, &[0x09, 0x02]).unwrap();
        assert_eq!(&r[0].data[3..], VIN);
        let r = d.request(&[0x03]).unwrap();
        assert_eq!(&r.messages[0].data[..], &[0x43, 0x01, 0x03, 0x00]);
        let r = d.request(&[0x01, 0x00]).unwrap();
        assert_eq!(r.messages.len(), 2, "{:02X?}", r.messages);
        let mv = d.read_voltage(Duration::from_millis(500)).unwrap();
        assert!(mv.is_some_and(|mv| mv > 12_000), "{mv:?}");
    }
}

/// A driver in session on the two-ECU CAN car, with `quirks`.
fn in_session(quirks: CloneQuirks) -> Elm327<Link, VirtualClock> {
    let mut link = MemLink::new(can_vehicle());
    link.quirks = quirks;
    let mut d = driver(link, Config::default());
    d.init().unwrap();
    d
}

#[test]
fn a_stray_prompt_before_a_reply_is_dropped_and_the_driver_stays_in_step() {
    let mut d = in_session(CloneQuirks::default());
    d.link_mut().inject = b">".to_vec();
    let r = d.request(&[0x01, 0x0C]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0C, 0x1A, 0xF8]);
    assert_eq!(d.stats().foreign_replies, 1);
    every_request_gets_its_own_answer(&mut d);
    assert_eq!(d.stats().foreign_replies, 1);
    assert_eq!(d.stats().resyncs, 0, "no timeout");
}

#[test]
fn two_stray_prompts_are_both_dropped() {
    let mut d = in_session(CloneQuirks::default());
    d.link_mut().inject = b"\r>\r\r>".to_vec();
    let r = d.request(&[0x01, 0x0C]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0C, 0x1A, 0xF8]);
    assert_eq!(d.stats().foreign_replies, 2);
    every_request_gets_its_own_answer(&mut d);
    // Before an AT command, and with a clone that echoes every command.
    let mut d = in_session(CloneQuirks {
        echo_always: true,
        ..CloneQuirks::default()
    });
    d.link_mut().inject = b">>".to_vec();
    let mv = d.read_voltage(Duration::from_millis(500)).unwrap();
    assert!(mv.is_some_and(|mv| mv > 12_000), "{mv:?}");
    every_request_gets_its_own_answer(&mut d);
    assert_eq!(d.stats().foreign_replies, 2);
}

#[test]
fn a_reply_for_another_pid_is_dropped_and_the_own_one_read() {
    let mut d = in_session(CloneQuirks::default());
    // The late answer to an earlier 01 0D, as this session prints it (headers, no spaces).
    d.link_mut().inject = b"7E803410D32\r\r>".to_vec();
    let r = d.request(&[0x01, 0x0C]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0C, 0x1A, 0xF8]);
    assert_eq!(d.stats().foreign_replies, 1);
    // A late data reply before an AT command, a late OK before a value command.
    d.link_mut().inject = b"7E803410D32\r\r>".to_vec();
    assert!(d.command(b"ATH1", Duration::from_millis(500)).is_ok());
    d.link_mut().inject = b"OK\r\r>".to_vec();
    let mv = d.read_voltage(Duration::from_millis(500)).unwrap();
    assert!(mv.is_some_and(|mv| mv > 12_000), "{mv:?}");
    assert_eq!(d.stats().foreign_replies, 3);
    every_request_gets_its_own_answer(&mut d);
    assert_eq!(d.stats().foreign_replies, 3);
}

#[test]
fn the_echo_of_the_previous_command_marks_its_late_reply() {
    let mut d = in_session(CloneQuirks {
        echo_always: true,
        ..CloneQuirks::default()
    });
    let id = d.command(b"ATI", Duration::from_millis(500)).unwrap();
    assert!(String::from_utf8_lossy(&id).contains("ELM327"));
    // ATI's reply again (a repeated notification): text that would fit AT DP.
    d.link_mut().inject = b"ATI\rELM327 v1.5\r\r>".to_vec();
    let dp = d.command(b"ATDP", Duration::from_millis(500)).unwrap();
    assert!(String::from_utf8_lossy(&dp).contains("15765"), "{dp:?}");
    assert_eq!(d.stats().foreign_replies, 1);
    every_request_gets_its_own_answer(&mut d);
}

#[test]
fn a_late_reply_after_a_timeout_leaves_every_later_request_in_step() {
    let cfg = Config {
        command_timeout: Duration::from_millis(100),
        ..Config::default()
    };
    let mut d = driver(MemLink::new(can_vehicle()), cfg);
    d.init().unwrap();
    for slow in [150, 400, 1_500] {
        d.link_mut().dongle.bus.latency = Duration::from_millis(slow);
        assert_eq!(
            d.request(&[0x01, 0x0C]).unwrap_err(),
            DriverError::Exchange(ExchangeError::Timeout),
            "{slow} ms"
        );
        d.link_mut().dongle.bus.latency = Duration::from_millis(8);
        every_request_gets_its_own_answer(&mut d);
    }
    // And the late reply arriving after the drain, before the next request's own.
    d.link_mut().inject = b"7E803410C1AF8\r\r>".to_vec();
    let r = d.request(&[0x01, 0x0D]).unwrap();
    assert_eq!(&r.messages[0].data[..], &[0x41, 0x0D, 0x32]);
    every_request_gets_its_own_answer(&mut d);
}
