//! Writing a recording: [`Recorder`] appends and flushes one line per request;
//! [`RecordingVehicle`] wraps any [`Vehicle`] and records every call it passes through.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::Path;
use std::time::Instant;

use super::format::{Call, Entry, HEADER};
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// Appends entries to a recording file, flushing each line.
pub struct Recorder {
    file: File,
    start: Instant,
    /// The first write error, if any (recording stops; the session goes on).
    pub error: Option<String>,
}

impl Recorder {
    /// Create (or append to) a recording at `path`; a new file gets the header line.
    pub fn create(path: &Path) -> io::Result<Self> {
        let mut file = OpenOptions::new().create(true).append(true).open(path)?;
        if file.metadata()?.len() == 0 {
            writeln!(file, "{HEADER}")?;
            file.flush()?;
        }
        Ok(Recorder {
            file,
            start: Instant::now(),
            error: None,
        })
    }

    /// Append one call.
    pub fn write(&mut self, call: &Call) {
        if self.error.is_some() {
            return;
        }
        let entry = Entry {
            t_ms: self.start.elapsed().as_millis() as u64,
            call: call.clone(),
        };
        let res = serde_json::to_string(&entry)
            .map_err(io::Error::other)
            .and_then(|s| {
                writeln!(self.file, "{s}")?;
                self.file.flush()?;
                self.file.sync_data()
            });
        if let Err(e) = res {
            self.error = Some(e.to_string());
        }
    }
}

/// A [`Vehicle`] that records every call of the one it wraps.
pub struct RecordingVehicle<V> {
    inner: V,
    recorder: Recorder,
}

impl<V: Vehicle> RecordingVehicle<V> {
    /// Record `inner` into `recorder`.
    pub fn new(inner: V, recorder: Recorder) -> Self {
        RecordingVehicle { inner, recorder }
    }
}

impl<V: Vehicle> Vehicle for RecordingVehicle<V> {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        let r = self.inner.identity();
        self.recorder.write(&Call::Identity(r.clone()));
        r
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        let r = self.inner.overview();
        self.recorder.write(&Call::Overview(r.clone()));
        r
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        let r = self.inner.dtcs(kinds);
        self.recorder.write(&Call::Dtcs {
            kinds: kinds.to_vec(),
            result: r.clone(),
        });
        r
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        let r = self.inner.freeze_frames();
        self.recorder.write(&Call::FreezeFrames(r.clone()));
        r
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        let r = self.inner.supported_pids();
        self.recorder.write(&Call::SupportedPids(r.clone()));
        r
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        let r = self.inner.read_pids(pids);
        self.recorder.write(&Call::ReadPids {
            pids: pids.to_vec(),
            result: r.clone(),
        });
        r
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        let r = self.inner.mode06();
        self.recorder.write(&Call::Mode06(r.clone()));
        r
    }
    fn clear_dtcs(&mut self, c: ClearConfirmation) -> Result<(), VehicleError> {
        let r = self.inner.clear_dtcs(c);
        self.recorder.write(&Call::ClearDtcs(r.clone()));
        r
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        let r = self.inner.misfire();
        self.recorder.write(&Call::Misfire(r.clone()));
        r
    }
}

impl Vehicle for Box<dyn Vehicle> {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        (**self).identity()
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        (**self).overview()
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        (**self).dtcs(kinds)
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        (**self).freeze_frames()
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        (**self).supported_pids()
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        (**self).read_pids(pids)
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        (**self).mode06()
    }
    fn clear_dtcs(&mut self, c: ClearConfirmation) -> Result<(), VehicleError> {
        (**self).clear_dtcs(c)
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        (**self).misfire()
    }
}
