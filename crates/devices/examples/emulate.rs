//! `obdkit emulate` built from its own module (`tui/src/emulate_cli.rs`) without the rest
//! of the obdkit binary: `cargo run -p devices --example emulate -- --tcp`.

#[path = "../../../tui/src/emulate_cli.rs"]
mod emulate_cli;

#[path = "../../../tui/src/device/sim_protocol.rs"]
pub mod sim_protocol;

/// What `emulate_cli` uses of the binary's crate: the simulated protocol choice.
mod device {
    pub use super::sim_protocol;
}

use clap::Parser;

/// The virtual ELM327 dongle on the simulated car.
#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: emulate_cli::EmulateArgs,
    /// As the binary's global option: the simulated vehicle's protocol, `j1939` the truck
    #[arg(long, value_name = "PROTOCOL")]
    sim_protocol: Option<sim_protocol::SimProtocol>,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = emulate_cli::run(&cli.args.with_global(cli.sim_protocol)) {
        eprintln!("obdkit emulate: {e}");
        std::process::exit(match e {
            emulate_cli::EmulateError::NothingToServe | emulate_cli::EmulateError::NoPty => 2,
            emulate_cli::EmulateError::Io(_) => 1,
        });
    }
}
