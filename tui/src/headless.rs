//! The headless commands (`scan`, `dtc`, `live`, `vin`, `mode06`, `freeze`) for scripts and
//! workshop logs: text for people, `--json` for programs, exit codes from [`Exit`].

use std::io::Write;
use std::thread;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::cli::{Cli, Command, DtcArgs, LiveArgs};
use crate::device::{DeviceError, Target};
use crate::exit::Exit;
use crate::export;
use crate::units::{self, UnitSystem};
use crate::vehicle::{ClearConfirmation, DtcKind, Vehicle, VehicleError};

/// Opens a device for a headless command (the binary passes [`crate::device::open`]).
pub type OpenFn<'a> = &'a mut dyn FnMut(&Target) -> Result<Box<dyn Vehicle>, DeviceError>;

/// Why `dtc --clear` refuses without `--yes` (printed, exit 3).
pub const CLEAR_REFUSAL: &str = "refusing to clear trouble codes without --yes.
Clearing (service 04) also erases the freeze frames and resets every readiness monitor:
the car will show \"not ready\" for an emissions inspection until it has been driven.
Switch the engine off (ignition on), then run: obdkit dtc --clear --yes";

struct Out<'a> {
    out: &'a mut dyn Write,
    err: &'a mut dyn Write,
    json: bool,
}

impl Out<'_> {
    fn fail(&mut self, exit: Exit, kind: &str, message: &str) -> Exit {
        if self.json {
            let v = serde_json::json!({ "error": { "kind": kind, "message": message } });
            let _ = writeln!(self.out, "{v}");
        }
        let _ = writeln!(self.err, "obdkit: {message}");
        exit
    }

    fn json<T: Serialize>(&mut self, value: &T) -> Exit {
        match serde_json::to_string(value) {
            Ok(s) => {
                let _ = writeln!(self.out, "{s}");
                Exit::Ok
            }
            Err(e) => self.fail(Exit::Vehicle, "internal", &e.to_string()),
        }
    }

    fn vehicle_error(&mut self, e: &VehicleError) -> Exit {
        let kind = match e {
            VehicleError::NoResponse(_) => "no_response",
            VehicleError::Adapter(_) => "adapter",
            VehicleError::Refused(_) => "refused",
            VehicleError::NotAvailable(_) => "not_available",
        };
        self.fail(Exit::Vehicle, kind, &e.to_string())
    }
}

/// Run one headless command; returns the exit status. Output goes to `out`, diagnostics to
/// `err`.
pub fn run(
    cli: &Cli,
    command: &Command,
    open: OpenFn<'_>,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Exit {
    let mut o = Out {
        out,
        err,
        json: cli.json,
    };
    // Safety first: refuse before touching the car.
    if let Command::Dtc(DtcArgs {
        clear: true,
        yes: false,
        ..
    }) = command
    {
        return o.fail(Exit::Refused, "refused", CLEAR_REFUSAL);
    }
    if let Command::Misfire(_) = command {
        // `obdkit misfire ...` works on files, not on a device: the binary runs it through
        // `misfire_cli::run`.
        return o.fail(Exit::Usage, "usage", "obdkit misfire runs without a device");
    }
    if let Command::Emulate(_) = command {
        // `obdkit emulate` is the device itself: the binary runs it through `emulate_cli::run`.
        return o.fail(Exit::Usage, "usage", "obdkit emulate runs without a device");
    }
    let Some(spec) = cli.target() else {
        return o.fail(
            Exit::Usage,
            "usage",
            "this command needs --device DEVICE (e.g. --device elm327:/dev/ttyUSB0) or --sim",
        );
    };
    let mut vehicle = match open(&spec) {
        Ok(v) => v,
        Err(e) => return o.fail(Exit::Vehicle, "device", &e.to_string()),
    };
    match command {
        Command::Misfire(_) | Command::Emulate(_) => Exit::Usage,
        Command::Scan => scan(&mut o, vehicle.as_mut()),
        Command::Vin => match vehicle.overview() {
            Err(e) => o.vehicle_error(&e),
            Ok(ov) => match ov.vin {
                None => o.fail(
                    Exit::Vehicle,
                    "not_available",
                    "the car did not report a VIN",
                ),
                Some(vin) if o.json => o.json(&serde_json::json!({ "vin": vin })),
                Some(vin) => {
                    let _ = writeln!(o.out, "{vin}");
                    Exit::Ok
                }
            },
        },
        Command::Dtc(args) => dtc(&mut o, vehicle.as_mut(), args),
        Command::Live(args) => live(&mut o, vehicle.as_mut(), args),
        Command::Mode06 => match vehicle.mode06() {
            Err(e) => o.vehicle_error(&e),
            Ok(r) if o.json => o.json(&r),
            Ok(results) => {
                let _ = writeln!(
                    o.out,
                    "{:<4} {:<4} {:<4} {:<34} {:>10} {:>10} {:>10}  result",
                    "ECU", "MID", "TID", "test", "value", "min", "max"
                );
                for r in &results {
                    let _ = writeln!(
                        o.out,
                        "{:<4} {:02X}   {:02X}   {:<34} {:>10.3} {:>10.3} {:>10.3}  {}",
                        r.ecu,
                        r.mid,
                        r.tid,
                        r.name,
                        r.value,
                        r.min,
                        r.max,
                        if r.passed() { "pass" } else { "FAIL" }
                    );
                }
                Exit::Ok
            }
        },
        Command::Freeze => match vehicle.freeze_frames() {
            Err(e) => o.vehicle_error(&e),
            Ok(f) if o.json => o.json(&f),
            Ok(frames) => {
                if frames.is_empty() {
                    let _ = writeln!(o.out, "no freeze frame stored");
                }
                for f in &frames {
                    let _ = writeln!(
                        o.out,
                        "ECU {} freeze frame (set by {})",
                        f.ecu,
                        f.dtc.as_deref().unwrap_or("unknown code")
                    );
                    for v in &f.values {
                        let (x, sym) = units::display(v.value, v.unit, UnitSystem::Metric);
                        let _ = writeln!(o.out, "  {:<32} {:>10.2} {sym}", v.name, x);
                    }
                }
                Exit::Ok
            }
        },
    }
}

fn scan(o: &mut Out<'_>, v: &mut dyn Vehicle) -> Exit {
    let id = match v.identity() {
        Ok(id) => id,
        Err(e) => return o.vehicle_error(&e),
    };
    let ov = match v.overview() {
        Ok(ov) => ov,
        Err(e) => return o.vehicle_error(&e),
    };
    if o.json {
        return o.json(&serde_json::json!({ "adapter": id, "overview": ov }));
    }
    let w = &mut o.out;
    let _ = writeln!(w, "adapter   {}", id.adapter);
    if let Some(b) = id.battery_volts {
        let _ = writeln!(w, "battery   {b:.1} V");
    }
    let _ = writeln!(w, "protocol  {}", ov.protocol);
    let ecus: Vec<_> = ov.ecus.iter().map(|e| e.address.as_str()).collect();
    let _ = writeln!(w, "ECUs      {}", ecus.join(", "));
    let _ = writeln!(
        w,
        "VIN       {}",
        ov.vin.as_deref().unwrap_or("(not reported)")
    );
    let _ = writeln!(w, "MIL       {}", if ov.mil_on { "ON" } else { "off" });
    let _ = writeln!(w, "DTCs      {}", ov.dtc_count);
    for r in ov.readiness.iter().filter(|r| r.supported) {
        let _ = writeln!(
            w,
            "  {:<28} {}",
            r.name,
            if r.complete { "complete" } else { "NOT READY" }
        );
    }
    Exit::Ok
}

fn dtc(o: &mut Out<'_>, v: &mut dyn Vehicle, args: &DtcArgs) -> Exit {
    if args.clear {
        let Some(confirmation) = ClearConfirmation::from_cli_flag(args.yes) else {
            return o.fail(Exit::Refused, "refused", CLEAR_REFUSAL);
        };
        return match v.clear_dtcs(confirmation) {
            Err(e) => o.vehicle_error(&e),
            Ok(()) if o.json => o.json(&serde_json::json!({ "cleared": true })),
            Ok(()) => {
                let _ = writeln!(
                    o.out,
                    "trouble codes, freeze frames and readiness cleared; drive the car to rerun the monitors"
                );
                Exit::Ok
            }
        };
    }
    let mut kinds = vec![DtcKind::Stored];
    if args.pending {
        kinds.push(DtcKind::Pending);
    }
    if args.permanent {
        kinds.push(DtcKind::Permanent);
    }
    match v.dtcs(&kinds) {
        Err(e) => o.vehicle_error(&e),
        Ok(list) if o.json => o.json(&list),
        Ok(list) => {
            let mut any = false;
            for ecu in &list {
                for c in &ecu.codes {
                    any = true;
                    let _ = writeln!(
                        o.out,
                        "{:<4} {:<9} {}  {}",
                        ecu.ecu,
                        c.kind.label(),
                        c.code,
                        c.description.as_deref().unwrap_or("(no description)")
                    );
                }
            }
            if !any {
                let _ = writeln!(o.out, "no trouble codes");
            }
            Exit::Ok
        }
    }
}

fn live(o: &mut Out<'_>, v: &mut dyn Vehicle, args: &LiveArgs) -> Exit {
    let interval = Duration::from_millis(args.interval);
    let start = Instant::now();
    let mut n = 0u64;
    while args.count.is_none_or(|c| n < c) {
        let t0 = Instant::now();
        match v.read_pids(&args.pids) {
            Err(e) => return o.vehicle_error(&e),
            Ok(values) => {
                let t = start.elapsed().as_secs_f64();
                if args.csv {
                    if n == 0 {
                        let cols = values.iter().map(|x| (x.name.clone(), x.unit));
                        let _ = writeln!(o.out, "{}", export::header(cols, UnitSystem::Metric));
                    }
                    let mut line = format!("{t:.3}");
                    for x in &values {
                        line.push_str(&format!(",{}", x.value));
                    }
                    let _ = writeln!(o.out, "{line}");
                } else if o.json {
                    let line = serde_json::json!({ "t_s": t, "values": values });
                    let _ = writeln!(o.out, "{line}");
                } else {
                    let parts: Vec<String> = values
                        .iter()
                        .map(|x| {
                            let (val, sym) = units::display(x.value, x.unit, UnitSystem::Metric);
                            format!(
                                "{}={val:.2}{}{sym}",
                                x.name,
                                if sym.is_empty() { "" } else { " " }
                            )
                        })
                        .collect();
                    let _ = writeln!(o.out, "{t:8.3}s  {}", parts.join("  "));
                }
                let _ = o.out.flush();
            }
        }
        n += 1;
        if args.count.is_none_or(|c| n < c) {
            thread::sleep(interval.saturating_sub(t0.elapsed()));
        }
    }
    Exit::Ok
}
