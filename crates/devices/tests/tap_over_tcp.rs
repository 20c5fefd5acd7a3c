//! The live crank tap end to end: the virtual dongle (the emulator's
//! `spawn_tcp`, what `obdkit emulate --tcp` serves) on 127.0.0.1 streams `OBKT` from the
//! simulated car's crank (the thesis's engine model, `ecu_sim::crank`) with its cam line; the
//! host parses the lines (`elm327::tap::parse_tap_line`) into `misfire_host::live::LiveTap`, whose
//! detector finds the 720-degree phase from the `C` lines alone and names the misfiring
//! cylinder of scenario `misfire3` (cylinder 3 from 60 s of engine run time, 20 % of its
//! combustions from 90 s).
//!
//! The tone-wheel profile is learned first from a healthy stretch of the same car (same
//! seed, so the same wheel) at the same operating point, driven on a virtual clock, as
//! `obdkit misfire learn` does from a healthy recording; the streaming part runs in real
//! time.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant as WallInstant};

use devices::emulator::{DongleOptions, spawn_tcp};
use ecu_sim::{Protocol, Scenario, SimVehicle};
use elm327::tap::{TapLine, parse_tap_line};
use misfire::Status;
use misfire::detector::{Detector, DetectorConfig};
use misfire::profile::Profile;
use misfire::{MonitorConfig, Wheel};
use misfire_host::live::{LiveSnapshot, LiveTap};

const SEED: u64 = 3;

/// The simulated car's engine as the host configures it: 4 cylinders, firing order 1-3-4-2,
/// 36-1 wheel, cylinder 1's TDC 90 degrees after cycle angle 0 (`ecu_sim::crank`).
fn config() -> DetectorConfig<4> {
    let mc = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
    DetectorConfig::new(mc)
}

/// The profile of the healthy car cruising at 50 km/h (from 57 s of the drive cycle).
fn healthy_profile() -> Profile<4> {
    let mut car = SimVehicle::new(Protocol::Can11_500, Scenario::Healthy, SEED);
    car.fast_forward(62.0);
    car.car_mut().crank_mut().drain_events().for_each(drop);
    let mut d = Detector::new(config(), None).expect("valid config");
    for _ in 0..200 {
        car.fast_forward(0.5);
        for ev in car.car_mut().crank_mut().drain_events() {
            if let Some(p) = d.handle(ev).learned {
                return p;
            }
        }
    }
    panic!("no profile learned in 100 s of healthy cruising");
}

#[derive(Default)]
struct Seen {
    teeth: u64,
    cams: u64,
    other: u64,
    last: Option<LiveSnapshot>,
    first_phase_at_cycle: Option<u32>,
}

fn feed(tap: &mut LiveTap<4>, line: &[u8], seen: &mut Seen) {
    let snap = match parse_tap_line(line) {
        Some(TapLine::Tooth { time_low, tooth }) => {
            seen.teeth += 1;
            tap.push_tap_tooth(time_low, tooth)
        }
        Some(TapLine::Cam { time_low, edge }) => {
            seen.cams += 1;
            tap.push_tap_cam(time_low, edge)
        }
        Some(TapLine::Ignition { time_low, cylinder }) => tap.push_tap_ignition(time_low, cylinder),
        _ => {
            seen.other += 1;
            None
        }
    };
    if let Some(s) = snap {
        if !matches!(s.status, Status::NoPhase | Status::Searching)
            && seen.first_phase_at_cycle.is_none()
        {
            seen.first_phase_at_cycle = Some(s.cycles);
        }
        seen.last = Some(s);
    }
}

#[test]
fn the_virtual_dongle_streams_crank_and_cam_and_the_host_names_cylinder_3() {
    let mut tap = LiveTap::new(config(), Some(healthy_profile())).expect("valid config");
    // 85 s into the drive: cruising at 50 km/h (about 1600 rpm), cylinder 3 misfiring.
    // No serial byte time: a WiFi dongle's TCP link (at 38400 baud the 16-byte tooth lines
    // of a 36-1 wheel do not fit above about 500 rpm).
    let server = spawn_tcp(
        "127.0.0.1:0",
        DongleOptions {
            protocol: Protocol::Can11_500,
            scenario: Scenario::Misfire3,
            seed: SEED,
            baud: 0,
            driven_s: 85.0,
            truck: false,
        },
    )
    .expect("bind 127.0.0.1");
    let port = server.addr.expect("tcp").port();
    let mut link = TcpStream::connect(("127.0.0.1", port)).expect("connect");
    link.set_read_timeout(Some(Duration::from_millis(20)))
        .expect("timeout");
    link.write_all(b"ATE0\rOBKT\r").expect("start the stream");

    let mut seen = Seen::default();
    let mut line = Vec::new();
    let mut buf = [0u8; 8192];
    let start = WallInstant::now();
    // Until the detector has counted a good number of misfires (15 s at most: the car
    // slows down at 105 s).
    while start.elapsed() < Duration::from_secs(15) {
        match link.read(&mut buf) {
            Ok(0) => panic!("the dongle closed the link"),
            Ok(n) => {
                for &b in &buf[..n] {
                    if b == b'\r' || b == b'\n' || b == b'>' {
                        if !line.is_empty() {
                            assert!(!line.starts_with(b"BUFFER FULL"), "the stream overflowed");
                            feed(&mut tap, &line, &mut seen);
                        }
                        line.clear();
                    } else if line.len() < 64 {
                        line.push(b);
                    }
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) => panic!("{e}"),
        }
        if seen.last.as_ref().is_some_and(|s| s.misfires[2] >= 40) {
            break;
        }
    }
    let _ = link.write_all(b"\r");
    let s = tap.snapshot();
    eprintln!(
        "{:?}: teeth {} cams {} other lines {} first phased snapshot at cycle {:?}\n{s:?}",
        start.elapsed(),
        seen.teeth,
        seen.cams,
        seen.other,
        seen.first_phase_at_cycle
    );
    // The stream carried the cam line: one per 70 teeth (36-1 wheel, two revolutions).
    assert!(seen.cams > 20, "{}", seen.cams);
    let per_cam = seen.teeth as f64 / seen.cams as f64;
    assert!((68.0..72.0).contains(&per_cam), "{per_cam}");
    // The phase came from the cam line: the monitor ran. (The simulated crank itself shows
    // about one phase error per 200-400 cycles, also without the dongle in between: a
    // cam edge off its place when `ecu_sim::crank` switches operating points. The monitor
    // re-sets the phase from the next cam edge.)
    assert_eq!(s.status, Status::Running, "{s:?}");
    assert!(s.phase_edges >= seen.cams);
    let phase_errors = tap.detector().monitor().phase_errors();
    assert!(
        phase_errors * 100 <= s.cycles,
        "{phase_errors} in {}",
        s.cycles
    );
    assert_eq!(s.sync_losses, 0);
    assert!(!s.learning_profile);
    // The detector names cylinder 3: most misfires, by far.
    let (best, &most) = s
        .misfires
        .iter()
        .enumerate()
        .max_by_key(|(_, m)| **m)
        .expect("4 cylinders");
    assert_eq!(best + 1, 3, "{s:?}");
    assert!(most >= 20, "{s:?}");
    let others: u32 = s.misfires.iter().sum::<u32>() - most;
    assert!(others * 4 <= most, "{s:?}");
    server.stop().expect("stop");
}
