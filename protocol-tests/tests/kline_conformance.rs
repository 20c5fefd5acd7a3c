//! K-line conformance: the obd-kline tester against obd-kline ECU responders on the
//! virtual line, timing checked exactly on the virtual clock. Each test's doc comment
//! names the clause (ISO 9141-2 §5.3 W/P times, ISO 14230-2 §5.2.4 fast init,
//! ISO 14230-4 §6 negative responses, SAE J1979 §6.2 keep-alive).

use obd_kline::ecu::{EcuConfig, EcuEvent, EcuResponder};
use obd_kline::tester::{Event, LinkError, Tester};
use obd_kline::timing::*;
use obd_kline::{
    InitMode, LineAction, LineLevel, Party, Protocol, TesterTiming, Trace, VirtualLine,
};
use obd_wire::{Duration, Instant};

#[path = "kline_conformance/init.rs"]
mod init;

const ENGINE: u8 = 0x10;
const TRANS: u8 = 0x18;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn at_ms(v: u64) -> Instant {
    Instant::ZERO + ms(v)
}

/// Answers to one request: (data, delay after bus idle; `None` = the ECU's P2).
type Answers = Vec<(Vec<u8>, Option<Duration>)>;
/// A simulated ECU application.
type Answerer = Box<dyn FnMut(&[u8]) -> Answers>;

/// The virtual line with a recorder and an answering simulator.
struct Sim {
    line: VirtualLine<2>,
    trace: Vec<Trace>,
    /// Per ECU: a function from request data to answers (data, delay after bus idle).
    answer: Vec<Answerer>,
}

fn pid_0100(src: u8) -> Vec<u8> {
    match src {
        ENGINE => vec![0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13],
        _ => vec![0x41, 0x00, 0x80, 0x00, 0x00, 0x01],
    }
}

impl Sim {
    fn new(tester: Tester, ecus: &[EcuConfig]) -> Self {
        let mut line = VirtualLine::new(tester);
        let mut answer: Vec<Answerer> = Vec::new();
        for c in ecus {
            line.add_ecu(EcuResponder::new(*c)).unwrap();
            let src = c.address;
            answer.push(Box::new(move |req: &[u8]| {
                if req == [0x01, 0x00] {
                    vec![(pid_0100(src), None)]
                } else {
                    vec![]
                }
            }));
        }
        Sim {
            line,
            trace: Vec::new(),
            answer,
        }
    }

    fn one(protocol: Protocol) -> Self {
        Sim::new(Tester::default(), &[EcuConfig::new(protocol, ENGINE)])
    }

    /// Runs until `until`, recording everything and answering ECU requests.
    fn run_until(&mut self, until: Instant) {
        while let Some(t) = self.line.step(until) {
            if let Trace::Ecu {
                index,
                event: EcuEvent::Request { data },
                ..
            } = &t
            {
                let answers = (self.answer[*index])(data);
                let ecu = self.line.ecu_mut(*index).unwrap();
                for (d, delay) in answers {
                    match delay {
                        Some(delay) => ecu.respond_after(&d, delay).unwrap(),
                        None => ecu.respond(&d).unwrap(),
                    }
                }
            }
            self.trace.push(t);
        }
    }

    fn run_for(&mut self, d: Duration) {
        let until = self.line.now() + d;
        self.run_until(until);
    }

    fn connect(&mut self, mode: InitMode) -> Instant {
        let now = self.line.now();
        self.line.tester.connect(now, mode);
        let limit = now + Duration::from_secs(4);
        while self.connected_at().is_none() && self.line.now() < limit {
            let step = self.line.now() + ms(1);
            self.run_until(step);
        }
        self.connected_at().expect("connected")
    }

    fn tester_events(&self) -> Vec<(Instant, Event)> {
        self.trace
            .iter()
            .filter_map(|t| match t {
                Trace::Tester { at, event } => Some((*at, event.clone())),
                _ => None,
            })
            .collect()
    }

    fn connected_at(&self) -> Option<Instant> {
        self.tester_events()
            .into_iter()
            .find(|(_, e)| matches!(e, Event::Connected { .. }))
            .map(|(t, _)| t)
    }

    /// Every line action with its time and the party that took it.
    fn actions(&self) -> impl Iterator<Item = (Instant, Party, LineAction)> + '_ {
        self.trace.iter().filter_map(|t| match t {
            Trace::Action { at, party, action } => Some((*at, *party, *action)),
            _ => None,
        })
    }

    /// Every `Send` with its start time and sender.
    fn sends(&self) -> Vec<(Instant, Party, u8)> {
        self.actions()
            .filter_map(|(at, party, a)| match a {
                LineAction::Send(b) => Some((at, party, b)),
                _ => None,
            })
            .collect()
    }

    /// Every byte's end on the line.
    fn bytes(&self) -> Vec<(Instant, u8)> {
        self.trace
            .iter()
            .filter_map(|t| match t {
                Trace::Byte { at, byte } => Some((*at, *byte)),
                _ => None,
            })
            .collect()
    }

    fn responses(&self) -> Vec<(Instant, u8, Vec<u8>)> {
        self.tester_events()
            .into_iter()
            .filter_map(|(t, e)| match e {
                Event::Response { source, data } => Some((t, source, data.to_vec())),
                _ => None,
            })
            .collect()
    }

    fn errors(&self) -> Vec<LinkError> {
        self.tester_events()
            .into_iter()
            .filter_map(|(_, e)| match e {
                Event::Error(e) => Some(e),
                _ => None,
            })
            .collect()
    }

    fn clear(&mut self) {
        self.trace.clear();
    }

    fn request(&mut self, data: &[u8]) {
        self.line.tester.request(data).unwrap();
    }

    /// Connect with `mode`, forget the init's bytes, and send `data`: when the connection
    /// stood.
    fn connect_and_request(&mut self, mode: InitMode, data: &[u8]) -> Instant {
        let connected = self.connect(mode);
        self.clear();
        self.request(data);
        connected
    }
}

/// The end-of-byte time of the byte that started at `start`.
fn end(start: Instant) -> Instant {
    start + BYTE_TIME
}

/// ISO 9141-2 §5.3.2 P3/P4/P2/P1: the first request starts P3 after the inverted address,
/// its bytes (`68 6A F1 01 00 C4`) are P4 apart, the response starts P2 after the request
/// and its bytes are P1 apart; the request is done P2 max after the last response byte.
#[test]
fn iso9141_request_p3_p4_p2_p1_exact() {
    let mut sim = Sim::one(Protocol::Iso9141);
    let connected = sim.connect_and_request(InitMode::FiveBaud, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(1));
    let s = sim.sends();
    let req: Vec<_> = s.iter().filter(|x| x.1 == Party::Tester).collect();
    assert_eq!(
        req.iter().map(|x| x.2).collect::<Vec<_>>(),
        [0x68, 0x6A, 0xF1, 0x01, 0x00, 0xC4]
    );
    assert_eq!(req[0].0, connected + P3_MIN, "P3 min");
    for w in req.windows(2) {
        assert_eq!(w[1].0, end(w[0].0) + P4_MIN, "P4");
    }
    let rsp: Vec<_> = s.iter().filter(|x| x.1 == Party::Ecu(0)).collect();
    assert_eq!(
        rsp.iter().map(|x| x.2).collect::<Vec<_>>(),
        [0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13, 0xAC]
    );
    let p2 = rsp[0].0 - end(req[5].0);
    assert_eq!(p2, EcuTiming::default().p2);
    assert!(p2 >= P2_MIN && p2 <= P2_MAX);
    for w in rsp.windows(2) {
        assert!(w[1].0 - end(w[0].0) <= P1_MAX, "P1");
    }
    let last = end(rsp[9].0);
    let ev = sim.tester_events();
    // An ISO 9141-2 frame has no length: it ends when the line is quiet for P1 max.
    let gap = P1_MAX + Duration::from_micros(1);
    assert_eq!(
        ev[0],
        (
            last + gap,
            Event::Response {
                source: ENGINE,
                data: pid_0100(ENGINE).as_slice().try_into().unwrap()
            }
        )
    );
    assert_eq!(
        ev[1],
        (
            last + P2_MAX + BYTE_TIME + Duration::from_micros(1),
            Event::RequestDone { responses: 1 }
        )
    );
}

/// ISO 14230-4 §5.2: KWP requests are framed `C2 33 F1 01 00 E7`, responses
/// `86 F1 10 41 00 ...` with the length in the format byte.
#[test]
fn kwp_request_and_response_framing() {
    let mut sim = Sim::one(Protocol::KwpFast);
    sim.connect_and_request(InitMode::Fast, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(1));
    let s = sim.sends();
    let req: Vec<u8> = s
        .iter()
        .filter(|x| x.1 == Party::Tester)
        .map(|x| x.2)
        .collect();
    assert_eq!(req, [0xC2, 0x33, 0xF1, 0x01, 0x00, 0xE7]);
    let rsp: Vec<u8> = s
        .iter()
        .filter(|x| x.1 == Party::Ecu(0))
        .map(|x| x.2)
        .collect();
    assert_eq!(
        rsp,
        [0x86, 0xF1, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13, 0x70]
    );
    assert_eq!(sim.responses().len(), 1);
}

/// ISO 9141-2 §5.1 half duplex: every byte the tester sends comes back; the echoes are
/// removed (the response event carries only the ECU's data, and nothing is reported as an
/// unexpected byte).
#[test]
fn echo_is_removed() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.connect_and_request(InitMode::FiveBaud, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(1));
    // Request bytes appear on the line (echo) ...
    let line: Vec<u8> = sim.bytes().iter().map(|b| b.1).collect();
    assert_eq!(&line[..6], &[0x68, 0x6A, 0xF1, 0x01, 0x00, 0xC4]);
    // ... but only the response is reported.
    assert_eq!(sim.responses().len(), 1);
    assert!(sim.errors().is_empty(), "{:?}", sim.errors());
}

/// ISO 14230-4 §6.3 / SAE J1979 §6.2 keep-alive: with no request for the keep-alive
/// interval (4 s < P3 max 5 s) the tester sends `01 00`; the ECU keeps the session, and
/// the keep-alive's answer is not reported as a response.
#[test]
fn keep_alive_sent_before_p3max() {
    for (protocol, mode, frame) in [
        (
            Protocol::Iso9141,
            InitMode::FiveBaud,
            [0x68, 0x6A, 0xF1, 0x01, 0x00, 0xC4],
        ),
        (
            Protocol::KwpFast,
            InitMode::Fast,
            [0xC2, 0x33, 0xF1, 0x01, 0x00, 0xE7],
        ),
    ] {
        let mut sim = Sim::one(protocol);
        let connected = sim.connect(mode);
        sim.clear();
        sim.run_for(Duration::from_secs(12));
        let tester: Vec<(Instant, u8)> = sim
            .sends()
            .iter()
            .filter(|x| x.1 == Party::Tester)
            .map(|x| (x.0, x.2))
            .collect();
        assert_eq!(tester[..6].iter().map(|x| x.1).collect::<Vec<_>>(), frame);
        let starts: Vec<Instant> = tester
            .iter()
            .filter(|x| x.1 == frame[0])
            .map(|x| x.0)
            .collect();
        assert_eq!(starts[0], connected + Duration::from_secs(4));
        assert!(starts[0] - connected < P3_MAX);
        assert_eq!(starts.len(), 2);
        // The next keep-alive follows 4 s after the last byte of the previous answer.
        let answer_end = sim
            .sends()
            .iter()
            .filter(|x| x.1 == Party::Ecu(0) && x.0 < starts[1])
            .map(|x| end(x.0))
            .max()
            .unwrap();
        assert_eq!(starts[1], answer_end + Duration::from_secs(4));
        assert!(sim.line.ecu(0).unwrap().in_session());
        assert!(sim.responses().is_empty());
        assert!(sim.errors().is_empty(), "{:?}", sim.errors());
    }
}

/// ISO 9141-2 §5.3.2 P3 max: an ECU drops the session after 5 s without a request (what
/// the keep-alive prevents).
#[test]
fn ecu_drops_session_after_p3max_without_keep_alive() {
    let timing = TesterTiming {
        keep_alive: Duration::from_secs(60),
        ..TesterTiming::default()
    };
    let mut sim = Sim::new(
        Tester::new(timing),
        &[EcuConfig::new(Protocol::Iso9141, ENGINE)],
    );
    let connected = sim.connect(InitMode::FiveBaud);
    sim.clear();
    sim.run_for(Duration::from_secs(6));
    let ended = sim.trace.iter().find_map(|t| match t {
        Trace::Ecu {
            at,
            event: EcuEvent::SessionEnded,
            ..
        } => Some(*at),
        _ => None,
    });
    assert_eq!(ended, Some(connected + P3_MAX));
    assert!(sim.errors().contains(&LinkError::SessionExpired));
}

/// ISO 14230-4 §6.4 busy-repeat: `7F 01 21` makes the tester repeat the request after
/// P3, until the positive answer comes.
#[test]
fn busy_repeat_0x21_repeats_request() {
    let mut sim = Sim::one(Protocol::KwpFast);
    let mut busy = 2;
    sim.answer[0] = Box::new(move |req: &[u8]| {
        if busy > 0 {
            busy -= 1;
            vec![(vec![0x7F, req[0], 0x21], None)]
        } else {
            vec![(pid_0100(ENGINE), None)]
        }
    });
    sim.connect_and_request(InitMode::Fast, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(2));
    let s = sim.sends();
    let starts: Vec<Instant> = s
        .iter()
        .filter(|x| x.1 == Party::Tester && x.2 == 0xC2)
        .map(|x| x.0)
        .collect();
    assert_eq!(starts.len(), 3, "sent once and repeated twice");
    // Each repeat starts P3 after the end of the busy answer (its checksum byte).
    let busy_ends: Vec<Instant> = s
        .windows(4)
        .filter(|w| w[0].2 == 0x7F && w[1].2 == 0x01 && w[2].2 == 0x21)
        .map(|w| end(w[3].0))
        .collect();
    assert_eq!(busy_ends.len(), 2);
    assert_eq!(starts[1], busy_ends[0] + P3_MIN);
    assert_eq!(starts[2], busy_ends[1] + P3_MIN);
    assert_eq!(sim.responses().len(), 1);
    assert!(sim.errors().is_empty());
    let done = sim
        .tester_events()
        .into_iter()
        .any(|(_, e)| e == Event::RequestDone { responses: 1 });
    assert!(done);
}

/// ISO 14230-4 §6.4: the busy-repeat is bounded (3 repeats by default), then an error.
#[test]
fn busy_repeat_is_bounded() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.answer[0] = Box::new(|req: &[u8]| vec![(vec![0x7F, req[0], 0x21], None)]);
    sim.connect_and_request(InitMode::FiveBaud, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(3));
    let n = sim
        .sends()
        .iter()
        .filter(|x| x.1 == Party::Tester && x.2 == 0x68)
        .count();
    assert_eq!(n, 1 + TesterTiming::default().busy_retries as usize);
    assert_eq!(
        sim.errors(),
        [LinkError::BusyRepeatExhausted { service: 0x01 }]
    );
}

/// ISO 14230-4 §6.4 / SAE J1979 §6.3: `7F 01 78` (response pending) extends the wait to
/// P2* max (5 s): an answer 2 s later is accepted.
#[test]
fn response_pending_0x78_extends_to_p2_star() {
    let mut sim = Sim::one(Protocol::KwpFast);
    sim.answer[0] = Box::new(|req: &[u8]| {
        vec![
            (vec![0x7F, req[0], 0x78], None),
            (pid_0100(ENGINE), Some(Duration::from_secs(2))),
        ]
    });
    sim.connect_and_request(InitMode::Fast, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(4));
    assert_eq!(sim.responses().len(), 1, "{:?}", sim.tester_events());
    assert!(sim.errors().is_empty(), "{:?}", sim.errors());
}

/// ISO 14230-4 §6.4: after `7F 01 78` with no further answer, the tester gives up exactly
/// P2* max after the pending frame.
#[test]
fn response_pending_times_out_at_p2_star_max() {
    let mut sim = Sim::one(Protocol::KwpFast);
    sim.answer[0] = Box::new(|req: &[u8]| vec![(vec![0x7F, req[0], 0x78], None)]);
    sim.connect_and_request(InitMode::Fast, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(7));
    let last_ecu = sim
        .sends()
        .iter()
        .rev()
        .find(|x| x.1 == Party::Ecu(0))
        .unwrap()
        .0;
    let no = sim
        .tester_events()
        .into_iter()
        .find(|(_, e)| *e == Event::Error(LinkError::NoResponse))
        .unwrap();
    assert_eq!(
        no.0,
        end(last_ecu) + P2_STAR_MAX + BYTE_TIME + Duration::from_micros(1)
    );
}

/// SAE J1979 §5.2 / ISO 9141-2 §5.3.2: two ECUs answer in turn, the second P2 after the
/// first one's last byte; the tester reports both, by source address, then is done.
#[test]
fn two_ecus_answer_in_turn() {
    let mut trans = EcuConfig::new(Protocol::Iso9141, TRANS);
    trans.answers_init = false;
    trans.timing.p2 = ms(40);
    let mut sim = Sim::new(
        Tester::default(),
        &[EcuConfig::new(Protocol::Iso9141, ENGINE), trans],
    );
    sim.connect_and_request(InitMode::FiveBaud, &[0x01, 0x00]);
    sim.run_for(Duration::from_secs(1));
    let r = sim.responses();
    assert_eq!(r.len(), 2);
    assert_eq!((r[0].1, r[0].2.clone()), (ENGINE, pid_0100(ENGINE)));
    assert_eq!((r[1].1, r[1].2.clone()), (TRANS, pid_0100(TRANS)));
    let s = sim.sends();
    let e_last = s.iter().rfind(|x| x.1 == Party::Ecu(0)).unwrap().0;
    let t_first = s.iter().find(|x| x.1 == Party::Ecu(1)).unwrap().0;
    assert_eq!(t_first, end(e_last) + ms(40));
    assert!(sim.errors().is_empty(), "{:?}", sim.errors());
    assert!(
        sim.tester_events()
            .iter()
            .any(|(_, e)| *e == Event::RequestDone { responses: 2 })
    );
}

/// ISO 9141-2 §5.3.1 W1 max: with no ECU answering, the tester reports no sync exactly
/// W1 max (plus one byte time) after the address byte.
#[test]
fn no_sync_after_w1_max() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.line.ecu_mut(0).unwrap().set_silent(true);
    sim.line.tester.connect(Instant::ZERO, InitMode::FiveBaud);
    sim.run_for(Duration::from_secs(4));
    let ev = sim.tester_events();
    assert_eq!(
        ev,
        [(
            at_ms(2300) + W1_MAX + BYTE_TIME + Duration::from_micros(1),
            Event::Error(LinkError::NoSync)
        )]
    );
    assert!(!sim.line.tester.is_connected());
}

/// ISO 14230-2 §5.2.4.2: an ISO 9141-2-only vehicle does not answer fast init: the tester
/// reports no response P2 max after StartCommunication.
#[test]
fn fast_init_on_iso9141_vehicle_gets_no_response() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.line.tester.connect(Instant::ZERO, InitMode::Fast);
    sim.run_for(Duration::from_secs(1));
    assert_eq!(sim.errors(), [LinkError::NoResponse]);
    assert!(sim.responses().is_empty());
}

/// ISO 9141-2 §5.3.2 P2 max: a request nobody answers ends with NoResponse exactly P2 max
/// after the request.
#[test]
fn unanswered_request_ends_at_p2_max() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.connect_and_request(InitMode::FiveBaud, &[0x09, 0x02]);
    sim.run_for(Duration::from_secs(1));
    let last = sim
        .sends()
        .iter()
        .rev()
        .find(|x| x.1 == Party::Tester)
        .unwrap()
        .0;
    let ev = sim.tester_events();
    assert_eq!(
        ev[0],
        (
            end(last) + P2_MAX + BYTE_TIME + Duration::from_micros(1),
            Event::Error(LinkError::NoResponse)
        )
    );
    assert_eq!(ev[1].1, Event::RequestDone { responses: 0 });
}

/// ISO 14230-4 §5.2.2: every ECU answers the functional StartCommunication; the tester
/// connects once, takes the second answer silently, and then hears both ECUs.
#[test]
fn fast_init_two_ecus_both_answer_start_communication() {
    let mut trans = EcuConfig::new(Protocol::KwpFast, TRANS);
    trans.timing.p2 = ms(40);
    let mut sim = Sim::new(
        Tester::default(),
        &[EcuConfig::new(Protocol::KwpFast, ENGINE), trans],
    );
    sim.connect(InitMode::Fast);
    sim.run_for(ms(200));
    assert!(sim.line.ecu(0).unwrap().in_session());
    assert!(sim.line.ecu(1).unwrap().in_session());
    assert!(sim.errors().is_empty(), "{:?}", sim.errors());
    sim.clear();
    sim.request(&[0x01, 0x00]);
    sim.run_for(Duration::from_secs(1));
    let src: Vec<u8> = sim.responses().iter().map(|r| r.1).collect();
    assert_eq!(src, [ENGINE, TRANS]);
}

/// ISO 14230-2 §5.2.4.2.3: the ECU accepts a wake-up low of T_iniL ±1 ms only.
#[test]
fn ecu_accepts_tinil_within_tolerance_only() {
    let sc = [0xC1, 0x33, 0xF1, 0x81, 0x66];
    for (low_us, answers) in [
        (25_000, true),
        (25_900, true),
        (24_100, true),
        (27_000, false),
        (30_000, false),
    ] {
        let mut ecu = EcuResponder::new(EcuConfig::new(Protocol::KwpFast, ENGINE));
        ecu.on_line_level(Instant::ZERO, LineLevel::Low);
        let mut now = Instant(low_us);
        ecu.on_line_level(now, LineLevel::High);
        now = Instant(50_000);
        for b in sc {
            ecu.on_byte(now, b);
            now += ms(6);
        }
        let mut sent = None;
        for _ in 0..100 {
            if let Some(a) = ecu.poll(now) {
                sent = Some(a);
                break;
            }
            now += ms(1);
        }
        assert_eq!(sent.is_some(), answers, "low {low_us} µs");
    }
}

/// ISO 14230-2 §5.2.4.2: an ECU refusing StartCommunication (`7F 81 10`) leaves the tester
/// idle with a typed error.
#[test]
fn start_communication_refused_by_ecu() {
    let mut cfg = EcuConfig::new(Protocol::KwpFast, ENGINE);
    cfg.refuse_start_communication = Some(0x10);
    let mut sim = Sim::new(Tester::default(), &[cfg]);
    sim.line.tester.connect(Instant::ZERO, InitMode::Fast);
    sim.run_for(Duration::from_secs(1));
    assert_eq!(sim.errors(), [LinkError::StartCommunicationRejected(0x10)]);
    assert!(!sim.line.tester.is_connected());
    assert!(!sim.line.ecu(0).unwrap().in_session());
}

/// ISO 9141-2 §5.3.1 W1 window edge: a sync byte that starts exactly W1 max after the
/// address is accepted; one that starts 1 ms later is not.
#[test]
fn w1_max_is_accepted_and_w1_max_plus_1ms_is_not() {
    for (w1, ok) in [(W1_MAX, true), (W1_MAX + ms(1), false), (W1_MIN, true)] {
        let mut cfg = EcuConfig::new(Protocol::Iso9141, ENGINE);
        cfg.timing.w1 = w1;
        let mut sim = Sim::new(Tester::default(), &[cfg]);
        sim.line.tester.connect(Instant::ZERO, InitMode::FiveBaud);
        sim.run_for(Duration::from_secs(4));
        assert_eq!(sim.line.tester.is_connected(), ok, "W1 {w1:?}");
        if !ok {
            assert_eq!(sim.errors()[0], LinkError::NoSync);
        }
    }
}

/// ISO 9141-2 §5.3.2 P2 window edge: an answer starting exactly P2 max after the request
/// is taken; one starting 1 ms later is NoResponse.
#[test]
fn p2_max_is_accepted_and_p2_max_plus_1ms_is_not() {
    for (p2, ok) in [(P2_MAX, true), (P2_MAX + ms(1), false), (P2_MIN, true)] {
        let mut cfg = EcuConfig::new(Protocol::KwpFast, ENGINE);
        cfg.timing.p2 = P2_MIN;
        let mut sim = Sim::new(Tester::default(), &[cfg]);
        sim.answer[0] = Box::new(move |_req: &[u8]| vec![(pid_0100(ENGINE), Some(p2))]);
        sim.connect_and_request(InitMode::Fast, &[0x01, 0x00]);
        sim.run_for(Duration::from_secs(1));
        assert_eq!(sim.responses().len(), usize::from(ok), "P2 {p2:?}");
        if !ok {
            assert!(sim.errors().contains(&LinkError::NoResponse));
        }
    }
}
