//! Markov-chain misfire monitor (crank tooth timing -> per-cylinder fault probability),
//! `no_std` core with `std` analysis.
//!
//! The method is the one of *Misfire fault detection in spark ignition engine using hybrid
//! model* (2010), chapters 6 and 7; equation numbers in the docs are the thesis's.
//!
//! - Core (`no_std`, no allocation, integers on the per-tooth path): [`decoder`] (tooth
//!   index from the wheel's reference), [`phase`] (720-degree phase from cam or igniter),
//!   [`stroke`] (per-cylinder windows and peaks), [`residual`] (Eq 6.8 / 6.18, Eq 6.9),
//!   [`markov`] (F, counts, decisions), tied together by [`monitor::Monitor`].
//! - Part 2 (issue 3, `no_std` too): [`profile`] (tooth-spacing / window corrections learned
//!   on a healthy stretch), [`classify`] (per-combustion-event misfire flags), [`regulation`]
//!   (200 / 1000-revolution windows, P030n / P0300, pending / confirmed / MIL, Mode 06),
//!   [`cusum`] (per-cylinder sequential early warning), tied together by
//!   [`detector::Detector`]; with `std`, [`live`] (the live crank tap on the host).
//! - `std` feature: [`analysis`] (P, pi, p(n), eigenvalues, convergence, ROC, histograms,
//!   reliability), [`io`] (tooth-event CSV, waveforms to edges) and [`report`] (a whole run
//!   through the monitor, serialisable for the CLI).
#![no_std]
#![forbid(unsafe_code)]
// Matrix and per-cylinder code indexes several arrays with one index; iterator rewrites of
// those loops read worse than the equations they implement.
#![allow(clippy::needless_range_loop)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod catalyst;
pub mod classify;
pub mod config;
pub mod continuous;
pub mod cusum;
pub mod decoder;
pub mod detector;
pub mod event;
pub mod markov;
pub mod monitor;
pub mod phase;
pub mod profile;
pub mod regulation;
pub mod residual;
pub mod stroke;
pub mod verdict;
pub mod wheel;

#[cfg(feature = "std")]
pub mod analysis;
#[cfg(feature = "std")]
pub mod io;
#[cfg(feature = "std")]
pub mod live;
#[cfg(feature = "std")]
pub mod report;

pub use config::{
    ConfigError, MAX_CYLINDERS, MonitorConfig, PeakKind, PhaseSource, Reference, ResidualKind,
};
pub use decoder::{Decoded, SyncLossReason, ToothDecoder};
pub use event::{Channel, ToothEvent};
pub use markov::MarkovCounters;
pub use monitor::{CycleObservation, Monitor, Output, Status, SyncEvent};
pub use stroke::StrokeObservation;

pub use catalyst::CatalystTable;
pub use classify::{ClassifierConfig, EventClassifier, EventVerdict, Gate};
pub use continuous::ContinuousMisfire;
pub use cusum::{Cusum, CusumConfig};
pub use detector::{Detector, DetectorConfig, DetectorOutput};
pub use profile::{Profile, ProfileLearner, Q16_ONE};
pub use regulation::{
    CodeSet, CodeStatus, MisfireCode, Mode06Test, RegulationConfig, RegulationEvent,
    RegulationMonitor,
};
pub use verdict::{DecidedBy, Verdict};
pub use wheel::{Wheel, WheelError};
