//! Test fixtures: view-model data written by hand for the tests, and a scripted `Vehicle`
//! that returns it (test code only; the product never invents vehicle data).
#![allow(dead_code, missing_docs)]

use std::sync::{Arc, Mutex};

use obdkit::pid::Pid;
use obdkit::units::Unit;
use obdkit::vehicle::*;

pub mod screen;

pub fn identity() -> Identity {
    Identity {
        adapter: "ELM327 v1.5".into(),
        battery_volts: Some(12.6),
        protocol: "ISO 15765-4 CAN 11/500".into(),
    }
}

pub fn overview() -> Overview {
    Overview {
        vin: Some("1HGCM82633A004352".into()),
        protocol: "ISO 15765-4 CAN 11/500".into(),
        ecus: vec![
            Ecu {
                address: "7E8".into(),
                name: Some("ECM-EngineControl".into()),
            },
            Ecu {
                address: "7E9".into(),
                name: None,
            },
        ],
        mil_on: true,
        dtc_count: 1,
        readiness: vec![
            Readiness {
                name: "Misfire".into(),
                supported: true,
                complete: true,
            },
            Readiness {
                name: "Catalyst".into(),
                supported: true,
                complete: false,
            },
            Readiness {
                name: "EGR/VVT system".into(),
                supported: false,
                complete: false,
            },
        ],
        compression_ignition: false,
        drive_cycle: Vec::new(),
    }
}

pub fn dtcs() -> Vec<EcuDtcs> {
    vec![
        EcuDtcs {
            ecu: "7E8".into(),
            codes: vec![
                Dtc {
                    code: "P0303".into(),
                    description: Some("Cylinder 3 misfire detected".into()),
                    kind: DtcKind::Stored,
                },
                Dtc {
                    code: "P0171".into(),
                    description: None,
                    kind: DtcKind::Pending,
                },
            ],
        },
        EcuDtcs {
            ecu: "7E9".into(),
            codes: vec![],
        },
    ]
}

pub fn value(pid: u8, name: &str, value: f64, unit: Unit) -> LiveValue {
    LiveValue {
        pid: Pid(pid),
        name: name.into(),
        value,
        unit,
    }
}

pub fn freeze() -> Vec<FreezeFrame> {
    vec![FreezeFrame {
        ecu: "7E8".into(),
        frame: 0,
        dtc: Some("P0303".into()),
        values: vec![
            value(0x0C, "Engine speed", 812.0, Unit::Rpm),
            value(0x05, "Coolant temperature", 88.0, Unit::Celsius),
        ],
    }]
}

pub fn mode06() -> Vec<Mode06Result> {
    let r = |mid, tid, name: &str, value, max| Mode06Result {
        ecu: "7E8".into(),
        mid,
        tid,
        name: name.into(),
        value,
        min: 0.0,
        max,
        unit: Unit::Count,
        margin: Some((max - value) / max),
    };
    vec![
        r(0x21, 0x80, "Catalyst B1 oxygen storage", 0.62, 1.0),
        r(0xA4, 0x0B, "Misfire cylinder 3 (avg 10 cycles)", 37.0, 20.0),
        r(0xA4, 0x0C, "Misfire cylinder 3 (this cycle)", 41.0, 65535.0),
        r(0xA2, 0x0B, "Misfire cylinder 1 (avg 10 cycles)", 0.0, 20.0),
    ]
}

pub fn misfire() -> MisfireView {
    MisfireView {
        source: "test fixture".into(),
        status: "running: judging".into(),
        cycles: 2000,
        sync_losses: 1,
        limiting_probability: vec![0.0645, 0.0645, 0.6452, 0.2258],
        misfire_rate: vec![0.0, 0.001, 0.31, 0.0],
        misfire_counts: vec![0, 1, 155, 0],
        every_cycle_pi: vec![0.2, 0.3, 0.3, 0.2],
        verdict_min_events: 10,
        transition_counts: vec![
            vec![1, 1, 36, 2],
            vec![1, 1, 36, 2],
            vec![1, 1, 36, 2],
            vec![1, 1, 30, 10],
        ],
        convergence: vec![
            (0, vec![0.25; 4]),
            (1000, vec![0.1, 0.1, 0.55, 0.25]),
            (2000, vec![0.0645, 0.0645, 0.6452, 0.2258]),
        ],
        threshold: 0.4,
        warnings: vec!["early warning: cylinder 3 CUSUM alarm at cycle 412".into()],
        ecu_counts: vec![Some(0), None, Some(37), Some(0)],
        verdict: Some(Box::new(obdkit::vehicle::VerdictView {
            suspects: vec![3],
            decided_by: "regulation".into(),
            words: "cylinder 3 misfires in 31.0 % of its combustions (P0303).".into(),
        })),
        regulation: Some(Box::new(RegulationView {
            cylinders: (0..4)
                .map(|i| CylinderRegulation {
                    misfires_200: if i == 2 { 7 } else { 0 },
                    rate_200: if i == 2 { 0.28 } else { 0.0 },
                    misfires_1000: [0, 1, 140, 0][i],
                    rate_1000: [0.0, 0.004, 0.28, 0.0][i],
                    code: if i == 2 {
                        CodeState::Pending
                    } else {
                        CodeState::Clear
                    },
                    early_warning: i == 2,
                })
                .collect(),
            revs_200: 50,
            revs_1000: 500,
            multiple: CodeState::Clear,
            mil_on: false,
            mil_blinking: true,
            gate: "counting".into(),
            trip: 1,
            trip_note: "driving cycle 1 of this session: a pending code is confirmed (MIL on) only if the misfire is detected again in the next driving cycle: stop the engine, restart it and drive".into(),
        })),
    }
}

/// A vehicle that answers from the fixtures and records what it was asked.
pub struct ScriptedVehicle {
    pub calls: Arc<Mutex<Vec<String>>>,
    pub rpm: f64,
}

impl ScriptedVehicle {
    pub fn new() -> (Self, Arc<Mutex<Vec<String>>>) {
        let calls = Arc::new(Mutex::new(Vec::new()));
        (
            ScriptedVehicle {
                calls: calls.clone(),
                rpm: 800.0,
            },
            calls,
        )
    }
    fn log(&self, s: &str) {
        self.calls.lock().unwrap().push(s.to_string());
    }
}

impl Vehicle for ScriptedVehicle {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        self.log("identity");
        Ok(identity())
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        self.log("overview");
        Ok(overview())
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        self.log(&format!("dtcs {kinds:?}"));
        let mut d = dtcs();
        for e in &mut d {
            e.codes.retain(|c| kinds.contains(&c.kind));
        }
        Ok(d)
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        self.log("freeze");
        Ok(freeze())
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        self.log("supported");
        Ok(vec![Pid(0x00), Pid(0x05), Pid(0x0C), Pid(0x0D)])
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        self.log("read_pids");
        self.rpm += 10.0;
        Ok(pids
            .iter()
            .map(|p| match p.0 {
                0x0C => value(0x0C, "Engine speed", self.rpm, Unit::Rpm),
                0x05 => value(0x05, "Coolant temperature", 90.0, Unit::Celsius),
                n => value(n, "Vehicle speed", 0.0, Unit::KmPerHour),
            })
            .collect())
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        self.log("mode06");
        Ok(mode06())
    }
    fn clear_dtcs(&mut self, _c: ClearConfirmation) -> Result<(), VehicleError> {
        self.log("clear");
        Ok(())
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        self.log("misfire");
        Ok(misfire())
    }
}

/// A vehicle whose adapter never answers: every call blocks until the test ends.
pub struct HungVehicle(pub std::sync::mpsc::Receiver<()>);

impl HungVehicle {
    fn hang(&self) -> VehicleError {
        let _ = self.0.recv();
        VehicleError::Adapter("released".into())
    }
}

impl Vehicle for HungVehicle {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        Ok(identity())
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        Err(self.hang())
    }
    fn dtcs(&mut self, _: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        Err(self.hang())
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        Err(self.hang())
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        Err(self.hang())
    }
    fn read_pids(&mut self, _: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        Err(self.hang())
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        Err(self.hang())
    }
    fn clear_dtcs(&mut self, _: ClearConfirmation) -> Result<(), VehicleError> {
        Err(self.hang())
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        Err(self.hang())
    }
}

/// A tooth-event CSV (docs/tooth-event-csv.md) of 500 healthy cycles at 800 rpm (the monitor learns
/// over the first 350), then 700 with cylinder 3 misfiring 30 % of its strokes.
pub fn misfire3_file(tag: &str) -> std::path::PathBuf {
    use engine_sim::{CylinderFault, EngineConfig, FiringOrder, SimOutput, Simulator};
    use misfire_host::io::event_csv::{Metadata, write_tooth_csv};
    let cfg = EngineConfig::new(
        FiringOrder::parse("1-3-4-2").unwrap(),
        misfire::Wheel::W36_1,
        800.0,
    );
    let mut out = SimOutput::default();
    Simulator::new(cfg.clone())
        .unwrap()
        .run_cycles(500, &mut out);
    let last = out.events.last().unwrap().time_ns;
    let mut faulty = cfg.clone();
    faulty.set_fault(3, CylinderFault::misfiring(0.3));
    let mut out2 = SimOutput::default();
    Simulator::new(faulty).unwrap().run_cycles(700, &mut out2);
    let first = out2.events[0].time_ns;
    let mut events = out.events;
    events.extend(out2.events.into_iter().map(|e| misfire::ToothEvent {
        time_ns: e.time_ns - first + last + 2_000_000,
        channel: e.channel,
    }));
    let meta = Metadata {
        wheel: Some(misfire::Wheel::W36_1),
        cylinders: Some(4),
        firing_order: Some(vec![1, 3, 4, 2]),
        tdc_offset_deg: Some(cfg.tdc_offset_deg),
        other: Vec::new(),
    };
    let dir = std::env::temp_dir().join(format!("obdkit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("misfire3.csv");
    let mut f = std::fs::File::create(&path).unwrap();
    write_tooth_csv(&mut f, &meta, &events).unwrap();
    path
}

/// The built `obdkit` binary as a command, ready for its arguments.
pub fn obdkit_command() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_obdkit"))
}

/// A finished run's exit code (-1 when killed by a signal), standard output and standard error.
pub fn outcome(out: std::process::Output) -> (i32, String, String) {
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the built `obdkit` binary with `args`: its exit code (-1 when killed by a signal),
/// standard output and standard error.
pub fn run_obdkit(args: &[&str]) -> (i32, String, String) {
    outcome(obdkit_command().args(args).output().expect("run obdkit"))
}

/// `name` in this test binary's own temporary folder `obdkit-TAG-PID` (made when missing).
pub fn tmp_file(tag: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("obdkit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The engine the `misfire simulate` tests run: four cylinders firing 1-3-4-2, a 36-1 wheel,
/// 800 rpm.
pub const FOUR_CYLINDERS_36_1: [&str; 8] = [
    "--cylinders",
    "4",
    "--firing-order",
    "1-3-4-2",
    "--wheel",
    "36-1",
    "--rpm",
    "800",
];

/// `obdkit misfire simulate ARGS... -o OUT` through the built binary, the arguments given
/// in groups.
pub fn misfire_simulate(args: &[&[&str]], out: &std::path::Path) -> std::process::Output {
    obdkit_command()
        .args(["misfire", "simulate"])
        .args(args.iter().flat_map(|group| group.iter()))
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

/// `obdkit ARGS` through `headless::run` with this opener; exit code, stdout, stderr.
pub fn run_with(
    args: &[&str],
    open: obdkit::headless::OpenFn<'_>,
) -> (obdkit::exit::Exit, String, String) {
    use clap::Parser;
    let cli =
        obdkit::cli::Cli::try_parse_from(std::iter::once("obdkit").chain(args.iter().copied()))
            .unwrap();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = obdkit::headless::run(
        &cli,
        cli.command.as_ref().unwrap(),
        open,
        &mut out,
        &mut err,
    );
    (
        code,
        String::from_utf8(out).unwrap(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// What opening a SocketCAN interface that is not there says on this platform.
pub fn socketcan_missing() -> &'static str {
    if cfg!(target_os = "linux") {
        "not found"
    } else {
        "Linux only"
    }
}

/// With `OBDKIT_WRITE_CAPTURES` set, `text` as it is in `docs/captures/NAME.txt` (the
/// captures the docs show).
pub fn capture_raw(name: &str, text: &str) {
    if std::env::var_os("OBDKIT_WRITE_CAPTURES").is_some() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/captures");
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(format!("{dir}/{name}.txt"), text).unwrap();
    }
}

/// [`capture_raw`] of the screen `lines`, one text line each.
pub fn capture(name: &str, lines: &[String]) {
    capture_raw(name, &(lines.join("\n") + "\n"));
}

/// [`capture`] of a screen's text, its lines' trailing blanks trimmed.
pub fn capture_text(name: &str, text: &str) {
    let lines: Vec<String> = text.lines().map(|l| l.trim_end().to_string()).collect();
    capture(name, &lines);
}
