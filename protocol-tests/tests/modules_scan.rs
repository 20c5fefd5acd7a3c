//! The all-modules scan (obd-uds) against the simulated car: ISO 14229-1 over ISO-TP on CAN
//! 11-bit and 29-bit, ISO 14230-3 on the KWP2000 K-line, and the read-only guarantee: every
//! request the simulated ECUs received is a read (or the default session / a confirmed
//! clear), never a reset, security access, write, routine or transfer.

use devices::sim::{SimTransport, open_sim};
use ecu_sim::server::{Addressing, EcuKind};
use ecu_sim::{Protocol, Scenario};
use obd_service::{EcuId, PhysicalTarget, Transport, TransportError};
use obd_uds::policy::is_forbidden_service;
use obd_uds::scan::{Answer, ScanReport, Scanner, final_answer, scan};

fn assert_read_only(t: &mut SimTransport) {
    let got = t.received_requests();
    assert!(!got.is_empty());
    for r in &got {
        let sid = r.data[0];
        assert!(!is_forbidden_service(sid), "{r:?}");
        assert!(
            matches!(
                sid,
                0x01..=0x0A | 0x10 | 0x3E | 0x22 | 0x19 | 0x1A | 0x18 | 0x81
            ),
            "unexpected service {sid:02X} to {:?}",
            r.ecu
        );
        if sid == 0x10 {
            assert_eq!(r.data.get(1), Some(&0x01));
        }
    }
}

fn module<'r>(rep: &'r ScanReport, addr: &str) -> &'r obd_uds::scan::ModuleReport {
    rep.module(addr)
        .unwrap_or_else(|| panic!("no module at {addr}: {rep:#?}"))
}

fn check_can(rep: &ScanReport, abs: &str, airbag: &str, body: &str, engine: &str) {
    assert_eq!(rep.modules.len(), 5, "{rep:#?}");
    assert!(rep.refused.is_empty());
    let a = module(rep, abs);
    assert_eq!(a.name.as_deref(), Some("ABS ESP"));
    assert_eq!(a.ident("part number"), Some("OBDK-ABS-2210"));
    assert_eq!(a.ident("VIN").map(str::len), Some(17));
    let codes: Vec<&str> = a.dtcs.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, ["C0035-1C", "C0040-00"]);
    assert_eq!(a.dtcs[0].summary, "confirmed");
    assert!(a.dtcs[0].status_bits.contains(&"failing now"));
    assert_eq!(
        a.dtcs[0].failure_type_text,
        Some("circuit voltage out of range")
    );
    assert_eq!(
        a.dtcs[0].description.as_deref(),
        Some("Left front wheel speed sensor circuit")
    );
    assert_eq!(a.dtcs[0].snapshot.as_deref(), Some("01 01 0D 00 00 2A"));
    assert_eq!(a.dtcs[0].extended.as_deref(), Some("01 05 02 01"));
    assert_eq!(a.dtcs[1].summary, "confirmed");
    assert!(!a.dtcs[1].status_bits.contains(&"failing now"));
    let s = module(rep, airbag);
    assert_eq!(s.dtcs[0].code, "B0001-13");
    assert!(s.dtcs[0].status_bits.contains(&"warning lamp on"));
    assert!(
        s.dtcs[0]
            .snapshot
            .as_deref()
            .is_some_and(|x| x.starts_with("not offered: sub-function not supported (NRC 12)")),
        "{:?}",
        s.dtcs[0]
    );
    let b = module(rep, body);
    assert!(b.dtcs.is_empty() && b.dtc_error.is_none());
    let serial = b.identification.iter().find(|i| i.id == 0xF18C).unwrap();
    assert_eq!(serial.value, None);
    assert_eq!(
        serial.error.as_deref(),
        Some("request out of range (NRC 31)")
    );
    assert_eq!(b.ident("VIN"), None);
    // F195 came after a response-pending 7F 22 78.
    assert_eq!(b.ident("software version"), Some("BCM SW 2.0"));
    let e = module(rep, engine);
    assert_eq!(e.name.as_deref(), Some("ECM 1.6 I4"));
}

#[test]
fn can11_scan_finds_and_reads_every_module() {
    let mut t = open_sim(Protocol::Can11_500, Scenario::Healthy, 3, false);
    let rep = scan(&mut t);
    assert_eq!(rep.scanned, "CAN 11-bit, physical 7E0-7E7");
    check_can(&rep, "7E3", "7E4", "7E5", "7E0");
    assert_eq!(
        module(&rep, "7E3").ecu,
        EcuId::Can(obd_wire::CanId::Standard(0x7EB))
    );
    assert_read_only(&mut t);
    // Every ECU index was probed with TesterPresent, the empty ones too.
    let tp = t
        .received_requests()
        .iter()
        .filter(|r| r.data == [0x3E, 0x00])
        .count();
    assert_eq!(tp, 5);
}

#[test]
fn can29_scan_finds_and_reads_every_module() {
    let mut t = open_sim(Protocol::Can29_500, Scenario::Healthy, 3, false);
    let rep = scan(&mut t);
    assert_eq!(rep.scanned, "CAN 29-bit, 18DAxxF1");
    check_can(&rep, "18DA28F1", "18DA58F1", "18DA40F1", "18DA10F1");
    assert_read_only(&mut t);
    // The functional TesterPresent reached every module.
    let functional = t
        .received_requests()
        .iter()
        .filter(|r| r.addressing == Addressing::Functional && r.data == [0x3E, 0x00])
        .count();
    assert_eq!(functional, 5);
}

#[test]
fn kline_scan_reads_kwp2000_identification_and_codes() {
    for p in [Protocol::KwpFast, Protocol::Kwp5Baud] {
        let mut t = open_sim(p, Scenario::Healthy, 3, false);
        // The OBD session first, as a scan tool opens it.
        t.request(&[0x01, 0x00]).unwrap();
        let rep = scan(&mut t);
        assert_eq!(rep.modules.len(), 5, "{p}: {rep:#?}");
        let a = module(&rep, "28");
        assert_eq!(a.protocol, "KWP2000");
        assert_eq!(a.name.as_deref(), Some("ABS ESP"));
        assert_eq!(a.ident("hardware number"), Some("OBDK-ABS-2210"));
        let codes: Vec<&str> = a.dtcs.iter().map(|d| d.code.as_str()).collect();
        assert_eq!(codes, ["C0035", "C0040"]);
        assert_eq!(a.dtcs[0].summary, "present now");
        let s = module(&rep, "58");
        assert!(s.dtcs[0].status_bits.contains(&"warning lamp on"));
        let b = module(&rep, "40");
        let serial = b.identification.iter().find(|i| i.id == 0x8C).unwrap();
        assert_eq!(
            serial.error.as_deref(),
            Some("sub-function not supported (NRC 12)")
        );
        assert_read_only(&mut t);
        // J1979 still works after the scan.
        assert!(t.request(&[0x01, 0x00]).is_ok(), "{p}");
    }
}

#[test]
fn iso9141_has_no_physical_addressing_and_says_so() {
    let mut t = open_sim(Protocol::Iso9141_2, Scenario::Healthy, 3, false);
    t.request(&[0x01, 0x00]).unwrap();
    let rep = scan(&mut t);
    assert!(rep.modules.is_empty());
    assert!(
        rep.unavailable
            .as_deref()
            .is_some_and(|u| u.contains("ISO 9141-2 has no physical addressing")),
        "{rep:?}"
    );
}

#[test]
fn negative_responses_are_typed_and_silence_is_not_an_error() {
    let mut t = open_sim(Protocol::Can11_500, Scenario::Healthy, 3, false);
    let mut s = Scanner::new(&mut t);
    let a = s.ask(PhysicalTarget::Can11(3), &[0x22, 0x12, 0x34]);
    assert!(
        matches!(a, Answer::Negative(n) if n.nrc.to_byte() == 0x31),
        "{a:?}"
    );
    let a = s.ask(PhysicalTarget::Can11(3), &[0x19, 0x0A]);
    assert!(
        matches!(a, Answer::Negative(n) if n.nrc.to_byte() == 0x12),
        "{a:?}"
    );
    let a = s.ask(PhysicalTarget::Can11(4), &[0x10, 0x01]);
    assert!(matches!(a, Answer::Positive(_)), "{a:?}");
    // An ECU that is not there: no answer within P2, not an error.
    assert_eq!(
        s.ask(PhysicalTarget::Can11(6), &[0x3E, 0x00]),
        Answer::Silent
    );
    // Forbidden services are not sent at all.
    for req in [
        &[0x11, 0x01][..],
        &[0x27, 0x01],
        &[0x2E, 0xF1, 0x90, 0],
        &[0x31, 0x01, 0, 0],
        &[0x10, 0x03],
        &[0x14, 0xFF, 0xFF, 0xFF],
    ] {
        assert!(
            matches!(s.ask(PhysicalTarget::Can11(3), req), Answer::Failed(e) if e.starts_with("not sent"))
        );
    }
    drop(s);
    assert_read_only(&mut t);
    // An 11-bit target on a 29-bit bus is refused by the transport, typed.
    let mut t = open_sim(Protocol::Can29_500, Scenario::Healthy, 3, false);
    assert!(matches!(
        t.request_physical(PhysicalTarget::Can11(0), &[0x3E, 0x00]),
        Err(TransportError::BadRequest(_))
    ));
    // Response pending then the answer: the final answer counts; pending alone is silence.
    assert_eq!(
        final_answer([vec![0x7F, 0x22, 0x78], vec![0x62, 0xF1, 0x95, b'1']]),
        Answer::Positive(vec![0x62, 0xF1, 0x95, b'1'])
    );
    assert_eq!(final_answer([vec![0x7F, 0x22, 0x78]]), Answer::Silent);
    assert!(matches!(
        final_answer([vec![0x7F, 0x22]]),
        Answer::Failed(_)
    ));
}

/// ISO 14229-1 NRC 0x22 (conditionsNotCorrect): the ABS module refuses to clear while the car
/// drives; the refusal is typed, its codes stay, and the same request clears once the car
/// stands.
#[test]
fn a_module_refuses_to_clear_while_the_car_moves() {
    let mut t = open_sim(Protocol::Can11_500, Scenario::Healthy, 3, false);
    t.car_mut().advance_to(ecu_sim::vehicle::IDLE_S + 60.0);
    let confirmed = obd_service::ClearConfirmation::from_typed_answer("CLEAR").unwrap();
    let token = obd_uds::ClearToken::from_confirmation(&confirmed);
    let mut s = Scanner::new(&mut t);
    let before = s.read_uds(PhysicalTarget::Can11(3)).dtcs.len();
    assert!(before > 0);
    assert_eq!(
        s.clear(PhysicalTarget::Can11(3), &token),
        Answer::Negative(obd_service::nrc::NegativeResponse {
            sid: 0x14,
            nrc: obd_service::nrc::Nrc::ConditionsNotCorrect,
        })
    );
    assert_eq!(s.read_uds(PhysicalTarget::Can11(3)).dtcs.len(), before);
    drop(s);
    assert_eq!(t.car_mut().modules.abs.cleared, 0);
    // Stopped at the end of the loop's first leg (75-95 s into the loop): cleared.
    t.car_mut().advance_to(ecu_sim::vehicle::IDLE_S + 85.0);
    let mut s = Scanner::new(&mut t);
    assert_eq!(
        s.clear(PhysicalTarget::Can11(3), &token),
        Answer::Positive(vec![0x54])
    );
    drop(s);
    assert_eq!(t.car_mut().modules.abs.cleared, 1);
}

#[test]
fn clearing_a_module_needs_the_confirmation_and_then_works() {
    let mut t = open_sim(Protocol::Can11_500, Scenario::Healthy, 3, false);
    let confirmed = obd_service::ClearConfirmation::from_typed_answer("CLEAR").unwrap();
    let token = obd_uds::ClearToken::from_confirmation(&confirmed);
    let mut s = Scanner::new(&mut t);
    assert_eq!(
        s.clear(PhysicalTarget::Can11(3), &token),
        Answer::Positive(vec![0x54])
    );
    let m = s.read_uds(PhysicalTarget::Can11(3));
    assert!(m.dtcs.is_empty());
    drop(s);
    assert_eq!(t.car_mut().modules.abs.cleared, 1);
    assert!(
        t.received_requests()
            .iter()
            .any(|r| r.ecu == EcuKind::Abs && r.data[0] == 0x14)
    );
}
