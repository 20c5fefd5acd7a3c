//! `replay:FILE`: a session recorded with `--record FILE` (`crates/session-log` format)
//! opened as a device. J1979 requests are answered by `session_log::ReplayTransport` (the
//! recorded answers to the same request bytes, at the recorded pace); the Misfire screen
//! shows the recorded misfire snapshots in order.
//!
//! A replay ends at the end of the recording: a request asked more often than it was
//! recorded gets [`VehicleError::Ended`]. With `--loop` ([`set_looping`]) it starts again
//! from the first answer instead, and [`Vehicle::replay_laps`] counts the restarts so that
//! `obdkit live` can mark them.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use session_log::{MisfireSnapshot, Pacing, Recording, ReplayTransport};

use super::open::DeviceError;
use super::service_vehicle::ServiceVehicle;
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// Whether replays opened from now on loop (`--loop`).
static LOOPING: AtomicBool = AtomicBool::new(false);

/// Every replay opened from now on starts again from its beginning after its end (`--loop`);
/// a process-wide choice of the command line, like the device itself.
pub fn set_looping(looping: bool) {
    LOOPING.store(looping, Ordering::Relaxed);
}

/// The choice [`set_looping`] made (default: a replay ends at its end).
pub fn looping() -> bool {
    LOOPING.load(Ordering::Relaxed)
}

/// A recorded session as a vehicle.
pub struct ReplayCar {
    inner: ServiceVehicle<ReplayTransport>,
    snapshots: Vec<MisfireSnapshot>,
    next: usize,
}

impl ReplayCar {
    /// Open `path`, replaying at `pacing`; it loops if [`looping`] says so.
    pub fn open(path: &Path, pacing: Pacing) -> Result<Self, DeviceError> {
        Self::open_looping(path, pacing, looping())
    }

    /// Open `path`, replaying at `pacing`, looping or ending at its end.
    pub fn open_looping(path: &Path, pacing: Pacing, looping: bool) -> Result<Self, DeviceError> {
        let err = |e: &dyn std::fmt::Display| DeviceError::Open(format!("{}: {e}", path.display()));
        let recording = Recording::open(path).map_err(|e| err(&e))?;
        let transport = ReplayTransport::new(&recording, pacing)
            .map_err(|e| err(&e))?
            .with_looping(looping);
        let first = recording
            .sessions
            .first()
            .ok_or_else(|| err(&"the recording holds no session"))?;
        let identity = Identity {
            adapter: format!("recording of {}", first.header.device),
            battery_volts: None,
            protocol: first
                .header
                .protocol
                .clone()
                .unwrap_or_else(|| "as recorded".into()),
        };
        let snapshots = recording
            .misfire_snapshots()
            .into_iter()
            .map(|(_, s)| s.clone())
            .collect();
        Ok(ReplayCar {
            inner: ServiceVehicle::new(transport, identity),
            snapshots,
            next: 0,
        })
    }

    /// The error in the replay's words: past the end of the recording it is
    /// [`VehicleError::Ended`].
    fn at_end(&mut self, e: VehicleError) -> VehicleError {
        if self.inner.transport_mut().ended() {
            VehicleError::Ended(
                "every recorded answer was replayed (--loop replays it again from the start)"
                    .into(),
            )
        } else {
            e
        }
    }
}

impl Vehicle for ReplayCar {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        self.inner.identity()
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        self.inner.overview().map_err(|e| self.at_end(e))
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        self.inner.dtcs(kinds).map_err(|e| self.at_end(e))
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        self.inner.freeze_frames().map_err(|e| self.at_end(e))
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        self.inner.supported_pids().map_err(|e| self.at_end(e))
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        self.inner.read_pids(pids).map_err(|e| self.at_end(e))
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        self.inner.mode06().map_err(|e| self.at_end(e))
    }
    /// A replay never clears anything.
    fn clear_dtcs(&mut self, _c: ClearConfirmation) -> Result<(), VehicleError> {
        Err(VehicleError::NotAvailable(
            "a recording cannot be cleared".into(),
        ))
    }
    /// The recorded snapshots one after the other, staying on the last.
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        let s = self.snapshots.get(self.next).ok_or_else(|| {
            VehicleError::NotAvailable("the recording holds no misfire snapshot".into())
        })?;
        if self.next + 1 < self.snapshots.len() {
            self.next += 1;
        }
        Ok(super::recording::view(s))
    }
    fn replay_laps(&mut self) -> Option<u64> {
        Some(self.inner.transport_mut().laps())
    }
}
