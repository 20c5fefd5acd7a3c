//! Devices: the `--device` syntax, opening a device, and listing the devices on this machine.

pub mod elm327;
pub mod list;
pub mod open;
pub mod recording;
pub mod replay;
pub mod service_vehicle;
pub mod sim;
pub mod spec;

pub use open::{DeviceError, open};
pub use spec::{DeviceSpec, SpecError};
