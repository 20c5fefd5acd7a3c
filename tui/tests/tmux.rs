//! End to end: the real `obdkit --sim` binary in a tmux session (120x40), driven by
//! `send-keys` and read with `capture-pane -p`. Skipped, with a printed reason, if tmux is not
//! installed. Uses its own tmux server socket, so it never touches a user's sessions.
#![allow(missing_docs)]

mod common;
use common::capture_raw as capture;
#[path = "common/dongle.rs"]
mod dongle;

use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
    /// This test's turn (see [`TURN`]); released when the session is killed.
    _turn: std::sync::MutexGuard<'static, ()>,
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
        self.wait_all_within(needles, Duration::from_secs(20))
    }

    /// [`Tmux::wait_all`] with a longer bound (the simulated misfire develops over minutes).
    fn wait_all_within(&self, needles: &[&str], bound: Duration) -> String {
        let deadline = Instant::now() + bound;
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

/// One tmux server per test (tests run in parallel; a shared server would be killed by the
/// first test to finish).
static NEXT_SOCKET: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The TUI sessions take turns: each runs the simulated car (crank included) on the real
/// clock in a debug build, and six at once on 2 cores starve each other until a car can no
/// longer keep up with real time.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn start(args: &str) -> Option<Tmux> {
    if Command::new("tmux").arg("-V").output().is_err() {
        println!("SKIPPED: tmux is not installed, the end-to-end TUI test cannot run");
        return None;
    }
    let turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let t = Tmux {
        _turn: turn,
        socket: format!(
            "obdkit-test-{}-{}",
            std::process::id(),
            NEXT_SOCKET.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        ),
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
    let s = t.wait_all(&["source: simulated car's crank (misfire3)", "q quit"]);
    capture("tmux-sim-misfire-start", &s);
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
    t.wait_for("kkl: needs a target");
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

/// `obdkit --sim`: cylinder 3 starts to misfire 60 s after start (ecu-sim's misfire3, fully
/// developed 30 s later); the Misfire screen, fed by the simulated car's crank through the
/// host monitor, must name it. The bound is generous (debug build, 2 shared cores); nothing is
/// asserted about how long it took.
#[test]
fn sim_misfire_screen_names_cylinder_3() {
    let Some(t) = start("--sim") else { return };
    t.wait_all(&["Connected", "q quit"]);
    t.keys(&["6"]);
    t.wait_all(&["source: simulated car's crank (misfire3)", "q quit"]);
    let s = t.wait_all_within(
        &["cylinder 3 misfires", "(decided by:", "q quit"],
        Duration::from_secs(300),
    );
    capture("tmux-sim-misfire", &s);
    for c in [
        "cylinder 1 misfires",
        "cylinder 2 misfires",
        "cylinder 4 misfires",
    ] {
        assert!(!s.contains(c), "{s}");
    }
    t.keys(&["q"]);
}

#[test]
fn replayed_session_fills_the_screens() {
    use obdkit::pid::Pid;
    use obdkit::vehicle::{DtcKind, Vehicle};
    let path = std::env::temp_dir().join(format!("obdkit-tmux-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    {
        let mut car =
            obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Misfire3, false, Some(&path))
                .unwrap();
        car.identity().unwrap();
        car.overview().unwrap();
        car.supported_pids().unwrap();
        car.dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent])
            .unwrap();
        let _ = car.freeze_frames();
        for _ in 0..50 {
            car.transport_mut().fast_forward(0.2);
            car.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
        }
        car.mode06().unwrap();
        car.record_misfire(&common::misfire());
    }
    let Some(t) = start(&format!("--device replay:{}", path.display())) else {
        return;
    };
    t.wait_all(&["Connected", "recording of sim:misfire3"]);
    t.keys(&["2"]);
    t.wait_all(&["VIN        1", "Readiness monitors"]);
    t.keys(&["4", "s"]);
    t.wait_for("reads/s");
    let s = t.wait_all(&["Engine speed over time (rpm)", "q quit"]);
    capture("tmux-replay-live", &s);
    t.keys(&["6"]);
    let s = t.wait_all(&[
        "cylinder 3 misfires in 31.0 % of its combustions (P0303).",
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

/// The mechanic picks the simulated car on the Connect screen, on ISO 9141-2 (K-line,
/// 5-baud init) with the misfire3 scenario, and reads P0303 on the trouble-code screen once
/// the simulated ECU has set it (cylinder 3 misfires from 60 s after start; the bound is
/// generous, nothing is asserted about how long it took).
#[test]
fn connect_screen_picks_the_simulated_car_on_iso9141() {
    // The car arrives after a 600 s drive: misfire3's P0303 is stored by then (the regulation
    // monitor confirms it in the second driving cycle), so the test does not wait out the drive.
    let Some(t) = start("--sim-start 600") else {
        return;
    };
    t.wait_all(&["Devices", "Choose the adapter", "q quit"]);
    // The simulator is the last row; Left from CAN 11/500 wraps to the J1939 truck, then
    // ISO 9141-2.
    t.keys(&["End"]);
    t.wait_all(&["> Built-in simulator (misfire3, CAN 11/500)", "Protocol: <"]);
    t.keys(&["Left"]);
    t.wait_all(&["Built-in simulator (misfire3, J1939 truck)"]);
    t.keys(&["Left"]);
    t.wait_all(&[
        "Built-in simulator (misfire3, ISO 9141-2)",
        "Scenario: misfire3",
    ]);
    // `s` cycles the scenario: round the four back to misfire3.
    t.keys(&["s"]);
    t.wait_for("Scenario: lean");
    t.keys(&["s", "s", "s"]);
    let s = t.wait_all(&["Built-in simulator (misfire3, ISO 9141-2)", "q quit"]);
    capture("tmux-connect-sim-iso9141", &s);
    t.keys(&["Enter"]);
    let s = t.wait_all_within(
        &["Connected", "Protocol: ISO 9141-2 (simulated)", "q quit"],
        Duration::from_secs(60),
    );
    capture("tmux-connect-sim-iso9141-connected", &s);
    t.keys(&["3"]);
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        let s = t.screen();
        if s.contains("P0303") && s.contains("q quit") {
            capture("tmux-iso9141-dtc-p0303", &s);
            break;
        }
        assert!(Instant::now() < deadline, "P0303 never appeared:\n{s}");
        // Read the codes again (the screen reads them once when shown) when the last read
        // ended without P0303, and look at the screen only after the new read had time to end
        // (on ISO 9141-2 one read of every code kind and the freeze frames takes seconds): a
        // capture right after `r` shows the screen waiting for the read it just asked for.
        if !s.contains("Reading from the vehicle") && s.contains("q quit") {
            t.keys(&["r"]);
        }
        std::thread::sleep(Duration::from_secs(5));
    }
    t.keys(&["q"]);
}

/// A tooth file chosen on the Connect screen (`f`): a wrong path is explained in words, the
/// right one opens the Misfire screen with its per-cylinder regulation view.
#[test]
fn connect_screen_picks_a_tooth_file_as_misfire_source() {
    let path = common::misfire3_file("tmux");
    let Some(t) = start("") else { return };
    t.wait_all(&["Misfire screen source", "q quit"]);
    t.keys(&["f"]);
    t.wait_for("Tooth-event file (CSV)");
    t.keys(&["-l", "/nonexistent/obdkit-no-such.csv"]);
    t.keys(&["Enter"]);
    t.wait_all(&["did not open", "obdkit-no-such.csv", "q quit"]);
    t.keys(&["f"]);
    t.wait_for("Tooth-event file (CSV)");
    t.keys(&["-l", &path.display().to_string()]);
    t.keys(&["Enter"]);
    let s = t.wait_all(&[
        "source: file misfire3.csv (real speed)",
        "Per cylinder",
        "200 rev",
        "1000 rev",
        "CUSUM",
        "regulation:",
        "q quit",
    ]);
    capture("tmux-misfire-file-source", &s);
    // Four cylinder rows, each with its window cells.
    for c in 1..=4 {
        assert!(
            s.lines().any(|l| l.starts_with(&format!("│{c}   "))),
            "cylinder {c} row missing:\n{s}"
        );
    }
    // The same screen in 80x24.
    t.cmd(&["resize-window", "-t", "obdkit", "-x", "80", "-y", "24"]);
    let s = t.wait_all(&["200 rev", "CUSUM", "learning profile", "q quit"]);
    capture("tmux-misfire-file-source-80x24", &s);
    t.keys(&["q"]);
}
