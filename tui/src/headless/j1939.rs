//! `obdkit scan`, `dtc` and `live` on a J1939 truck (`--sim --sim-protocol j1939`): codes
//! as SPN / FMI with the SPN's name and the FMI's words, lamps and occurrence counts
//! (SAE J1939-73 DM1 / DM2), parameters by name with units (SAE J1939-71), `--json` like
//! the car's commands, DM11 / DM3 only behind the `--yes` that service 04 needs.

use std::io::Write;
use std::time::{Duration, Instant};

use obd_j1939::Address;

use super::Out;
use crate::cli::{Command, DtcArgs, LiveArgs};
use crate::exit::Exit;
use crate::truck::reader::{CodeList, Truck, TruckValue, vehicle_error};
use crate::truck::{TruckBus, TruckParam};
use crate::vehicle::ClearConfirmation;

/// The engine's source address, which the commands read (engine #1, SAE J1939 appendix B).
pub const ENGINE: Address = 0x00;

/// Runs `command` on the simulated truck for the car scenario `scenario`, in real time.
pub(super) fn run_sim(o: &mut Out<'_>, command: &Command, scenario: ecu_sim::Scenario) -> Exit {
    let tool = devices::sim_truck::open_truck(scenario, crate::device::sim::SIM_SEED, true);
    let adapter = format!(
        "obdkit built-in simulator (J1939 truck, {})",
        scenario.name()
    );
    run(o, command, Truck::new(tool), &adapter)
}

/// Runs `command` on `truck`.
pub fn run_on<B: TruckBus>(
    out: &mut dyn Write,
    err: &mut dyn Write,
    json: bool,
    command: &Command,
    truck: Truck<B>,
) -> Exit {
    let mut o = Out {
        out: crate::output::Checked::new(out),
        err,
        json,
    };
    run(&mut o, command, truck, "J1939 tool")
}

fn run<B: TruckBus>(
    o: &mut Out<'_>,
    command: &Command,
    mut truck: Truck<B>,
    adapter: &str,
) -> Exit {
    match command {
        Command::Scan => scan(o, &mut truck, adapter),
        Command::Dtc(args) => dtc(o, &mut truck, args),
        Command::Live(args) => live(o, &mut truck, args),
        _ => o.fail(
            Exit::Usage,
            "usage",
            "on a J1939 truck obdkit runs scan, dtc and live (the other commands are SAE J1979 services)",
        ),
    }
}

fn scan<B: TruckBus>(o: &mut Out<'_>, t: &mut Truck<B>, adapter: &str) -> Exit {
    let ecus = match t.ecus() {
        Ok(e) => e,
        Err(e) => return o.vehicle_error(&vehicle_error(e)),
    };
    let active = match t.codes(CodeList::Active, ENGINE) {
        Ok(c) => c,
        Err(e) => return o.vehicle_error(&vehicle_error(e)),
    };
    let previous = t.codes(CodeList::PreviouslyActive, ENGINE).ok();
    let protocol = "SAE J1939 (CAN 29-bit, 250 kbit/s)";
    if o.json {
        return o.json(&serde_json::json!({
            "adapter": adapter,
            "protocol": protocol,
            "ecus": ecus,
            "lamps": active.lamps,
            "active_codes": active.codes.len(),
            "previously_active_codes": previous.as_ref().map(|p| p.codes.len()),
        }));
    }
    let w = &mut o.out;
    let _ = writeln!(w, "adapter   {adapter}");
    let _ = writeln!(w, "protocol  {protocol}");
    let names: Vec<String> = ecus
        .iter()
        .map(|e| match e.role {
            Some(r) => format!("{} ({r})", e.address),
            None => e.address.clone(),
        })
        .collect();
    let _ = writeln!(w, "ECUs      {}", names.join(", "));
    let _ = writeln!(w, "lamps     {}", active.lamps.summary());
    let _ = writeln!(
        w,
        "DTCs      {} active, {} previously active",
        active.codes.len(),
        previous
            .as_ref()
            .map_or("?".to_string(), |p| p.codes.len().to_string())
    );
    Exit::Ok
}

fn dtc<B: TruckBus>(o: &mut Out<'_>, t: &mut Truck<B>, args: &DtcArgs) -> Exit {
    if args.clear {
        let Some(confirmation) = ClearConfirmation::from_cli_flag(args.yes) else {
            return o.fail(Exit::Refused, "refused", super::CLEAR_REFUSAL);
        };
        return match t.clear(confirmation, ENGINE) {
            Err(e) => o.vehicle_error(&vehicle_error(e)),
            Ok(()) if o.json => o.json(&serde_json::json!({ "cleared": true })),
            Ok(()) => {
                let _ = writeln!(
                    o.out,
                    "active (DM11) and previously active (DM3) codes cleared at {ENGINE:02X}"
                );
                Exit::Ok
            }
        };
    }
    let mut lists = Vec::new();
    for list in [CodeList::Active, CodeList::PreviouslyActive] {
        match t.codes(list, ENGINE) {
            Ok(c) => lists.push(c),
            Err(e) => return o.vehicle_error(&vehicle_error(e)),
        }
    }
    if o.json {
        return o.json(&lists);
    }
    for l in &lists {
        let _ = writeln!(o.out, "{} {}: {}", l.ecu, l.list.label(), l.lamps.summary());
        if l.codes.is_empty() {
            let _ = writeln!(o.out, "  no trouble codes");
        }
        for c in &l.codes {
            let oc = c.occurrences.map_or("--".to_string(), |n| n.to_string());
            let what = match (c.legacy_layout, c.description) {
                (true, _) => "(legacy SPN layout: SPN uncertain)",
                (false, Some(d)) => d,
                (false, None) => "(SPN not in obdkit's table)",
            };
            let _ = writeln!(
                o.out,
                "  SPN {:<6} FMI {:<2}  x{oc:<3} {what}: {}",
                c.spn, c.fmi, c.fmi_text
            );
        }
    }
    Exit::Ok
}

fn live<B: TruckBus>(o: &mut Out<'_>, t: &mut Truck<B>, args: &LiveArgs) -> Exit {
    let mut params: Vec<TruckParam> = Vec::new();
    for item in &args.pids {
        match item.truck() {
            Some(p) => params.push(p),
            None => {
                return o.fail(
                    Exit::Usage,
                    "usage",
                    &format!(
                        "{item} has no J1939 parameter on a truck; use one of {}",
                        TruckParam::ALL
                            .iter()
                            .map(|p| p.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
        }
    }
    crate::interrupt::set_polled();
    let start = Instant::now();
    let interval = Duration::from_millis(args.interval);
    let mut rows = 0u64;
    while args.count.is_none_or(|c| rows < c) {
        if crate::interrupt::requested() {
            return Exit::Interrupted;
        }
        let t0 = Instant::now();
        let values = match t.read(&params, ENGINE) {
            Ok(v) => v,
            Err(e) => return o.vehicle_error(&vehicle_error(e)),
        };
        row(o, args, start.elapsed().as_secs_f64(), &values, rows == 0);
        rows += 1;
        if args.count.is_some_and(|c| rows >= c) {
            break;
        }
        let wait = interval.saturating_sub(t0.elapsed());
        if !super::pause(wait) {
            return Exit::Interrupted;
        }
    }
    Exit::Ok
}

fn row(o: &mut Out<'_>, args: &LiveArgs, t: f64, values: &[TruckValue], first: bool) {
    if args.csv {
        if first {
            let cols: Vec<String> = values
                .iter()
                .map(|v| format!("{} ({})", v.name, v.unit))
                .collect();
            let _ = writeln!(o.out, "t_s,{},gap", cols.join(","));
        }
        let cells: Vec<String> = values
            .iter()
            .map(|v| v.value.map_or(String::new(), |x| x.to_string()))
            .collect();
        let gap: Vec<String> = values
            .iter()
            .filter(|v| v.value.is_none())
            .map(|v| format!("{}: {}", v.name, v.status))
            .collect();
        let _ = writeln!(o.out, "{t:.3},{},{}", cells.join(","), gap.join("; "));
    } else if o.json {
        let _ = writeln!(
            o.out,
            "{}",
            serde_json::json!({ "t_s": t, "values": values })
        );
    } else {
        let parts: Vec<String> = values
            .iter()
            .map(|v| match v.value {
                Some(x) => format!("{}={x:.2} {}", v.name, v.unit),
                None => format!("{}=-- ({})", v.name, v.status),
            })
            .collect();
        let _ = writeln!(o.out, "{t:8.3}s  {}", parts.join("  "));
    }
    let _ = o.out.flush();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::Cli;
    use clap::Parser;

    fn run_virtual(args: &[&str], scenario: ecu_sim::Scenario) -> (Exit, String, String) {
        let mut argv = vec!["obdkit"];
        argv.extend(args);
        let cli = Cli::try_parse_from(argv).unwrap();
        let tool = devices::sim_truck::open_truck(scenario, 1, false);
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let exit = run_on(
            &mut out,
            &mut err,
            cli.json,
            cli.command.as_ref().unwrap(),
            Truck::new(tool),
        );
        (
            exit,
            String::from_utf8(out).unwrap(),
            String::from_utf8(err).unwrap(),
        )
    }

    #[test]
    fn scan_dtc_and_live_on_the_truck() {
        let (exit, out, _) = run_virtual(&["scan"], ecu_sim::Scenario::Misfire3);
        assert_eq!(exit, Exit::Ok);
        assert!(
            out.contains("SAE J1939") && out.contains("00 (engine #1)"),
            "{out}"
        );
        assert!(out.contains("40 active, 3 previously active"), "{out}");
        assert!(out.contains("MIL on"), "{out}");

        let (exit, out, _) = run_virtual(&["dtc"], ecu_sim::Scenario::Misfire3);
        assert_eq!(exit, Exit::Ok);
        assert!(out.contains("SPN 110    FMI 0"), "{out}");
        assert!(out.contains("Engine coolant temperature"), "{out}");
        assert!(out.contains("(SPN not in obdkit's table)"), "{out}");
        assert_eq!(out.lines().filter(|l| l.starts_with("  SPN")).count(), 43);

        let (exit, out, _) = run_virtual(&["dtc", "--json"], ecu_sim::Scenario::Healthy);
        assert_eq!(exit, Exit::Ok);
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(v[0]["list"], "active");
        assert_eq!(v[0]["codes"][0]["spn"], 3226);
        assert_eq!(v[0]["lamps"]["amber_warning"]["status"], "on");
        assert_eq!(v[1]["codes"].as_array().unwrap().len(), 3);

        let (exit, out, _) = run_virtual(
            &[
                "live",
                "rpm",
                "coolant",
                "hours",
                "distance",
                "fuel-economy",
                "--count",
                "2",
                "--interval",
                "0",
                "--json",
            ],
            ecu_sim::Scenario::Healthy,
        );
        assert_eq!(exit, Exit::Ok);
        let rows: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(rows.len(), 2);
        let vals = rows[1]["values"].as_array().unwrap();
        assert_eq!(vals[0]["name"], "engine-speed");
        assert!(vals.iter().all(|v| v["status"] == "ok"), "{vals:?}");
        assert!(vals[2]["value"].as_f64().unwrap() > 12_345.0);
        assert_eq!(vals[3]["unit"], "km");
    }

    #[test]
    fn clearing_needs_yes_and_then_clears_both_lists() {
        let (exit, _, err) = run_virtual(&["dtc", "--clear"], ecu_sim::Scenario::Misfire3);
        assert_eq!(exit, Exit::Refused);
        assert!(err.contains("--yes"), "{err}");
        let (exit, out, _) = run_virtual(&["dtc", "--clear", "--yes"], ecu_sim::Scenario::Misfire3);
        assert_eq!(exit, Exit::Ok, "{out}");
        assert!(out.contains("cleared"), "{out}");
    }

    #[test]
    fn other_commands_and_car_pids_are_refused_in_words() {
        let (exit, _, err) = run_virtual(&["mode06"], ecu_sim::Scenario::Healthy);
        assert_eq!(exit, Exit::Usage);
        assert!(err.contains("scan, dtc and live"), "{err}");
        let (exit, _, err) = run_virtual(&["live", "maf"], ecu_sim::Scenario::Healthy);
        assert_eq!(exit, Exit::Usage);
        assert!(err.contains("hours"), "{err}");
    }
}
