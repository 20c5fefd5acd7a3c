//! obdkit: OBD-II scan tool with a live per-cylinder misfire monitor.
#![forbid(unsafe_code)]

mod misfire_cli;

use clap::{Parser, Subcommand};

/// obdkit: OBD-II diagnostics and a per-cylinder misfire monitor.
#[derive(Parser, Debug)]
#[command(name = "obdkit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Misfire tools: simulate an engine's crank signal, analyse a tooth-event file.
    Misfire(misfire_cli::MisfireArgs),
}

fn main() {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Misfire(args) => misfire_cli::run(args),
    };
    match code {
        Ok(c) => std::process::exit(c),
        Err(e) => {
            eprintln!("obdkit: error: {e:#}");
            std::process::exit(2);
        }
    }
}
