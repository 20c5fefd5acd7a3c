//! End-to-end: `obdkit misfire simulate` through the real binary.

mod common;
use common::obdkit_command as obdkit;

fn tmp(name: &str) -> std::path::PathBuf {
    common::tmp_file("sim", name)
}

/// The four-cylinder engine over 30 cycles, then `extra`, to `out`.
fn simulate(extra: &[&str], out: &std::path::Path) -> std::process::Output {
    common::misfire_simulate(
        &[&common::FOUR_CYLINDERS_36_1, &["--cycles", "30"], extra],
        out,
    )
}

#[test]
fn writes_metadata_header_and_one_row_per_edge() {
    let out = tmp("a.csv");
    let truth = tmp("a_truth.csv");
    let truth_arg = truth.to_str().unwrap();
    let r = simulate(
        &[
            "--misfire",
            "3:1.0",
            "--weak",
            "2:0.9",
            "--seed",
            "7",
            "--ignition-advance",
            "10",
            "--truth",
            truth_arg,
        ],
        &out,
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let meta = lines.next().unwrap();
    assert!(meta.starts_with("# wheel=36-1 cylinders=4 firing_order=1-3-4-2 tdc_offset_deg=90"));
    assert_eq!(lines.next(), Some("time_us,channel"));
    let rows: Vec<(f64, &str)> = lines
        .map(|l| {
            let (t, c) = l.split_once(',').unwrap();
            (t.parse().unwrap(), c)
        })
        .collect();
    assert_eq!(rows.iter().filter(|r| r.1 == "cam").count(), 30);
    for c in ["ign1", "ign2", "ign3", "ign4"] {
        assert!(rows.iter().filter(|r| r.1 == c).count() >= 30);
    }
    assert!(rows.windows(2).all(|w| w[0].0 <= w[1].0));
    // 35 teeth per revolution, two revolutions per cycle.
    let crank = rows.iter().filter(|r| r.1 == "crank").count();
    assert!((70 * 30..=70 * 31).contains(&crank), "{crank}");
    // Ground truth: cylinder 3 always misfires, the others never.
    let truth = std::fs::read_to_string(&truth).unwrap();
    let mut t = truth.lines();
    assert_eq!(t.next(), Some("tdc_time_us,cylinder,misfire"));
    for l in t {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[2] == "1", f[1] == "3", "{l}");
    }
}

#[test]
fn same_seed_same_file() {
    let a = tmp("s1.csv");
    let b = tmp("s2.csv");
    let c = tmp("s3.csv");
    assert!(
        simulate(&["--misfire", "1:0.5", "--seed", "3"], &a)
            .status
            .success()
    );
    assert!(
        simulate(&["--misfire", "1:0.5", "--seed", "3"], &b)
            .status
            .success()
    );
    assert!(
        simulate(&["--misfire", "1:0.5", "--seed", "4"], &c)
            .status
            .success()
    );
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn bad_flags_give_a_clear_error_not_a_panic() {
    let out = tmp("bad.csv");
    for (args, needle) in [
        (&["--misfire", "9:1.0"][..], "cylinder must be 1..=4"),
        (&["--misfire", "3"][..], "expected CYLINDER:VALUE"),
        (&["--misfire", "3:1.5"][..], "misfire probability"),
        (&["--weak", "2:x"][..], "bad value"),
    ] {
        let r = simulate(args, &out);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
    let r = common::misfire_simulate(&[&["--cylinders", "4", "--firing-order", "1-2-3"]], &out);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--firing-order"));
    // The cylinder counts `misfire analyze` takes, and no others.
    for n in ["0", "13"] {
        let r = obdkit()
            .args(["misfire", "simulate", "--cylinders", n])
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "--cylinders {n}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains("the monitor handles 1 to 12 cylinders"),
            "{err}"
        );
    }
    let r = common::misfire_simulate(&[&["--wheel", "36+5"]], &out);
    assert_eq!(r.status.code(), Some(2));
}
