//! Bluetooth LE ELM327 adapters (`ble:NAME` or `ble:ADDRESS`): the adapter found by a scan,
//! connected, its GATT layout chosen from `obd_ble::layout::LAYOUTS`, notifications enabled,
//! and the ELM327 driver run over `obd_ble::link::GattLink` where a serial port or TCP
//! socket goes ([`open_gatt`]: initialised as [`crate::elm327_transport`] does).
//!
//! The host Bluetooth stack is btleplug behind the cargo feature `ble` (BlueZ over D-Bus on
//! Linux: building it needs libdbus-1-dev and pkg-config). Without the feature [`open`]
//! returns [`OpenError::Unsupported`] with [`NO_BLE_SUPPORT`] and nothing is scanned.

use std::boxed::Box;

use elm327::blocking::Elm327;
use elm327::host::Config;
use obd_ble::AttMtu;
use obd_ble::link::{GattLink, GattPeer};

use crate::elm327_transport::{ConnectOptions, initialise_with};
use crate::open_error::OpenError;

#[cfg(feature = "ble")]
mod host;

/// Why `ble:` cannot be opened by a build without the feature.
pub const NO_BLE_SUPPORT: &str = "this obdkit was built without Bluetooth LE support \
     (rebuild with `--features ble`; on Linux that needs libdbus-1-dev and pkg-config); \
     a Bluetooth Classic (SPP) adapter works as elm327:/dev/rfcomm0 or elm327:COM5";

/// Whether this build can open `ble:` devices.
pub const SUPPORTED: bool = cfg!(feature = "ble");

/// The GATT peer of an opened adapter (the host stack's, boxed).
pub type BlePeer = Box<dyn GattPeer + Send>;

/// The byte stream the driver reads on a BLE adapter.
pub type BleLink = GattLink<BlePeer>;

/// How long a scan looks for the named adapter.
pub const SCAN_TIME: std::time::Duration = std::time::Duration::from_secs(8);
/// How long connecting and service discovery may take each.
pub const CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);
/// How long one write may wait for its acknowledgement.
pub const WRITE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(2);

/// What `ble:` names: a Bluetooth device address (`AA:BB:CC:DD:EE:FF`, any case), or the
/// name the adapter advertises (`OBDII`, `IOS-Vlink`, `VEEPEAK`), or on macOS the
/// peripheral identifier CoreBluetooth gives (matched against the device's id).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BleTarget {
    /// A 48-bit device address, upper case.
    Address(String),
    /// An advertised name or a platform peripheral id.
    Name(String),
}

impl BleTarget {
    /// `AA:BB:CC:DD:EE:FF` (or with `-`) is an address; anything else a name.
    pub fn parse(s: &str) -> BleTarget {
        let parts: Vec<&str> = s.split([':', '-']).collect();
        if parts.len() == 6
            && parts
                .iter()
                .all(|p| p.len() == 2 && p.chars().all(|c| c.is_ascii_hexdigit()))
        {
            BleTarget::Address(parts.join(":").to_ascii_uppercase())
        } else {
            BleTarget::Name(s.to_string())
        }
    }

    /// Whether a device with this advertised `name`, `address` and platform `id` is the one.
    pub fn matches(&self, name: Option<&str>, address: &str, id: &str) -> bool {
        match self {
            BleTarget::Address(a) => a.eq_ignore_ascii_case(address),
            BleTarget::Name(n) => {
                name.is_some_and(|x| x.trim().eq_ignore_ascii_case(n.trim()))
                    || n.eq_ignore_ascii_case(id)
            }
        }
    }
}

/// A Bluetooth LE device seen by a scan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BleDevice {
    /// The advertised name, if any.
    pub name: Option<String>,
    /// Its address (on macOS, which hides addresses, the peripheral id).
    pub address: String,
    /// It advertises one of the known OBD adapter services.
    pub known_service: bool,
}

impl BleDevice {
    /// Whether it looks like an OBD adapter: a known service advertised, or a name the
    /// usual adapters advertise (`OBD`, `ELM`, `Vlink`, `Vgate`, `iCar`, `Veepeak`, ...).
    pub fn looks_like_obd(&self) -> bool {
        const NAMES: &[&str] = &[
            "OBD", "ELM", "VLINK", "V-LINK", "VGATE", "ICAR", "VEEPEAK", "KONNWEI", "CARISTA",
        ];
        self.known_service
            || self.name.as_deref().is_some_and(|n| {
                let n = n.to_ascii_uppercase();
                NAMES.iter().any(|k| n.contains(k))
            })
    }

    /// The `ble:` target that opens it: the name when it has one (stable on every OS),
    /// else the address.
    pub fn target(&self) -> String {
        self.name
            .clone()
            .filter(|n| !n.trim().is_empty())
            .unwrap_or_else(|| self.address.clone())
    }
}

/// The ELM327 driver over `peer` (a connected GATT peer with notifications on) at `mtu`,
/// initialised as on a serial port ([`initialise_with`]: reset, settings, protocol search,
/// the protocol cache under the name `port`).
pub fn open_gatt<P: GattPeer>(
    peer: P,
    mtu: AttMtu,
    cfg: Config,
    port: &str,
    options: ConnectOptions,
) -> Result<Elm327<GattLink<P>>, OpenError> {
    initialise_with(Elm327::new(GattLink::new(peer, mtu), cfg), port, options)
}

/// [`open_gatt`], or the adapter on protocol A when no OBD-II protocol answered and the bus
/// carries J1939 frames ([`crate::elm327_j1939::initialise_or_j1939`]): a Bluetooth LE
/// ELM327 on a truck, as on a serial port or WiFi.
pub fn open_gatt_or_j1939<P: GattPeer>(
    peer: P,
    mtu: AttMtu,
    cfg: Config,
    port: &str,
    options: ConnectOptions,
) -> Result<crate::elm327_j1939::ElmOpened<GattLink<P>>, OpenError> {
    crate::elm327_j1939::initialise_or_j1939(
        Elm327::new(GattLink::new(peer, mtu), cfg),
        port,
        options,
    )
}

/// Open the BLE adapter `target` names as [`open`] does, trying protocol A (SAE J1939) when
/// the OBD-II protocols find nothing ([`open_gatt_or_j1939`]).
pub fn open_or_j1939(
    target: &str,
    cfg: Config,
    options: ConnectOptions,
) -> Result<crate::elm327_j1939::ElmOpened<BleLink>, OpenError> {
    let (peer, mtu) = connect(&BleTarget::parse(target))?;
    open_gatt_or_j1939(peer, mtu, cfg, &format!("ble:{target}"), options)
}

/// Open the BLE adapter `target` names (scan, connect, choose the layout, enable
/// notifications) and initialise the ELM327 on it.
pub fn open(
    target: &str,
    cfg: Config,
    options: ConnectOptions,
) -> Result<Elm327<BleLink>, OpenError> {
    let (peer, mtu) = connect(&BleTarget::parse(target))?;
    open_gatt(peer, mtu, cfg, &format!("ble:{target}"), options)
}

/// Scan, connect and set up the GATT peer of `target`.
#[cfg(feature = "ble")]
pub fn connect(target: &BleTarget) -> Result<(BlePeer, AttMtu), OpenError> {
    host::connect(target)
}

/// Without the feature: [`OpenError::Unsupported`] with [`NO_BLE_SUPPORT`].
#[cfg(not(feature = "ble"))]
pub fn connect(_target: &BleTarget) -> Result<(BlePeer, AttMtu), OpenError> {
    Err(OpenError::Unsupported(NO_BLE_SUPPORT.into()))
}

/// Whether the host has a Bluetooth adapter this build can use (false without the feature).
pub fn adapter_present() -> bool {
    #[cfg(feature = "ble")]
    {
        host::adapter_present()
    }
    #[cfg(not(feature = "ble"))]
    {
        false
    }
}

/// The Bluetooth LE devices a scan of `time` sees (an error without the feature or without
/// an adapter).
pub fn scan(time: std::time::Duration) -> Result<Vec<BleDevice>, OpenError> {
    #[cfg(feature = "ble")]
    {
        host::scan(time)
    }
    #[cfg(not(feature = "ble"))]
    {
        let _ = time;
        Err(OpenError::Unsupported(NO_BLE_SUPPORT.into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_are_addresses_or_names() {
        assert_eq!(
            BleTarget::parse("aa:bb:cc:00:11:22"),
            BleTarget::Address("AA:BB:CC:00:11:22".into())
        );
        assert_eq!(
            BleTarget::parse("AA-BB-CC-00-11-22"),
            BleTarget::Address("AA:BB:CC:00:11:22".into())
        );
        assert_eq!(BleTarget::parse("OBDII"), BleTarget::Name("OBDII".into()));
        assert_eq!(
            BleTarget::parse("AA:BB:CC:00:11"),
            BleTarget::Name("AA:BB:CC:00:11".into())
        );
        let a = BleTarget::parse("aa:bb:cc:00:11:22");
        assert!(a.matches(None, "AA:BB:CC:00:11:22", "hci0/dev_AA_BB"));
        assert!(!a.matches(Some("aa:bb:cc:00:11:22"), "00:00:00:00:00:00", ""));
        let n = BleTarget::parse("ios-vlink");
        assert!(n.matches(Some("IOS-Vlink "), "x", "y"));
        assert!(!n.matches(None, "x", "y"));
        let id = BleTarget::parse("0B7E3C1A-0000-4000-8000-00805F9B34FB");
        assert!(id.matches(None, "", "0b7e3c1a-0000-4000-8000-00805f9b34fb"));
    }

    #[test]
    fn obd_looking_devices() {
        let d = |name: Option<&str>, known| BleDevice {
            name: name.map(Into::into),
            address: "AA:BB:CC:00:11:22".into(),
            known_service: known,
        };
        assert!(d(Some("OBDII"), false).looks_like_obd());
        assert!(d(Some("IOS-Vlink"), false).looks_like_obd());
        assert!(d(None, true).looks_like_obd());
        assert!(!d(Some("Mi Band 4"), false).looks_like_obd());
        assert_eq!(d(None, true).target(), "AA:BB:CC:00:11:22");
        assert_eq!(d(Some("OBDII"), true).target(), "OBDII");
    }

    #[cfg(not(feature = "ble"))]
    #[test]
    fn without_the_feature_ble_is_a_typed_unsupported_error() {
        let e = open("OBDII", Config::default(), ConnectOptions::default())
            .err()
            .unwrap();
        assert_eq!(e, OpenError::Unsupported(NO_BLE_SUPPORT.into()));
        assert!(e.to_string().contains("without Bluetooth LE support"));
        assert!(!adapter_present());
        assert!(scan(std::time::Duration::from_millis(1)).is_err());
    }
}
