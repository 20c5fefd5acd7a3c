//! End to end: the real `obdkit --sim` binary in a tmux session (120x40), driven by
//! `send-keys` and read with `capture-pane -p`. Skipped, with a printed reason, if tmux is not
//! installed. Uses its own tmux server socket, so it never touches a user's sessions.
#![allow(missing_docs)]

use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
}

impl Tmux {
    fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("run tmux")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p", "-t", "obdkit"]).stdout)
            .into_owned()
    }

    /// Wait until the screen contains `needle` (the wait is bounded so a broken binary fails the
    /// test instead of hanging it; nothing is asserted about how long it took).
    fn wait_for(&self, needle: &str) -> String {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let s = self.screen();
            if s.contains(needle) {
                return s;
            }
            if Instant::now() > deadline {
                panic!("{needle:?} never appeared; screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "obdkit"];
        args.extend_from_slice(keys);
        assert!(self.cmd(&args).status.success());
    }

    fn alive(&self) -> bool {
        self.cmd(&["has-session", "-t", "obdkit"]).status.success()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
    }
}

fn start(args: &str) -> Option<Tmux> {
    if Command::new("tmux").arg("-V").output().is_err() {
        println!("SKIPPED: tmux is not installed, the end-to-end TUI test cannot run");
        return None;
    }
    let t = Tmux {
        socket: format!("obdkit-test-{}-{}", std::process::id(), args.len()),
    };
    let cmd = format!("{} {args}", env!("CARGO_BIN_EXE_obdkit"));
    let out = t.cmd(&[
        "new-session",
        "-d",
        "-s",
        "obdkit",
        "-x",
        "120",
        "-y",
        "40",
        &cmd,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(t)
}

#[test]
fn sim_tui_navigates_helps_and_quits() {
    let Some(t) = start("--sim") else { return };
    let s = t.wait_for("1 Connect");
    assert!(s.contains("Devices"), "{s}");
    // The simulator is not wired into this build yet: the Connect screen says so plainly.
    let s = t.wait_for("Connection failed");
    assert!(s.contains("sim:misfire3: not yet supported"), "{s}");
    t.keys(&["2"]);
    t.wait_for("Press 1 for the Connect screen");
    t.keys(&["?"]);
    let s = t.wait_for("Help");
    assert!(s.contains("Tab / Shift-Tab"), "{s}");
    t.keys(&["Escape"]);
    t.keys(&["1", "e"]);
    t.wait_for("Device string:");
    t.keys(&["-l", "kkl:"]);
    t.keys(&["Enter"]);
    t.wait_for("`kkl` needs a target");
    t.keys(&["Escape"]);
    // Resize: the UI redraws at the new size.
    t.cmd(&["resize-window", "-t", "obdkit", "-x", "80", "-y", "24"]);
    t.wait_for("1 Connect");
    t.keys(&["q"]);
    let deadline = Instant::now() + Duration::from_secs(20);
    while t.alive() {
        assert!(
            Instant::now() < deadline,
            "obdkit did not quit on q:\n{}",
            t.screen()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}
