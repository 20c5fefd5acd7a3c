//! The misfire tap: the dongle's misfire monitor (`misfire::Monitor`, integer counters only)
//! fed by the crank capture, served to the host through the interpreter's `OBK` commands
//! ([`elm327::tap`]).
//!
//! - `OBKT` streams the raw crank and cam edges, in the time order of the capture (one
//!   queue for both), so the host can run the full analysis itself, phase included: `T`
//!   lines for crank teeth, `C` lines for cam edges (`elm327::tap`). The counter field of each
//!   record is a running counter of its own channel (wrapping at 2^16), so the host sees any
//!   record the dongle had to drop; [`Tap::dropped_teeth`] / [`Tap::dropped_cams`] count them
//!   here. Igniter pulses (`misfire::Channel::Ignition`) go out as `I` lines.
//! - `OBKM` / `OBKMS` report per cylinder the limiting probability of the thesis's Markov
//!   chain (Eq 6.17, `MarkovCounters::limiting_q30`, in 1/10000) and how many engine cycles
//!   named that cylinder as the state (Eq 6.9: the cylinder with the largest speed loss).
//!   Each completed engine cycle makes one fresh set of N records; records already reported are
//!   not repeated, so `OBKM` answers `NO DATA` until the next cycle completes. A report ends
//!   with the `V` line: the one verdict ([`Tap::verdict`]).
//!
//! Per engine cycle the dongle only updates the integer counters (the thesis's section 7.6:
//! counters and comparisons); the limiting distribution is computed when a report starts,
//! i.e. at most once per cycle and only while the host asks. Computing it every cycle cost
//! about 1.8 M instructions on the Cortex-M3 (measured on the QEMU image), eighteen times the
//! rest of the cycle's work.

use elm327::tap::{CylinderRecord, TapEdge, TapSource, ToothRecord, VerdictRecord};
use heapless::Deque;
use misfire::monitor::{Monitor, Output};
use misfire::{Channel, ToothEvent};
use obd_wire::Instant;

/// Crank, cam and igniter edges kept for `OBKT` while the host has not read them (oldest
/// dropped first, and counted).
pub const TOOTH_BACKLOG: usize = 32;
/// Power-iteration steps for the limiting distribution (each is N² multiply-adds).
pub const LIMIT_ITERATIONS: u32 = 64;

/// The running numbers `OBKT` gives crank teeth and cam edges (each wraps at 2^16), and the
/// stream's edge each capture event becomes.
#[derive(Clone, Copy, Debug, Default)]
pub struct EdgeNumbers {
    crank: u16,
    cam: u16,
}

impl EdgeNumbers {
    /// The `OBKT` edge of `ev`, numbered after the edges before it.
    pub fn edge(&mut self, ev: ToothEvent) -> TapEdge {
        let time = Instant(ev.time_ns / 1_000);
        match ev.channel {
            Channel::Crank => {
                let tooth = self.crank;
                self.crank = tooth.wrapping_add(1);
                TapEdge::Crank(ToothRecord { time, tooth })
            }
            Channel::Cam => {
                let tooth = self.cam;
                self.cam = tooth.wrapping_add(1);
                TapEdge::Cam(ToothRecord { time, tooth })
            }
            Channel::Ignition(cylinder) => TapEdge::Ignition { time, cylinder },
        }
    }
}

/// The monitor and what the tap has still to report.
#[derive(Debug)]
pub struct Tap<const N: usize> {
    monitor: Monitor<N>,
    teeth: Deque<TapEdge, TOOTH_BACKLOG>,
    numbers: EdgeNumbers,
    dropped_teeth: u32,
    dropped_cams: u32,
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
            numbers: EdgeNumbers::default(),
            dropped_teeth: 0,
            dropped_cams: 0,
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

    /// Cam and igniter edges dropped because the host did not read the `OBKT` stream fast
    /// enough.
    pub fn dropped_cams(&self) -> u32 {
        self.dropped_cams
    }

    /// Per-cylinder limiting probabilities in 1/10000 as last reported, by cylinder number - 1.
    pub fn probabilities(&self) -> &[u16; N] {
        &self.probability
    }

    /// One edge from the crank / cam capture, in time order (integer path; the limiting
    /// distribution is computed only when a report asks for it).
    pub fn on_event(&mut self, ev: ToothEvent) -> Output<N> {
        let edge = self.numbers.edge(ev);
        if self.teeth.is_full()
            && let Some(old) = self.teeth.pop_front()
        {
            match old {
                TapEdge::Crank(_) => self.dropped_teeth = self.dropped_teeth.saturating_add(1),
                _ => self.dropped_cams = self.dropped_cams.saturating_add(1),
            }
        }
        let _ = self.teeth.push_back(edge);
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

    /// The one verdict (`misfire::verdict::decide`) from the chain alone: the dongle keeps no
    /// per-event counts and no profile, so the chain may name a cylinder only with a
    /// significant share and a mean loss above the tooth-error allowance of the wheel.
    pub fn verdict(&self) -> VerdictRecord {
        let v = misfire::verdict::decide(&misfire::verdict::Evidence {
            cylinders: self.monitor.config().cylinders,
            counts: None,
            chain: self.monitor.chain_evidence(true, 0),
        });
        VerdictRecord {
            suspects: v.suspects,
            decided_by: match v.decided_by {
                misfire::DecidedBy::Nothing => b'N',
                misfire::DecidedBy::Regulation => b'R',
                misfire::DecidedBy::ContinuousMisfire => b'C',
                misfire::DecidedBy::Counts => b'K',
                misfire::DecidedBy::EarlyWarning => b'E',
                misfire::DecidedBy::Chain => b'M',
            },
        }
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
        // Crank-only readers skip the other edges.
        while let Some(e) = self.teeth.pop_front() {
            if let TapEdge::Crank(r) = e {
                return Some(r);
            }
        }
        None
    }

    fn next_edge(&mut self) -> Option<TapEdge> {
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

    fn verdict(&mut self) -> Option<VerdictRecord> {
        Some(Tap::verdict(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use misfire::{MonitorConfig, Wheel};

    fn tap() -> Tap<4> {
        let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
        Tap::new(Monitor::new(cfg).expect("valid config"))
    }

    #[test]
    fn crank_and_cam_edges_stream_in_capture_order_with_their_own_counters() {
        let mut t = tap();
        t.on_event(ToothEvent::crank(1_000));
        t.on_event(ToothEvent::cam(1_500));
        t.on_event(ToothEvent::crank(2_000));
        t.on_event(ToothEvent::cam(9_000));
        let rec = |us, n| ToothRecord {
            time: Instant(us),
            tooth: n,
        };
        assert_eq!(t.next_edge(), Some(TapEdge::Crank(rec(1, 0))));
        assert_eq!(t.next_edge(), Some(TapEdge::Cam(rec(1, 0))));
        assert_eq!(t.next_edge(), Some(TapEdge::Crank(rec(2, 1))));
        assert_eq!(t.next_edge(), Some(TapEdge::Cam(rec(9, 1))));
        assert_eq!(t.next_edge(), None);
    }

    #[test]
    fn a_full_backlog_drops_the_oldest_edges_and_counts_them_per_channel() {
        let mut t = tap();
        t.on_event(ToothEvent::cam(0));
        for k in 0..TOOTH_BACKLOG as u64 + 5 {
            t.on_event(ToothEvent::crank(1_000 * (k + 1)));
        }
        assert_eq!(t.dropped_cams(), 1);
        assert_eq!(t.dropped_teeth(), 5);
        // The oldest kept is crank edge 5 (counters show the gap to the host).
        match t.next_edge() {
            Some(TapEdge::Crank(r)) => assert_eq!(r.tooth, 5),
            other => panic!("{other:?}"),
        }
        // A crank-only reader skips cam edges.
        let mut t = tap();
        t.on_event(ToothEvent::cam(0));
        t.on_event(ToothEvent::crank(3_000));
        assert_eq!(t.next_tooth().map(|r| r.time), Some(Instant(3)));
    }
}
