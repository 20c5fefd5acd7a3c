//! `--device elm327+tcp://` end to end: the real `obdkit` binary and the real ELM327 host
//! driver against the ELM327 dongle interpreter (crates/elm327) served on a local TCP port,
//! on a test bus where one engine ECU (7E8, CAN 11/500) answers fixed single-frame J1979
//! replies (test code only).
#![allow(missing_docs)]

#[path = "common/dongle.rs"]
mod dongle;

use dongle::serve;

fn obdkit(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn scan_through_a_wifi_elm327() {
    let dev = format!("elm327+tcp://127.0.0.1:{}", serve());
    let (code, out, err) = obdkit(&["scan", "--device", &dev]);
    assert_eq!(code, 0, "{out}\n{err}");
    for s in [
        "adapter   ELM327",
        "battery   12.6 V",
        "ECUs      7E8",
        "MIL       ON",
        "DTCs      1",
    ] {
        assert!(out.contains(s), "missing {s}:\n{out}");
    }
}

#[test]
fn live_and_codes_through_a_wifi_elm327() {
    let dev = format!("elm327+tcp://127.0.0.1:{}", serve());
    let (code, out, err) = obdkit(&[
        "live",
        "rpm",
        "coolant",
        "--count",
        "2",
        "--interval",
        "50",
        "--device",
        &dev,
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(out.lines().count(), 2, "{out}");
    assert!(
        out.contains("Engine speed=1726.00 rpm") && out.contains("=83.00 °C"),
        "{out}"
    );
    let dev = format!("elm327+tcp://127.0.0.1:{}", serve());
    let (code, out, err) = obdkit(&["dtc", "--device", &dev]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("7E8  stored    P0303  Cylinder 3 misfire detected"),
        "{out}"
    );
}
