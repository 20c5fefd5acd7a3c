//! Trace an ELM327 driver session against a TCP dongle: `cargo run -p backends --example trace_client -- PORT`.
use std::io::{Read, Write};
struct Log(std::net::TcpStream, std::time::Instant);
impl Read for Log {
    fn read(&mut self, b: &mut [u8]) -> std::io::Result<usize> {
        let r = self.0.read(b);
        if let Ok(n) = r {
            eprintln!(
                "{:>8.1?} < {:?}",
                self.1.elapsed(),
                String::from_utf8_lossy(&b[..n])
            );
        }
        r
    }
}
impl Write for Log {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        eprintln!(
            "{:>8.1?} > {:?}",
            self.1.elapsed(),
            String::from_utf8_lossy(b)
        );
        self.0.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}
fn main() {
    let port: u16 = std::env::args().nth(1).unwrap().parse().unwrap();
    let s = backends::tcp::connect("127.0.0.1", port, std::time::Duration::from_secs(2)).unwrap();
    let mut elm =
        elm327::blocking::Elm327::new(Log(s, std::time::Instant::now()), Default::default());
    println!("{:?}", elm.init());
    println!(
        "{:?}",
        obd_service::Transport::request(&mut elm, &[1, 0x0c])
    );
}
