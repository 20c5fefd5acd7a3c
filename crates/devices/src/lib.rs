//! Every device obdkit opens or serves, above both the product's adapters (`backends`) and
//! the simulated vehicle (`ecu-sim`):
//!
//! - [`spec`]: the one `--device` syntax ([`spec::DeviceSpec`]) and [`spec::open`], which
//!   opens a real adapter through `backends` or the simulated car through [`sim`];
//! - [`sim`]: the real tester stacks (`backends`' ISO-TP and K-line transports, protocol
//!   detection) on the simulated car's buses, through the links of [`sim_link`];
//! - [`emulator`]: the virtual ELM327 dongle of `obdkit emulate`: the firmware's dongle
//!   application (`crates/dongle`) with the simulated car as its hardware, served on a
//!   pseudo-terminal or TCP.
#![forbid(unsafe_code)]

pub mod emulator;
#[cfg(any(test, feature = "fuzzing"))]
#[doc(hidden)]
pub mod fuzzing;
pub mod sim;
pub mod sim_link;
pub mod sim_truck;
pub mod spec;
