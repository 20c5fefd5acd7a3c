//! Serving the virtual dongle on a pseudo-terminal (any serial-port client opens the path
//! it prints) or on TCP (`127.0.0.1:35000`, the address WiFi ELM327 adapters use).

use std::io;
use std::net::{SocketAddr, TcpListener};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;

use super::dongle::{Control, DongleOptions, VirtualDongle};

/// A running virtual dongle.
pub struct DongleHandle {
    /// Where clients connect: the pseudo-terminal's path, or `host:port`.
    pub endpoint: String,
    /// The TCP address, for a TCP dongle.
    pub addr: Option<SocketAddr>,
    /// Stop / brown-out requests.
    pub control: Arc<Control>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

impl DongleHandle {
    /// Stop serving and wait for the server thread; its result.
    pub fn stop(mut self) -> io::Result<()> {
        self.control.stop.store(true, Ordering::SeqCst);
        self.join()
    }

    /// Simulate a supply brown-out (`LV RESET` and a reset of every setting).
    pub fn brown_out(&self) {
        self.control.brown_out.store(true, Ordering::SeqCst);
    }

    /// True once the server thread has ended (stopped, or failed: see [`Self::join`]).
    pub fn finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Wait for the server thread to end (after a stop or an error).
    pub fn join(&mut self) -> io::Result<()> {
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err(io::Error::other("dongle thread panicked"))),
            None => Ok(()),
        }
    }
}

impl Drop for DongleHandle {
    fn drop(&mut self) {
        self.control.stop.store(true, Ordering::SeqCst);
        let _ = self.join();
    }
}

/// Serve a virtual dongle on a new pseudo-terminal; the handle's `endpoint` is the path
/// a client opens (`/dev/pts/N`). The pseudo-terminal lives until the dongle stops.
#[cfg(unix)]
pub fn spawn_pty(opts: DongleOptions) -> io::Result<DongleHandle> {
    use crate::serial::SerialStream;
    use serialport::SerialPort;
    let (master, slave) = serialport::TTYPort::pair().map_err(io::Error::other)?;
    let path = slave
        .name()
        .ok_or_else(|| io::Error::other("pseudo-terminal has no path"))?;
    // The slave end stays open here too (no lock taken on it), so the pseudo-terminal
    // survives a client closing and reopening it.
    let control = Arc::new(Control::default());
    let c = control.clone();
    let p = path.clone();
    // Build the car (and drive it `driven_s`, which runs the crank model) before the port
    // is handed out, so that a client's first probe is answered at once.
    let mut dongle = VirtualDongle::new(opts);
    let thread = std::thread::Builder::new()
        .name("virtual-dongle-pty".into())
        .spawn(move || {
            let _keep_open = slave;
            let mut link = SerialStream::from_port(Box::new(master), &p);
            dongle.serve(&mut link, &c)
        })?;
    Ok(DongleHandle {
        endpoint: path,
        addr: None,
        control,
        thread: Some(thread),
    })
}

/// Pseudo-terminals exist only on Unix: elsewhere this fails with
/// `ErrorKind::Unsupported`, naming TCP ([`spawn_tcp`]) as the way to serve the dongle.
#[cfg(not(unix))]
pub fn spawn_pty(_opts: DongleOptions) -> io::Result<DongleHandle> {
    Err(io::Error::new(
        io::ErrorKind::Unsupported,
        "this operating system has no pseudo-terminals; serve the dongle on TCP (--tcp) instead",
    ))
}

/// Serve a virtual dongle on TCP at `addr` (port 0: any free port; see the handle's
/// `addr`). One client at a time, as a WiFi adapter; the dongle keeps its settings and
/// its car between connections.
pub fn spawn_tcp(addr: &str, opts: DongleOptions) -> io::Result<DongleHandle> {
    let listener = TcpListener::bind(addr)?;
    // As for the pty: the car is built and driven before the port is handed out.
    serve_tcp(listener, VirtualDongle::new(opts))
}

/// Serve `dongle` (any car, any clock: e.g. a `VirtualDongle::on_vehicle` on a virtual
/// clock for tests) on TCP at `addr`, as [`spawn_tcp`] does.
pub fn spawn_tcp_dongle(addr: &str, dongle: VirtualDongle) -> io::Result<DongleHandle> {
    serve_tcp(TcpListener::bind(addr)?, dongle)
}

fn serve_tcp(listener: TcpListener, mut dongle: VirtualDongle) -> io::Result<DongleHandle> {
    listener.set_nonblocking(true)?;
    let local = listener.local_addr()?;
    let control = Arc::new(Control::default());
    let c = control.clone();
    let thread = std::thread::Builder::new()
        .name("virtual-dongle-tcp".into())
        .spawn(move || {
            while !c.stop.load(Ordering::SeqCst) {
                match listener.accept() {
                    Ok((mut s, _)) => {
                        s.set_nonblocking(false)?;
                        crate::tcp::configure(&s)?;
                        // A client that breaks its connection ends only that session.
                        let _ = dongle.serve(&mut s, &c);
                    }
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                        std::thread::sleep(std::time::Duration::from_millis(5));
                    }
                    Err(e) => return Err(e),
                }
            }
            Ok(())
        })?;
    Ok(DongleHandle {
        endpoint: local.to_string(),
        addr: Some(local),
        control,
        thread: Some(thread),
    })
}
