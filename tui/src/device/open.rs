//! Opening a [`DeviceSpec`] as a [`Vehicle`].
//!
//! Every kind but `replay:` needs an `obd_service::Transport` from its backend, wrapped in
//! [`super::service_vehicle::ServiceVehicle`] (the J1979 layer, wired and tested). What each
//! kind needs, and whether this build has it:
//!
//! | kind | transport from | this build |
//! |---|---|---|
//! | `elm327:` / `elm327+tcp://` | `crates/elm327` host driver ([`super::elm327`]) | **supported** |
//! | `socketcan:` | `crates/backends` SocketCAN link + ISO-TP transport | not yet supported |
//! | `slcan:` | `crates/backends` SLCAN link | not yet supported |
//! | `kkl:` | `crates/backends` KKL link + K-line transport | not yet supported |
//! | `sim[:SCENARIO]` | `crates/ecu-sim` + `backends::sim::open` ([`super::sim`]) | **supported** |
//! | `replay:FILE` | a `crates/session-log` recording made with `--record FILE` ([`super::replay`]) | **supported** |
//!
//! Each unsupported kind fails with [`DeviceError::NotSupported`] naming the missing part; no
//! device is ever faked.

use core::fmt;

use std::path::{Path, PathBuf};

use super::replay::ReplayCar;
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
            "ELM327 adapters are opened by `open` itself"
        }
        DeviceSpec::SocketCan { .. } => "the SocketCAN backend is not wired in yet",
        DeviceSpec::Slcan { .. } => "the SLCAN backend is not wired in yet",
        DeviceSpec::Kkl { .. } => "the K-line (KKL) backend is not wired in yet",
        DeviceSpec::Sim { .. } => "the simulator is opened by `open` itself",
        DeviceSpec::Replay { .. } => "recordings are opened by `open` itself",
    }
}

/// Open a device. Blocks while the adapter is initialised; call it from the worker thread.
pub fn open(spec: &DeviceSpec) -> Result<Box<dyn Vehicle>, DeviceError> {
    open_recording(spec, None)
}

/// [`open`], recording the session to `record` if given (`crates/session-log`: the
/// transport wrapped in `RecordingTransport`, a session appended to the file and flushed per
/// line; decoded values and misfire snapshots recorded too). A replay is not re-recorded.
pub fn open_recording(
    spec: &DeviceSpec,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    match spec {
        DeviceSpec::Sim { scenario } => super::sim::open_sim(scenario, true, record),
        DeviceSpec::Elm327Tcp { host, port } => super::elm327::open_tcp(host, *port, record),
        DeviceSpec::Elm327Serial { path, baud } => super::elm327::open_serial(path, *baud, record),
        DeviceSpec::Replay { file } => ReplayCar::open(
            Path::new(file),
            session_log::Pacing::RealTime { speed: 1.0 },
        )
        .map(|v| Box::new(v) as Box<dyn Vehicle>),
        _ => Err(DeviceError::NotSupported {
            device: spec.to_string(),
            reason: missing_part(spec),
        }),
    }
}

/// The opener the worker and the headless commands use: [`open_recording`] with a fixed
/// recording path.
pub fn opener(
    record: Option<PathBuf>,
) -> impl FnMut(&DeviceSpec) -> Result<Box<dyn Vehicle>, DeviceError> + Send + 'static {
    move |spec| open_recording(spec, record.as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsupported_devices_say_what_is_missing() {
        let spec: DeviceSpec = "socketcan:can0".parse().unwrap();
        let e = open(&spec).err().unwrap().to_string();
        assert!(
            e.contains("socketcan:can0") && e.contains("not yet supported"),
            "{e}"
        );
        let spec: DeviceSpec = "sim:flat-tyre".parse().unwrap();
        let e = open(&spec).err().unwrap().to_string();
        assert!(e.contains("flat-tyre") && e.contains("misfire3"), "{e}");
        let spec: DeviceSpec = "replay:/nonexistent/x.rec".parse().unwrap();
        let e = open(&spec).err().unwrap().to_string();
        assert!(e.contains("/nonexistent/x.rec"), "{e}");
    }
}
