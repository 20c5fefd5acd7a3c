//! The ELM327 J1979 transport over a byte stream: the `elm327` crate's blocking driver
//! ([`elm327::blocking::Elm327`], which implements `obd_service::Transport`) opened on a
//! serial port (USB, Bluetooth SPP `/dev/rfcomm0`, a pseudo-terminal) with the automatic
//! baud search, or on a TCP socket (WiFi adapters).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration as StdDuration, Instant as StdInstant};

use elm327::blocking::{DriverError, Elm327, ProgressSink, transport_error};
use elm327::host::Config;
use elm327::host::baud::{BAUD_ORDER, PROBE, probe_answered, search_baud};

use crate::open_error::OpenError;
use crate::protocol_cache::ProtocolCache;
use crate::serial::SerialStream;

/// What a connect may use besides the init settings.
#[derive(Debug, Default)]
pub struct ConnectOptions {
    /// Remember the protocol per adapter and port ([`ProtocolCache`]): tried first, stored
    /// after a connect that found it by search.
    pub cache: Option<ProtocolCache>,
    /// Where the init reports what it is trying.
    pub progress: Option<ProgressSink>,
}

/// How long the baud search waits for a probe's reply at one rate.
pub const PROBE_WINDOW: StdDuration = StdDuration::from_millis(400);
/// How long a TCP connect may take.
pub const TCP_CONNECT_TIMEOUT: StdDuration = StdDuration::from_secs(5);

/// Write the baud probe and read what comes back for up to [`PROBE_WINDOW`] (less once a
/// prompt arrived and the line went quiet).
fn probe<L: Read + Write>(link: &mut L) -> Result<bool, OpenError> {
    link.write_all(PROBE)
        .and_then(|_| link.flush())
        .map_err(|e| OpenError::Io(e.to_string()))?;
    let start = StdInstant::now();
    let mut got: Vec<u8> = Vec::new();
    let mut last = start;
    let mut buf = [0u8; 256];
    while start.elapsed() < PROBE_WINDOW {
        if got.contains(&b'>') && last.elapsed() > StdDuration::from_millis(60) {
            break;
        }
        match link.read(&mut buf) {
            Ok(0) => return Err(OpenError::Io("adapter closed the link".into())),
            Ok(n) => {
                got.extend_from_slice(&buf[..n]);
                last = StdInstant::now();
                if got.len() > 4096 {
                    break;
                }
            }
            Err(e) if elm327::blocking::is_idle(e.kind()) => {}
            Err(e) => return Err(OpenError::Io(e.to_string())),
        }
    }
    Ok(probe_answered(&got))
}

/// Find the adapter's baud rate: each rate of [`BAUD_ORDER`] in turn (ELM327 data sheet
/// "Setting the baud rate"; clones ship at 38400 or 9600, fast ones at 115200 and up).
pub fn find_baud(port: &mut SerialStream) -> Result<u32, OpenError> {
    let mut failure: Option<OpenError> = None;
    let found = search_baud(|b| {
        if failure.is_some() || port.set_baud(b).is_err() {
            return false;
        }
        let _ = port.discard_buffers();
        match probe(port) {
            Ok(ok) => ok,
            Err(e) => {
                failure = Some(e);
                false
            }
        }
    });
    match (found, failure) {
        (Some(b), _) => Ok(b),
        (None, Some(e)) => Err(e),
        (None, None) => Err(OpenError::NoAdapter(format!(
            "{}: no ELM327 answered at {:?} baud",
            port.path(),
            BAUD_ORDER
        ))),
    }
}

/// Reset and initialise the adapter (ATZ, settings, protocol search, speed-up detection).
pub fn initialise<L: Read + Write>(driver: Elm327<L>) -> Result<Elm327<L>, OpenError> {
    initialise_with(driver, "", ConnectOptions::default())
}

/// [`initialise`] for the adapter on `port`, with `options`: the protocol remembered for
/// this port is tried first when the adapter's identity is the same, and the protocol
/// found is remembered.
pub fn initialise_with<L: Read + Write>(
    driver: Elm327<L>,
    port: &str,
    options: ConnectOptions,
) -> Result<Elm327<L>, OpenError> {
    initialise_keeping(driver, port, options).map_err(|(e, _)| e)
}

/// [`initialise_with`], the driver handed back with the error (to try SAE J1939 on it,
/// [`crate::elm327_j1939`]).
pub fn initialise_keeping<L: Read + Write>(
    mut driver: Elm327<L>,
    port: &str,
    options: ConnectOptions,
) -> Result<Elm327<L>, (OpenError, Box<Elm327<L>>)> {
    let remembered = options.cache.as_ref().and_then(|c| c.lookup(port));
    if let Some(e) = &remembered {
        driver.prefer_protocol(&e.identity, e.protocol);
    }
    if let Some(p) = options.progress {
        driver.set_progress(p);
    }
    match driver.init() {
        Ok(s) => {
            let (identity, protocol) = (s.identity.to_string(), s.protocol);
            let same = remembered
                .as_ref()
                .is_some_and(|e| e.identity == identity && e.protocol == protocol);
            if let Some(c) = options.cache.as_ref().filter(|_| !same) {
                // A speed-up only: a cache that cannot be written costs the next connect
                // a search, nothing else.
                let _ = c.store(port, &identity, protocol);
            }
            Ok(driver)
        }
        Err(e @ DriverError::Init(elm327::host::InitError::NoAdapter)) => Err((
            OpenError::NoAdapter(format!("no ELM327 identity after ATZ ({e:?})")),
            Box::new(driver),
        )),
        Err(DriverError::Disconnected) => {
            Err((OpenError::NoAdapter("link closed".into()), Box::new(driver)))
        }
        Err(e) => Err((OpenError::Vehicle(transport_error(e)), Box::new(driver))),
    }
}

/// An ELM327 on serial port `path`: at `baud` if given, else found by [`find_baud`];
/// initialised with `cfg`.
pub fn open_serial(
    path: &str,
    baud: Option<u32>,
    cfg: Config,
) -> Result<Elm327<SerialStream>, OpenError> {
    open_serial_with(path, baud, cfg, ConnectOptions::default())
}

/// [`open_serial`] with a protocol cache and progress reports.
pub fn open_serial_with(
    path: &str,
    baud: Option<u32>,
    cfg: Config,
    options: ConnectOptions,
) -> Result<Elm327<SerialStream>, OpenError> {
    initialise_with(Elm327::new(connect_serial(path, baud)?, cfg), path, options)
}

/// The serial port `path` at `baud`, or at the rate [`find_baud`] finds.
pub fn connect_serial(path: &str, baud: Option<u32>) -> Result<SerialStream, OpenError> {
    let mut port = SerialStream::open(path, baud.unwrap_or(BAUD_ORDER[0]))?;
    if baud.is_none() {
        find_baud(&mut port)?;
    }
    Ok(port)
}

/// An ELM327 at `host:port` (WiFi adapter, the virtual dongle), initialised with `cfg`.
pub fn open_tcp(host: &str, port: u16, cfg: Config) -> Result<Elm327<TcpStream>, OpenError> {
    open_tcp_with(host, port, cfg, ConnectOptions::default())
}

/// [`open_tcp`] with a protocol cache and progress reports.
pub fn open_tcp_with(
    host: &str,
    port: u16,
    cfg: Config,
    options: ConnectOptions,
) -> Result<Elm327<TcpStream>, OpenError> {
    let s = connect_tcp(host, port)?;
    initialise_with(Elm327::new(s, cfg), &format!("{host}:{port}"), options)
}

/// The TCP connection to an adapter at `host:port`.
pub fn connect_tcp(host: &str, port: u16) -> Result<TcpStream, OpenError> {
    crate::tcp::connect(host, port, TCP_CONNECT_TIMEOUT).map_err(|e| match e.kind() {
        std::io::ErrorKind::ConnectionRefused | std::io::ErrorKind::TimedOut => {
            OpenError::NoAdapter(format!("{host}:{port}: {e}"))
        }
        _ => OpenError::Io(format!("{host}:{port}: {e}")),
    })
}
