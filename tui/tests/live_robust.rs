//! `obdkit live` and the other headless commands against a hostile world: a reader that
//! closes the pipe, a full disk, a bus that goes silent mid-log, an adapter that is pulled,
//! a replay that reaches its end, Ctrl-C. The real binary (`CARGO_BIN_EXE_obdkit`) on the
//! simulated car for output and signals; `headless::run` on a scripted vehicle that fails
//! on cue for the bus and the adapter.
#![allow(missing_docs)]

mod common;
use common::run_with;

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command as Proc, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use obdkit::device::{DeviceError, Target};
use obdkit::exit::Exit;
use obdkit::pid::Pid;
use obdkit::vehicle::*;

/// The bound on how long a command may take to stop after its output broke.
const STOP_BOUND: Duration = Duration::from_secs(20);

fn obdkit() -> Proc {
    Proc::new(env!("CARGO_BIN_EXE_obdkit"))
}

/// Wait for `child` to exit, at most [`STOP_BOUND`]; its exit code and stderr.
fn wait_bounded(mut child: Child) -> (i32, String) {
    let end = Instant::now() + STOP_BOUND;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            return (status.code().unwrap_or(-1), err);
        }
        if Instant::now() > end {
            let _ = child.kill();
            panic!("obdkit did not stop within {STOP_BOUND:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Run `args` with stdout into a pipe whose reader takes two lines and closes it, as
/// `| head -2` does.
fn head_2(args: &[&str]) -> (Vec<String>, i32, String) {
    let mut child = obdkit()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut reader = BufReader::new(child.stdout.take().unwrap());
    let mut lines = Vec::new();
    for _ in 0..2 {
        let mut l = String::new();
        reader.read_line(&mut l).unwrap();
        lines.push(l);
    }
    drop(reader);
    let (code, err) = wait_bounded(child);
    (lines, code, err)
}

/// True (the reason printed) when `test` cannot run here because `needs` is missing.
fn skip_without(ok: bool, test: &str, needs: &str) -> bool {
    if !ok {
        eprintln!("SKIPPED {test}: needs {needs}, which this OS does not have");
    }
    !ok
}

/// Whether this OS has `/dev/full` (Linux, FreeBSD; not macOS or Windows).
fn have_dev_full() -> bool {
    std::path::Path::new("/dev/full").exists()
}

/// Run `args` with stdout on `/dev/full` (every write fails with ENOSPC).
fn to_dev_full(args: &[&str]) -> (i32, String) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let child = obdkit()
        .args(args)
        .stdout(full)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_bounded(child)
}

/// Run `args` with stdout on a pipe whose reader is already gone (EPIPE on the first write).
fn to_closed_pipe(args: &[&str]) -> (i32, String) {
    // The write end of a pipe whose only reader, `true`, has exited without reading.
    let mut sink = Proc::new("true").stdin(Stdio::piped()).spawn().unwrap();
    let writer = sink.stdin.take().unwrap();
    assert!(sink.wait().unwrap().success());
    let child = obdkit()
        .args(args)
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_bounded(child)
}

#[test]
fn live_stops_with_exit_5_when_the_reader_closes_the_pipe() {
    for args in [
        &["live", "rpm", "--sim", "--csv", "--interval", "20"][..],
        &["live", "rpm", "--sim", "--json", "--interval", "20"][..],
        &["live", "rpm", "--sim", "--interval", "20"][..],
    ] {
        let (lines, code, err) = head_2(args);
        assert_eq!(code, Exit::Output.code(), "{args:?}: {err}");
        assert!(err.contains("closed the pipe"), "{args:?}: {err}");
        assert!(lines.iter().all(|l| l.ends_with('\n')), "{lines:?}");
    }
}

#[test]
fn every_command_fails_with_exit_5_on_a_full_disk_or_a_closed_pipe() {
    if skip_without(
        have_dev_full(),
        "every_command_fails_with_exit_5_on_a_full_disk_or_a_closed_pipe",
        "/dev/full",
    ) {
        return;
    }
    for args in [
        &[
            "live",
            "rpm",
            "--sim",
            "--csv",
            "--count",
            "3",
            "--interval",
            "10",
        ][..],
        &[
            "live",
            "rpm",
            "--sim",
            "--json",
            "--count",
            "3",
            "--interval",
            "10",
        ][..],
        &["live", "rpm", "--sim", "--count", "3", "--interval", "10"][..],
        &["scan", "--sim"][..],
        &["scan", "--sim", "--json"][..],
        &["vin", "--sim"][..],
        &["vin", "--sim", "--json"][..],
        &["dtc", "--sim"][..],
        &["dtc", "--sim", "--json"][..],
    ] {
        let (code, err) = to_dev_full(args);
        assert_eq!(code, Exit::Output.code(), "{args:?}: {err}");
        assert!(err.contains("the disk is full"), "{args:?}: {err}");
    }
    let (code, err) = to_closed_pipe(&["vin", "--sim"]);
    assert_eq!(code, Exit::Output.code(), "{err}");
    assert!(err.contains("closed the pipe"), "{err}");
}

#[test]
fn misfire_analyze_fails_with_exit_5_on_a_full_disk() {
    if skip_without(
        have_dev_full(),
        "misfire_analyze_fails_with_exit_5_on_a_full_disk",
        "/dev/full",
    ) {
        return;
    }
    let file = common::misfire3_file("analyze-full");
    let f = file.to_str().unwrap();
    for args in [
        &["misfire", "analyze", f][..],
        &["misfire", "analyze", f, "--json"][..],
    ] {
        let (code, err) = to_dev_full(args);
        assert_eq!(code, Exit::Output.code(), "{args:?}: {err}");
        assert!(err.contains("cannot write the output"), "{args:?}: {err}");
    }
    let (code, err) = to_closed_pipe(&["misfire", "analyze", f]);
    assert_eq!(code, Exit::Output.code(), "{err}");
    let _ = std::fs::remove_file(file);
}

#[test]
fn ctrl_c_ends_live_with_exit_130_and_whole_rows() {
    if skip_without(
        cfg!(unix),
        "ctrl_c_ends_live_with_exit_130_and_whole_rows",
        "kill -INT",
    ) {
        return;
    }
    let mut child = obdkit()
        .args(["live", "rpm", "--sim", "--csv", "--interval", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut reader = BufReader::new(child.stdout.take().unwrap());
    let mut l = String::new();
    for _ in 0..3 {
        l.clear();
        reader.read_line(&mut l).unwrap();
    }
    let kill = Proc::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let mut rest = String::new();
    reader.read_to_string(&mut rest).unwrap();
    let (code, err) = wait_bounded(child);
    assert_eq!(code, Exit::Interrupted.code(), "{err}");
    // Every row that was started was finished: three cells each (t_s, rpm, gap).
    assert!(rest.is_empty() || rest.ends_with('\n'), "{rest:?}");
    for row in rest.lines() {
        assert_eq!(row.split(',').count(), 3, "{row}");
    }
}

/// The scripted car, but its bus says nothing (NO DATA) during `silent`, and its adapter is
/// gone for good from read number `lost_after`.
struct FaultyCar {
    inner: common::ScriptedVehicle,
    reads: Arc<Mutex<u32>>,
    silent: Option<(Instant, Instant)>,
    /// From this many reads on, every read says the adapter is gone.
    lost_after: Option<u32>,
}

impl FaultyCar {
    /// The scripted car, silent during `silent`, gone from read `lost_after`, its reads
    /// counted in `reads`.
    fn new(
        reads: Arc<Mutex<u32>>,
        silent: Option<(Instant, Instant)>,
        lost_after: Option<u32>,
    ) -> Self {
        FaultyCar {
            inner: common::ScriptedVehicle::new().0,
            reads,
            silent,
            lost_after,
        }
    }
}

impl Vehicle for FaultyCar {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        self.inner.identity()
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        self.inner.overview()
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        self.inner.dtcs(kinds)
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        self.inner.freeze_frames()
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        self.inner.supported_pids()
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        let n = {
            let mut r = self.reads.lock().unwrap();
            *r += 1;
            *r
        };
        if self.lost_after.is_some_and(|l| n > l) {
            return Err(VehicleError::Disconnected("link closed".into()));
        }
        let now = Instant::now();
        if self.silent.is_some_and(|(a, b)| a <= now && now < b) {
            return Err(VehicleError::NoResponse("NO DATA".into()));
        }
        self.inner.read_pids(pids)
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        self.inner.mode06()
    }
    fn clear_dtcs(&mut self, c: ClearConfirmation) -> Result<(), VehicleError> {
        self.inner.clear_dtcs(c)
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        self.inner.misfire()
    }
}

#[test]
fn a_bus_silent_for_three_seconds_leaves_gap_rows_and_the_log_goes_on() {
    let start = Instant::now();
    let silent = (
        start + Duration::from_millis(500),
        start + Duration::from_millis(3500),
    );
    let car = FaultyCar::new(Arc::default(), Some(silent), None);
    let mut car = Some(car);
    let mut opens = 0;
    let mut open = |_: &Target| -> Result<Box<dyn Vehicle>, DeviceError> {
        opens += 1;
        Ok(Box::new(car.take().expect("opened once")))
    };
    let (code, out, err) = run_with(
        &[
            "live",
            "rpm",
            "coolant",
            "--csv",
            "--interval",
            "100",
            "--count",
            "50",
            "--sim",
        ],
        &mut open,
    );
    assert_eq!(code, Exit::Ok, "{err}");
    assert_eq!(opens, 1, "a silent bus is not a lost adapter");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "t_s,Engine speed (rpm),Coolant temperature (°C),gap"
    );
    assert_eq!(lines.len(), 51, "{out}");
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 4), "{out}");
    let gaps: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i][3] == "no_response")
        .collect();
    assert!(!gaps.is_empty(), "{out}");
    for &i in &gaps {
        assert_eq!((rows[i][1], rows[i][2]), ("", ""), "{out}");
    }
    // Values before the silence, and after it until the count is reached.
    let (first_gap, last_gap) = (gaps[0], *gaps.last().unwrap());
    assert!(first_gap > 0);
    assert!(last_gap + 1 < rows.len(), "{out}");
    for r in rows[..first_gap].iter().chain(&rows[last_gap + 1..]) {
        assert!(r[1].parse::<f64>().is_ok() && r[3].is_empty(), "{out}");
    }
    // The silence was gaps only, one stretch of them.
    assert_eq!(last_gap - first_gap + 1, gaps.len(), "{out}");
    assert!(
        err.contains("no values") && err.contains("retrying"),
        "{err}"
    );
    assert!(err.contains("values again after a"), "{err}");
}

#[test]
fn a_lost_adapter_is_reconnected() {
    let reads = Arc::new(Mutex::new(0));
    let mut cars = vec![
        FaultyCar::new(Arc::default(), None, None),
        FaultyCar::new(reads.clone(), None, Some(3)),
    ];
    let mut open = |_: &Target| -> Result<Box<dyn Vehicle>, DeviceError> {
        Ok(Box::new(cars.pop().expect("opened twice at most")))
    };
    let (code, out, err) = run_with(
        &[
            "--json",
            "live",
            "rpm",
            "--interval",
            "10",
            "--count",
            "8",
            "--sim",
        ],
        &mut open,
    );
    assert_eq!(code, Exit::Ok, "{err}");
    let rows: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 8);
    assert_eq!(rows[3]["gap"], "adapter_lost", "{out}");
    assert_eq!(rows[3]["values"].as_array().unwrap().len(), 0);
    for (i, r) in rows.iter().enumerate().filter(|(i, _)| *i != 3) {
        assert_eq!(r["values"][0]["pid"], 12, "row {i}: {out}");
        assert!(r.get("gap").is_none(), "row {i}: {out}");
    }
    assert!(err.contains("reconnecting, try 1 of"), "{err}");
    assert!(err.contains("reconnected"), "{err}");
}

#[test]
fn an_adapter_gone_for_good_ends_live_with_the_rows_intact() {
    let car = FaultyCar::new(Arc::default(), None, Some(5));
    let mut car = Some(car);
    let mut open = |_: &Target| -> Result<Box<dyn Vehicle>, DeviceError> {
        car.take()
            .map(|c| Box::new(c) as Box<dyn Vehicle>)
            .ok_or_else(|| DeviceError::Open("/dev/ttyUSB0: no such file".into()))
    };
    let (code, out, err) = run_with(
        &["live", "rpm", "--csv", "--interval", "10", "--sim"],
        &mut open,
    );
    assert_eq!(code, Exit::Vehicle, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "t_s,Engine speed (rpm),gap");
    // Five good rows, the read that found the adapter gone, then one per failed reopen.
    let want_rpm = ["810", "820", "830", "840", "850"];
    for (l, rpm) in lines[1..6].iter().zip(want_rpm) {
        assert!(l.ends_with(&format!(",{rpm},")), "{out}");
    }
    assert!(lines[6].ends_with(",,adapter_lost"), "{out}");
    let reconnecting = lines[7..]
        .iter()
        .filter(|l| l.ends_with(",,reconnecting"))
        .count();
    assert_eq!(
        reconnecting,
        obdkit::headless::REOPEN_TRIES as usize,
        "{out}"
    );
    assert!(err.contains("gone for good"), "{err}");
    assert!(err.contains("no such file"), "{err}");
    assert!(err.contains("rows written"), "{err}");
}

/// A session of five reads of 0C and 05 recorded from the simulated car (virtual clock).
fn recorded_five_reads(name: &str) -> std::path::PathBuf {
    let path =
        std::env::temp_dir().join(format!("obdkit-live-{name}-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let mut car =
        obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Healthy, false, Some(&path)).unwrap();
    for _ in 0..5 {
        car.transport_mut().fast_forward(0.1);
        car.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
    }
    path
}

#[test]
fn a_replay_ends_at_its_end_or_marks_each_restart_with_loop() {
    let path = recorded_five_reads("end");
    let dev = format!("replay:{}", path.display());
    let out = obdkit()
        .args([
            "live",
            "rpm",
            "coolant",
            "--csv",
            "--interval",
            "0",
            "--device",
            &dev,
        ])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(stdout.lines().count(), 6, "{stdout}");
    assert!(stderr.contains("the replay ended"), "{stderr}");
    let out = obdkit()
        .args([
            "live",
            "rpm",
            "coolant",
            "--csv",
            "--interval",
            "0",
            "--count",
            "12",
            "--loop",
            "--device",
            &dev,
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    let rows: Vec<&str> = stdout.lines().skip(1).collect();
    assert_eq!(rows.len(), 12);
    let marked: Vec<usize> = (0..12)
        .filter(|&i| rows[i].ends_with(",replay_restart"))
        .collect();
    assert_eq!(marked, vec![5, 10], "{stdout}");
    // The restart repeats the recording's first values.
    let values = |r: &str| r.split(',').skip(1).take(2).collect::<Vec<_>>().join(",");
    assert_eq!(values(rows[5]), values(rows[0]), "{stdout}");
    // Recording a replay is refused with a message.
    let rec = std::env::temp_dir().join(format!("obdkit-live-rerec-{}.obdrec", std::process::id()));
    let out = obdkit()
        .args(["scan", "--device", &dev, "--record"])
        .arg(&rec)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(Exit::Usage.code()));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--record cannot be used"),
        "{out:?}"
    );
    assert!(!rec.exists());
    let _ = std::fs::remove_file(path);
}
