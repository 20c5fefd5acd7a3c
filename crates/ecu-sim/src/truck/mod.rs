//! The simulated truck: an SAE J1939 engine ECU on a 29-bit CAN bus at 250 kbit/s, the
//! heavy-duty counterpart of the J1979 car of [`crate::SimVehicle`]. `obdkit --sim
//! --sim-protocol j1939` and the transport-protocol conformance tests run against it.
//!
//! - [`engine::TruckEngine`]: source address 0x00; claims its address (PGN 60928,
//!   SAE J1939-81), broadcasts EEC1 (20 ms), LFE (100 ms), ET1 (1 s) and DM1 (1 s, by BAM
//!   when it holds more than one code), answers requests (PGN 59904, SAE J1939-21 §5.4.2)
//!   for those, HOURS, VD, DM1 and DM2 (RTS/CTS to a destination-specific request, BAM to a
//!   global one), clears with DM3 / DM11 (SAE J1939-73 §5.7.3, §5.7.11) and NACKs the rest.
//!   Its transport is `obd_j1939`'s `TpSender`.
//! - [`codes::TruckScenario`]: the normal truck (2 active codes, 3 previously active) and
//!   the one with 40 active codes (a 162-byte DM1, 24 TP.DT packets).
//! - [`profile`]: the drive and the J1939-71 encodings of the parameter groups.
//! - [`bus::SimJ1939Bus`]: the bus with exact frame times and arbitration;
//!   [`faults::FaultyJ1939Bus`]: the same with a fault-injecting rule in between.

pub mod bus;
pub mod codes;
pub mod engine;
pub mod faults;
pub mod profile;

pub use bus::{J1939_BITRATE, SimJ1939Bus};
pub use codes::TruckScenario;
pub use engine::{ENGINE_ADDRESS, TruckEngine};
pub use faults::{Direction, FaultAction, FaultRule, FaultyJ1939Bus};
