//! `replay:FILE`: a session recorded with `--record FILE` (`crates/session-log` format)
//! opened as a device. J1979 requests are answered by `session_log::ReplayTransport` (the
//! recorded answers to the same request bytes, at the recorded pace); the Misfire screen
//! shows the recorded misfire snapshots in order.

use std::path::Path;

use session_log::{MisfireSnapshot, Pacing, Recording, ReplayTransport};

use super::open::DeviceError;
use super::service_vehicle::ServiceVehicle;
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// A recorded session as a vehicle.
pub struct ReplayCar {
    inner: ServiceVehicle<ReplayTransport>,
    snapshots: Vec<MisfireSnapshot>,
    next: usize,
}

impl ReplayCar {
    /// Open `path`, replaying at `pacing`.
    pub fn open(path: &Path, pacing: Pacing) -> Result<Self, DeviceError> {
        let err = |e: &dyn std::fmt::Display| DeviceError::Open(format!("{}: {e}", path.display()));
        let recording = Recording::open(path).map_err(|e| err(&e))?;
        let transport = ReplayTransport::new(&recording, pacing).map_err(|e| err(&e))?;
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
}

impl Vehicle for ReplayCar {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        self.inner.identity()
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        self.inner.overview()
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        self.inner.dtcs(kinds)
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        self.inner.freeze_frames()
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        self.inner.supported_pids()
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        self.inner.read_pids(pids)
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        self.inner.mode06()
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
}
