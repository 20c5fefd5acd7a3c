//! `obdkit misfire learn` and `analyze --profile` end to end (and their JSON
//! keys): a profile learned on a healthy run of the engine flags the misfiring cylinder's
//! combustions of a later run, names its code, and is refused for another engine.

mod common;
use common::obdkit_command as obdkit;

use std::path::Path;

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp_file("misfire-learn", name)
}

/// The default engine with seed 9 and 3 % cycle-to-cycle variation, then `extra`, to `out`.
fn simulate(extra: &[&str], out: &Path) {
    let base = ["--seed", "9", "--cycle-variation", "0.03"];
    let o = common::misfire_simulate(&[&base, extra], out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn learn_then_analyze_with_the_profile() {
    let healthy = tmp("healthy.csv");
    let faulty = tmp("faulty.csv");
    let profile = tmp("profile.json");
    let events = tmp("events.csv");
    simulate(&["--cycles", "450"], &healthy);
    simulate(&["--cycles", "1100", "--misfire", "3:0.04"], &faulty);
    let o = obdkit()
        .args(["misfire", "learn"])
        .arg(&healthy)
        .arg("-o")
        .arg(&profile)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&profile).unwrap();
    assert!(text.contains("obdkit-misfire-profile/3"), "{text}");

    let o = obdkit()
        .args(["misfire", "analyze"])
        .arg(&faulty)
        .arg("--profile")
        .arg(&profile)
        .args(["--json", "--events-detail", "--events"])
        .arg(&events)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json = String::from_utf8(o.stdout).unwrap();
    assert!(json.contains("\"dtc\":\"P0303\""), "{json}");
    assert!(json.contains("\"misfire_counts\":[0,0,"), "{json}");
    assert!(json.contains("\"misfire_rate\":["), "{json}");
    let ev = std::fs::read_to_string(&events).unwrap();
    assert!(ev.starts_with(
        "tdc_time_us,cylinder,metric,misfire,event_metric_ppm,event_deviation_ppm,event_misfire,event_suspended\n"
    ));
    let flagged: Vec<&str> = ev
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(6) == Some("1"))
        .collect();
    assert!(flagged.len() > 20, "{}", flagged.len());
    assert!(flagged.iter().all(|l| l.split(',').nth(1) == Some("3")));

    // The healthy run itself: no code, exit 0 unless the thesis's view flags a cylinder.
    let o = obdkit()
        .args(["misfire", "analyze"])
        .arg(&healthy)
        .arg("--profile")
        .arg(&profile)
        .arg("--json")
        .output()
        .unwrap();
    let json = String::from_utf8(o.stdout).unwrap();
    assert!(json.contains("\"dtc\":null"), "{json}");
    assert!(json.contains("\"misfire_counts\":[0,0,0,0]"), "{json}");

    // Another wheel: the profile does not fit.
    let other = tmp("other.csv");
    simulate(&["--cycles", "50", "--wheel", "60-2"], &other);
    let o = obdkit()
        .args(["misfire", "analyze"])
        .arg(&other)
        .arg("--profile")
        .arg(&profile)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("wheel differs"));
}
