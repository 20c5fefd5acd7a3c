//! End-to-end: `obdkit misfire simulate` -> `obdkit misfire analyze` through the real binary.

mod common;
use common::obdkit_command as obdkit;

use std::path::Path;

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp_file("ana", name)
}

/// The four-cylinder engine over 300 cycles (seed 7), then `extra`, to `out`.
fn simulate(extra: &[&str], out: &Path) {
    let base = ["--cycles", "300", "--seed", "7"];
    let r = common::misfire_simulate(&[&common::FOUR_CYLINDERS_36_1, &base, extra], out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

/// `obdkit misfire analyze FLAGS FILE`.
fn analyze(flags: &[&str], file: impl AsRef<std::ffi::OsStr>) -> std::process::Output {
    obdkit()
        .args(["misfire", "analyze"])
        .args(flags)
        .arg(file)
        .output()
        .unwrap()
}

/// The value of `"key":` in a flat JSON object, as raw text up to the matching bracket or comma.
fn field<'a>(json: &'a str, key: &str) -> &'a str {
    let k = format!("\"{key}\":");
    let start = json
        .find(&k)
        .unwrap_or_else(|| panic!("no key {key} in {json}"))
        + k.len();
    let rest = &json[start..];
    let mut depth = 0;
    for (i, ch) in rest.char_indices() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' if depth > 0 => {
                depth -= 1;
                if depth == 0 {
                    return &rest[..=i];
                }
            }
            ',' | '}' if depth == 0 => return &rest[..i],
            _ => {}
        }
    }
    rest
}

#[test]
fn a_dead_cylinder_is_found_from_the_metadata_alone() {
    let run = tmp("dead.csv");
    let events = tmp("dead_events.csv");
    simulate(&["--misfire", "3:1.0"], &run);
    let r = obdkit()
        .args(["misfire", "analyze"])
        .arg(&run)
        .arg("--json")
        .arg("--events")
        .arg(&events)
        .output()
        .unwrap();
    // Exit code 4: a cylinder is flagged.
    assert_eq!(
        r.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let json = String::from_utf8(r.stdout).unwrap();
    for key in [
        "cycles",
        "sync_losses",
        "state_counts",
        "transition_counts",
        "transition_matrix",
        "limiting_probability",
        "p_n",
        "suspect_cylinders",
    ] {
        field(&json, key);
    }
    assert_eq!(field(&json, "suspect_cylinders"), "[3]");
    assert_eq!(field(&json, "sync_losses"), "0");
    let cycles: u32 = field(&json, "cycles").parse().unwrap();
    assert!((290..=300).contains(&cycles), "{cycles}");
    let p_n = field(&json, "p_n");
    assert!(p_n.contains("\"2\":[") && p_n.contains("\"10\":["), "{p_n}");
    let pi: Vec<f64> = field(&json, "limiting_probability")
        .trim_matches(['[', ']'])
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(pi.len(), 4);
    assert!(pi[2] > 0.9, "{pi:?}");
    assert!((pi.iter().sum::<f64>() - 1.0).abs() < 1e-9);

    // The events file: one row per combustion of every analysed cycle, in time order; the
    // misfire column marks the counted misfires (cylinder 3's, as many as its count; the
    // spread is learned over the first 200 cycles, so only the cycles after are judged).
    let text = std::fs::read_to_string(&events).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("tdc_time_us,cylinder,metric,misfire"));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len() as u32, 4 * cycles);
    let mut last = 0.0;
    let mut flagged = 0;
    for r in &rows {
        let t: f64 = r[0].parse().unwrap();
        assert!(t >= last);
        last = t;
        if r[3] == "1" {
            assert_eq!(r[1], "3");
            flagged += 1;
        }
    }
    let counts: Vec<u32> = field(&json, "misfire_counts")
        .trim_matches(['[', ']'])
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let judged: Vec<u32> = field(&json, "judged_events")
        .trim_matches(['[', ']'])
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(flagged as u32, counts[2], "{counts:?}");
    assert!(
        counts[2] * 10 >= judged[2] * 9 && judged[2] > 50,
        "{counts:?} of {judged:?}"
    );
}

#[test]
fn the_summary_names_the_cylinder_and_flags_override_metadata() {
    let run = tmp("sum.csv");
    simulate(&["--misfire", "2:1.0"], &run);
    let r = analyze(&[], &run);
    assert_eq!(r.status.code(), Some(4));
    let text = String::from_utf8(r.stdout).unwrap();
    assert!(text.contains("Verdict: cylinder 2"), "{text}");
    // A wrong wheel on the command line overrides the file's and is reported, not a panic.
    let r = obdkit()
        .args(["misfire", "analyze"])
        .arg(&run)
        .args(["--wheel", "60-2"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("crank reference") || err.contains("cycle"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_files_name_the_line() {
    let bad = tmp("bad.csv");
    std::fs::write(&bad, "# wheel=36-1 cylinders=4 firing_order=1-3-4-2 tdc_offset_deg=90\ntime_us,channel\n10.0,crank\n5.0,crank\n").unwrap();
    let r = analyze(&[], &bad);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("line 4"));
    std::fs::write(&bad, "").unwrap();
    let r = analyze(&[], &bad);
    assert_eq!(r.status.code(), Some(2));
    // No metadata and no flags: the missing setting is named.
    std::fs::write(&bad, "time_us,channel\n10.0,crank\n").unwrap();
    let r = analyze(&[], &bad);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cylinders"));
}

#[test]
fn reproduce_writes_the_tables() {
    let out = tmp("repro.md");
    let r = obdkit()
        .args([
            "misfire",
            "reproduce",
            "--cycles",
            "40",
            "--roc-runs",
            "1",
            "--roc-window",
            "20",
        ])
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let md = std::fs::read_to_string(&out).unwrap();
    for needle in [
        "Table 7.3",
        "Table 7.4",
        "Table 7.5",
        "ROC study",
        "Baseline",
        "[0.603 0.129 0.124 0.143]",
    ] {
        assert!(md.contains(needle), "{needle}");
    }
}

#[test]
fn errors_are_in_words_and_bom_or_cr_files_are_read() {
    let out = tmp("words.csv");
    let stderr = |r: &std::process::Output| String::from_utf8_lossy(&r.stderr).into_owned();
    let r = common::misfire_simulate(&[&["--wheel", "99999-1"]], &out);
    assert_eq!(r.status.code(), Some(2));
    let e = stderr(&r);
    assert!(e.contains("--wheel 99999-1: no such tone wheel"), "{e}");
    assert!(!e.contains("Syntax") && !e.contains("OutOfRange"), "{e}");
    let r = common::misfire_simulate(&[&["--wheel", "36"]], &out);
    assert!(stderr(&r).contains("write N-M"), "{}", stderr(&r));
    let r = common::misfire_simulate(&[&["--cylinders", "0"]], &out);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("--cylinders 0"), "{}", stderr(&r));

    simulate(&[], &out);
    let r = analyze(&["--cylinders", "0"], &out);
    assert_eq!(r.status.code(), Some(2));
    let e = stderr(&r);
    assert!(
        e.contains("--cylinders 0: the monitor handles engines of 1 to"),
        "{e}"
    );
    assert!(!e.contains("FiringOrder"), "{e}");
    let r = analyze(&["--cylinders", "6"], &out);
    let e = stderr(&r);
    assert!(e.contains("names 4 cylinders but the engine has 6"), "{e}");

    // The same file with a byte order mark, and with lone CR line ends, gives the same report.
    let want = analyze(&["--json"], &out);
    assert!(
        matches!(want.status.code(), Some(0 | 4)),
        "{}",
        stderr(&want)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    for (name, variant) in [
        ("bom.csv", format!("\u{feff}{text}")),
        ("cr.csv", text.replace('\n', "\r")),
    ] {
        let p = tmp(name);
        std::fs::write(&p, variant).unwrap();
        let got = analyze(&["--json"], &p);
        assert_eq!(
            got.status.code(),
            want.status.code(),
            "{name}: {}",
            stderr(&got)
        );
        assert_eq!(got.stdout, want.stdout, "{name}");
        let _ = std::fs::remove_file(p);
    }
    let _ = std::fs::remove_file(out);
}
