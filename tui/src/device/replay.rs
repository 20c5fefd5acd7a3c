//! `replay:FILE`: a session recorded with `--record FILE` (`crates/session-log` format)
//! opened as a device. J1979 requests are answered by `session_log::ReplayTransport` (the
//! recorded answers to the same request bytes, at the recorded pace); the Misfire screen
//! shows the recorded misfire snapshots in order.

use std::path::Path;

use session_log::{MisfireSnapshot, Pacing, Recording, ReplayTransport};

use super::open::DeviceError;
use super::service_vehicle::ServiceVehicle;
use crate::vehicle::{ClearConfirmation, Identity, MisfireView, Vehicle, VehicleError};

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
    super::delegate::delegate_j1979!(inner);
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
