//! SAE J1939 through the ELM327 (protocol A) end to end: obdkit's host driver
//! (`elm327::blocking::j1939`) over TCP on 127.0.0.1 to the virtual dongle
//! (`elm327` dongle interpreter) plugged into the simulated truck (`ecu_sim::truck`), in
//! real time with the bus's frame timing and the engine's 52 ms BAM packet gap.
//! The 40-code DM1 (162 bytes, 24 packets) is read as a broadcast by `AT DM1` (BAM, which
//! the dongle follows) and by a request to the engine (RTS/CTS, which the dongle answers);
//! engine speed (EEC1, SPN 190) and coolant (ET1, SPN 110) come from `AT MP`.

use std::time::Instant;

use devices::emulator::{DongleOptions, spawn_tcp};
use ecu_sim::Scenario;
use elm327::blocking::Elm327;
use elm327::blocking::j1939::{J1939DriverError, J1939Session};
use elm327::host::Config;
use obd_j1939::params::{Eec1, Et1};
use obd_j1939::{DiagnosticMessage, GLOBAL, Pgn};
use obd_wire::Duration;

/// The tests run the dongle in real time; on a 2-core machine they take turns.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    REAL_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn truck(scenario: Scenario) -> devices::emulator::DongleHandle {
    spawn_tcp(
        "127.0.0.1:0",
        DongleOptions {
            scenario,
            truck: true,
            ..DongleOptions::default()
        },
    )
    .expect("bind 127.0.0.1")
}

fn driver(port: u16) -> Elm327<std::net::TcpStream> {
    let s = backends::tcp::connect("127.0.0.1", port, std::time::Duration::from_secs(2)).unwrap();
    Elm327::new(s, Config::default())
}

fn codes(data: &[u8]) -> usize {
    DiagnosticMessage::parse(data).unwrap().dtcs().count()
}

#[test]
fn dm1_with_40_codes_by_broadcast_and_by_request() {
    let _t = turn();
    let d = truck(Scenario::Misfire3);
    let mut s = J1939Session::start(driver(d.addr.unwrap().port())).unwrap();

    // AT DM1: the engine broadcasts DM1 every second, by BAM when it is long.
    let start = Instant::now();
    let heard = s.dm1_broadcasts(Duration::from_millis(2600)).unwrap();
    assert!(!heard.is_empty(), "no DM1 in 2.6 s");
    assert!(heard.iter().all(|m| m.source == 0 && codes(&m.data) == 40));
    eprintln!(
        "AT DM1: {} DM1 broadcast(s) of 40 codes in {:?}",
        heard.len(),
        start.elapsed()
    );

    // A request to the engine: RTS/CTS to the adapter, which answers the CTS itself.
    let start = Instant::now();
    let dm1 = s.request(Pgn::DM1, 0).unwrap();
    let rts = start.elapsed();
    assert_eq!(codes(&dm1), 40);
    // A request to all: the answer comes by BAM (SAE J1939-21 §5.4.2), 24 packets at the
    // engine's 52 ms gap.
    let start = Instant::now();
    let dm1 = s.request(Pgn::DM1, GLOBAL).unwrap();
    let bam = start.elapsed();
    assert_eq!(codes(&dm1), 40);
    eprintln!("DM1 (40 codes, 162 bytes) requested: RTS/CTS {rts:?}, BAM {bam:?}");
    // DM2: three previously active codes; a PGN the engine does not have is refused.
    assert_eq!(codes(&s.request(Pgn::DM2, 0).unwrap()), 3);
    assert!(matches!(
        s.request(Pgn::CCVS, 0),
        Err(J1939DriverError::Refused { .. })
    ));
    d.stop().unwrap();
}

#[test]
fn live_engine_speed_and_coolant_by_monitor() {
    let _t = turn();
    let d = truck(Scenario::Healthy);
    let mut s = J1939Session::start(driver(d.addr.unwrap().port())).unwrap();
    let eec1 = s
        .broadcast(Pgn::EEC1, 0, Duration::from_millis(500))
        .unwrap();
    let rpm = Eec1::decode(&eec1).unwrap().engine_speed.value().unwrap();
    assert!((400.0..3000.0).contains(&rpm), "{rpm} rpm");
    let et1 = s
        .broadcast(Pgn::ET1, 0, Duration::from_millis(1500))
        .unwrap();
    let coolant = Et1::decode(&et1).unwrap().coolant_temp.value().unwrap();
    assert!((-40.0..130.0).contains(&coolant), "{coolant} °C");
    // Nobody sends PGN 65265 (CCVS) on this truck: the monitor's window bounds the wait.
    let start = Instant::now();
    assert!(matches!(
        s.broadcast(Pgn::CCVS, 0, Duration::from_millis(300)),
        Err(J1939DriverError::NoAnswer { .. })
    ));
    assert!(start.elapsed() < std::time::Duration::from_secs(3));
    // The session still works after the stopped monitor.
    assert!(
        s.broadcast(Pgn::EEC1, 0, Duration::from_millis(500))
            .is_ok()
    );
    let found = s.discover(Duration::from_millis(300)).unwrap();
    assert!(
        found.iter().any(|(a, n)| *a == 0 && n.is_some()),
        "{found:?}"
    );
    // DM11 and DM3 only with the confirmation; the engine acknowledges both and its lists
    // are empty after.
    assert_eq!(codes(&s.request(Pgn::DM1, 0).unwrap()), 2);
    let yes = || obd_j1939::ClearConfirmation::from_command_line(true, true).unwrap();
    s.clear(true, yes(), 0).unwrap();
    s.clear(false, yes(), 0).unwrap();
    assert_eq!(codes(&s.request(Pgn::DM1, 0).unwrap()), 0);
    assert_eq!(codes(&s.request(Pgn::DM2, 0).unwrap()), 0);
    assert!(matches!(
        s.request(Pgn::DM11, 0),
        Err(J1939DriverError::Refused { .. })
    ));
    d.stop().unwrap();
}

#[test]
fn the_obd_search_finds_nothing_on_the_truck_then_protocol_a_does() {
    let _t = turn();
    let d = truck(Scenario::Healthy);
    let mut elm = driver(d.addr.unwrap().port());
    assert!(elm.init().is_err(), "the truck answered 01 00");
    let mut s = J1939Session::start(elm).unwrap();
    assert!(s.request(Pgn::ENGINE_HOURS, 0).unwrap().len() == 8);
    d.stop().unwrap();
}

/// A Bluetooth LE ELM327 on the truck: the same search, then protocol A, through the GATT
/// link (an in-memory GATT peer in front of the dongle's TCP socket, ATT MTU 23,
/// notifications of 1 to 20 bytes).
#[test]
fn a_bluetooth_le_adapter_finds_the_truck_on_protocol_a() {
    use backends::elm327_j1939::ElmOpened;
    use obd_ble::mem_peer::{Split, StreamPeer};
    let _t = turn();
    let d = truck(Scenario::Misfire3);
    let port = d.addr.unwrap().port();
    let s = backends::tcp::connect("127.0.0.1", port, std::time::Duration::from_secs(2)).unwrap();
    let mtu = obd_ble::AttMtu::DEFAULT;
    let peer = StreamPeer::new(s, mtu, Split::Random(u64::from(port)));
    let opened = backends::ble::open_gatt_or_j1939(
        peer,
        mtu,
        Config::default(),
        "gatt-truck",
        backends::elm327_transport::ConnectOptions::default(),
    )
    .unwrap();
    let ElmOpened::J1939(mut s) = opened else {
        panic!("the truck was taken for an OBD-II vehicle");
    };
    assert_eq!(codes(&s.request(Pgn::DM1, 0).unwrap()), 40);
    d.stop().unwrap();
}

/// The figure of docs/j1939.md: one 40-code DM1 BAM read by `AT MP FECA 1` with each line
/// time-stamped as it arrives over TCP: the packet gaps (SAE J1939-21 §5.10.3.5 allows
/// 50-200 ms) and the whole transfer. Printed, not asserted (a loaded machine shifts them);
/// the packets and the 40 codes are asserted.
#[test]
fn dm1_bam_line_timing() {
    use std::io::{Read, Write};
    let _t = turn();
    let d = truck(Scenario::Misfire3);
    let mut s = backends::tcp::connect(
        "127.0.0.1",
        d.addr.unwrap().port(),
        std::time::Duration::from_secs(2),
    )
    .unwrap();
    s.set_read_timeout(Some(std::time::Duration::from_millis(2)))
        .unwrap();
    let mut lines: Vec<(Instant, String)> = Vec::new();
    let ask = |s: &mut std::net::TcpStream, cmd: &str, lines: &mut Vec<(Instant, String)>| {
        s.write_all(cmd.as_bytes()).unwrap();
        let end = Instant::now() + std::time::Duration::from_secs(5);
        let mut pending = String::new();
        let mut buf = [0u8; 256];
        while Instant::now() < end {
            match s.read(&mut buf) {
                Ok(0) => panic!("closed"),
                Ok(n) => {
                    for c in String::from_utf8_lossy(&buf[..n]).chars() {
                        match c {
                            '\r' => lines.push((Instant::now(), std::mem::take(&mut pending))),
                            '>' => return,
                            c => pending.push(c),
                        }
                    }
                }
                Err(_) => {}
            }
        }
        panic!("no prompt after {cmd:?}");
    };
    for c in ["ATE0\r", "ATSPA\r", "ATH1\r"] {
        ask(&mut s, c, &mut lines);
    }
    lines.clear();
    ask(&mut s, "ATMPFECA1\r", &mut lines);
    let text: String = lines.iter().map(|(_, l)| format!("{l}\r")).collect();
    let p = elm327::blocking::j1939::parse_reply(text.as_bytes());
    assert_eq!(p.messages.len(), 1, "{text}");
    assert_eq!(codes(&p.messages[0].data), 40);
    let dt: Vec<Instant> = lines
        .iter()
        .filter(|(_, l)| l.starts_with("7 0EBFF"))
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(dt.len(), 24, "{text}");
    let cm = lines
        .iter()
        .find(|(_, l)| l.starts_with("7 0ECFF"))
        .unwrap()
        .0;
    let gaps: Vec<f64> = dt
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64() * 1e3)
        .collect();
    let (min, max) = gaps
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), g| (a.min(*g), b.max(*g)));
    eprintln!(
        "DM1 BAM through the ELM327: TP.CM to last TP.DT {:.0} ms, 24 packets, gaps {min:.1}-{max:.1} ms (mean {:.1})",
        (dt[23] - cm).as_secs_f64() * 1e3,
        gaps.iter().sum::<f64>() / gaps.len() as f64
    );
    d.stop().unwrap();
}

/// A scripted adapter on 127.0.0.1: `OK` to every AT command, the J1939 lines of `reply`
/// to anything else (no prompt when it returns `None`: a monitor that never ends), and
/// `STOPPED` to the space that stops it. The port.
fn scripted(reply: fn(&str) -> Option<&'static str>) -> u16 {
    use std::io::{Read, Write};
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    std::thread::spawn(move || {
        let Ok((mut s, _)) = l.accept() else { return };
        let mut line = Vec::new();
        let mut b = [0u8; 1];
        while let Ok(1) = s.read(&mut b) {
            let out: Option<String> = match b[0] {
                b'\r' => {
                    let cmd = String::from_utf8_lossy(&std::mem::take(&mut line)).into_owned();
                    if cmd.starts_with("AT") && !cmd.starts_with("ATMP") {
                        Some("OK\r\r>".into())
                    } else {
                        reply(&cmd).map(|r| format!("{r}\r\r>"))
                    }
                }
                b' ' if line.is_empty() => Some("\rSTOPPED\r\r>".into()),
                c => {
                    line.push(c);
                    None
                }
            };
            if let Some(o) = out
                && s.write_all(o.as_bytes()).is_err()
            {
                return;
            }
        }
    });
    port
}

#[test]
fn garbled_and_truncated_j1939_lines_are_typed_errors() {
    use elm327::host::j1939::LineError;
    let port = scripted(|cmd| match cmd {
        // DM1's BAM with its last packet cut mid-byte.
        "00FECA1" => Some(
            "7 0ECFF 00 20 0E 00 02 FF CA FE 00\r7 0EBFF 00 01 44 FF 64 00 01 05 6E\r7 0EBFF 00 02 00 0",
        ),
        // DM2 with a character that is not hex.
        "00FECB1" => Some("6 0FECB 00 44 FF 6Z 00 01 05 FF FF"),
        // HOURS with a header cut short.
        "00FEE51" => Some("6 0FE"),
        // EEC1: a good line.
        "00F0041" => Some("3 0F004 00 F0 7D 7D 00 2E 00 F0 FF"),
        // A monitor that never ends by itself.
        _ => None,
    });
    let mut s = J1939Session::start(driver(port)).unwrap();
    assert_eq!(
        s.request(Pgn::DM1, 0),
        Err(J1939DriverError::Line(LineError::OddData))
    );
    assert_eq!(
        s.request(Pgn::DM2, 0),
        Err(J1939DriverError::Line(LineError::NotHex { at: 18 }))
    );
    assert_eq!(
        s.request(Pgn::ENGINE_HOURS, 0),
        Err(J1939DriverError::Line(LineError::Truncated { digits: 4 }))
    );
    // A monitor with no end is stopped at its bound, and the session goes on.
    let start = Instant::now();
    assert!(matches!(
        s.broadcast(Pgn::ET1, 0, Duration::from_millis(200)),
        Err(J1939DriverError::NoAnswer { .. })
    ));
    assert!(start.elapsed() < std::time::Duration::from_secs(3));
    assert_eq!(s.request(Pgn::EEC1, 0).unwrap().len(), 8);
}
