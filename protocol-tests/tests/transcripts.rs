//! The transcript corpus (`protocol-tests/transcripts/*.txt`): each transcript replayed by a
//! fake adapter (`protocol_tests::transcript::ReplayAdapter`) to the real ELM327 host driver
//! and J1979 client on a virtual clock, and what it must decode to, written by hand from the
//! transcript's bytes.
#![allow(missing_docs)]

use std::sync::{Arc, Mutex};

use elm327::Protocol;
use elm327::blocking::{Clock, DriverError, ProgressSink};
use elm327::host::InitError;
use elm327::reply::AdapterError;
use obd_service::{Client, ClientError, DtcKind, EcuId, PidData, TransportError};
use obd_wire::CanId;
use protocol_tests::transcript::Transcript;

mod replay;
use replay::{assert_readiness_clear, client, driver, value};

fn can(id: u16) -> EcuId {
    EcuId::Can(CanId::Standard(id))
}

#[test]
fn the_corpus_has_fifteen_transcripts_with_sources_on_every_protocol_family() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("transcripts");
    let all = Transcript::load_dir(&dir).unwrap();
    assert!(all.len() >= 15, "{} transcripts", all.len());
    for t in &all {
        assert!(
            t.source.starts_with("https://") || t.source.starts_with("written"),
            "{}: source {:?}",
            t.name,
            t.source
        );
    }
    let has = |p: u8| all.iter().filter(|t| t.protocol == p).count();
    assert!(has(6) >= 5 && has(7) >= 1 && has(5) >= 4 && has(3) >= 2);
    assert!(all.iter().any(|t| !t.spaces) && all.iter().any(|t| !t.headers));
}

#[test]
fn can11_multi_frame_vins() {
    let (mut c, s) = client("can11-vin-porsche");
    assert_eq!(s.protocol, Protocol::Can11_500);
    assert_eq!(c.vin().unwrap().as_str(), "WP0ZZZ99ZTS392124");
    let (mut c, _) = client("can11-vin-calid");
    assert_eq!(c.vin().unwrap().as_str(), "UU1B5220X65966756");
    let cal = c.calibration_ids().unwrap();
    assert_eq!(cal[0].ecu, can(0x7E8));
    assert_eq!(cal[0].value, vec!["237616425S".to_string()]);
    let info = c.supported(0x09).unwrap();
    let s = &info[&can(0x7E8)];
    assert!(
        [0x02, 0x04, 0x06, 0x08, 0x0A]
            .iter()
            .all(|&i| s.contains(i))
    );
}

#[test]
fn two_ecus_recorded_without_headers() {
    let (mut c, s) = client("can11-two-ecus-headers-off");
    assert!(
        !s.headers,
        "AT H1 is refused for a recording without headers"
    );
    assert_eq!(s.ecus, 2);
    let sets = c.supported_pids().unwrap();
    assert_eq!(
        sets.keys().copied().collect::<Vec<_>>(),
        vec![EcuId::Unknown]
    );
    let all = &sets[&EcuId::Unknown];
    // 01 60 answers 00 00 00 01: PID 80 announced, and 01 80 is not answered.
    assert!(all.contains(0x0C) && all.contains(0x60) && all.contains(0x80));
    assert_readiness_clear(&mut c);
}

#[test]
fn three_ecus_found_by_the_automatic_search() {
    let (mut c, s) = client("can11-three-ecus-mercedes");
    assert_eq!((s.protocol, s.ecus), (Protocol::Can11_500, 3));
    let sets = c.supported_pids().unwrap();
    assert_eq!(
        sets.keys().copied().collect::<Vec<_>>(),
        vec![can(0x7E8), can(0x7E9), can(0x7EB)]
    );
    assert!(sets[&can(0x7E8)].contains(0x20) && sets[&can(0x7E8)].contains(0x21));
    let r = c.readiness().unwrap();
    assert_eq!(r.len(), 3);
    assert!(r.iter().all(|s| s.value.mil == Some(false)));
}

#[test]
fn live_values_of_two_ecus_with_a_missing_pid() {
    let (mut c, _) = client("can11-two-ecus-live-wican");
    let r = c.read_pids(&[0x0D, 0x05, 0x10, 0x0F, 0x0C]).unwrap();
    let get = |pid: u8, ecu: u16| {
        r.iter()
            .find(|x| x.pid == pid && x.ecu == can(ecu))
            .map(|x| match &x.data {
                PidData::Values(v) => v[0].value,
                o => panic!("{o:?}"),
            })
    };
    assert_eq!(get(0x0D, 0x7E8), Some(0.0));
    assert_eq!(get(0x05, 0x7E8), Some(76.0));
    assert!((get(0x10, 0x7E8).unwrap() - 20.02).abs() < 0.01);
    assert_eq!(get(0x0C, 0x7E9), Some(731.0));
    assert_eq!(get(0x0F, 0x7E8), None, "01 0F: NO DATA");
}

#[test]
fn kwp_fast_sprinter_walks_three_ranges() {
    let (mut c, s) = client("kwp-fast-sprinter");
    assert_eq!(s.protocol, Protocol::KwpFast);
    let sets = c.supported_pids().unwrap();
    let e = &sets[&EcuId::KLine(0x12)];
    assert!(e.contains(0x0C) && e.contains(0x40) && e.contains(0x42));
    assert!(!e.contains(0x60));
}

#[test]
fn an_all_zero_bitmap_ecu_is_listed() {
    let (mut c, s) = client("kwp-all-zero-bitmap-renault");
    assert_eq!(s.protocol, Protocol::KwpFast);
    let sets = c.supported_pids().unwrap();
    assert_eq!(sets.len(), 1);
    assert!(sets[&EcuId::KLine(0x7A)].is_empty());
}

#[test]
fn kwp_values_and_a_negative_response() {
    let (mut c, _) = client("kwp-freediag-pids");
    assert_eq!(value(&mut c, 0x0F), 25.0);
    let r = c.read_pids(&[0x1C]).unwrap();
    assert_eq!(r[0].ecu, EcuId::KLine(0x12));
    let (mut c, _) = client("kwp-negative-response");
    match c.read_pids(&[0x42]) {
        Err(ClientError::Rejected(f)) => {
            assert_eq!(f[0].ecu, EcuId::KLine(0x10));
            match &f[0].error {
                obd_service::DecodeError::Negative(n) => {
                    assert_eq!(
                        (n.sid, n.nrc),
                        (0x01, obd_service::Nrc::ServiceNotSupported),
                        "{n}"
                    )
                }
                other => panic!("{other:?}"),
            }
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_half_byte_reply_is_named() {
    let (mut c, s) = client("kline-odd-digits-freematics");
    assert_eq!(s.protocol, Protocol::KwpFast);
    let e = c.read_pids(&[0x0C]).unwrap_err().to_string();
    assert!(e.contains("odd number of hex digits"), "{e}");
}

#[test]
fn connect_failures_name_the_adapter_answer() {
    let (mut d, _) = driver(Transcript::corpus("iso9141-bus-init-error"));
    let e = d.init().unwrap_err();
    assert_eq!(
        e,
        DriverError::Init(InitError::NoVehicle(Some(AdapterError::BusInitError)))
    );
    assert!(e.to_string().contains("BUS INIT: ...ERROR"), "{e}");
    let tried: Vec<String> = d
        .link_mut()
        .received
        .iter()
        .filter(|c| c.starts_with("ATTP"))
        .cloned()
        .collect();
    assert_eq!(
        tried,
        [
            "ATTP6", "ATTP7", "ATTP8", "ATTP9", "ATTP5", "ATTP4", "ATTP3", "ATTP2", "ATTP1"
        ],
        "every protocol once, cheapest first"
    );
    let (mut d, _) = driver(Transcript::corpus("unable-to-connect-nospaces"));
    let e = d.init().unwrap_err();
    assert!(
        matches!(e, DriverError::Init(InitError::NoVehicle(Some(_)))),
        "{e:?}"
    );
}

#[test]
fn can_error_on_the_vin_is_reported_in_the_adapter_words() {
    let (mut c, _) = client("can-error-vin");
    let e = c.vin().unwrap_err();
    assert_eq!(
        e,
        ClientError::Transport(TransportError::Protocol("adapter: CAN ERROR".into()))
    );
}

#[test]
fn can29_vin_and_codes_of_two_ecus() {
    let (mut c, s) = client("can29-vin-dtc");
    assert_eq!(s.protocol, Protocol::Can29_500);
    assert_eq!(c.vin().unwrap().as_str(), "1D4GP00R55B123456");
    let d = c.dtcs(DtcKind::Stored).unwrap();
    let e10 = EcuId::Can(CanId::Extended(0x18DA_F110));
    let e18 = EcuId::Can(CanId::Extended(0x18DA_F118));
    let codes = |e: EcuId| {
        d.iter()
            .find(|x| x.ecu == e)
            .map(|x| x.dtcs.iter().map(|c| c.to_string()).collect::<Vec<_>>())
    };
    assert_eq!(codes(e10), Some(vec!["P0133".to_string()]));
    assert_eq!(codes(e18), Some(vec![]));
    let sets = c.supported_pids().unwrap();
    assert!(sets[&e18].is_empty() && sets[&e10].contains(0x01));
    let r = c.readiness().unwrap();
    assert_eq!(
        (r[0].value.mil, r[0].value.dtc_count),
        (Some(true), Some(1))
    );
}

#[test]
fn an_empty_automatic_search_falls_back_to_each_protocol() {
    let (mut d, _) = driver(Transcript::corpus("empty-search-then-tp6"));
    let lines = Arc::new(Mutex::new(Vec::new()));
    let sink = lines.clone();
    d.set_progress(ProgressSink(Box::new(move |l: &str| {
        sink.lock().unwrap().push(l.to_string())
    })));
    let s = d.init().unwrap().clone();
    assert_eq!(s.protocol, Protocol::Can11_500);
    assert!(d.link_mut().received.contains(&"ATTP6".to_string()));
    let lines = lines.lock().unwrap().clone();
    assert!(
        lines
            .iter()
            .any(|l| l.contains("trying ISO 15765-4 (CAN 11/500) (1 of 9)")),
        "{lines:?}"
    );
    let mut c = Client::new(d);
    assert!(c.dtcs(DtcKind::Stored).unwrap()[0].dtcs.is_empty());
    let r = c.readiness().unwrap();
    assert_eq!(r[0].value.mil, Some(false));
}

#[test]
fn kwp_frames_without_checksum_decode() {
    let (mut c, s) = client("kwp-no-checksum-clone");
    assert_eq!(s.protocol, Protocol::KwpFast);
    assert_eq!(value(&mut c, 0x0D), 50.0);
    assert_eq!(value(&mut c, 0x0C), 1726.0);
    let d = c.dtcs(DtcKind::Stored).unwrap();
    assert_eq!(d[0].ecu, EcuId::KLine(0x11));
    assert_eq!(
        d[0].dtcs.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
        ["P0133"]
    );
}

#[test]
fn an_adapter_searching_forever_costs_the_connect_bound_only() {
    let (mut d, clock) = driver(Transcript::corpus("searching-forever"));
    let e = d.init().unwrap_err();
    assert!(
        matches!(e, DriverError::Init(InitError::OutOfTime(_))),
        "{e:?}"
    );
    // Virtual time: the bound is 30 s (Config::connect_timeout) plus the drains after each
    // interrupted search (at most 1 s each).
    let spent = clock.now().0 / 1_000_000;
    assert!(spent <= 33, "{spent} s of virtual time");
    assert!(e.to_string().contains("connect time ran out"), "{e}");
}

#[test]
fn iso9141_clone_that_echoes_and_keeps_spaces() {
    let (mut c, s) = client("iso9141-dtc-echo-clone");
    assert_eq!(s.protocol, Protocol::Iso9141);
    assert!(s.quirks.echo_despite_e0 && s.quirks.spaces_forced);
    assert_eq!(value(&mut c, 0x0C), 1726.0);
    assert_eq!(value(&mut c, 0x0D), 50.0);
    let d = c.dtcs(DtcKind::Stored).unwrap();
    assert_eq!(
        d[0].dtcs.iter().map(|c| c.to_string()).collect::<Vec<_>>(),
        ["P0133"]
    );
    let r = c.readiness().unwrap();
    assert_eq!(
        (r[0].value.mil, r[0].value.dtc_count),
        (Some(true), Some(1))
    );
}

#[test]
fn a_remembered_protocol_skips_the_search_and_a_stale_one_falls_back() {
    // Remembered right: AT TP 5, 01 00 answers, no AT SP 0 and no AT DPN.
    let (mut d, _) = driver(Transcript::corpus("kwp-fast-sprinter"));
    d.prefer_protocol("ELM327 v2.3", Protocol::KwpFast);
    assert_eq!(d.init().unwrap().protocol, Protocol::KwpFast);
    let sent = d.link_mut().received.clone();
    assert!(
        sent.contains(&"ATTP5".into()) && !sent.contains(&"ATSP0".into()),
        "{sent:?}"
    );
    assert!(!sent.contains(&"ATDPN".into()));
    // Remembered wrong (the adapter moved to another car): AT TP 6 fails, then the search.
    let (mut d, _) = driver(Transcript::corpus("kwp-fast-sprinter"));
    d.prefer_protocol("ELM327 v2.3", Protocol::Can11_500);
    assert_eq!(d.init().unwrap().protocol, Protocol::KwpFast);
    let sent = d.link_mut().received.clone();
    let tp6 = sent.iter().position(|c| c == "ATTP6").unwrap();
    let sp0 = sent.iter().position(|c| c == "ATSP0").unwrap();
    assert!(tp6 < sp0, "{sent:?}");
    // Another adapter on the port: the entry is not used.
    let (mut d, _) = driver(Transcript::corpus("kwp-fast-sprinter"));
    d.prefer_protocol("ELM327 v1.5", Protocol::Can11_500);
    d.init().unwrap();
    assert!(!d.link_mut().received.contains(&"ATTP6".into()));
}

#[test]
fn warm_start_falls_back_to_atz_on_a_clone_that_refuses_it() {
    let (mut d, _) = driver(Transcript::corpus("can11-vin-porsche"));
    let s = d.init().unwrap().clone();
    assert!(!s.quirks.no_warm_start);
    let sent = &d.link_mut().received;
    assert_eq!(sent[0], "ATWS");
    assert!(!sent.contains(&"ATZ".into()));
    let mut t = Transcript::corpus("can11-vin-porsche");
    t.refuse.push("ATWS".into());
    let (mut d, _) = driver(t);
    let s = d.init().unwrap().clone();
    assert!(s.quirks.no_warm_start);
    assert_eq!(&d.link_mut().received[..2], ["ATWS", "ATZ"]);
}

#[test]
fn an_ecu_that_answers_twice_is_one_ecu() {
    let (mut c, s) = client("can11-duplicate-answer-ff-bitmap");
    assert_eq!((s.protocol, s.ecus), (Protocol::Can11_500, 1));
    let sets = c.supported_pids().unwrap();
    assert_eq!(sets.keys().copied().collect::<Vec<_>>(), vec![can(0x7E8)]);
    // FF FF FF FF: every PID 01-20 claimed, 20 included; 01 20 is then not answered.
    let set = &sets[&can(0x7E8)];
    assert!((0x01..=0x20).all(|p| set.contains(p)));
    assert_eq!(value(&mut c, 0x0C), 1000.0);
    assert_eq!(value(&mut c, 0x0D), 50.0);
}
