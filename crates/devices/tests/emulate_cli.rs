//! `obdkit emulate` (the module `tui/src/emulate_cli.rs`, compiled here on its own):
//! argument parsing, the usage error, and a short run on a pseudo-terminal and TCP.

#[path = "../../../tui/src/emulate_cli.rs"]
mod emulate_cli;

#[path = "../../backends/tests/common/mod.rs"]
mod common;

#[path = "../../../tui/src/device/sim_protocol.rs"]
pub mod sim_protocol;

/// What `emulate_cli` uses of the binary's crate: the simulated protocol choice.
mod device {
    pub use super::sim_protocol;
}

use device::sim_protocol::SimProtocol;

use clap::Parser;
use emulate_cli::{EmulateArgs, EmulateError, run};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: EmulateArgs,
}

fn parse(args: &[&str]) -> Result<EmulateArgs, clap::Error> {
    Cli::try_parse_from(std::iter::once("emulate").chain(args.iter().copied())).map(|c| c.args)
}

#[test]
fn arguments_parse_with_defaults() {
    let a = parse(&["--tcp"]).unwrap();
    assert_eq!(a.tcp.as_deref(), Some("127.0.0.1:35000"));
    assert!(!a.pty);
    assert_eq!(a.protocol, SimProtocol::Obd(ecu_sim::Protocol::Can11_500));
    assert_eq!(a.scenario, ecu_sim::Scenario::Misfire3);
    assert_eq!(a.baud, 38_400);
    assert_eq!(a.idle_timeout, 60.0);
    assert_eq!(a.max_clients, 8);
    let a = parse(&[
        "--pty",
        "--protocol",
        "iso9141",
        "--scenario",
        "lean",
        "--baud",
        "9600",
    ])
    .unwrap();
    assert!(a.pty && a.tcp.is_none());
    assert_eq!(a.protocol, SimProtocol::Obd(ecu_sim::Protocol::Iso9141_2));
    assert!(parse(&["--tcp", "--protocol", "j1850"]).is_err());
    let a = parse(&["--tcp", "--protocol", "j1939"]).unwrap();
    assert_eq!(a.protocol, SimProtocol::J1939);
    let a = parse(&["--tcp"])
        .unwrap()
        .with_global(Some(SimProtocol::J1939));
    assert_eq!(a.protocol, SimProtocol::J1939);
    assert!(parse(&["--scenario", "flat-tyre"]).is_err());
}

#[test]
fn nothing_to_serve_is_a_usage_error() {
    let a = parse(&[]).unwrap();
    assert!(matches!(run(&a), Err(EmulateError::NothingToServe)));
}

#[test]
fn serves_for_the_given_duration() {
    let _g = common::PTY_LOCK.lock().unwrap();
    let a = parse(&["--pty", "--tcp", "127.0.0.1:0", "--duration", "0.3"]).unwrap();
    if cfg!(unix) {
        run(&a).unwrap();
    } else {
        // No pseudo-terminals: a usage error that names the way that works.
        let e = run(&a).unwrap_err();
        assert!(matches!(e, EmulateError::NoPty), "{e}");
        assert!(e.to_string().contains("--tcp"), "{e}");
    }
    // An address that cannot be bound is reported, not a panic.
    let busy = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = busy.local_addr().unwrap().to_string();
    let a = parse(&["--tcp", &addr, "--duration", "0.1"]).unwrap();
    assert!(matches!(run(&a), Err(EmulateError::Io(_))));
}
