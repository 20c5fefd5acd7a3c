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

pub mod config;
pub mod decoder;
pub mod event;
pub mod markov;
pub mod monitor;
pub mod phase;
pub mod residual;
pub mod stroke;
pub mod wheel;

#[cfg(feature = "std")]
pub mod analysis;
#[cfg(feature = "std")]
pub mod io;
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
pub use wheel::{Wheel, WheelError};
