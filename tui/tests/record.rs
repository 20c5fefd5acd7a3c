//! Session recording and replay through `crates/session-log`: a session of the simulated car
//! recorded with `--record` (transport exchanges, decoded values, misfire snapshots) replays
//! as `--device replay:FILE`, in the library and in the real binary, and a file cut short by
//! a crash still replays.
#![allow(missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use obdkit::device::replay::ReplayCar;
use obdkit::pid::Pid;
use obdkit::vehicle::{ClearConfirmation, DtcKind, LiveValue, Overview, Vehicle};
use session_log::{Pacing, Recording};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("obdkit-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_file(&p);
    p
}

/// Record a short session of the simulated car (virtual clock): overview, codes, live
/// reads, Mode 06 and one misfire snapshot. Returns what the car answered.
pub fn record_session(path: &Path) -> (Overview, Vec<Vec<LiveValue>>) {
    let mut car =
        obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Misfire3, false, Some(path)).unwrap();
    car.identity().unwrap();
    let overview = car.overview().unwrap();
    car.supported_pids().unwrap();
    car.dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent])
        .unwrap();
    let _ = car.freeze_frames();
    let mut reads = Vec::new();
    for _ in 0..3 {
        car.transport_mut().fast_forward(0.5);
        reads.push(car.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap());
    }
    car.mode06().unwrap();
    car.record_misfire(&common::misfire());
    (overview, reads)
}

#[test]
fn recorded_session_replays_exchanges_values_and_misfire() {
    let path = tmp("order.obdrec");
    let (overview, reads) = record_session(&path);
    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.sessions.len(), 1);
    assert_eq!(rec.sessions[0].header.device, "sim:misfire3");
    assert!(rec.exchanges().count() > 10);
    // Decoded values were recorded beside the exchanges.
    let series = session_log::export::LiveSeries::from_recording(&rec);
    assert!(
        session_log::export::csv_long(&series).contains("Engine speed"),
        "{}",
        session_log::export::csv_long(&series)
    );
    assert_eq!(rec.misfire_snapshots().len(), 1);

    let mut r = ReplayCar::open(&path, Pacing::Instant).unwrap();
    assert!(r.identity().unwrap().adapter.contains("sim:misfire3"));
    assert_eq!(r.overview().unwrap(), overview);
    for want in &reads {
        assert_eq!(&r.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap(), want);
    }
    // A replay never clears anything.
    assert!(
        r.clear_dtcs(ClearConfirmation::typed("CLEAR").unwrap())
            .is_err()
    );
    let m = r.misfire().unwrap();
    assert_eq!(
        m.limiting_probability,
        common::misfire().limiting_probability
    );
    assert_eq!(m.misfire_counts, common::misfire().misfire_counts);
    assert_eq!(m.transition_counts, common::misfire().transition_counts);
    assert!(m.source.contains("test fixture"), "{}", m.source);
    // Format version 2: the regulation view comes back whole.
    assert_eq!(m.regulation, common::misfire().regulation);
    let _ = std::fs::remove_file(path);
}

fn screen(view: obdkit::vehicle::MisfireView) -> String {
    use obdkit::app::{App, Tab};
    use obdkit::worker::Event;
    let mut app = App::new(obdkit::device::list::fixed_choices(), None);
    app.start_with("sim".parse().unwrap());
    app.apply(Event::Connected(common::identity()));
    let _ = app.select(Tab::Misfire);
    app.apply(Event::Misfire(Ok(view)));
    common::screen::lines(&app, 120, 40).join("\n")
}

#[test]
fn a_replayed_session_shows_the_recorded_regulation_view() {
    let path = tmp("regulation.obdrec");
    record_session(&path);
    let mut r = ReplayCar::open(&path, Pacing::Instant).unwrap();
    let text = screen(r.misfire().unwrap());
    common::capture_text("replay-regulation", &text);
    assert!(
        text.contains("regulation: P0303 pending; MIL blinking; counting"),
        "{text}"
    );
    assert!(text.contains("driving cycle 1 of this session"), "{text}");
    // The window columns: cylinder 3's 1000-revolution count and rate.
    assert!(text.contains("140 28.0%"), "{text}");
    let _ = std::fs::remove_file(path);
}

/// A recording written by the version-1 recorder (before the regulation view was
/// recorded; `crates/session-log/tests/data/v1-misfire.obdrec`) still replays: the
/// probabilities and counts, and no regulation line.
#[test]
fn a_version_1_recording_replays_without_a_regulation_view() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/session-log/tests/data/v1-misfire.obdrec");
    let mut r = ReplayCar::open(&path, Pacing::Instant).unwrap();
    let m = r.misfire().unwrap();
    assert_eq!(m.misfire_counts, vec![0, 1, 63, 0]);
    assert_eq!(m.regulation, None);
    assert_eq!(m.ecu_counts, vec![Some(0), Some(0), Some(37), Some(0)]);
    let text = screen(m);
    assert!(text.contains("cylinder 3: misfire likely"), "{text}");
    assert!(!text.contains("regulation:"), "{text}");
}

#[test]
fn a_file_cut_short_still_replays() {
    let path = tmp("torn.obdrec");
    let (overview, _) = record_session(&path);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() - 40]).unwrap();
    let mut r = ReplayCar::open(&path, Pacing::Instant).unwrap();
    assert_eq!(r.overview().unwrap(), overview);
    let _ = std::fs::remove_file(path);
}

#[test]
fn garbage_file_is_a_clear_error_in_the_binary() {
    let path = tmp("garbage.obdrec");
    std::fs::write(&path, "not json\n{}\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["scan", "--device", &format!("replay:{}", path.display())])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 1"), "{err}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn binary_records_and_replays_scan_and_live() {
    let path = tmp("bin.obdrec");
    // Record with the real binary on the simulator.
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["scan", "--sim", "--record"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let live = String::from_utf8_lossy(&out.stdout).into_owned();
    let dev = format!("replay:{}", path.display());
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["scan", "--device", &dev])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let replayed = String::from_utf8_lossy(&out.stdout);
    let vin = live.lines().find(|l| l.starts_with("VIN")).unwrap();
    assert!(replayed.contains(vin), "{replayed}");
    // A request never recorded is a clear error, not an invented answer.
    let out = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["--json", "live", "rpm", "--count", "1", "--device", &dev])
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{s}");
    assert!(s.contains("error"), "{s}");
    let _ = std::fs::remove_file(path);
}
