//! `obdkit inspect`, `obdkit vin` and the inspection line of `obdkit scan` on the simulated
//! car, through the real binary: a driven healthy car passes, the misfire3 car that has set
//! P0303 and the MIL fails (exit 4), a just-started car fails on readiness, a rules file
//! changes the verdict.
#![allow(missing_docs)]

mod common;

use std::process::Command;

use common::run_obdkit;

/// The tests take turns on the real-time simulated car: the ISO 9141-2 one missed its K-line
/// timing (a frame cut after one byte) when eight such cars ran at once on a loaded 2-core
/// machine, as the cli tests found before (they take turns too).
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn obdkit(args: &[&str]) -> (i32, String, String) {
    let _turn = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_obdkit(args)
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn misfiring_car_with_mil_on_would_fail() {
    let (code, out, err) = obdkit(&["--sim", "--sim-start", "600", "inspect"]);
    assert_eq!(code, 4, "{out}{err}");
    assert!(out.contains("verdict     would FAIL"), "{out}");
    assert!(
        out.contains("FAIL MIL commanded on with 1 stored code(s) (P0303)"),
        "{out}"
    );
    let (code, out, _) = obdkit(&["--sim", "--sim-start", "600", "inspect", "--json"]);
    assert_eq!(code, 4);
    let v = json(&out);
    assert_eq!(v["outcome"], "fail");
    assert_eq!(v["model_year"], 2020);
    assert_eq!(v["findings"][0]["fails"], true);
}

#[test]
fn driven_healthy_car_would_pass() {
    let (code, out, err) = obdkit(&["--device", "sim:healthy", "--sim-start", "600", "inspect"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("verdict     would pass"), "{out}");
    assert!(out.contains("MIL off, no stored codes"), "{out}");
    let (code, out, _) = obdkit(&[
        "--device",
        "sim:healthy",
        "--sim-start",
        "600",
        "inspect",
        "--json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(json(&out)["outcome"], "pass");
}

#[test]
fn just_started_car_is_not_ready() {
    let (code, out, _) = obdkit(&["--device", "sim:healthy", "inspect", "--json"]);
    assert_eq!(code, 4, "{out}");
    let v = json(&out);
    assert_eq!(v["outcome"], "fail");
    assert!(v["not_ready"].as_array().unwrap().len() > 1, "{v}");
    assert_eq!(v["allowed_not_ready"], 1);
}

#[test]
fn a_rules_file_changes_the_verdict() {
    let dir = std::env::temp_dir().join(format!("obdkit-rules-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A programme that lets every monitor be not ready and ignores the MIL.
    let lax = dir.join("lax.json");
    std::fs::write(
        &lax,
        r#"{ "name": "Lax programme", "mil_on_fails": false,
             "spark": [ { "from": 1996, "max_not_ready": 11 } ] }"#,
    )
    .unwrap();
    let (code, out, err) = obdkit(&[
        "--sim",
        "--sim-start",
        "600",
        "inspect",
        "--rules",
        lax.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("rules       Lax programme"), "{out}");
    assert!(out.contains("verdict     would pass"), "{out}");
    // A broken file is a usage error, named.
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{ "name": "x", "spark": [], "colour": 3 }"#).unwrap();
    let (code, _, err) = obdkit(&["--sim", "inspect", "--rules", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("rules file"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vin_is_decoded_offline() {
    let (code, out, _) = obdkit(&["--sim", "vin"]);
    assert_eq!(code, 0);
    let first = out.lines().next().unwrap();
    assert_eq!(first.len(), 17, "{out}");
    assert!(out.contains("model year    2020 (or 1990)"), "{out}");
    assert!(out.contains("check digit   valid"), "{out}");
    assert!(out.contains("region        North America"), "{out}");
    let (code, out, _) = obdkit(&["--sim", "vin", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["plausible"], true);
    assert_eq!(v["decoded"]["model_year"]["year"], 2020);
    assert_eq!(v["decoded"]["model_year"]["basis"], "position7");
    assert_eq!(v["decoded"]["check_digit"]["result"], "valid");
    assert_eq!(v["vin"].as_str().unwrap().len(), 17);
}

#[test]
fn scan_has_the_decoded_vin_and_the_verdict() {
    let (code, out, _) = obdkit(&["--sim", "--sim-start", "600", "scan"]);
    assert_eq!(code, 0);
    assert!(out.contains("model year 2020, check digit valid"), "{out}");
    assert!(
        out.contains("inspect   would FAIL: MIL commanded on with 1 stored code(s)"),
        "{out}"
    );
    let (_, out, _) = obdkit(&["--sim", "--sim-start", "600", "scan", "--json"]);
    let v = json(&out);
    assert_eq!(v["inspection"]["outcome"], "fail");
    assert_eq!(v["vin_decoded"]["region"], "North America");
}

#[test]
fn k_line_car_gets_the_same_verdict() {
    let (code, out, err) = obdkit(&[
        "--sim",
        "--sim-protocol",
        "iso9141",
        "--sim-start",
        "600",
        "inspect",
        "--json",
    ]);
    assert_eq!(code, 4, "{out}{err}");
    let v = json(&out);
    assert_eq!(v["outcome"], "fail");
    assert_eq!(v["model_year"], 2020);
    assert!(
        v["findings"][0]["text"]
            .as_str()
            .unwrap()
            .contains("(P0303)"),
        "{v}"
    );
}

/// Through the virtual ELM327 dongle (`obdkit emulate --tcp`) and the ELM327 driver.
#[test]
fn verdict_through_the_virtual_elm327() {
    let port = 36_000 + (std::process::id() % 2000) as u16;
    let addr = format!("127.0.0.1:{port}");
    let mut dongle = Command::new(env!("CARGO_BIN_EXE_obdkit"))
        .args(["emulate", "--tcp", &addr, "--driven", "600"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start obdkit emulate");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while std::net::TcpStream::connect(&addr).is_err() {
        assert!(
            std::time::Instant::now() < deadline,
            "emulate did not listen"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let dev = format!("elm327+tcp://{addr}");
    let (code, out, err) = obdkit(&["--device", &dev, "inspect"]);
    let _ = dongle.kill();
    let _ = dongle.wait();
    assert_eq!(code, 4, "{out}{err}");
    assert!(
        out.contains("FAIL MIL commanded on with 1 stored code(s) (P0303)"),
        "{out}"
    );
}
