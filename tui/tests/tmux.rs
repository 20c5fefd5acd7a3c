//! End to end: the real `obdkit --sim` binary in a tmux session (120x40), driven by
//! `send-keys` and read with `capture-pane -p`. Skipped, with a printed reason, if tmux is not
//! installed. Uses its own tmux server socket, so it never touches a user's sessions.
#![allow(missing_docs)]

mod common;
#[path = "common/dongle.rs"]
mod dongle;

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
        self.wait_all(&[needle])
    }

    /// Wait until one capture holds every needle (a capture can catch a half-drawn frame).
    fn wait_all(&self, needles: &[&str]) -> String {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let s = self.screen();
            if needles.iter().all(|n| s.contains(n)) {
                return s;
            }
            if Instant::now() > deadline {
                panic!("{needles:?} never all appeared; screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Wait until a complete frame (status line drawn) no longer shows `needle`.
    fn wait_gone(&self, needle: &str) {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let s = self.screen();
            if !s.contains(needle) && s.contains("q quit") {
                break;
            }
            assert!(Instant::now() < deadline, "{needle:?} never went away");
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

/// With OBDKIT_WRITE_CAPTURES set, keep the screen as docs/captures/NAME.txt.
fn capture(name: &str, screen: &str) {
    if std::env::var_os("OBDKIT_WRITE_CAPTURES").is_some() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/captures");
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(format!("{dir}/{name}.txt"), screen).unwrap();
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
    t.wait_all(&["1 Connect", "Devices"]);
    let s = t.wait_all(&[
        "Connected",
        "obdkit built-in simulator (misfire3)",
        "q quit",
    ]);
    capture("tmux-sim-connect", &s);
    t.keys(&["2"]);
    let s = t.wait_all(&[
        "VIN        1",
        "ECUs       7E8",
        "Readiness monitors",
        "q quit",
    ]);
    capture("tmux-sim-overview", &s);
    t.keys(&["4", "s"]);
    t.wait_all(&["Engine speed", "reads/s", "q quit"]);
    t.wait_gone("Refresh: 0.0 reads/s");
    let s = t.wait_all(&["Engine speed over time", "reads/s", "q quit"]);
    capture("tmux-sim-live", &s);
    t.keys(&["s", "5"]);
    let s = t.wait_all(&["Misfire counts per cylinder", "q quit"]);
    capture("tmux-sim-mode06", &s);
    t.keys(&["6"]);
    let s = t.wait_all(&["not available with this device", "q quit"]);
    capture("tmux-sim-misfire", &s);
    t.keys(&["2"]);
    t.wait_for("Readiness monitors");
    t.keys(&["?"]);
    t.wait_all(&["Help", "Tab / Shift-Tab"]);
    // `?` closes the overlay (an Escape directly followed by a key would read as Alt+key).
    t.keys(&["?"]);
    t.wait_gone("Tab / Shift-Tab");
    t.keys(&["1", "e"]);
    t.wait_for("Device string:");
    t.keys(&["-l", "kkl:"]);
    t.keys(&["Enter"]);
    t.wait_for("`kkl` needs a target");
    t.keys(&["Escape"]);
    t.wait_gone("Device string:");
    // Resize: the UI redraws at the new size.
    t.cmd(&["resize-window", "-t", "obdkit", "-x", "80", "-y", "24"]);
    t.wait_all(&["1 Connect", "q quit"]);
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

#[test]
fn replayed_session_fills_the_screens() {
    use obdkit::pid::Pid;
    use obdkit::record::{Recorder, RecordingVehicle};
    use obdkit::vehicle::{DtcKind, Vehicle};
    let path = std::env::temp_dir().join(format!("obdkit-tmux-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    {
        let (v, _) = common::ScriptedVehicle::new();
        let mut rec = RecordingVehicle::new(v, Recorder::create(&path).unwrap());
        rec.identity().unwrap();
        rec.overview().unwrap();
        rec.supported_pids().unwrap();
        rec.dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent])
            .unwrap();
        rec.freeze_frames().unwrap();
        for _ in 0..50 {
            rec.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
        }
        rec.mode06().unwrap();
        rec.misfire().unwrap();
    }
    let Some(t) = start(&format!("--device replay:{}", path.display())) else {
        return;
    };
    t.wait_all(&["Connected", "Adapter:  replay of"]);
    t.keys(&["2"]);
    t.wait_all(&["VIN        1HGCM82633A004352", "NOT READY"]);
    t.keys(&["3"]);
    t.wait_for("Cylinder 3 misfire detected");
    t.keys(&["4", "s"]);
    t.wait_for("reads/s");
    t.wait_for("Engine speed over time (rpm)");
    // After the 50 recorded reads the screen keeps the last value and says the replay ended.
    let s = t.wait_all(&["end of the recording", "1300.0 rpm", "q quit"]);
    capture("tmux-replay-live", &s);
    t.keys(&["6"]);
    let s = t.wait_all(&[
        "cylinder 3: misfire likely, 0.65 (threshold 0.40)",
        "Convergence",
        "q quit",
    ]);
    capture("tmux-replay-misfire", &s);
    t.keys(&["q"]);
    let _ = std::fs::remove_file(path);
}

#[test]
fn wifi_elm327_tui() {
    let port = dongle::serve();
    let Some(t) = start(&format!("--device elm327+tcp://127.0.0.1:{port}")) else {
        return;
    };
    let s = t.wait_all(&[
        "Connected",
        "Adapter:  ELM327",
        "Battery:  12.6 V",
        "q quit",
    ]);
    capture("tmux-elm327-connect", &s);
    t.keys(&["2"]);
    let s = t.wait_all(&["MIL        ON", "ECUs       7E8", "q quit"]);
    capture("tmux-elm327-overview", &s);
    t.keys(&["4", "s"]);
    t.wait_all(&["1726.0 rpm", "83.0 °C", "reads/s", "q quit"]);
    // Once the measured refresh rate is in.
    t.wait_gone("Refresh: 0.0 reads/s");
    let s = t.wait_all(&["1726.0 rpm", "reads/s", "q quit"]);
    capture("tmux-elm327-live", &s);
    t.keys(&["q"]);
}
