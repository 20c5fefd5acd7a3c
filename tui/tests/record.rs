//! Session recording and replay: a session recorded through `RecordingVehicle` replays as
//! `--device replay:FILE` in the real binary, and a file cut short by a crash still replays.
#![allow(missing_docs)]

mod common;

use std::path::PathBuf;
use std::process::Command;

use obdkit::pid::Pid;
use obdkit::record::{Recorder, RecordingVehicle, ReplayVehicle};
use obdkit::vehicle::{ClearConfirmation, DtcKind, Vehicle};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("obdkit-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_file(&p);
    p
}

/// Record a short session of the scripted vehicle: identity, overview, codes, two live reads.
pub fn record_session(path: &std::path::Path) {
    let (v, _) = common::ScriptedVehicle::new();
    let mut rec = RecordingVehicle::new(v, Recorder::create(path).unwrap());
    rec.identity().unwrap();
    rec.overview().unwrap();
    rec.supported_pids().unwrap();
    rec.dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent])
        .unwrap();
    rec.freeze_frames().unwrap();
    rec.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
    rec.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
    rec.mode06().unwrap();
    rec.misfire().unwrap();
}

#[test]
fn recorded_session_replays_in_order() {
    let path = tmp("order.obdrec");
    record_session(&path);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("{\"obdkit_recording\":1}\n"));
    assert_eq!(text.lines().count(), 10);
    let mut r = ReplayVehicle::open(&path).unwrap();
    assert!(r.identity().unwrap().adapter.contains("ELM327 v1.5"));
    assert_eq!(r.overview().unwrap(), common::overview());
    // Repeated reads of static data give the last answer again.
    assert_eq!(r.overview().unwrap(), common::overview());
    let a = r.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
    let b = r.read_pids(&[Pid(0x0C)]).unwrap();
    assert_eq!((a[0].value, a.len()), (810.0, 2));
    assert_eq!((b[0].value, b.len()), (820.0, 1));
    assert!(
        r.read_pids(&[Pid(0x0C)])
            .unwrap_err()
            .to_string()
            .contains("end of the recording")
    );
    let only_stored = r.dtcs(&[DtcKind::Stored]).unwrap();
    assert_eq!(only_stored[0].codes.len(), 1);
    // A replay never clears anything.
    assert!(
        r.clear_dtcs(ClearConfirmation::typed("CLEAR").unwrap())
            .is_err()
    );
    assert_eq!(r.misfire().unwrap(), common::misfire());
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_file_cut_short_still_replays() {
    let path = tmp("torn.obdrec");
    record_session(&path);
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = &text[..text.len() - 40];
    std::fs::write(&path, cut).unwrap();
    let mut r = ReplayVehicle::open(&path).unwrap();
    assert_eq!(r.overview().unwrap(), common::overview());
    let _ = std::fs::remove_file(path);
}

#[test]
fn garbage_file_is_a_clear_error_in_the_binary() {
    let path = tmp("garbage.obdrec");
    std::fs::write(&path, "{\"obdkit_recording\":1}\nnot json\n{}\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["scan", "--device", &format!("replay:{}", path.display())])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2"), "{err}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn binary_replays_scan_and_live() {
    let path = tmp("bin.obdrec");
    record_session(&path);
    let dev = format!("replay:{}", path.display());
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["scan", "--device", &dev])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("VIN       1HGCM82633A004352") && s.contains("MIL       ON"),
        "{s}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args([
            "--json",
            "live",
            "rpm",
            "--count",
            "3",
            "--interval",
            "10",
            "--device",
            &dev,
        ])
        .output()
        .unwrap();
    // Two recorded reads, then the recording ends: exit 1 with a JSON error line.
    assert_eq!(out.status.code(), Some(1));
    let s = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<serde_json::Value> = s
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{s}");
    assert_eq!(lines[0]["values"][0]["value"], 810.0);
    assert_eq!(lines[2]["error"]["kind"], "not_available");
    // Recording a replay (--record) writes a new, valid recording.
    let again = tmp("again.obdrec");
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["vin", "--device", &dev, "--record"])
        .arg(&again)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let mut r = ReplayVehicle::open(&again).unwrap();
    assert_eq!(
        r.overview().unwrap().vin.as_deref(),
        Some("1HGCM82633A004352")
    );
    let _ = std::fs::remove_file(path);
    let _ = std::fs::remove_file(again);
}
