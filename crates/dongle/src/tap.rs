//! The misfire tap: the dongle's misfire monitor (`misfire::Monitor`, integer counters only)
//! fed by the crank capture, served to the host through the interpreter's `OBK` commands
//! ([`elm327::tap`]).
//!
//! - `OBKT` streams the raw crank edges so the host can run the full analysis itself. The
//!   `tooth` field of each record is a running edge counter (wrapping at 2^16), so the host
//!   sees any record the dongle had to drop.
//! - `OBKM` / `OBKMS` report per cylinder the limiting probability of the thesis's Markov
//!   chain (Eq 6.17, `MarkovCounters::limiting_q30`, in 1/10000) and how many engine cycles
//!   named that cylinder as the state (Eq 6.9: the cylinder with the largest speed loss).
//!   Each completed engine cycle makes one fresh set of N records; records already reported are
//!   not repeated, so `OBKM` answers `NO DATA` until the next cycle completes.
//!
//! Per engine cycle the dongle only updates the integer counters (the thesis's section 7.6:
//! counters and comparisons); the limiting distribution is computed when a report starts,
//! i.e. at most once per cycle and only while the host asks. Computing it every cycle cost
//! about 1.8 M instructions on the Cortex-M3 (measured on the QEMU image), eighteen times the
//! rest of the cycle's work.

use elm327::tap::{CylinderRecord, TapSource, ToothRecord};
use heapless::Deque;
use misfire::monitor::{Monitor, Output};
use misfire::{Channel, ToothEvent};
use obd_wire::Instant;

/// Crank edges kept for `OBKT` while the host has not read them (oldest dropped first).
pub const TOOTH_BACKLOG: usize = 32;
/// Power-iteration steps for the limiting distribution (each is N² multiply-adds).
pub const LIMIT_ITERATIONS: u32 = 64;

/// The monitor and what the tap has still to report.
#[derive(Debug)]
pub struct Tap<const N: usize> {
    monitor: Monitor<N>,
    teeth: Deque<ToothRecord, TOOTH_BACKLOG>,
    edges: u16,
    dropped_teeth: u32,
    probability: [u16; N],
    cursor: u8,
}

impl<const N: usize> Tap<N> {
    /// A tap around a configured monitor.
    pub fn new(monitor: Monitor<N>) -> Self {
        let n = monitor.config().cylinders;
        Tap {
            monitor,
            teeth: Deque::new(),
            edges: 0,
            dropped_teeth: 0,
            probability: [0; N],
            cursor: n, // nothing to report yet
        }
    }

    /// The monitor (for its counters and status).
    pub fn monitor(&self) -> &Monitor<N> {
        &self.monitor
    }

    /// Crank edges dropped because the host did not read the `OBKT` stream fast enough.
    pub fn dropped_teeth(&self) -> u32 {
        self.dropped_teeth
    }

    /// Per-cylinder limiting probabilities in 1/10000 as last reported, by cylinder number - 1.
    pub fn probabilities(&self) -> &[u16; N] {
        &self.probability
    }

    /// One edge from the crank capture (integer path; the limiting distribution is
    /// recomputed once per completed engine cycle).
    pub fn on_event(&mut self, ev: ToothEvent) -> Output<N> {
        if ev.channel == Channel::Crank {
            if self.teeth.is_full() {
                self.teeth.pop_front();
                self.dropped_teeth = self.dropped_teeth.saturating_add(1);
            }
            let rec = ToothRecord {
                time: Instant(ev.time_ns / 1_000),
                tooth: self.edges,
            };
            let _ = self.teeth.push_back(rec);
            self.edges = self.edges.wrapping_add(1);
        }
        let out = self.monitor.handle(ev);
        if out.cycle.is_some_and(|c| c.state.is_some()) {
            // A new cycle entered the chain: a fresh report is due (computed when asked).
            self.cursor = 0;
        }
        out
    }

    /// The engine stalled: let the monitor time out its sync.
    pub fn on_timeout(&mut self, now: Instant) {
        let _ = self.monitor.handle_timeout(now);
    }

    fn refresh(&mut self) {
        let q30 = self.monitor.markov().limiting_q30(LIMIT_ITERATIONS);
        for (p, q) in self.probability.iter_mut().zip(q30.iter()) {
            *p = ((u64::from(*q) * 10_000 + (1 << 29)) >> 30) as u16;
        }
    }
}

impl<const N: usize> TapSource for Tap<N> {
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        self.teeth.pop_front()
    }

    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        let n = self.monitor.config().cylinders;
        if self.cursor >= n {
            return None;
        }
        if self.cursor == 0 {
            self.refresh();
        }
        let i = usize::from(self.cursor);
        self.cursor += 1;
        Some(CylinderRecord {
            cylinder: i as u8 + 1,
            probability: self.probability[i],
            misfires: self.monitor.markov().state_counts()[i],
        })
    }
}
