//! Installing obdkit as a tool: `--version` names the commit, `completions` and `manpage`
//! give non-empty output that names obdkit's subcommands, from the real binary.
#![allow(missing_docs)]

mod common;

const SUBCOMMANDS: [&str; 10] = [
    "scan",
    "dtc",
    "live",
    "vin",
    "mode06",
    "freeze",
    "misfire",
    "emulate",
    "completions",
    "manpage",
];

use common::run_obdkit as bin;

#[test]
fn version_names_the_commit_or_unknown() {
    let (code, out, _) = bin(&["--version"]);
    assert_eq!(code, 0);
    let line = out.trim();
    let prefix = format!("obdkit {} (commit ", env!("CARGO_PKG_VERSION"));
    let commit = line
        .strip_prefix(&prefix)
        .and_then(|r| r.strip_suffix(')'))
        .unwrap_or_else(|| panic!("{line:?}"));
    assert!(
        commit == "unknown" || (commit.len() >= 7 && commit.bytes().all(|b| b.is_ascii_hexdigit())),
        "{commit:?}"
    );
    assert_eq!(commit, obdkit::install::COMMIT);
}

#[test]
fn completions_name_every_subcommand_for_every_shell() {
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let (code, out, err) = bin(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {err}");
        assert!(out.len() > 500, "{shell}: {} bytes", out.len());
        assert!(out.contains("obdkit"), "{shell}");
        for sub in SUBCOMMANDS {
            assert!(out.contains(sub), "{shell} completions lack {sub}");
        }
        // Options of subcommands are completed too.
        assert!(
            out.contains("pending") && out.contains("interval"),
            "{shell}"
        );
    }
    let (code, _, err) = bin(&["completions", "cmd.exe"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn manpage_is_roff_naming_every_subcommand() {
    let (code, out, _) = bin(&["manpage"]);
    assert_eq!(code, 0);
    assert!(
        out.contains(".TH obdkit 1"),
        "{}",
        &out[..out.len().min(300)]
    );
    assert!(out.contains(".SH NAME") && out.contains(".SH SYNOPSIS"));
    assert!(out.contains(obdkit::install::COMMIT));
    for sub in SUBCOMMANDS {
        assert!(out.contains(sub), "manpage lacks {sub}");
    }
}

#[test]
fn manpage_dir_writes_a_page_per_subcommand() {
    let dir = std::env::temp_dir().join(format!("obdkit-man-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, out, err) = bin(&["manpage", "--dir", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for page in [
        "obdkit.1",
        "obdkit-scan.1",
        "obdkit-live.1",
        "obdkit-emulate.1",
    ] {
        let p = dir.join(page);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{page}: {e}"));
        assert!(text.contains(".TH"), "{page}");
        assert!(out.contains(page), "{out}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
