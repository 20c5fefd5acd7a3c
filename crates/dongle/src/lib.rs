//! The obdkit dongle application: the ELM327 interpreter (`elm327::dongle`) wired to the
//! board's CAN controller, its K-line transceiver ([`kline_bus`], running the `obd_kline`
//! tester core) and to the misfire monitor (`misfire`) fed by the crank capture.
//!
//! It is the same code on every board: the STM32F103 binary, the QEMU lm3s6965 image and
//! the host tests all drive one [`Dongle`] through the traits in [`board`]. No clock, no
//! allocation, no I/O of its own: the caller passes bytes, frames, tooth events and the time.
#![no_std]
#![forbid(unsafe_code)]

pub mod app;
pub mod board;
pub mod bxcan_timing;
pub mod can_bus;
pub mod capture_clock;
pub mod crank_queue;
pub mod kline_bus;
pub mod kline_port;
#[cfg(feature = "sim")]
pub mod sim;
pub mod tap;

pub use app::Dongle;
pub use board::{CanFault, CanPort};
pub use kline_bus::KLineObdBus;
pub use kline_port::{KLinePort, NoKLine};
