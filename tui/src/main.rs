//! obdkit: OBD-II scan tool with a live per-cylinder misfire monitor.
#![forbid(unsafe_code)]

use clap::Parser;

use obdkit::cli::Cli;
use obdkit::exit::Exit;

fn main() {
    let cli = Cli::parse();
    let code = match &cli.command {
        None => match obdkit::terminal::run(cli.device_spec(), cli.record.clone()) {
            Ok(()) => Exit::Ok,
            Err(e) => {
                eprintln!("obdkit: terminal error: {e}");
                Exit::Vehicle
            }
        },
        Some(cmd) => {
            let mut open = obdkit::device::open::opener(cli.record.clone());
            let stdout = std::io::stdout();
            let stderr = std::io::stderr();
            obdkit::headless::run(&cli, cmd, &mut open, &mut stdout.lock(), &mut stderr.lock())
        }
    };
    std::process::exit(code.code());
}
