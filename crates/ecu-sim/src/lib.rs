//! A simulated vehicle: J1979 ECUs on CAN and K-line with realistic timing and fault injection.
#![forbid(unsafe_code)]

pub mod can_bus;
pub mod can_ecu;
pub mod can_timing;
pub mod car;
pub mod clock;
pub mod dtc;
pub mod fault;
pub mod fuzzing;
pub mod kline_bus;
pub mod misfire_truth;
pub mod protocol;
pub mod readiness;
pub mod responder;
pub mod rng;
pub mod scenario;
pub mod server;
pub mod sim_vehicle;
pub mod vehicle;
pub mod vin;

pub use clock::{Clock, RealClock, VirtualClock};
pub use protocol::Protocol;
pub use scenario::Scenario;
pub use sim_vehicle::SimVehicle;
