//! The built-in simulated car for the QEMU image and the host tests: one engine ECU on a
//! virtual 11-bit 500 kbit/s CAN bus ([`car::SimCar`], a [`crate::CanPort`]) answering a
//! small set of SAE J1979 requests ([`server`]), and a crank signal replayed from a table the
//! engine simulator generated ([`crank::CrankPlayer`]); for the host tests also a K-line
//! with `obd_kline` ECUs on a virtual clock ([`kline_line::SimKLine`], a
//! [`crate::KLinePort`]).
//!
//! It is deliberately small (it has to fit beside the application in the image); the full
//! simulated vehicle with several ECUs, K-line and fault injection is `ecu-sim` on the host.

pub mod car;
pub mod crank;
pub mod kline_drive;
pub mod kline_line;
pub mod kline_replay;
pub mod server;
