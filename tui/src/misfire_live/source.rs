//! Where the Misfire screen's tooth events come from, and the feed that ties a source to the
//! host monitor. The worker polls the feed every [`POLL`] while it runs, off the UI thread.

use std::time::{Duration, Instant};

use super::engine::EngineSetup;
use super::host::HostMonitor;
use crate::vehicle::{MisfireView, Vehicle};

/// How often the worker polls an active feed.
pub const POLL: Duration = Duration::from_millis(100);

/// A batch of tooth data from a source.
#[derive(Clone, Debug, PartialEq)]
pub enum Teeth {
    /// Timed edges (crank, cam, igniter) on one monotonic time base.
    Events(Vec<misfire::ToothEvent>),
    /// `OBKT` tap lines in stream order: crank teeth, cam edges and igniter pulses, each
    /// with its 32-bit microsecond time on one time base (`elm327::tap`).
    Tap(Vec<elm327::tap::TapLine>),
}

/// A live stream of tooth events.
pub trait MisfireSource: Send {
    /// What the screen calls it (`simulator crank (misfire3)`, `file run.csv`, `dongle tap`).
    fn describe(&self) -> String;
    /// The events that arrived since the last call (never blocks for long). `vehicle` is the
    /// connected device, for sources that read through it (the simulator's crank).
    fn poll(
        &mut self,
        vehicle: Option<&mut (dyn Vehicle + 'static)>,
        now: Instant,
    ) -> Result<Teeth, String>;
    /// `true` once the source has nothing more to give (a file replayed to its end).
    fn finished(&self) -> bool {
        false
    }
}

/// The simulated car's own crank stream (`ecu_sim`'s engine-sim model and its monitor),
/// read through the connected vehicle ([`Vehicle::tooth_events`]).
pub struct VehicleCrank {
    /// The scenario's name, for the description.
    pub scenario: String,
}

impl MisfireSource for VehicleCrank {
    fn describe(&self) -> String {
        format!("simulated car's crank ({})", self.scenario)
    }

    fn poll(
        &mut self,
        vehicle: Option<&mut (dyn Vehicle + 'static)>,
        _now: Instant,
    ) -> Result<Teeth, String> {
        let v = vehicle.ok_or("the simulated car is not connected")?;
        v.tooth_events()
            .map(Teeth::Events)
            .map_err(|e| e.to_string())
    }
}

/// A source plus the host monitor it feeds.
pub struct MisfireFeed {
    source: Box<dyn MisfireSource>,
    monitor: HostMonitor,
    error: Option<String>,
    ended: bool,
}

impl MisfireFeed {
    /// A feed of `source` into `monitor`.
    pub fn new(source: Box<dyn MisfireSource>, monitor: HostMonitor) -> Self {
        MisfireFeed {
            source,
            monitor,
            error: None,
            ended: false,
        }
    }

    /// Run already-read events through the monitor.
    pub fn push_events(&mut self, evs: Vec<misfire::ToothEvent>) {
        for e in evs {
            self.monitor.push(e);
        }
    }

    /// Cylinders of the engine monitored.
    pub fn cylinders(&self) -> usize {
        self.monitor.cylinders()
    }

    /// Pull what the source has and run it through the monitor.
    pub fn poll(&mut self, vehicle: Option<&mut (dyn Vehicle + 'static)>, now: Instant) {
        match self.source.poll(vehicle, now) {
            Ok(Teeth::Events(evs)) => {
                self.error = None;
                self.push_events(evs);
            }
            Ok(Teeth::Tap(lines)) => {
                self.error = None;
                for l in &lines {
                    self.monitor.push_tap_line(l);
                }
            }
            Err(e) => self.error = Some(e),
        }
        // The source's own end (a file replayed to its end) ends the driving cycle, once.
        if !self.ended && self.source.finished() {
            self.ended = true;
            self.monitor
                .end_trip("the tooth file was replayed to its end");
        }
    }

    /// The host monitor.
    pub fn monitor(&self) -> &HostMonitor {
        &self.monitor
    }

    /// The ECU's own Mode 06 counts, shown beside obdkit's estimate.
    pub fn set_ecu_counts(&mut self, counts: Vec<Option<u32>>) {
        self.monitor.set_ecu_counts(counts);
    }

    /// The screen's view, with the source's state.
    pub fn view(&self) -> MisfireView {
        let mut v = self.monitor.view();
        if let Some(e) = &self.error {
            v.warnings.insert(0, format!("source error: {e}"));
        }
        if self.source.finished() {
            v.warnings
                .push("the file has been replayed to its end".into());
        }
        v
    }

    /// The source's description.
    pub fn describe(&self) -> String {
        self.source.describe()
    }
}

/// A misfire source named by the user (`--misfire-file`, `--misfire-tap`, the Connect
/// screen), opened by the worker.
#[derive(Clone, Debug, PartialEq)]
pub enum FeedSpec {
    /// A tooth-event CSV replayed at `speed` times real time.
    File {
        /// The file.
        path: std::path::PathBuf,
        /// 1.0 = real time.
        speed: f64,
    },
    /// The connected device's own crank stream (the built-in simulator's), opened by the
    /// worker from the vehicle it holds.
    Vehicle,
    /// The obdkit dongle's crank tap on a WiFi link.
    Tap {
        /// Host name or address.
        host: String,
        /// TCP port.
        port: u16,
    },
}

impl FeedSpec {
    /// Parse `HOST:PORT` for [`FeedSpec::Tap`].
    pub fn tap(s: &str) -> Result<Self, String> {
        let s = s.strip_prefix("elm327+tcp://").unwrap_or(s);
        let (host, port) = s
            .rsplit_once(':')
            .ok_or_else(|| format!("`{s}`: expected HOST:PORT"))?;
        let port = port
            .parse()
            .map_err(|_| format!("`{port}` is not a TCP port"))?;
        if host.is_empty() {
            return Err(format!("`{s}`: no host"));
        }
        Ok(FeedSpec::Tap {
            host: host.to_string(),
            port,
        })
    }

    /// Open the source and its host monitor ([`FeedSpec::Vehicle`] is opened by the worker,
    /// which holds the vehicle).
    pub fn open(&self) -> Result<MisfireFeed, String> {
        match self {
            FeedSpec::Vehicle => {
                Err("the connected device's crank is opened with the device".into())
            }
            FeedSpec::File { path, speed } => {
                let (src, setup, missing) = super::file::FileReplay::open(path, *speed)?;
                let notes = if missing.is_empty() {
                    Vec::new()
                } else {
                    vec![format!(
                        "the file's metadata lacks {}: the simulated car's values are used",
                        missing.join(", ")
                    )]
                };
                let monitor = HostMonitor::new(&setup, src.describe(), notes)?;
                Ok(MisfireFeed::new(Box::new(src), monitor))
            }
            FeedSpec::Tap { host, port } => {
                let src = super::tap::open_tcp(host, *port)?;
                let monitor =
                    HostMonitor::new(&EngineSetup::sim_car(), src.describe(), Vec::new())?;
                Ok(MisfireFeed::new(Box::new(src), monitor))
            }
        }
    }
}
