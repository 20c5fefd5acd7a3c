//! `obdkit emulate`: the virtual ELM327 dongle. The `elm327` dongle
//! interpreter runs on this machine against the simulated car (`ecu-sim`, real time,
//! serial byte time at `--baud`) and is served on a pseudo-terminal (`--pty`: any
//! serial-port app opens the printed path) and/or on TCP (`--tcp ADDR`, default
//! `127.0.0.1:35000` as WiFi adapters use). Apps made for ELM327 adapters connect as
//! they would to a real one; obdkit's own `--device elm327:PATH` / `elm327+tcp://ADDR`
//! does too. The tap commands (`OBKI`, `OBKM`, `OBKMS`, `OBKT`) are served as well. On
//! TCP several clients are served at once, each with its own adapter on the one car.

use std::time::{Duration, Instant};

use crate::device::sim_protocol::SimProtocol;
use clap::Args;
use devices::emulator::{DongleHandle, DongleOptions, TcpOptions, spawn_pty, spawn_tcp_with};
use ecu_sim::Scenario;

/// `obdkit emulate` options.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    obdkit emulate --pty                                   prints /dev/pts/N; open it as a serial port\n  \
    obdkit emulate --tcp                                   127.0.0.1:35000, like a WiFi adapter\n  \
    obdkit emulate --tcp 127.0.0.1:35001 --protocol iso9141 --scenario healthy\n  \
    obdkit emulate --tcp --sim-protocol j1939              the J1939 truck (ELM327 protocol A)\n  \
    obdkit --device elm327+tcp://127.0.0.1:35000 scan      talk to it from another terminal")]
pub struct EmulateArgs {
    /// Serve on a new pseudo-terminal and print its path (Linux, macOS; elsewhere use --tcp)
    #[arg(long)]
    pub pty: bool,
    /// Serve on TCP at ADDR (default 127.0.0.1:35000)
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:35000")]
    pub tcp: Option<String>,
    /// Protocol the simulated vehicle speaks: can11-500, can29-500, can11-250, can29-250,
    /// kwp-fast, kwp-5baud, iso9141 (the car), or j1939 (the truck: ELM327 protocol A,
    /// `AT SP A`, `AT DM1`, `AT MP`); the global `--sim-protocol` chooses it too
    #[arg(long, default_value = "can11-500")]
    pub protocol: SimProtocol,
    /// What is wrong with the car: healthy, misfire3 (cylinder 3 starts to misfire after
    /// 60 s), lean, o2
    #[arg(long, default_value = "misfire3")]
    pub scenario: Scenario,
    /// Serial baud rate whose byte time is simulated (0 = none)
    #[arg(long, default_value_t = 38_400)]
    pub baud: u32,
    /// Seconds the car has been driven before the dongle is plugged in
    #[arg(long, default_value_t = 0.0, value_name = "SECONDS")]
    pub driven: f64,
    /// Seed of the car's random processes
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// TCP: disconnect a client that has sent nothing for this long
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub idle_timeout: f64,
    /// TCP: at most this many clients at once (each has its own adapter on the one car)
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub max_clients: usize,
    /// Stop after this many seconds (default: until interrupted)
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
}

impl EmulateArgs {
    /// The arguments with the global `--sim-protocol`, if given, as `--protocol`
    /// (`obdkit emulate --sim-protocol j1939`).
    pub fn with_global(mut self, sim_protocol: Option<SimProtocol>) -> Self {
        if let Some(p) = sim_protocol {
            self.protocol = p;
        }
        self
    }
}

/// Why `obdkit emulate` stopped with an error.
#[derive(Debug)]
pub enum EmulateError {
    /// Neither `--pty` nor `--tcp` was given (a usage error, exit code 2).
    NothingToServe,
    /// `--pty` on an operating system without pseudo-terminals (Windows): a usage error,
    /// exit code 2; `--tcp` serves the same dongle there.
    NoPty,
    /// The pseudo-terminal or the TCP port could not be opened, or a server failed.
    Io(String),
}

impl core::fmt::Display for EmulateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EmulateError::NothingToServe => f.write_str("give --pty, --tcp [ADDR] or both"),
            EmulateError::NoPty => f.write_str(
                "--pty needs pseudo-terminals, which this operating system does not have; \
                 use --tcp [ADDR] (127.0.0.1:35000 by default) and connect to it as a WiFi adapter",
            ),
            EmulateError::Io(w) => f.write_str(w),
        }
    }
}

impl std::error::Error for EmulateError {}

/// Run `obdkit emulate`: start the servers, print where they are (one line each on
/// stdout), serve until `--duration` ends (or the process is interrupted).
pub fn run(args: &EmulateArgs) -> Result<(), EmulateError> {
    if !args.pty && args.tcp.is_none() {
        return Err(EmulateError::NothingToServe);
    }
    if args.pty && !cfg!(unix) {
        return Err(EmulateError::NoPty);
    }
    let opts = DongleOptions {
        protocol: args.protocol.obd().unwrap_or(obd_wire::Protocol::Can11_500),
        truck: args.protocol == SimProtocol::J1939,
        scenario: args.scenario,
        seed: args.seed,
        baud: args.baud,
        driven_s: args.driven.max(0.0),
    };
    let what = format!(
        "{}, scenario {}, {} baud",
        args.protocol.description(),
        args.scenario,
        args.baud
    );
    let mut servers: Vec<DongleHandle> = Vec::new();
    if args.pty {
        let d = spawn_pty(opts).map_err(|e| EmulateError::Io(format!("pseudo-terminal: {e}")))?;
        println!("virtual ELM327 on {} ({what})", d.endpoint);
        servers.push(d);
    }
    if let Some(addr) = &args.tcp {
        let tcp = TcpOptions {
            idle_timeout: Duration::from_secs_f64(args.idle_timeout.clamp(0.1, 1.0e6)),
            max_clients: args.max_clients.max(1),
            ..TcpOptions::default()
        };
        let d = spawn_tcp_with(addr, opts, tcp)
            .map_err(|e| EmulateError::Io(format!("tcp {addr}: {e}")))?;
        println!("virtual ELM327 on tcp {} ({what})", d.endpoint);
        servers.push(d);
    }
    let start = Instant::now();
    let until = args.duration.map(|s| Duration::from_secs_f64(s.max(0.0)));
    loop {
        if until.is_some_and(|u| start.elapsed() >= u) {
            break;
        }
        if let Some(i) = servers.iter().position(|s| s.finished()) {
            let mut s = servers.remove(i);
            let end = s.endpoint.clone();
            return match s.join() {
                Ok(()) => Err(EmulateError::Io(format!("{end}: server stopped"))),
                Err(e) => Err(EmulateError::Io(format!("{end}: {e}"))),
            };
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    for s in servers {
        s.stop().map_err(|e| EmulateError::Io(e.to_string()))?;
    }
    Ok(())
}
