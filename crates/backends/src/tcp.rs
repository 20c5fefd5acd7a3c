//! TCP byte streams: WiFi ELM327 adapters (`192.168.0.10:35000` on most of them) and the
//! virtual dongle's TCP server. Reads are bounded like a serial port's: a read returns
//! within [`POLL_TIMEOUT`](crate::serial::POLL_TIMEOUT) with data or `Err(WouldBlock |
//! TimedOut)`; a closed peer reads as end of file.

use std::io;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use crate::serial::POLL_TIMEOUT;

/// Connect to `host:port` within `timeout` per resolved address and configure the socket
/// for request/reply traffic (no Nagle delay, bounded reads, bounded writes).
pub fn connect(host: &str, port: u16, timeout: Duration) -> io::Result<TcpStream> {
    let mut last = io::Error::new(io::ErrorKind::NotFound, "host has no address");
    for addr in (host, port).to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, timeout) {
            Ok(s) => {
                configure(&s)?;
                return Ok(s);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Configure an accepted or connected socket as [`connect`] does.
pub fn configure(s: &TcpStream) -> io::Result<()> {
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(POLL_TIMEOUT))?;
    s.set_write_timeout(Some(Duration::from_secs(2)))?;
    Ok(())
}
