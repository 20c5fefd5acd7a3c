//! The virtual dongle's misfire tap ([`TapSource`]), served from the simulated engine
//! behind the car's bus (`ecu-sim`) rather than from a crank capture: `OBKT` streams the
//! simulated crank's edges, `OBKM` / `OBKMS` report the ECU's misfire counters and the
//! limiting probability of the monitor that runs on the simulated crank (thesis §6.2.5).

use std::collections::VecDeque;
use std::sync::Arc;

use dongle::app::AppTap;
use dongle::tap::EdgeNumbers;
use ecu_sim::Clock;
use ecu_sim::car::Car;
use ecu_sim::misfire_counter::MisfireCounter;
use ecu_sim::vehicle::CYLINDERS;
use elm327::tap::{CylinderRecord, TapEdge, TapSource, ToothRecord};
use obd_wire::{Duration, Instant};

use super::sim_ports::{Buses, SharedBuses};

/// Crank / cam edges held for the `OBKT` stream (about two engine cycles at 6000 rpm would
/// be 140; this is about 4 s at idle): when the host reads slower, the oldest are dropped
/// and the running counters show the gap.
pub const TAP_BACKLOG: usize = 2_048;

/// The car behind the bus it speaks on, run up to the bus clock (it otherwise advances
/// only on requests).
fn car(b: &mut Buses) -> &mut Car {
    if b.can.protocol().is_can() {
        b.can.fast_forward(0.0);
        b.can.car_mut()
    } else {
        b.kline.fast_forward(0.0);
        b.kline.car_mut()
    }
}

/// The tap over the simulated engine.
pub struct SimTap {
    buses: SharedBuses,
    clock: Arc<dyn Clock + Send + Sync>,
    tap_cursor: usize,
    last_tap_window: Option<u32>,
    /// The crank's edges not yet streamed by `OBKT`, and their running counters.
    edges: VecDeque<TapEdge>,
    numbers: EdgeNumbers,
    /// When the tap last asked for an edge (a longer pause starts a new stream).
    last_edge_pull: Option<Instant>,
    dropped_edges: u64,
}

impl SimTap {
    /// The tap over the engine behind `buses`, on their `clock`.
    pub fn new(buses: SharedBuses, clock: Arc<dyn Clock + Send + Sync>) -> Self {
        SimTap {
            buses,
            clock,
            tap_cursor: 0,
            last_tap_window: None,
            edges: VecDeque::new(),
            numbers: EdgeNumbers::default(),
            last_edge_pull: None,
            dropped_edges: 0,
        }
    }

    /// `OBKT` edges dropped because the host read slower than the engine turned.
    pub fn dropped_edges(&self) -> u64 {
        self.dropped_edges
    }
}

/// The simulated engine has no monitor timeouts of the dongle's own to run.
impl AppTap for SimTap {}

/// A pause between two `OBKT` reads longer than this starts a new stream: what the crank
/// did before it is not sent (the host wants the live signal, not a backlog).
pub const STREAM_GAP: Duration = Duration::from_millis(200);

impl SimTap {
    /// Moves the crank's new edges into the tap's backlog.
    fn refill_edges(&mut self) {
        let now = self.clock.now();
        let fresh = self
            .last_edge_pull
            .is_none_or(|t| now.saturating_since(t) > STREAM_GAP);
        self.last_edge_pull = Some(now);
        let buses = self.buses.clone();
        let mut b = buses.lock();
        let events = car(&mut b).crank_mut().drain_events();
        if fresh {
            // A new stream: only what the crank does from now on.
            drop(events);
            self.edges.clear();
            return;
        }
        for ev in events {
            let edge = self.numbers.edge(ev);
            if self.edges.len() == TAP_BACKLOG {
                self.edges.pop_front();
                self.dropped_edges += 1;
            }
            self.edges.push_back(edge);
        }
    }

    /// The ECU's misfire counters and the crank monitor's limiting probability per
    /// cylinder (Q30).
    fn misfire(&mut self) -> (MisfireCounter, [u32; CYLINDERS]) {
        let mut b = self.buses.lock();
        let car = car(&mut b);
        let pi = car.crank().markov().limiting_q30(200);
        (car.misfire().clone(), pi)
    }
}

/// The tap over the simulated engine. `OBKT` streams the simulated crank's edges
/// (`ecu_sim::crank::CrankSim::drain_events`: the 36-1 wheel's teeth and the cam edge, in
/// time order, on the crank's own time base) as `T` and `C` lines with running counters per
/// channel; edges older than the stream (a pause of more than [`STREAM_GAP`] between two
/// reads starts a new one) are not sent, and at most [`TAP_BACKLOG`] wait (the oldest
/// dropped, the counters showing the gap). `OBKM` / `OBKMS` report one round of four records (one per cylinder) at first and after each
/// completed 1000-revolution window: the limiting probability of the misfire monitor that
/// runs on the simulated crank (thesis section 6.2.5) and the misfires the ECU counted this
/// driving cycle.
impl TapSource for SimTap {
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        loop {
            match self.next_edge()? {
                TapEdge::Crank(r) => return Some(r),
                _ => continue,
            }
        }
    }

    fn next_edge(&mut self) -> Option<TapEdge> {
        if self.buses.lock().truck.is_some() {
            // The simulated truck has no crank tap.
            return None;
        }
        if self.edges.is_empty() {
            self.refill_edges();
        }
        self.edges.pop_front()
    }

    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        if self.buses.lock().truck.is_some() {
            return None;
        }
        let cursor = self.tap_cursor;
        let last = self.last_tap_window;
        let (m, pi) = self.misfire();
        let windows = m.windows;
        if cursor == 0 && last == Some(windows) {
            return None;
        }
        let rec = CylinderRecord {
            cylinder: cursor as u8 + 1,
            probability: ((u64::from(pi[cursor]) * 10_000) >> 30).min(10_000) as u16,
            misfires: m.this_cycle[cursor],
        };
        self.tap_cursor = (cursor + 1) % CYLINDERS;
        if self.tap_cursor == 0 {
            self.last_tap_window = Some(windows);
        }
        Some(rec)
    }
}
