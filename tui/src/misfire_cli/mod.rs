//! `obdkit misfire ...`: the simulator and the tooth-event CSV on the command line
//! (issue 2, "CLI"). One entry point, [`run`], taking [`MisfireArgs`].

mod baseline;
mod simulate;
mod tooth_csv;

use clap::{Args, Subcommand};

pub use simulate::SimulateArgs;

/// `obdkit misfire`.
#[derive(Args, Debug)]
pub struct MisfireArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: MisfireCommand,
}

/// The `misfire` subcommands.
#[derive(Subcommand, Debug)]
pub enum MisfireCommand {
    /// Simulate an engine (the thesis's hybrid model) and write its tooth-event CSV.
    Simulate(SimulateArgs),
}

/// Runs `obdkit misfire ...`; returns the process exit code.
pub fn run(args: MisfireArgs) -> anyhow::Result<i32> {
    match args.command {
        MisfireCommand::Simulate(a) => simulate::run(&a),
    }
}
