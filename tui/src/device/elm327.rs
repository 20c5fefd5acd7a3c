//! ELM327 adapters (issue 5 item 2): WiFi over TCP (`elm327+tcp://HOST:PORT`) and USB /
//! Bluetooth serial (`elm327:/dev/ttyUSB0[@BAUD]`, baud searched in the ELM327 crate's order
//! when not given), each driven by `elm327::blocking::Elm327` as the J1979 transport under a
//! [`ServiceVehicle`].

use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use elm327::blocking::{Elm327, transport_error};
use elm327::host::baud::{BAUD_ORDER, PROBE, probe_answered};
use elm327::host::init::Config;

use std::path::Path;

use super::open::DeviceError;
use super::recording::Link;
use super::service_vehicle::ServiceVehicle;
use crate::vehicle::{Identity, Vehicle, VehicleError};

/// How long a read on the link may block before the driver looks at its deadlines.
const READ_POLL: Duration = Duration::from_millis(20);
/// Time allowed to reach a WiFi adapter.
const TCP_CONNECT: Duration = Duration::from_secs(5);

/// The battery voltage in an `AT RV` reply (`12.6V`).
pub fn parse_volts(reply: &[u8]) -> Option<f64> {
    let text = String::from_utf8_lossy(reply);
    text.split(|c: char| c.is_whitespace() || c == '>')
        .find_map(|t| t.strip_suffix(['V', 'v'])?.parse::<f64>().ok())
        .filter(|v| (0.0..40.0).contains(v))
}

/// Initialise the adapter on `link` (reset, protocol search, speed-ups) and wrap it.
fn start<L: Read + Write + Send + 'static>(
    link: L,
    device: &str,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let mut driver = Elm327::new(link, Config::default());
    let (adapter, protocol) = match driver.init() {
        Ok(s) => (s.identity.to_string(), s.protocol.description().to_string()),
        Err(e) => {
            let message = match transport_error(e) {
                obd_service::TransportError::NoResponse => {
                    VehicleError::NoResponse("the adapter found no protocol".into()).to_string()
                }
                t => VehicleError::Adapter(t.to_string()).to_string(),
            };
            return Err(DeviceError::Open(message));
        }
    };
    let battery_volts = driver
        .command(b"ATRV", obd_wire::Duration(1_000_000))
        .ok()
        .and_then(|r| parse_volts(&r));
    let (link, rec) = Link::open(driver, record, device, &protocol)?;
    Ok(Box::new(
        ServiceVehicle::new(
            link,
            Identity {
                adapter,
                battery_volts,
                protocol,
            },
        )
        .with_recorder(rec),
    ))
}

/// Open a WiFi ELM327.
pub fn open_tcp(
    host: &str,
    port: u16,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let addr = (host, port)
        .to_socket_addrs()
        .map_err(|e| DeviceError::Open(format!("{host}:{port}: {e}")))?
        .next()
        .ok_or_else(|| DeviceError::Open(format!("{host}: no address")))?;
    let stream = TcpStream::connect_timeout(&addr, TCP_CONNECT).map_err(|e| {
        DeviceError::Open(format!(
            "{host}:{port}: {e}. Is this machine on the adapter's WiFi?"
        ))
    })?;
    stream
        .set_read_timeout(Some(READ_POLL))
        .and_then(|()| stream.set_nodelay(true))
        .map_err(|e| DeviceError::Open(e.to_string()))?;
    start(stream, &format!("elm327+tcp://{host}:{port}"), record)
}

/// Try one baud rate: write the probe and read for up to 300 ms.
fn probe(port: &mut Box<dyn serialport::SerialPort>, baud: u32) -> bool {
    if port.set_baud_rate(baud).is_err() || port.write_all(PROBE).is_err() {
        return false;
    }
    let deadline = Instant::now() + Duration::from_millis(300);
    let mut got = Vec::new();
    let mut buf = [0u8; 64];
    while Instant::now() < deadline && got.len() < 512 {
        if let Ok(n) = port.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
            if probe_answered(&got) {
                return true;
            }
        }
    }
    false
}

/// Open an ELM327 on a serial port (USB, or Bluetooth SPP through its serial device).
pub fn open_serial(
    path: &str,
    baud: Option<u32>,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let mut port = serialport::new(path, baud.unwrap_or(BAUD_ORDER[0]))
        .timeout(READ_POLL)
        .open()
        .map_err(|e| DeviceError::Open(format!("{path}: {e}")))?;
    if baud.is_none() && !BAUD_ORDER.iter().any(|&b| probe(&mut port, b)) {
        return Err(DeviceError::Open(format!(
            "{path}: no ELM327 answered at any of {BAUD_ORDER:?} baud. Is it an OBD adapter, and powered by the car?"
        )));
    }
    start(port, &format!("elm327:{path}"), record)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn battery_reply() {
        assert_eq!(parse_volts(b"12.6V"), Some(12.6));
        assert_eq!(parse_volts(b"\r14.1V\r\r>"), Some(14.1));
        assert_eq!(parse_volts(b"?"), None);
        assert_eq!(parse_volts(b"ELM327 v1.5"), None);
        assert_eq!(parse_volts(b"99.9V"), None);
    }

    #[test]
    fn unreachable_adapters_are_clear_errors() {
        // A port nobody listens on (bound, then closed).
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let e = open_tcp("127.0.0.1", port, None).err().unwrap().to_string();
        assert!(e.contains(&format!("127.0.0.1:{port}")), "{e}");
        let e = open_serial("/dev/obdkit-no-such-port", None, None)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("/dev/obdkit-no-such-port"), "{e}");
    }
}
