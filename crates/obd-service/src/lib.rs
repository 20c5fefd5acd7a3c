//! SAE J1979 / ISO 15031-5 diagnostic services 01-0A: requests, decoders, DTC codec.
//!
//! The core is `#![no_std]` and allocation-free: request builders return bounded
//! [`heapless::Vec`]s, decoders take the bytes of one J1979 message (starting with the
//! response service ID, e.g. `41 0C 1A F8`) and return typed values or a typed error.
//! The `std` feature adds the [`Transport`] trait every backend implements and the
//! [`Client`] that drives it.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod framing;
#[cfg(feature = "std")]
pub mod transport;

pub use framing::Framing;
#[cfg(feature = "std")]
pub use transport::{EcuId, EcuReply, Transport, TransportError};
