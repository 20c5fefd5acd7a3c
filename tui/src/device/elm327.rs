//! ELM327 adapters: WiFi over TCP (`elm327+tcp://HOST:PORT`), USB /
//! Bluetooth serial (`elm327:/dev/ttyUSB0[@BAUD]`, baud searched in the ELM327 crate's order
//! when not given) and Bluetooth LE (`ble:NAME|ADDRESS`, builds with the feature `ble`), each driven by `elm327::blocking::Elm327` as the J1979 transport under a
//! [`ServiceVehicle`].

use std::io::{Read, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use backends::elm327_transport::ConnectOptions;
use backends::protocol_cache::ProtocolCache;
use elm327::blocking::ProgressSink;

use elm327::blocking::Elm327;
use elm327::host::init::Config;

use super::open::{DeviceError, open_error};
use super::recording::Link;
use super::service_vehicle::ServiceVehicle;
use crate::vehicle::{Identity, Vehicle};

static PROGRESS_TO_STDERR: AtomicBool = AtomicBool::new(false);

/// Print what the adapter's connect is trying on stderr (`obdkit: ...` lines): set by the
/// headless commands, whose stdout is data; the terminal UI shows its own status instead.
pub fn set_progress_to_stderr(on: bool) {
    PROGRESS_TO_STDERR.store(on, Ordering::Relaxed);
}

/// The connect options every ELM327 open uses: the protocol cache of the user's cache
/// directory (`backends::protocol_cache`, `$OBDKIT_PROTOCOL_CACHE` to move or disable it)
/// and, for headless commands, progress on stderr.
fn connect_options() -> ConnectOptions {
    ConnectOptions {
        cache: ProtocolCache::from_env(),
        progress: PROGRESS_TO_STDERR
            .load(Ordering::Relaxed)
            .then(|| ProgressSink(Box::new(|line: &str| eprintln!("obdkit: {line}")))),
    }
}

/// A battery voltage a vehicle's supply can have (under 40 V), from elm327's `AT RV` read.
fn supply_volts(millivolts: Option<u32>) -> Option<f64> {
    millivolts
        .map(|mv| f64::from(mv) / 1000.0)
        .filter(|v| *v < 40.0)
}

/// Read identity and battery voltage off an initialised adapter and wrap it.
fn finish<L: Read + Write + Send + 'static>(
    mut driver: Elm327<L>,
    device: &str,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let (adapter, protocol) = driver
        .session()
        .map(|s| (s.identity.to_string(), s.protocol.description().to_string()))
        .unwrap_or_else(|| ("ELM327".into(), "unknown".into()));
    let battery_volts = driver
        .read_voltage(obd_wire::Duration(1_000_000))
        .ok()
        .and_then(supply_volts);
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

/// The adapter initialised: J1979 on an OBD-II vehicle ([`finish`]), or a J1939 truck on
/// protocol A when no OBD-II protocol answered (`backends::elm327_j1939`; the truck's
/// session is not recorded, as on the direct CAN path).
fn open_driver<L: Read + Write + Send + 'static>(
    driver: Elm327<L>,
    port: &str,
    device: &str,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let opened = backends::elm327_j1939::initialise_or_j1939(driver, port, connect_options())
        .map_err(|e| open_error(device, e))?;
    vehicle_of(opened, device, record)
}

/// The vehicle an initialised adapter reaches: an OBD-II one ([`finish`]) or a J1939 truck.
fn vehicle_of<L: Read + Write + Send + 'static>(
    opened: backends::elm327_j1939::ElmOpened<L>,
    device: &str,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    use backends::elm327_j1939::ElmOpened;
    match opened {
        ElmOpened::Obd(d) => finish(*d, device, record),
        ElmOpened::J1939(session) => Ok(Box::new(super::truck::TruckVehicle::new(
            crate::truck::Truck::new(crate::truck::ElmTruck::new(*session)),
            format!("ELM327 on SAE J1939, protocol A ({device}, detected)"),
        ))),
    }
}

/// Open a WiFi ELM327 (connect, reset, protocol search; protocol A when the OBD-II
/// protocols find nothing).
pub fn open_tcp(
    host: &str,
    port: u16,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let device = format!("elm327+tcp://{host}:{port}");
    let s =
        backends::elm327_transport::connect_tcp(host, port).map_err(|e| open_error(&device, e))?;
    open_driver(
        Elm327::new(s, Config::default()),
        &format!("{host}:{port}"),
        &device,
        record,
    )
}

/// Open an ELM327 on a serial port (USB, or Bluetooth SPP through its serial device); the
/// baud rate is searched when not given (`backends::elm327_transport::connect_serial`);
/// protocol A when the OBD-II protocols find nothing, as [`open_tcp`].
pub fn open_serial(
    path: &str,
    baud: Option<u32>,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    let device = format!("elm327:{path}");
    let port = backends::elm327_transport::connect_serial(path, baud)
        .map_err(|e| open_error(&device, e))?;
    open_driver(Elm327::new(port, Config::default()), path, &device, record)
}

/// Open a Bluetooth LE ELM327 (`backends::ble::open_or_j1939`: scan, connect, GATT layout,
/// reset, protocol search; protocol A when the OBD-II protocols find nothing, as
/// [`open_tcp`]); a build without the feature `ble` answers "not supported here".
pub fn open_ble(target: &str, record: Option<&Path>) -> Result<Box<dyn Vehicle>, DeviceError> {
    let device = format!("ble:{target}");
    let opened = backends::ble::open_or_j1939(target, Config::default(), connect_options())
        .map_err(|e| open_error(&device, e))?;
    vehicle_of(opened, &device, record)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn battery_voltage_is_a_vehicle_supply() {
        assert_eq!(supply_volts(Some(12_600)), Some(12.6));
        assert_eq!(supply_volts(Some(14_100)), Some(14.1));
        assert_eq!(supply_volts(None), None);
        assert_eq!(supply_volts(Some(99_900)), None);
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
