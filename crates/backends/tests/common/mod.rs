//! Shared test helpers: a serialising lock for pseudo-terminal pairs and a TCP proxy that
//! misbehaves on cue (pulls the cable mid-reply, or sends a reply that never ends).
#![allow(dead_code)]

pub mod kline_peer;
pub mod slcan_peer;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Mutex;
use std::time::Duration;

/// `serialport::TTYPort::pair()` is not thread-safe (ptsname): tests that make a pair hold
/// this lock while they do.
pub static PTY_LOCK: Mutex<()> = Mutex::new(());

/// True (with the reason printed) where the OS has no pseudo-terminals: the calling test
/// `test` then returns early as skipped.
pub fn skip_without_ptys(test: &str) -> bool {
    if cfg!(unix) {
        return false;
    }
    eprintln!("SKIPPED {test}: this OS has no pseudo-terminals");
    true
}

/// One end of a pseudo-terminal pair.
pub type Port = Box<dyn serialport::SerialPort>;

/// A new pseudo-terminal pair (master, slave) and the slave's path, made under
/// [`PTY_LOCK`]; `None` (the reason printed) where the OS has none.
pub fn pty_pair(test: &str) -> Option<(Port, Port, String)> {
    if skip_without_ptys(test) {
        return None;
    }
    #[cfg(unix)]
    {
        let (master, slave) = {
            let _g = PTY_LOCK.lock().unwrap();
            serialport::TTYPort::pair().unwrap()
        };
        let path = serialport::SerialPort::name(&slave).unwrap();
        Some((Box::new(master), Box::new(slave), path))
    }
    #[cfg(not(unix))]
    None
}

/// What the proxy does once the client has sent a line containing the trigger text.
#[derive(Clone, Copy, Debug)]
pub enum Misbehave {
    /// Forward this many reply bytes, then close both connections.
    CutAfter(usize),
    /// Drop the real reply and send this line forever, without a prompt.
    Babble(&'static str),
}

/// Forward one client connection to `upstream` until the client sends `trigger`.
pub fn proxy(upstream: SocketAddr, trigger: &'static str, what: Misbehave) -> SocketAddr {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap();
    std::thread::spawn(move || {
        let (mut client, _) = l.accept().unwrap();
        let mut up = TcpStream::connect(upstream).unwrap();
        client
            .set_read_timeout(Some(Duration::from_millis(1)))
            .unwrap();
        up.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
        let mut sent: Vec<u8> = Vec::new();
        let mut triggered = false;
        let mut forwarded_after = 0usize;
        let mut buf = [0u8; 512];
        let start = std::time::Instant::now();
        // Bounded: a proxy never outlives its test by much.
        while start.elapsed() < Duration::from_secs(30) {
            match client.read(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    sent.extend_from_slice(&buf[..n]);
                    if !triggered && String::from_utf8_lossy(&sent).contains(trigger) {
                        triggered = true;
                    }
                    if up.write_all(&buf[..n]).is_err() {
                        return;
                    }
                }
                Err(_) => {}
            }
            if let (true, Misbehave::Babble(line)) = (triggered, what) {
                let _ = up.read(&mut buf);
                if client.write_all(line.as_bytes()).is_err() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            match up.read(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    let mut n = n;
                    if let (true, Misbehave::CutAfter(limit)) = (triggered, what) {
                        n = n.min(limit - forwarded_after);
                        forwarded_after += n;
                    }
                    if client.write_all(&buf[..n]).is_err() {
                        return;
                    }
                    if let Misbehave::CutAfter(limit) = what {
                        if triggered && forwarded_after >= limit {
                            let _ = client.shutdown(std::net::Shutdown::Both);
                            return;
                        }
                    }
                }
                Err(_) => {}
            }
        }
    });
    addr
}
