//! Export a recording for a customer report:
//! `cargo run -p session-log --example export -- RECORDING OUTDIR`
//! writes `live.csv` (long form), `live-wide.csv`, `live.svg` and, when the recording has
//! misfire data, `misfire.svg` (the last snapshot) and `misfire-probability.svg` (over time).

use std::path::PathBuf;
use std::process::ExitCode;

use session_log::Recording;
use session_log::event::Event;
use session_log::export::{self, ChartOptions, LiveSeries};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, outdir] = args.as_slice() else {
        eprintln!("usage: export RECORDING OUTDIR");
        return ExitCode::from(2);
    };
    let rec = match Recording::open(input) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{input}: {e}");
            return ExitCode::from(1);
        }
    };
    for s in &rec.skipped {
        eprintln!(
            "{input}: line {} skipped (torn by a crash): {}",
            s.line, s.reason
        );
    }
    let out = PathBuf::from(outdir);
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("{outdir}: {e}");
        return ExitCode::from(1);
    }
    let header = &rec.sessions[0].header;
    let title = format!("Live data, {} ({})", header.started, header.device);
    let series = LiveSeries::from_recording(&rec);
    let mut files: Vec<(&str, String)> = vec![
        ("live.csv", export::csv_long(&series)),
        ("live-wide.csv", export::csv_wide(&series)),
        (
            "live.svg",
            export::svg_chart(
                &series,
                &ChartOptions {
                    title,
                    ..Default::default()
                },
            ),
        ),
    ];
    let last_misfire =
        rec.sessions
            .iter()
            .flat_map(|s| &s.events)
            .rev()
            .find_map(|(_, e)| match e {
                Event::Misfire(m) => Some(m.snapshot.clone()),
                _ => None,
            });
    if let Some(snap) = last_misfire {
        let opts = ChartOptions {
            title: "Misfire: fault probability per cylinder".into(),
            ..Default::default()
        };
        files.push(("misfire.svg", export::svg_misfire_bars(&snap, &opts)));
        let over_time = LiveSeries::misfire_from_recording(&rec);
        let opts = ChartOptions {
            title: "Misfire: fault probability over time".into(),
            unitless_label: "fault probability".into(),
            ..Default::default()
        };
        files.push((
            "misfire-probability.svg",
            export::svg_chart(&over_time, &opts),
        ));
    }
    for (name, text) in files {
        let path = out.join(name);
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("{}: {e}", path.display());
            return ExitCode::from(1);
        }
        println!("{}", path.display());
    }
    ExitCode::SUCCESS
}
