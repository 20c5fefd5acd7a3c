//! Test harness: the ELM327 dongle interpreter (crates/elm327) served on a local TCP port, on a
//! test bus where one engine ECU (7E8, CAN 11/500) answers fixed single-frame J1979 replies.
#![allow(dead_code, missing_docs)]

use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::TcpListener;
use std::time::Duration as StdDuration;

use elm327::Protocol;
use elm327::dongle::{BusFault, Interpreter, ObdBus, RxFrame, TxFrame};
use elm327::tap::TapSource;
use obd_wire::{CanFrame, CanId, Duration, Instant};

struct Bus {
    answers: HashMap<Vec<u8>, Vec<u8>>,
    queue: Vec<(Instant, CanFrame)>,
}

impl TapSource for Bus {}

impl ObdBus for Bus {
    fn transmit(
        &mut self,
        protocol: Protocol,
        frame: TxFrame<'_>,
        now: Instant,
    ) -> Result<(), BusFault> {
        let TxFrame::Can(f) = frame else {
            return Ok(());
        };
        if protocol != Protocol::Can11_500 || f.id().raw() != 0x7DF {
            return Ok(());
        }
        let d = f.data();
        let len = (d[0] & 0x0F) as usize;
        let req = &d[1..1 + len.min(d.len() - 1)];
        // Several PIDs in one service 01 request: answer the ones known, in order.
        let answer = if req[0] == 1 && req.len() > 2 {
            let mut out = vec![0x41];
            for p in &req[1..] {
                if let Some(a) = self.answers.get(&vec![1, *p]) {
                    out.extend_from_slice(&a[1..]);
                }
            }
            (out.len() > 1).then_some(out)
        } else {
            self.answers.get(req).cloned()
        };
        if let Some(p) = answer.filter(|p| p.len() <= 7) {
            let mut b = vec![p.len() as u8];
            b.extend_from_slice(&p);
            b.resize(8, 0x55);
            let f = CanFrame::new(CanId::Standard(0x7E8), &b).unwrap();
            self.queue.push((now + Duration::from_millis(5), f));
        }
        Ok(())
    }
    fn init(&mut self, _p: Protocol, _now: Instant) -> Result<(), BusFault> {
        Err(BusFault::InitFailed)
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        Some(12_600)
    }
}

/// How the served adapter misbehaves.
#[derive(Clone, Copy, Default)]
pub struct Faults {
    /// From `.0` after the connection on, the adapter sends nothing for `.1`, then all it
    /// held back at once (the late answers included): a bus pause.
    pub pause: Option<(StdDuration, StdDuration)>,
    /// The adapter closes the connection this long after it was made (a WiFi adapter that
    /// drops its client), then accepts the next one.
    pub drop_after: Option<StdDuration>,
}

/// Serve one connection of the dongle interpreter on a free local port; returns the port.
pub fn serve() -> u16 {
    serve_with(Faults::default())
}

/// Serve connections of the dongle interpreter with `faults`, one after the other (a fresh
/// adapter each), on a free local port; returns the port.
pub fn serve_with(faults: Faults) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for _ in 0..if faults.drop_after.is_some() { 4 } else { 1 } {
            let Ok((sock, _)) = listener.accept() else {
                return;
            };
            serve_one(sock, faults);
        }
    });
    port
}

fn serve_one(mut sock: std::net::TcpStream, faults: Faults) {
    sock.set_read_timeout(Some(StdDuration::from_millis(2)))
        .unwrap();
    let mut answers: HashMap<Vec<u8>, Vec<u8>> = HashMap::new();
    answers.insert(vec![1, 0x00], vec![0x41, 0x00, 0x88, 0x18, 0x00, 0x00]);
    answers.insert(vec![1, 0x01], vec![0x41, 0x01, 0x81, 0x07, 0x01, 0x01]);
    answers.insert(vec![1, 0x05], vec![0x41, 0x05, 0x7B]);
    answers.insert(vec![1, 0x0C], vec![0x41, 0x0C, 0x1A, 0xF8]);
    answers.insert(vec![3], vec![0x43, 0x01, 0x03, 0x03]);
    let mut bus = Bus {
        answers,
        queue: Vec::new(),
    };
    let mut interp = Interpreter::new();
    let start = std::time::Instant::now();
    let now = || Instant(start.elapsed().as_micros() as u64);
    let mut buf = [0u8; 256];
    let mut held: Vec<u8> = Vec::new();
    loop {
        if faults.drop_after.is_some_and(|d| start.elapsed() >= d) {
            let _ = sock.shutdown(std::net::Shutdown::Both);
            return;
        }
        match sock.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => interp.receive(&buf[..n], now(), &mut bus),
            Err(_) => {}
        }
        let t = now();
        bus.queue.sort_by_key(|q| q.0);
        while bus.queue.first().is_some_and(|q| q.0 <= t) {
            let (_, f) = bus.queue.remove(0);
            interp.on_frame(RxFrame::Can(f), t, &mut bus);
        }
        interp.poll(t, &mut bus);
        let mut out = [0u8; 512];
        while interp.has_output() {
            let n = interp.read_output(&mut out);
            held.extend_from_slice(&out[..n]);
        }
        let paused = faults
            .pause
            .is_some_and(|(from, len)| (from..from + len).contains(&start.elapsed()));
        if !paused && !held.is_empty() {
            if sock.write_all(&held).is_err() {
                return;
            }
            held.clear();
        }
    }
}
