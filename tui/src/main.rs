//! obdkit: OBD-II scan tool with a live per-cylinder misfire monitor.
#![forbid(unsafe_code)]

use clap::Parser;

use obdkit::cli::{Cli, Command};
use obdkit::exit::Exit;

fn main() {
    let mut cli = Cli::parse();
    obdkit::device::sim::set_start_offset_s(cli.sim_start.unwrap_or(0));
    obdkit::device::replay::set_looping(cli.looping);
    obdkit::interrupt::install();
    let code = match cli.command.take() {
        None if cli.record_conflict().is_some() => {
            eprintln!("obdkit: {}", cli.record_conflict().unwrap_or_default());
            Exit::Usage.code()
        }
        None => match cli
            .misfire_feed()
            .map_err(std::io::Error::other)
            .and_then(|feed| obdkit::terminal::run(cli.target(), cli.record.clone(), feed))
        {
            Ok(()) if obdkit::interrupt::requested() => Exit::Interrupted.code(),
            Ok(()) => Exit::Ok.code(),
            Err(e) => {
                eprintln!("obdkit: terminal error: {e}");
                Exit::Vehicle.code()
            }
        },
        // The engine-sim engineer's `obdkit misfire ...` (exit 4: a cylinder is flagged).
        Some(Command::Misfire(args)) => match obdkit::misfire_cli::run(*args) {
            Ok(c) => c,
            Err(e) if e.downcast_ref::<obdkit::output::OutputError>().is_some() => {
                eprintln!("obdkit: {e:#}");
                Exit::Output.code()
            }
            Err(e) => {
                eprintln!("obdkit: error: {e:#}");
                Exit::Usage.code()
            }
        },
        Some(Command::Emulate(args)) => {
            match obdkit::emulate_cli::run(&args.with_global(cli.sim_protocol)) {
                Ok(()) => Exit::Ok.code(),
                Err(e) => {
                    eprintln!("obdkit emulate: {e}");
                    match e {
                        obdkit::emulate_cli::EmulateError::NothingToServe
                        | obdkit::emulate_cli::EmulateError::NoPty => Exit::Usage.code(),
                        _ => Exit::Vehicle.code(),
                    }
                }
            }
        }
        Some(Command::Completions(args)) => install_output(obdkit::install::run_completions(
            &args,
            &mut std::io::stdout(),
        )),
        Some(Command::Manpage(args)) => {
            install_output(obdkit::install::run_manpage(&args, &mut std::io::stdout()))
        }
        Some(cmd) => {
            obdkit::device::elm327::set_progress_to_stderr(true);
            let mut open = obdkit::device::open::opener(cli.record.clone());
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            obdkit::headless::run(
                &cli,
                &cmd,
                &mut open,
                &mut stdout.lock(),
                &mut stderr.lock(),
            )
            .code()
        }
    };
    std::process::exit(code);
}

/// The exit code of `obdkit completions` / `manpage`: 0, or 5 with the reason when the
/// output could not be written.
fn install_output(r: std::io::Result<()>) -> i32 {
    match r {
        Ok(()) => Exit::Ok.code(),
        Err(e) => {
            eprintln!("obdkit: {e}");
            Exit::Output.code()
        }
    }
}
