//! `obdkit --device elm327+tcp://` on a SAE J1939 truck, end to end: the real `obdkit`
//! binary, its ELM327 host driver finding no OBD-II protocol and then J1939 traffic on
//! protocol A (`AT SP A`, headers on), against the virtual dongle (`devices::emulator`, the
//! `elm327` dongle interpreter) plugged into the simulated truck (`ecu_sim::truck`) on
//! 127.0.0.1, in real time.
#![allow(missing_docs)]

use devices::emulator::{DongleHandle, DongleOptions, spawn_tcp};

/// Real-time tests take turns on a 2-core machine.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn truck(scenario: ecu_sim::Scenario) -> (DongleHandle, String) {
    let d = spawn_tcp(
        "127.0.0.1:0",
        DongleOptions {
            scenario,
            truck: true,
            ..DongleOptions::default()
        },
    )
    .expect("bind 127.0.0.1");
    let dev = format!("elm327+tcp://127.0.0.1:{}", d.addr.unwrap().port());
    (d, dev)
}

fn obdkit(args: &[&str]) -> (i32, String, String) {
    obdkit_with_cache(args, "")
}

fn obdkit_with_cache(args: &[&str], cache: &str) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(args)
        .env("OBDKIT_PROTOCOL_CACHE", cache)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn scan_dtc_and_live_through_an_elm327_on_the_truck() {
    let _t = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (d, dev) = truck(ecu_sim::Scenario::Misfire3);
    let (code, out, err) = obdkit(&["scan", "--device", &dev]);
    assert_eq!(code, 0, "{out}\n{err}");
    for s in [
        "SAE J1939",
        "protocol A",
        "ECUs      00",
        "MIL       ON",
        "DTCs      40",
    ] {
        assert!(out.contains(s), "missing {s}:\n{out}");
    }
    let (code, out, err) = obdkit(&["dtc", "--device", &dev]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("SPN 110 FMI 0"), "{out}");
    assert!(
        out.lines().filter(|l| l.contains("SPN ")).count() >= 40,
        "{out}"
    );
    let (code, out, err) = obdkit(&[
        "live",
        "rpm",
        "coolant",
        "--count",
        "2",
        "--interval",
        "100",
        "--device",
        &dev,
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(out.lines().count(), 2, "{out}");
    assert!(out.contains("rpm") && out.contains("°C"), "{out}");
    d.stop().unwrap();
}

#[test]
fn a_truck_found_once_is_listened_for_first_next_time() {
    let _t = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let cache = format!("{}/j1939-protocols.tsv", env!("CARGO_TARGET_TMPDIR"));
    let _ = std::fs::remove_file(&cache);
    let (d, dev) = truck(ecu_sim::Scenario::Healthy);
    let (code, out, err) = obdkit_with_cache(&["scan", "--device", &dev], &cache);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        err.contains("searching for the vehicle's protocol"),
        "{err}"
    );
    let stored = std::fs::read_to_string(&cache).unwrap();
    assert!(stored.contains("ELM327"), "{stored}");
    // The second connect: protocol A first, no OBD-II search.
    let (code, out, err) = obdkit_with_cache(&["scan", "--device", &dev], &cache);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("SAE J1939") && out.contains("DTCs      2"),
        "{out}"
    );
    assert!(!err.contains("searching"), "{err}");
    d.stop().unwrap();
    let _ = std::fs::remove_file(&cache);
}
