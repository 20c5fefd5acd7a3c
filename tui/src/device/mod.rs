//! Devices: the `--device` syntax, opening a device, and listing the devices on this machine.

mod delegate;
pub mod elm327;
pub mod list;
pub mod open;
pub mod recording;
pub mod replay;
pub mod service_vehicle;
pub mod sim;
pub mod sim_protocol;
pub mod target;
pub mod truck;

/// The one `--device` syntax, from `devices::spec`.
pub use devices::spec::{DEFAULT_SIM_SCENARIO, DeviceSpec, SpecError};
pub use open::{DeviceError, open};
pub use target::Target;
