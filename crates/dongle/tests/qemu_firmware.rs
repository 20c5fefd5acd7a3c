//! The firmware's QEMU image driven from the host exactly as over USB: QEMU's serial port
//! (a TCP socket on 127.0.0.1) is the dongle's host link, and obdkit's own ELM327 driver
//! (`elm327::blocking::Elm327` as an `obd_service::Transport`, under `obd_service::Client`)
//! talks to it: ATZ / ATI, 01 00, the stored P0303 of the built-in car, the misfire
//! monitor's verdict for the cylinder-3 scenario the image replays, and the `OBKT` tap
//! stream with its crank (`T`) and cam (`C`) lines.
//!
//! Needs `qemu-system-arm` and the image (`firmware/ci.sh` builds it and runs this test with
//! `OBDKIT_QEMU_ELF` set); without them the test says it skipped.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use elm327::blocking::Elm327;
use elm327::host::Config;
use elm327::tap::{TapLine, parse_tap_line};
use obd_service::{Client, DtcKind};

struct Qemu(Child);

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn image() -> Option<PathBuf> {
    if let Some(elf) = std::env::var_os("OBDKIT_QEMU_ELF").map(PathBuf::from) {
        // Asked for explicitly (firmware/ci.sh): a missing image is a failure, not a skip.
        assert!(
            elf.exists(),
            "OBDKIT_QEMU_ELF={} does not exist",
            elf.display()
        );
        return Some(elf);
    }
    let elf = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../firmware/target/thumbv7m-none-eabi/release/obdkit-dongle-qemu");
    elf.exists().then_some(elf)
}

fn start(elf: &PathBuf) -> (Qemu, TcpStream) {
    let port = TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .port();
    let child = Command::new("qemu-system-arm")
        .args(["-machine", "lm3s6965evb", "-nographic", "-monitor", "none"])
        .args(["-semihosting-config", "enable=on,target=native"])
        .args(["-icount", "shift=0,sleep=on"])
        .arg("-serial")
        .arg(format!("tcp:127.0.0.1:{port},server=on,wait=on"))
        .arg("-kernel")
        .arg(elf)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start qemu-system-arm");
    let qemu = Qemu(child);
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => {
                s.set_read_timeout(Some(Duration::from_millis(20)))
                    .expect("socket timeout");
                return (qemu, s);
            }
            Err(e) if Instant::now() < deadline => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => panic!("QEMU's serial port never opened: {e}"),
        }
    }
}

fn read_to_prompt(link: &mut TcpStream, limit: Duration) -> String {
    let end = Instant::now() + limit;
    let mut out = Vec::new();
    let mut buf = [0u8; 256];
    while Instant::now() < end && out.last() != Some(&b'>') {
        match link.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Everything the link sends for `d`.
fn read_for(link: &mut TcpStream, d: Duration) -> String {
    let end = Instant::now() + d;
    let mut out = Vec::new();
    let mut buf = [0u8; 4096];
    while Instant::now() < end {
        match link.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[test]
fn obdkit_drives_the_qemu_firmware_over_its_serial_port() {
    let Some(elf) = image() else {
        eprintln!("skipped: no firmware image (run firmware/ci.sh, or set OBDKIT_QEMU_ELF)");
        return;
    };
    if Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("skipped: qemu-system-arm is not installed");
        return;
    }
    let (mut qemu, mut link) = start(&elf);
    // Power-on: the image measures its misfire path first, then prints the ELM327 banner.
    let banner = read_to_prompt(&mut link, Duration::from_secs(30));
    assert!(banner.contains("ELM327 v1.5"), "banner: {banner:?}");
    let mut elm = Elm327::new(link, Config::default());

    let atz = elm
        .command(b"ATZ", obd_wire::Duration::from_secs(3))
        .expect("ATZ");
    assert!(String::from_utf8_lossy(&atz).contains("ELM327 v1.5"));
    let ati = elm
        .command(b"ATI", obd_wire::Duration::from_secs(3))
        .expect("ATI");
    assert!(String::from_utf8_lossy(&ati).contains("ELM327"));
    let session = elm.init().expect("init and protocol search").clone();
    eprintln!("session: {session:?}");

    let mut client = Client::new(elm);
    let supported = client.supported_pids().expect("01 00");
    let engine = supported.values().next().expect("one ECU answered 01 00");
    assert!(engine.contains(0x0C), "the built-in car supports RPM");
    let dtcs = client.dtcs(DtcKind::Stored).expect("03");
    let codes: Vec<String> = dtcs
        .iter()
        .flat_map(|e| e.dtcs.iter().map(|d| d.to_string()))
        .collect();
    assert_eq!(codes, ["P0303"]);
    assert_eq!(
        client.vin().expect("09 02").to_string(),
        "1DKTS03P0RN000303"
    );

    // The misfire monitor on the replayed crank signal (cylinder 3 dead): wait until it has
    // learned and counted enough cycles, then read its verdict with the tap command.
    let elm = client.transport_mut();
    let deadline = Instant::now() + Duration::from_secs(60);
    let verdict = loop {
        let reply = elm
            .command(b"OBKM", obd_wire::Duration::from_secs(2))
            .expect("OBKM");
        let mut probs = [0u16; 4];
        for line in reply.split(|b| *b == b'\r' || *b == b'\n') {
            if let Some(TapLine::Cylinder(c)) = parse_tap_line(line) {
                if (1..=4).contains(&c.cylinder) {
                    probs[usize::from(c.cylinder) - 1] = c.probability;
                }
            }
        }
        if probs[2] > 8_000 || Instant::now() > deadline {
            break probs;
        }
        std::thread::sleep(Duration::from_millis(500));
    };
    eprintln!("limiting probabilities (1/10000) by cylinder: {verdict:?}");
    let best = verdict
        .iter()
        .enumerate()
        .max_by_key(|(_, p)| **p)
        .map(|(i, _)| i + 1);
    assert_eq!(best, Some(3), "the monitor names cylinder 3: {verdict:?}");
    assert!(verdict[2] > 8_000, "and is sure of it: {verdict:?}");

    // The tap stream carries the cam line: the replayed table's crank teeth and its one cam
    // edge per engine cycle, in capture order on one time base.
    let link = elm.link_mut();
    link.write_all(b"OBKT\r").expect("write OBKT");
    let streamed = read_for(link, Duration::from_secs(3));
    link.write_all(b"\r").expect("stop the stream");
    let _ = read_to_prompt(link, Duration::from_secs(3));
    let lines: Vec<TapLine> = streamed
        .split(['\r', '\n', '>'])
        .filter_map(|l| parse_tap_line(l.as_bytes()))
        .collect();
    let times: Vec<u32> = lines
        .iter()
        .filter_map(|l| match *l {
            TapLine::Tooth { time_low, .. } | TapLine::Cam { time_low, .. } => Some(time_low),
            _ => None,
        })
        .collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "crank and cam lines in time order"
    );
    let cams: Vec<usize> = (0..lines.len())
        .filter(|&i| matches!(lines[i], TapLine::Cam { .. }))
        .collect();
    eprintln!(
        "OBKT: {} lines in 3 s, {} cam lines",
        lines.len(),
        cams.len()
    );
    assert!(cams.len() >= 3, "cam lines streamed: {streamed:?}");
    // Between two cam edges one engine cycle of a 36-1 wheel: 70 teeth, when nothing was
    // dropped in between (the crank counters are consecutive).
    for w in cams.windows(2) {
        let teeth: Vec<u16> = lines[w[0]..w[1]]
            .iter()
            .filter_map(|l| match *l {
                TapLine::Tooth { tooth, .. } => Some(tooth),
                _ => None,
            })
            .collect();
        let contiguous = teeth.windows(2).all(|p| p[1] == p[0].wrapping_add(1));
        if contiguous {
            assert_eq!(teeth.len(), 70, "teeth per engine cycle");
        }
    }
    let TapLine::Cam { edge: first, .. } = lines[cams[0]] else {
        unreachable!()
    };
    let TapLine::Cam { edge: last, .. } = lines[cams[cams.len() - 1]] else {
        unreachable!()
    };
    assert_eq!(
        usize::from(last.wrapping_sub(first)),
        cams.len() - 1,
        "no cam edge dropped"
    );

    // Line noise and an over-long line: `?`, and the dongle keeps answering.
    let noise = elm
        .command(b"\x01zz!!", obd_wire::Duration::from_secs(2))
        .unwrap_or_default();
    assert!(String::from_utf8_lossy(&noise).contains('?'));
    // (Written straight to the link: the driver itself refuses to send such a line.)
    let link = elm.link_mut();
    link.write_all(&[b'0'; 300])
        .and_then(|_| link.write_all(b"\r"))
        .expect("write");
    let r = read_to_prompt(link, Duration::from_secs(3));
    assert!(r.contains('?'), "over-long line: {r:?}");
    let r = elm.request(&[0x01, 0x00]).expect("still answering 01 00");
    eprintln!("01 00 after the noise: {r:?}");

    // The boot-time cost measurement on the semihosting console.

    let _ = qemu.0.kill();
    let mut console = String::new();
    if let Some(mut out) = qemu.0.stdout.take() {
        let _ = out.read_to_string(&mut console);
    }
    if let Some(line) = console.lines().find(|l| l.starts_with("obdkit-cost")) {
        eprintln!("{line}");
    }
}
