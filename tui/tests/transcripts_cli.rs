//! The real `obdkit` binary against transcripts of the corpus (`protocol-tests/transcripts`)
//! replayed by a fake WiFi adapter on 127.0.0.1 (test code only): what `scan`, `vin` and
//! `dtc` print and exit with, what they ask the car, the progress lines on stderr and the
//! remembered protocol.
#![allow(missing_docs)]

mod common;
#[path = "../../protocol-tests/src/transcript.rs"]
#[allow(dead_code)]
mod transcript;

use transcript::{Received, Transcript, serve_tcp};

fn cache(name: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!(
        "obdkit-transcripts-{}-{name}.tsv",
        std::process::id()
    ));
    let _ = std::fs::remove_file(&p);
    p
}

fn obdkit(args: &[&str], cache: &std::path::Path) -> (i32, String, String) {
    let cmd = common::obdkit_command()
        .args(args)
        .env("OBDKIT_PROTOCOL_CACHE", cache)
        .output();
    common::outcome(cmd.unwrap())
}

fn serve(name: &str) -> (String, Received) {
    let (port, rx) = serve_tcp(Transcript::corpus(name));
    (format!("elm327+tcp://127.0.0.1:{port}"), rx)
}

fn asked(rx: &Received) -> Vec<String> {
    rx.lock().unwrap().clone()
}

#[test]
fn scan_lists_an_ecu_with_an_all_zero_bitmap_and_asks_nothing_undeclared() {
    let (dev, rx) = serve("kwp-all-zero-bitmap-renault");
    let c = cache("zero");
    let (code, out, err) = obdkit(&["scan", "--device", &dev], &c);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("ECUs      7A"), "{out}");
    assert!(out.contains("VIN       (not reported)"), "{out}");
    let sent = asked(&rx);
    assert!(
        !sent.contains(&"0101".to_string()),
        "01 01 not declared: {sent:?}"
    );
    assert!(
        !sent.contains(&"0902".to_string()),
        "09 02 not declared: {sent:?}"
    );
}

#[test]
fn vin_exits_0_when_the_car_has_no_pid_01() {
    let (dev, rx) = serve("can11-vin-porsche");
    let c = cache("vin");
    let (code, out, err) = obdkit(&["vin", "--device", &dev], &c);
    assert_eq!(
        (code, out.lines().next()),
        (0, Some("WP0ZZZ99ZTS392124")),
        "{err}"
    );
    // Decoded offline: a German Porsche whose position 9 is a filler, not a check digit.
    assert!(out.contains("manufacturer  Porsche\n"), "{out}");
    assert!(out.contains("country       Germany\n"), "{out}");
    assert!(
        out.contains("check digit   not used by this region\n"),
        "{out}"
    );
    assert!(!asked(&rx).contains(&"0101".to_string()));
}

#[test]
fn dtc_reports_what_it_got() {
    let (dev, _) = serve("can29-vin-dtc");
    let c = cache("dtc");
    let (code, out, err) = obdkit(&["dtc", "--device", &dev], &c);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("18DAF110") && out.contains("P0133"), "{out}");
    let (dev, _) = serve("kwp-no-checksum-clone");
    let (code, out, err) = obdkit(&["dtc", "--device", &dev], &c);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("P0133"), "{out}");
}

#[test]
fn empty_search_falls_back_with_progress_on_stderr_and_is_remembered() {
    let (dev, rx) = serve("empty-search-then-tp6");
    let c = cache("fallback");
    let (code, out, err) = obdkit(&["scan", "--device", &dev], &c);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("protocol  ISO 15765-4 (CAN 11/500)"), "{out}");
    assert!(
        err.contains(
            "obdkit: the automatic search found nothing; trying ISO 15765-4 (CAN 11/500) (1 of 9)"
        ),
        "{err}"
    );
    let cached = std::fs::read_to_string(&c).unwrap();
    assert!(cached.contains("ELM327 v1.5\t6"), "{cached}");
    // The next connect to the same adapter tries protocol 6 first: no automatic search.
    rx.lock().unwrap().clear();
    let port = dev.rsplit(':').next().unwrap();
    assert!(
        cached.starts_with(&format!("127.0.0.1:{port}\t")),
        "{cached}"
    );
    let (code, out, err) = obdkit(&["vin", "--device", &dev], &c);
    let sent = asked(&rx);
    assert!(sent.contains(&"ATTP6".to_string()), "{sent:?}");
    assert!(!sent.contains(&"ATSP0".to_string()), "{sent:?}");
    assert!(err.contains("found with this adapter last time"), "{err}");
    // This car declares no VIN (no 09 00 answer): vin says so.
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("did not report a VIN"), "{err}");
}

#[test]
fn errors_say_what_was_wrong() {
    let (dev, _) = serve("iso9141-bus-init-error");
    let c = cache("errors");
    let (code, _, err) = obdkit(&["scan", "--device", &dev], &c);
    assert_eq!(code, 1);
    assert!(err.contains("no ECU answered"), "{err}");
    let (dev, _) = serve("kline-odd-digits-freematics");
    let (code, _, err) = obdkit(&["live", "rpm", "--count", "1", "--device", &dev], &c);
    assert_eq!(code, 1);
    assert!(err.contains("odd number of hex digits"), "{err}");
    assert!(!err.contains("no ECU answered"), "an ECU did answer: {err}");
}
