//! The obdkit dongle's crank tap over its ELM327 link (`elm327::tap`): the host sends `OBKT`
//! and reads edge lines until it sends any character: `T tttttttt nnnn` crank teeth,
//! `C tttttttt nnnn` cam edges and `I tttttttt c` igniter pulses (time in µs, low 32 bits,
//! one time base for all three). Lines that are none of these (the echo, `BUFFER FULL`,
//! `M` monitor lines, garbage) are counted and skipped, never trusted.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use elm327::tap::{TapCommand, TapLine, parse_tap_line};

use super::source::{MisfireSource, Teeth};
use crate::vehicle::Vehicle;

/// Longest line kept; a longer run without a line end is garbage and dropped.
pub const MAX_LINE: usize = 64;
/// Most bytes read per poll (a 36-1 wheel at 6000 rpm gives about 3 600 teeth per second,
/// 16 bytes each: about 6 kB per 100 ms poll).
pub const MAX_READ_PER_POLL: usize = 64 * 1024;

/// A tap stream on a byte link.
pub struct TapStream<L: Read + Write + Send> {
    link: L,
    name: String,
    started: bool,
    line: Vec<u8>,
    skipped: u64,
    overflowed: bool,
}

impl<L: Read + Write + Send> TapStream<L> {
    /// A tap on `link` (already open; reads must time out quickly), named `name`.
    pub fn new(link: L, name: String) -> Self {
        TapStream {
            link,
            name,
            started: false,
            line: Vec::new(),
            skipped: 0,
            overflowed: false,
        }
    }

    /// Lines that were not edge lines.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Split `bytes` into lines and parse the edge lines (`T`, `C`, `I`), in stream order.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<TapLine>) {
        for &b in bytes {
            if b == b'\r' || b == b'\n' || b == b'>' {
                if !self.line.is_empty() {
                    match parse_tap_line(&self.line) {
                        Some(
                            l @ (TapLine::Tooth { .. }
                            | TapLine::Cam { .. }
                            | TapLine::Ignition { .. }),
                        ) => out.push(l),
                        _ => {
                            self.skipped += 1;
                            if self.line.starts_with(b"BUFFER FULL") {
                                self.overflowed = true;
                            }
                        }
                    }
                }
                self.line.clear();
            } else if self.line.len() < MAX_LINE {
                self.line.push(b);
            } else {
                self.skipped += 1;
                self.line.clear();
            }
        }
    }
}

impl<L: Read + Write + Send> MisfireSource for TapStream<L> {
    fn describe(&self) -> String {
        format!("dongle crank tap on {}", self.name)
    }

    fn poll(
        &mut self,
        _vehicle: Option<&mut (dyn Vehicle + 'static)>,
        _now: Instant,
    ) -> Result<Teeth, String> {
        if self.overflowed {
            return Err(
                "the dongle's tap buffer overflowed (BUFFER FULL): the stream stopped; reconnect"
                    .into(),
            );
        }
        if !self.started {
            let cmd = format!("{}\r", TapCommand::StreamTeeth.encode());
            self.link
                .write_all(cmd.as_bytes())
                .and_then(|()| self.link.flush())
                .map_err(|e| format!("{}: {e}", self.name))?;
            self.started = true;
        }
        let mut out = Vec::new();
        let mut buf = [0u8; 4096];
        let mut total = 0;
        while total < MAX_READ_PER_POLL {
            match self.link.read(&mut buf) {
                Ok(0) => return Err(format!("{}: the link closed", self.name)),
                Ok(n) => {
                    total += n;
                    let chunk = buf[..n].to_vec();
                    self.feed(&chunk, &mut out);
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(format!("{}: {e}", self.name)),
            }
        }
        Ok(Teeth::Tap(out))
    }
}

impl<L: Read + Write + Send> Drop for TapStream<L> {
    fn drop(&mut self) {
        // Any character stops the stream (elm327::tap).
        if self.started {
            let _ = self.link.write_all(b"\r");
        }
    }
}

/// Open the tap on a WiFi dongle (`HOST:PORT`).
pub fn open_tcp(host: &str, port: u16) -> Result<TapStream<TcpStream>, String> {
    let addr = (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("{host}:{port}: {e}"))?
        .next()
        .ok_or_else(|| format!("{host}: no address"))?;
    let s = TcpStream::connect_timeout(&addr, Duration::from_secs(5))
        .map_err(|e| format!("{host}:{port}: {e}"))?;
    s.set_read_timeout(Some(Duration::from_millis(5)))
        .map_err(|e| e.to_string())?;
    Ok(TapStream::new(s, format!("{host}:{port}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// A link that replies with fixed bytes, then times out, and records what was written.
    struct Link {
        rx: Cursor<Vec<u8>>,
        tx: Vec<u8>,
    }
    impl Read for Link {
        fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> {
            match self.rx.read(b)? {
                0 => Err(ErrorKind::WouldBlock.into()),
                n => Ok(n),
            }
        }
    }
    impl Write for Link {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.tx.extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn sends_obkt_and_parses_tooth_lines_skipping_garbage() {
        let rx = b"OBKT\rT 000003E8 0001\r\nT 000007D0 0002\rgarbage\r\xff\xfe\rT 1 2\r\
C 000007D8 0005\rI 000007E0 3\rI 000007E0 0\rM 1 0000 00000000\r"
            .to_vec();
        let mut t = TapStream::new(
            Link {
                rx: Cursor::new(rx),
                tx: Vec::new(),
            },
            "test".into(),
        );
        let got = t.poll(None, Instant::now()).unwrap();
        assert_eq!(
            got,
            Teeth::Tap(vec![
                TapLine::Tooth {
                    time_low: 1000,
                    tooth: 1
                },
                TapLine::Tooth {
                    time_low: 2000,
                    tooth: 2
                },
                TapLine::Cam {
                    time_low: 2008,
                    edge: 5
                },
                TapLine::Ignition {
                    time_low: 2016,
                    cylinder: 3
                },
            ])
        );
        // The echo, garbage, the bad bytes, the short tooth line, cylinder 0 and the
        // monitor line.
        assert_eq!(t.skipped(), 6);
        assert_eq!(t.link.tx, b"OBKT\r");
        // Only one OBKT, however often it is polled.
        t.poll(None, Instant::now()).unwrap();
        assert_eq!(t.link.tx, b"OBKT\r");
    }

    #[test]
    fn lines_split_across_reads_are_joined() {
        let mut t = TapStream::new(
            Link {
                rx: Cursor::new(Vec::new()),
                tx: Vec::new(),
            },
            "x".into(),
        );
        let mut out = Vec::new();
        t.feed(b"T 0000", &mut out);
        t.feed(b"0010 000A\r", &mut out);
        assert_eq!(
            out,
            vec![TapLine::Tooth {
                time_low: 16,
                tooth: 10
            }]
        );
    }

    #[test]
    fn buffer_full_is_reported() {
        let mut t = TapStream::new(
            Link {
                rx: Cursor::new(b"T 00000001 0000\rBUFFER FULL\r".to_vec()),
                tx: Vec::new(),
            },
            "x".into(),
        );
        t.poll(None, Instant::now()).unwrap();
        let e = t.poll(None, Instant::now()).unwrap_err();
        assert!(e.contains("BUFFER FULL"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..512)) {
            let mut t = TapStream::new(
                Link { rx: Cursor::new(bytes), tx: Vec::new() },
                "x".into(),
            );
            let _ = t.poll(None, Instant::now());
            proptest::prop_assert!(t.line.len() <= MAX_LINE);
        }
    }
}
