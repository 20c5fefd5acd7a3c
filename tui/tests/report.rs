//! `obdkit report`: the visit report of the simulated car holds what the mechanic hands
//! over, is self-contained, renders in a real headless browser (Debian's chromium, printed
//! to PDF and read back with pdftotext; skipped with a printed reason when either is
//! missing), and comes out the same from a recording.
#![allow(missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::run_obdkit;

const VIN: &str = "1SBFC7KEXLA310891";

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("obdkit-report-{}-{name}", std::process::id()))
}

fn report(args: &[&str], out: &Path) -> String {
    let mut all: Vec<&str> = args.to_vec();
    let out_s = out.to_str().unwrap();
    all.extend(["report", "--samples", "4", "--interval", "100", "-o", out_s]);
    let (code, stdout, stderr) = run_obdkit(&all);
    assert_eq!(code, 0, "{stdout}{stderr}");
    std::fs::read_to_string(out).expect("the report file")
}

#[test]
fn the_simulated_cars_report_names_the_car_the_verdict_and_the_code() {
    let out = temp("sim.html");
    let page = report(&["--sim", "--sim-start", "600"], &out);
    for needle in [
        VIN,
        "Would FAIL",
        "P0303",
        "Cylinder 3 misfire detected",
        "Live data during the visit",
        "Per-cylinder misfire view",
    ] {
        assert!(page.contains(needle), "{needle:?} missing");
    }
    // Self-contained: no script, and nothing fetched (the only URL is the SVG namespace).
    assert!(!page.contains("<script"));
    let urls = page.matches("http").count();
    let namespaces = page.matches("http://www.w3.org/2000/svg").count();
    assert_eq!(urls, namespaces, "only the SVG namespace may name a URL");
    assert!(
        page.matches("<svg").count() >= 2,
        "the live chart and the misfire bars"
    );
    let _ = std::fs::remove_file(out);
}

#[test]
fn the_report_lists_every_modules_codes_with_modules() {
    let out = temp("modules.html");
    let page = report(&["--device", "sim:healthy"], &out);
    assert!(!page.contains("All modules"), "the scan is opt-in");
    let mut all = vec!["--device", "sim:healthy", "report", "--modules"];
    let out_s = out.to_str().unwrap().to_string();
    all.extend(["--samples", "2", "--interval", "50", "-o", &out_s]);
    let (code, stdout, stderr) = run_obdkit(&all);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let page = std::fs::read_to_string(&out).unwrap();
    for needle in [
        "All modules (ABS, airbag, body, ...)",
        "ABS ESP (7E3)",
        "OBDK-ABS-2210",
        "C0035-1C",
        "Left front wheel speed sensor circuit: circuit voltage out of range",
        "B0001-13",
    ] {
        assert!(page.contains(needle), "{needle:?} missing");
    }
    let _ = std::fs::remove_file(out);
}

#[test]
fn a_recording_of_the_visit_makes_the_same_report() {
    let rec = temp("visit.obdrec");
    let (a, b) = (temp("live.html"), temp("replay.html"));
    let rec_s = rec.to_str().unwrap();
    let live = report(&["--sim", "--sim-start", "600", "--record", rec_s], &a);
    let spec = format!("replay:{rec_s}");
    let replay = report(&["--device", &spec], &b);
    for needle in [VIN, "Would FAIL", "P0303", "Per-cylinder misfire view"] {
        assert!(
            live.contains(needle) && replay.contains(needle),
            "{needle:?}"
        );
    }
    for f in [rec, a, b] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn the_report_renders_in_a_headless_browser() {
    let have = |c: &str| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !have("chromium") || !have("pdftotext") {
        println!(
            "SKIPPED: chromium or pdftotext is not installed, the browser rendering cannot run"
        );
        return;
    }
    let html = temp("browser.html");
    let pdf = temp("browser.pdf");
    report(&["--sim", "--sim-start", "600"], &html);
    let out = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-pdf-header-footer",
        ])
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg(format!("file://{}", html.display()))
        .output()
        .expect("run chromium");
    assert!(
        pdf.exists(),
        "chromium printed nothing: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = Command::new("pdftotext")
        .arg(&pdf)
        .arg("-")
        .output()
        .expect("run pdftotext");
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains(VIN),
        "the VIN is not in the printed page:\n{text}"
    );
    assert!(
        text.contains("Would FAIL"),
        "the verdict is not in the printed page:\n{text}"
    );
    assert!(text.contains("P0303"));
    for f in [html, pdf] {
        let _ = std::fs::remove_file(f);
    }
}
