//! Replaying a recording as a device (`--device replay:FILE`): each request gets the next
//! recorded answer to the same request, in order. When a kind runs out, reads of live data report
//! the end of the recording; other reads repeat their last answer (as a
//! car would give the same VIN twice). Clearing in a replay never touches a car: it returns the
//! recorded result.

use std::collections::VecDeque;
use std::path::Path;

use super::format::{CALL_KINDS, Call, ParseError, parse};
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// A recorded session acting as a vehicle.
pub struct ReplayVehicle {
    queues: Vec<VecDeque<Call>>,
    last: Vec<Option<Call>>,
    name: String,
}

/// Why a replay file could not be opened.
#[derive(Debug)]
pub enum ReplayError {
    /// The file could not be read.
    Io(std::io::Error),
    /// The file is not a valid recording.
    Parse(ParseError),
}

impl core::fmt::Display for ReplayError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReplayError::Io(e) => write!(f, "{e}"),
            ReplayError::Parse(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ReplayError {}

impl ReplayVehicle {
    /// Load a recording.
    pub fn open(path: &Path) -> Result<Self, ReplayError> {
        let text = std::fs::read_to_string(path).map_err(ReplayError::Io)?;
        let entries = parse(&text).map_err(ReplayError::Parse)?;
        Ok(Self::from_calls(
            entries.into_iter().map(|e| e.call),
            path.display().to_string(),
        ))
    }

    /// A replay of these calls.
    pub fn from_calls(calls: impl IntoIterator<Item = Call>, name: String) -> Self {
        let mut queues: Vec<VecDeque<Call>> = (0..CALL_KINDS).map(|_| VecDeque::new()).collect();
        for c in calls {
            queues[c.kind()].push_back(c);
        }
        ReplayVehicle {
            queues,
            last: vec![None; CALL_KINDS],
            name,
        }
    }

    fn next(&mut self, kind: usize, repeat: bool) -> Option<Call> {
        match self.queues[kind].pop_front() {
            Some(c) => {
                self.last[kind] = Some(c.clone());
                Some(c)
            }
            None if repeat => self.last[kind].clone(),
            None => None,
        }
    }

    fn missing(&self, what: &str) -> VehicleError {
        VehicleError::NotAvailable(format!("the recording {} has no {what}", self.name))
    }

    fn ended(&self) -> VehicleError {
        VehicleError::NotAvailable(format!("end of the recording {}", self.name))
    }
}

impl Vehicle for ReplayVehicle {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        match self.next(0, true) {
            Some(Call::Identity(r)) => r.map(|mut id| {
                id.adapter = format!("replay of {} ({})", self.name, id.adapter);
                id
            }),
            _ => Err(self.missing("adapter identity")),
        }
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        match self.next(1, true) {
            Some(Call::Overview(r)) => r,
            _ => Err(self.missing("overview")),
        }
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        match self.next(2, true) {
            Some(Call::Dtcs { result, .. }) => result.map(|mut list| {
                for e in &mut list {
                    e.codes.retain(|c| kinds.contains(&c.kind));
                }
                list
            }),
            _ => Err(self.missing("trouble codes")),
        }
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        match self.next(3, true) {
            Some(Call::FreezeFrames(r)) => r,
            _ => Err(self.missing("freeze frames")),
        }
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        match self.next(4, true) {
            Some(Call::SupportedPids(r)) => r,
            _ => Err(self.missing("supported PIDs")),
        }
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        match self.next(5, false) {
            Some(Call::ReadPids { result, .. }) => {
                result.map(|v| v.into_iter().filter(|x| pids.contains(&x.pid)).collect())
            }
            _ => Err(self.ended()),
        }
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        match self.next(6, true) {
            Some(Call::Mode06(r)) => r,
            _ => Err(self.missing("Mode 06 results")),
        }
    }
    fn clear_dtcs(&mut self, _c: ClearConfirmation) -> Result<(), VehicleError> {
        match self.next(7, false) {
            Some(Call::ClearDtcs(r)) => r,
            _ => Err(VehicleError::NotAvailable(format!(
                "{} is a replay: nothing to clear",
                self.name
            ))),
        }
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        // The last view stays on screen after the recording ends.
        match self.next(8, true) {
            Some(Call::Misfire(r)) => r,
            _ => Err(self.missing("misfire data")),
        }
    }
}
