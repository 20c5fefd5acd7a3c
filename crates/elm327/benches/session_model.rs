//! Connect time and live-data refresh rate of the host driver talking to the dongle
//! interpreter over a modelled 38400-baud serial link (10 bit times per byte) to a fake
//! single-ECU vehicle answering after a fixed latency, on a virtual clock: each speed-up is
//! switched off in turn, so its gain is a ratio from one run. Deterministic: the figures are
//! virtual time, not host CPU time.
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::{MemLink, VirtualClock, vehicle};
use elm327::Protocol;
use elm327::blocking::Elm327;
use elm327::host::Config;
use obd_service::Transport;
use obd_wire::Duration;

const SIX: [u8; 7] = [0x01, 0x04, 0x05, 0x0B, 0x0C, 0x0D, 0x11];
const ROUNDS: u32 = 40;

fn run(protocol: Protocol, latency: Duration, cfg: Config) -> (f64, f64) {
    let mut bus = vehicle(protocol);
    bus.latency = latency;
    let mut link = MemLink::new(bus);
    link.baud = Some(38_400);
    let clock: VirtualClock = link.clock();
    let mut d = Elm327::with_clock(link, cfg, clock.clone());
    let t0 = clock.0.get();
    d.init().expect("init");
    Transport::request(&mut d, &[0x01, 0x00]).expect("01 00");
    let connect = (clock.0.get() - t0) as f64 / 1e6;
    let t1 = clock.0.get();
    for _ in 0..ROUNDS {
        let r = Transport::request(&mut d, &SIX).expect("six PIDs");
        assert_eq!(r[0].data.len(), 14);
    }
    let secs = (clock.0.get() - t1) as f64 / 1e6;
    (connect, (ROUNDS * 6) as f64 / secs)
}

fn main() {
    println!(
        "memory: dongle Interpreter {} B, host Exchange {} B, Init {} B, assembled Response {} B",
        core::mem::size_of::<elm327::dongle::Interpreter>(),
        core::mem::size_of::<elm327::host::Exchange>(),
        core::mem::size_of::<elm327::host::Init>(),
        core::mem::size_of::<elm327::reply::Response>(),
    );
    let all = Config::default();
    let variants: [(&str, Config); 7] = [
        ("all speed-ups", all),
        (
            "no count suffix",
            Config {
                count_suffix: false,
                tune_timeout: false,
                ..all
            },
        ),
        (
            "no multi-PID",
            Config {
                multi_pid: false,
                ..all
            },
        ),
        (
            "no bare-CR repeat",
            Config {
                repeat: false,
                ..all
            },
        ),
        (
            "no adaptive/ATST",
            Config {
                adaptive: Some(0),
                tune_timeout: false,
                ..all
            },
        ),
        (
            "no suffix, no AT",
            Config {
                count_suffix: false,
                tune_timeout: false,
                adaptive: Some(0),
                ..all
            },
        ),
        ("none (plain)", Config::plain()),
    ];
    for (protocol, latency) in [
        (Protocol::Can11_500, Duration::from_millis(10)),
        (Protocol::Iso9141, Duration::from_millis(40)),
    ] {
        println!(
            "{:?}, ECU latency {} ms, 38400 baud, 6 PIDs per refresh:",
            protocol,
            latency.as_millis()
        );
        let (_, base) = run(protocol, latency, all);
        for (name, cfg) in variants {
            let (connect, rate) = run(protocol, latency, cfg);
            println!(
                "  {name:<18} connect {connect:6.3} s   {rate:7.1} PIDs/s   (all-on / this = {:.2})",
                base / rate
            );
        }
        println!(
            "  bus floor: one PID per request-response takes >= {} ms: <= {:.0} PIDs/s per request of one PID",
            latency.as_millis(),
            1000.0 / latency.as_millis() as f64
        );
    }
}
