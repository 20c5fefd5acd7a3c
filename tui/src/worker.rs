//! The vehicle worker: one thread owns the opened [`Vehicle`] and does all adapter I/O; the UI
//! sends [`Request`]s and polls [`Event`]s without ever blocking, so a slow or dead adapter
//! shows as "busy" or an error, never as a frozen screen.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use crate::device::{DeviceError, DeviceSpec, Target};
use crate::misfire_live::source::{POLL, VehicleCrank};
use crate::misfire_live::{EngineSetup, HostMonitor, MisfireFeed};
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// What the UI asks the worker to do.
#[derive(Debug)]
pub enum Request {
    /// Open a device and identify adapter and car.
    Connect(Target),
    /// Close the device.
    Disconnect,
    /// Re-read the overview.
    Overview,
    /// Read stored, pending and permanent codes and the freeze frames.
    Dtcs,
    /// Read the supported service 01 PIDs.
    SupportedPids,
    /// Poll these PIDs every `interval` until [`Request::StopLive`].
    StartLive {
        /// PIDs to read.
        pids: Vec<Pid>,
        /// Time between the starts of two reads; zero reads again as soon as a read is in.
        interval: Duration,
    },
    /// Stop live polling.
    StopLive,
    /// Read service 06 results.
    Mode06,
    /// Read the misfire monitor's view.
    Misfire,
    /// The all-modules scan (read-only, opt-in from the Modules screen).
    Modules,
    /// Clear codes (service 04) with the user's confirmation.
    Clear(ClearConfirmation),
    /// Feed the Misfire screen from this source (a tooth file, the dongle's tap) instead of
    /// the connected device's crank.
    OpenMisfire(crate::misfire_live::source::FeedSpec),
}

/// What the worker reports back.
// A few events a frame go through the channel, so the Misfire view's size (larger on
// Windows, whose paths and times are wider) is not worth a box on every other event.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Event {
    /// The worker started a request (shown as the busy indicator).
    Busy(&'static str),
    /// The worker finished the request it was busy with.
    Idle,
    /// A connection step (`opening elm327:/dev/ttyUSB0`, `detecting protocol`).
    Progress(String),
    /// Connected: adapter identity, battery voltage, protocol.
    Connected(Identity),
    /// The device could not be opened or the car did not answer.
    ConnectFailed(String),
    /// The device was closed.
    Disconnected,
    /// Result of [`Request::Overview`] (also sent after connecting).
    Overview(Result<Overview, VehicleError>),
    /// Result of [`Request::Dtcs`].
    Dtcs(
        Result<Vec<EcuDtcs>, VehicleError>,
        Result<Vec<FreezeFrame>, VehicleError>,
    ),
    /// Result of [`Request::SupportedPids`].
    SupportedPids(Result<Vec<Pid>, VehicleError>),
    /// One live read.
    Live {
        /// Seconds since [`Request::StartLive`].
        at: f64,
        /// The values, or why the read failed.
        values: Result<Vec<LiveValue>, VehicleError>,
        /// Measured reads per second (averaged).
        rate_hz: f64,
    },
    /// Result of [`Request::Mode06`].
    Mode06(Result<Vec<Mode06Result>, VehicleError>),
    /// Result of [`Request::Misfire`].
    Misfire(Result<MisfireView, VehicleError>),
    /// Result of [`Request::Clear`].
    Cleared(Result<(), VehicleError>),
    /// Result of [`Request::Modules`].
    Modules(Result<obd_uds::scan::ScanReport, VehicleError>),
    /// A request that needs a connection came while disconnected.
    NotConnected,
    /// The Misfire screen's live source started (its description), or stopped (`None`).
    MisfireSource(Result<Option<String>, String>),
}

/// How the worker opens devices (the product passes [`crate::device::open`]).
pub type Opener = Box<dyn FnMut(&Target) -> Result<Box<dyn Vehicle>, DeviceError> + Send>;

/// The UI's end of the worker.
pub struct Worker {
    tx: Option<Sender<Request>>,
    rx: Receiver<Event>,
    handle: Option<JoinHandle<()>>,
}

impl Worker {
    /// Start the worker thread.
    pub fn spawn(opener: Opener) -> Self {
        let (req_tx, req_rx) = mpsc::channel();
        let (ev_tx, ev_rx) = mpsc::channel();
        let handle = thread::Builder::new()
            .name("obdkit-vehicle".into())
            .spawn(move || run(opener, req_rx, ev_tx))
            .ok();
        Worker {
            tx: Some(req_tx),
            rx: ev_rx,
            handle,
        }
    }

    /// Queue a request; never blocks.
    pub fn send(&self, request: Request) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(request);
        }
    }

    /// Every event that has arrived; never blocks.
    pub fn poll(&self) -> Vec<Event> {
        let mut out = Vec::new();
        loop {
            match self.rx.try_recv() {
                Ok(ev) => out.push(ev),
                Err(TryRecvError::Empty) | Err(TryRecvError::Disconnected) => return out,
            }
        }
    }

    /// Wait up to `timeout` for the next event (tests and headless use).
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Event> {
        self.rx.recv_timeout(timeout).ok()
    }

    /// Stop the worker. Waits for it only if it is not stuck inside an adapter call, so quitting
    /// never hangs on a dead adapter (a stuck thread ends with the process).
    pub fn shutdown(mut self) {
        self.tx = None;
        if let Some(h) = self.handle.take() {
            if h.is_finished() {
                let _ = h.join();
            }
        }
    }
}

struct Live {
    pids: Vec<Pid>,
    interval: Duration,
    started: Instant,
    next: Instant,
    last_done: Option<Instant>,
    rate_hz: f64,
}

/// The Misfire screen's feed and where it came from.
struct Feed {
    feed: MisfireFeed,
    /// Fed from the connected vehicle's crank: ends with the connection.
    from_vehicle: bool,
    next_poll: Instant,
    last_mode06: Option<Instant>,
}

/// How often the ECU's own Mode 06 misfire counts are re-read while the Misfire screen
/// refreshes from a live feed on a connected vehicle.
pub const MODE06_REFRESH: Duration = Duration::from_secs(5);

/// A host-side misfire monitor fed from a vehicle's crank (a device that streams tooth
/// events, as the built-in simulator does), outside the worker: `obdkit report` runs one
/// while it samples live data.
pub struct CrankMonitor(Feed);

impl CrankMonitor {
    /// The monitor for `v`, or `None` when the device streams no crank.
    pub fn open(v: &mut dyn Vehicle, spec: &DeviceSpec) -> Option<Self> {
        vehicle_feed(v, spec).map(CrankMonitor)
    }

    /// Takes the crank events since the last call and returns the monitor's view.
    pub fn poll(&mut self, v: &mut (dyn Vehicle + 'static), now: Instant) -> MisfireView {
        self.0.feed.poll(Some(v), now);
        self.0.feed.view()
    }
}

fn vehicle_feed(v: &mut dyn Vehicle, spec: &DeviceSpec) -> Option<Feed> {
    // Only a device that streams its crank gets a feed (the built-in simulator).
    let first = v.tooth_events().ok()?;
    let scenario = match spec {
        DeviceSpec::Sim { scenario } => scenario.name().to_string(),
        other => other.to_string(),
    };
    let source = VehicleCrank { scenario };
    let monitor = HostMonitor::new(
        &EngineSetup::sim_car(),
        crate::misfire_live::source::MisfireSource::describe(&source),
        Vec::new(),
    )
    .ok()?;
    let mut feed = MisfireFeed::new(Box::new(source), monitor);
    feed.push_events(first);
    Some(Feed {
        feed,
        from_vehicle: true,
        next_poll: Instant::now() + POLL,
        last_mode06: None,
    })
}

fn run(mut opener: Opener, rx: Receiver<Request>, tx: Sender<Event>) {
    let mut vehicle: Option<Box<dyn Vehicle>> = None;
    let mut live: Option<Live> = None;
    let mut feed: Option<Feed> = None;
    let mut connected: Option<DeviceSpec> = None;
    loop {
        let live_due = match &live {
            Some(l) if vehicle.is_some() => Some(l.next),
            _ => None,
        };
        let due = match (live_due, feed.as_ref().map(|f| f.next_poll)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let req = match due {
            Some(due) => {
                let wait = due.saturating_duration_since(Instant::now());
                match rx.recv_timeout(wait) {
                    Ok(r) => Some(r),
                    Err(RecvTimeoutError::Timeout) => None,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            }
            None => match rx.recv() {
                Ok(r) => Some(r),
                Err(_) => return,
            },
        };
        let send = |e: Event| tx.send(e).is_ok();
        if let Some(f) = feed.as_mut() {
            let now = Instant::now();
            if now >= f.next_poll {
                f.feed.poll(vehicle.as_deref_mut(), now);
                f.next_poll = now + POLL;
            }
        }
        match req {
            None if live_due.is_none_or(|d| Instant::now() < d) => {}
            None => {
                if let (Some(v), Some(l)) = (vehicle.as_mut(), live.as_mut()) {
                    send(Event::Busy("reading live data"));
                    let values = v.read_pids(&l.pids);
                    let now = Instant::now();
                    if let Some(prev) = l.last_done {
                        let dt = now.duration_since(prev).as_secs_f64();
                        if dt > 0.0 {
                            let inst = 1.0 / dt;
                            l.rate_hz = if l.rate_hz == 0.0 {
                                inst
                            } else {
                                0.8 * l.rate_hz + 0.2 * inst
                            };
                        }
                    }
                    l.last_done = Some(now);
                    l.next = (l.next + l.interval).max(now);
                    let at = now.duration_since(l.started).as_secs_f64();
                    send(Event::Idle);
                    if !send(Event::Live {
                        at,
                        values,
                        rate_hz: l.rate_hz,
                    }) {
                        return;
                    }
                }
            }
            Some(Request::Connect(spec)) => {
                live = None;
                vehicle = None;
                connected = None;
                if feed.as_ref().is_some_and(|f| f.from_vehicle) {
                    feed = None;
                }
                send(Event::Busy("connecting"));
                send(Event::Progress(format!("opening {spec}")));
                match opener(&spec) {
                    Err(e) => {
                        send(Event::Idle);
                        send(Event::ConnectFailed(e.to_string()));
                    }
                    Ok(mut v) => {
                        send(Event::Progress(
                            "identifying adapter and detecting protocol".into(),
                        ));
                        match v.identity() {
                            Err(e) => {
                                send(Event::Idle);
                                send(Event::ConnectFailed(e.to_string()));
                            }
                            Ok(id) => {
                                send(Event::Progress(format!("connected: {}", id.protocol)));
                                send(Event::Connected(id));
                                send(Event::Overview(v.overview()));
                                if feed.as_ref().is_none_or(|f| f.from_vehicle) {
                                    feed = vehicle_feed(v.as_mut(), &spec.spec);
                                    if let Some(f) = &feed {
                                        send(Event::MisfireSource(Ok(Some(f.feed.describe()))));
                                    }
                                }
                                send(Event::Idle);
                                vehicle = Some(v);
                                connected = Some(spec.spec.clone());
                            }
                        }
                    }
                }
            }
            Some(Request::Disconnect) => {
                live = None;
                vehicle = None;
                connected = None;
                if feed.as_ref().is_some_and(|f| f.from_vehicle) {
                    feed = None;
                    send(Event::MisfireSource(Ok(None)));
                }
                send(Event::Disconnected);
            }
            Some(Request::OpenMisfire(crate::misfire_live::source::FeedSpec::Vehicle)) => {
                let opened = match (vehicle.as_mut(), connected.as_ref()) {
                    (Some(v), Some(spec)) => vehicle_feed(v.as_mut(), spec).ok_or_else(|| {
                        format!(
                            "{spec} streams no crank tooth events (the built-in simulator does)"
                        )
                    }),
                    _ => Err("not connected: connect the simulated car first".to_string()),
                };
                match opened {
                    Ok(f) => {
                        send(Event::MisfireSource(Ok(Some(f.feed.describe()))));
                        feed = Some(f);
                    }
                    Err(e) => {
                        send(Event::MisfireSource(Err(e)));
                    }
                }
            }
            Some(Request::OpenMisfire(spec)) => {
                send(Event::Busy("opening the misfire source"));
                match spec.open() {
                    Ok(f) => {
                        send(Event::MisfireSource(Ok(Some(f.describe()))));
                        feed = Some(Feed {
                            feed: f,
                            from_vehicle: false,
                            next_poll: Instant::now(),
                            last_mode06: None,
                        });
                    }
                    Err(e) => {
                        send(Event::MisfireSource(Err(e)));
                    }
                }
                send(Event::Idle);
            }
            Some(Request::Misfire) if feed.is_some() => {
                if let (Some(f), Some(v)) = (feed.as_mut(), vehicle.as_mut()) {
                    if f.last_mode06.is_none_or(|t| t.elapsed() >= MODE06_REFRESH) {
                        f.last_mode06 = Some(Instant::now());
                        send(Event::Busy("reading the ECU's Mode 06 misfire counts"));
                        if let Ok(results) = v.mode06() {
                            let n = f.feed.cylinders();
                            f.feed
                                .set_ecu_counts(crate::ui::mode06::ecu_counts(&results, n));
                        }
                        send(Event::Idle);
                    }
                }
                if let Some(f) = feed.as_ref() {
                    let view = f.feed.view();
                    if let Some(v) = vehicle.as_mut() {
                        v.record_misfire(&view);
                    }
                    if !send(Event::Misfire(Ok(view))) {
                        return;
                    }
                }
            }
            Some(Request::StopLive) => live = None,
            Some(Request::StartLive { pids, interval }) => {
                if vehicle.is_none() {
                    send(Event::NotConnected);
                } else {
                    let now = Instant::now();
                    live = Some(Live {
                        pids,
                        // Zero is the Live screen's fast mode: the next read as soon as
                        // the last one is in (requests are still taken between reads).
                        interval,
                        started: now,
                        next: now,
                        last_done: None,
                        rate_hz: 0.0,
                    });
                }
            }
            Some(other) => {
                let Some(v) = vehicle.as_mut() else {
                    send(Event::NotConnected);
                    continue;
                };
                let ev = match other {
                    Request::Overview => {
                        send(Event::Busy("reading overview"));
                        Event::Overview(v.overview())
                    }
                    Request::Dtcs => {
                        send(Event::Busy("reading trouble codes"));
                        let codes =
                            v.dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent]);
                        Event::Dtcs(codes, v.freeze_frames())
                    }
                    Request::SupportedPids => {
                        send(Event::Busy("reading supported PIDs"));
                        Event::SupportedPids(v.supported_pids())
                    }
                    Request::Mode06 => {
                        send(Event::Busy("reading Mode 06 results"));
                        Event::Mode06(v.mode06())
                    }
                    Request::Misfire => {
                        send(Event::Busy("reading misfire monitor"));
                        Event::Misfire(v.misfire())
                    }
                    Request::Clear(c) => {
                        send(Event::Busy("clearing trouble codes"));
                        Event::Cleared(v.clear_dtcs(c))
                    }
                    Request::Modules => {
                        send(Event::Busy(crate::ui::chrome::MODULE_SCAN_BUSY));
                        Event::Modules(v.modules())
                    }
                    Request::Connect(_)
                    | Request::OpenMisfire(_)
                    | Request::Disconnect
                    | Request::StartLive { .. }
                    | Request::StopLive => continue,
                };
                send(Event::Idle);
                if !send(ev) {
                    return;
                }
            }
        }
    }
}
