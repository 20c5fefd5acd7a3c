//! Markov-chain misfire monitor (crank tooth timing -> per-cylinder fault probability),
//! `no_std` core with `std` analysis.
//!
//! The method is the one of *Misfire fault detection in spark ignition engine using hybrid
//! model* (2010), chapters 6 and 7; equation numbers in the docs are the thesis's.
#![no_std]
#![forbid(unsafe_code)]

pub mod event;
pub mod wheel;

pub use event::{Channel, ToothEvent};
pub use wheel::{Wheel, WheelError};
