//! ISO 15765-2 transport protocol (ISO-TP) for ISO 15765-4 OBD on CAN, as a sans-IO state machine.
//!
//! * [`pci`]: the N_PCI wire format (checked view + parsed `Repr`).
//! * [`Sender`] / [`Receiver`]: one direction of an ISO-TP channel each; [`Channel`] pairs
//!   them (full duplex) for one CAN ID pair.
//! * [`addressing`]: ISO 15765-4 11-bit and 29-bit OBD identifiers.
//! * [`ObdRequest`]: the tester side of one OBD request answered by up to `E` ECUs.
//! * [`EcuEndpoint`]: the ECU side (functional + physical request IDs, response ID).
//!
//! No core reads a clock: every call takes `now`, and `next_deadline` says when to call
//! `poll` again.
#![no_std]
#![forbid(unsafe_code)]

pub mod addressing;
pub mod channel;
pub mod config;
pub mod ecu;
pub mod event;
pub mod frame;
pub mod fuzzing;
pub mod obd_request;
pub mod pci;
pub mod receiver;
pub mod sender;
pub mod stmin;
pub mod timing;

pub use addressing::Addressing;
pub use channel::Channel;
pub use config::Config;
pub use ecu::EcuEndpoint;
pub use event::{Error, Event, SendError};
pub use obd_request::{EcuResponse, ObdRequest, RequestError, Target};
pub use receiver::Receiver;
pub use sender::Sender;
pub use stmin::StMin;
