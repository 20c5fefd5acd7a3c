//! `--device elm327+tcp://` end to end: the real `obdkit` binary and the real ELM327 host
//! driver against the ELM327 dongle interpreter (crates/elm327) served on a local TCP port,
//! on a test bus where one engine ECU (7E8, CAN 11/500) answers fixed single-frame J1979
//! replies (test code only).
#![allow(missing_docs)]

mod common;
#[path = "common/dongle.rs"]
mod dongle;

use common::run_obdkit as obdkit;
use dongle::serve;
use std::time::Duration as StdDuration;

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

/// The CSV rows of `obdkit live rpm coolant --csv` (header dropped), each split in cells.
fn csv_rows(out: &str) -> Vec<Vec<String>> {
    out.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn a_bus_pause_through_a_wifi_elm327_leaves_a_gap_and_the_log_goes_on_in_step() {
    // The adapter is silent for 5 s (longer than the driver's 2 s timeout), then sends all
    // it held back: the late answer to the timed-out request included.
    let dev = format!(
        "elm327+tcp://127.0.0.1:{}",
        dongle::serve_with(dongle::Faults {
            pause: Some((StdDuration::from_millis(1500), StdDuration::from_secs(5))),
            ..dongle::Faults::default()
        })
    );
    let (code, out, err) = obdkit(&[
        "live",
        "rpm",
        "coolant",
        "--csv",
        "--count",
        "40",
        "--interval",
        "100",
        "--device",
        &dev,
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(!err.contains("panicked"), "{err}");
    let rows = csv_rows(&out);
    assert_eq!(rows.len(), 40, "{out}");
    let gap_row = |r: &Vec<String>| r[1].is_empty() && r[2].is_empty();
    let t = |r: &Vec<String>| r[0].parse::<f64>().unwrap();
    // The pause is a gap: rows without values, or a stretch of time without rows.
    let gaps: Vec<usize> = (1..rows.len())
        .filter(|&i| gap_row(&rows[i]) || t(&rows[i]) - t(&rows[i - 1]) > 2.0)
        .collect();
    assert!(!gaps.is_empty(), "the pause shows as a gap:\n{out}\n{err}");
    let last_gap = *gaps.last().unwrap();
    assert!(
        last_gap + 5 < rows.len(),
        "the log goes on after the pause:\n{out}"
    );
    // Every row that has values has the car's values: nothing out of step.
    for r in rows.iter().filter(|r| !gap_row(r)) {
        assert_eq!((r[1].as_str(), r[2].as_str()), ("1726", "83"), "{out}");
    }
    // After the pause every row has its values again.
    assert!(rows[last_gap + 1..].iter().all(|r| !gap_row(r)), "{out}");
}

#[test]
fn a_wifi_elm327_that_drops_the_connection_is_reported_or_reconnected_not_hung() {
    let dev = format!(
        "elm327+tcp://127.0.0.1:{}",
        dongle::serve_with(dongle::Faults {
            drop_after: Some(StdDuration::from_millis(1500)),
            ..dongle::Faults::default()
        })
    );
    let t0 = std::time::Instant::now();
    let (code, out, err) = obdkit(&[
        "live",
        "rpm",
        "--csv",
        "--count",
        "30",
        "--interval",
        "100",
        "--device",
        &dev,
    ]);
    let took = t0.elapsed();
    eprintln!("exit {code} after {took:?}\n{out}\n{err}");
    assert!(took < StdDuration::from_secs(60), "no hang: {took:?}");
    assert!(!err.contains("panicked"), "{err}");
    let rows = csv_rows(&out);
    assert!(rows.len() >= 5, "rows before the drop are kept:\n{out}");
    if code == 0 {
        assert_eq!(rows.len(), 30, "reconnected and finished:\n{out}");
        assert!(rows.last().is_some_and(|r| r[1] == "1726"), "{out}");
    } else {
        assert!(
            err.contains("closed") || err.contains("reconnect") || err.contains("lost"),
            "a clear message: {err}"
        );
    }
}
