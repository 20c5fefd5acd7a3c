//! Opening a [`DeviceSpec`] as a [`Vehicle`].
//!
//! What each kind needs, and whether this build has it:
//!
//! | kind | needs | this build |
//! |---|---|---|
//! | `elm327:` / `elm327+tcp://` | `crates/elm327` host driver + `obd-service` client | not yet supported |
//! | `socketcan:` | `crates/backends` SocketCAN link + ISO-TP transport | not yet supported |
//! | `slcan:` | `crates/backends` SLCAN link | not yet supported |
//! | `kkl:` | `crates/backends` KKL link + K-line transport | not yet supported |
//! | `sim[:SCENARIO]` | `crates/ecu-sim` + `backends::sim::open` | not yet supported |
//! | `replay:FILE` | the session recording format (issue 6 item 4) | not yet supported |
//!
//! Each unsupported kind fails with [`DeviceError::NotSupported`] naming the missing part; no
//! device is ever faked.

use core::fmt;

use super::spec::DeviceSpec;
use crate::vehicle::Vehicle;

/// Why a device could not be opened.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceError {
    /// This build of obdkit cannot talk to this kind of device yet.
    NotSupported {
        /// The device as given.
        device: String,
        /// What is missing.
        reason: &'static str,
    },
    /// The device exists in this build but could not be opened (port busy, no such file).
    Open(String),
}

impl fmt::Display for DeviceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceError::NotSupported { device, reason } => {
                write!(
                    f,
                    "{device}: not yet supported in this build of obdkit ({reason})"
                )
            }
            DeviceError::Open(m) => write!(f, "cannot open device: {m}"),
        }
    }
}

impl std::error::Error for DeviceError {}

/// Why each kind is not available yet (see the module table).
fn missing_part(spec: &DeviceSpec) -> &'static str {
    match spec {
        DeviceSpec::Elm327Serial { .. } | DeviceSpec::Elm327Tcp { .. } => {
            "the ELM327 driver and the J1979 client are not wired in yet"
        }
        DeviceSpec::SocketCan { .. } => "the SocketCAN backend is not wired in yet",
        DeviceSpec::Slcan { .. } => "the SLCAN backend is not wired in yet",
        DeviceSpec::Kkl { .. } => "the K-line (KKL) backend is not wired in yet",
        DeviceSpec::Sim { .. } => "the simulated vehicle is not wired in yet",
        DeviceSpec::Replay { .. } => "session recording and replay are not implemented yet",
    }
}

/// Open a device. Blocks while the adapter is initialised; call it from the worker thread.
pub fn open(spec: &DeviceSpec) -> Result<Box<dyn Vehicle>, DeviceError> {
    Err(DeviceError::NotSupported {
        device: spec.to_string(),
        reason: missing_part(spec),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsupported_devices_say_what_is_missing() {
        let spec: DeviceSpec = "sim".parse().unwrap();
        let e = open(&spec).err().unwrap().to_string();
        assert!(
            e.contains("sim:misfire3") && e.contains("not yet supported"),
            "{e}"
        );
        let spec: DeviceSpec = "replay:x.rec".parse().unwrap();
        let e = open(&spec).err().unwrap().to_string();
        assert!(e.contains("replay"), "{e}");
    }
}
