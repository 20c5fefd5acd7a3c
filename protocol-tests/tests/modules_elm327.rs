//! The all-modules scan through the ELM327 host driver and the virtual dongle (the elm327
//! crate's interpreter on the simulated car): `AT SH`, `AT CRA`, `AT FC SH/SD/SM`, `AT CP`
//! on CAN 11-bit and 29-bit, `AT SH 80 xx F1` on KWP2000; the OBD set-up restored after;
//! and no request line the driver sent carries a service that changes the car.

use devices::emulator::virtual_serial::virtual_elm327;
use ecu_sim::{Protocol, Scenario};
use elm327::host::Config;
use obd_service::Transport;
use obd_uds::policy::is_forbidden_service;
use obd_uds::scan::scan;

/// The request lines (not AT commands) the host wrote, as bytes.
fn request_lines(transcript: &[u8]) -> Vec<Vec<u8>> {
    let text = String::from_utf8_lossy(transcript);
    text.split("\n> ")
        .skip(1)
        .flat_map(|chunk| chunk.split(['\r', '\n']).next())
        .map(|l| l.trim().to_ascii_uppercase())
        .filter(|l| !l.is_empty() && !l.starts_with("AT"))
        .filter_map(|l| {
            let hex: String = l.chars().filter(|c| !c.is_whitespace()).collect();
            (0..hex.len() / 2)
                .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).ok())
                .collect::<Option<Vec<u8>>>()
        })
        .collect()
}

fn run(p: Protocol) -> (obd_uds::scan::ScanReport, String, Vec<Vec<u8>>) {
    let (mut elm, _clock) = virtual_elm327(p, Scenario::Healthy, 5, 500_000, Config::default());
    elm.init().unwrap();
    elm.link_mut().transcript = Some(Vec::new());
    let rep = scan(&mut elm);
    elm.end_physical().unwrap();
    // The OBD set-up is back: a functional J1979 request answers as before.
    let r = Transport::request(&mut elm, &[0x01, 0x00]).unwrap();
    assert!(r.len() >= 2, "{p}: {r:?}");
    let t = elm.link_mut().transcript.take().unwrap();
    let text = String::from_utf8_lossy(&t).into_owned();
    let reqs = request_lines(&t);
    (rep, text, reqs)
}

/// Every one of `cmds` is in the transcript `text`.
fn assert_sent(text: &str, cmds: &[&str]) {
    for cmd in cmds {
        assert!(text.contains(cmd), "{cmd} not sent");
    }
}

fn check_read_only(reqs: &[Vec<u8>]) {
    assert!(!reqs.is_empty());
    for r in reqs {
        assert!(!is_forbidden_service(r[0]), "{r:02X?}");
        assert!(
            matches!(r[0], 0x01..=0x0A | 0x3E | 0x22 | 0x19 | 0x1A | 0x18),
            "{r:02X?}"
        );
    }
}

#[test]
fn can11_through_the_virtual_dongle() {
    let (rep, text, reqs) = run(Protocol::Can11_500);
    assert_eq!(rep.modules.len(), 5, "{rep:#?}");
    let abs = rep.module("7E3").unwrap();
    assert_eq!(abs.name.as_deref(), Some("ABS ESP"));
    assert_eq!(
        abs.ident("VIN").map(str::len),
        Some(17),
        "multi-frame VIN via AT FC"
    );
    assert_eq!(abs.dtcs[0].code, "C0035-1C");
    let body = rep.module("7E5").unwrap();
    assert_eq!(body.ident("software version"), Some("BCM SW 2.0"));
    assert_sent(
        &text,
        &[
            "ATSH7E3",
            "ATCRA7EB",
            "ATFCSH7E3",
            "ATFCSD300000",
            "ATFCSM1",
            "ATFCSM0",
            "ATCRA\r",
            "ATSH7DF",
        ],
    );
    check_read_only(&reqs);
}

#[test]
fn can29_through_the_virtual_dongle() {
    let (rep, text, reqs) = run(Protocol::Can29_500);
    assert_eq!(rep.modules.len(), 5, "{rep:#?}");
    let airbag = rep.module("18DA58F1").unwrap();
    assert_eq!(airbag.dtcs[0].code, "B0001-13");
    assert_sent(
        &text,
        &[
            "ATCP18",
            "ATSHDA58F1",
            "ATCRA18DAF158",
            "ATFCSH18DA58F1",
            "ATSHDB33F1",
        ],
    );
    check_read_only(&reqs);
}

#[test]
fn kwp2000_through_the_virtual_dongle() {
    let (rep, text, reqs) = run(Protocol::KwpFast);
    assert_eq!(rep.modules.len(), 5, "{rep:#?}");
    let abs = rep.module("28").unwrap();
    assert_eq!(abs.protocol, "KWP2000");
    assert_eq!(abs.dtcs.len(), 2);
    assert!(text.contains("ATSH8028F1") && text.contains("ATSHC133F1"));
    check_read_only(&reqs);
}
