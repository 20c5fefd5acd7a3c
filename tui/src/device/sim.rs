//! The built-in simulated vehicle (`sim[:SCENARIO]`, `obdkit --sim`): `ecu_sim`'s car on
//! ISO 15765-4 CAN 11/500 behind `backends::sim::open`, on the real clock (bus and ECU
//! timing as a real car has them), through [`ServiceVehicle`].

use super::open::DeviceError;
use super::service_vehicle::ServiceVehicle;
use crate::vehicle::{Identity, Vehicle};

/// The seed of the simulated car (one fixed car, so every run shows the same VIN).
pub const SIM_SEED: u64 = 1;

/// Open the simulator running `scenario` (`healthy`, `misfire3`, `lean`, `o2`).
pub fn open_sim(scenario: &str, realtime: bool) -> Result<Box<dyn Vehicle>, DeviceError> {
    let scenario: ecu_sim::Scenario =
        scenario
            .parse()
            .map_err(|e: <ecu_sim::Scenario as core::str::FromStr>::Err| {
                DeviceError::Open(e.to_string())
            })?;
    let protocol = ecu_sim::Protocol::Can11_500;
    let transport = backends::sim::open(protocol, scenario, SIM_SEED, realtime);
    Ok(Box::new(ServiceVehicle::new(
        transport,
        Identity {
            adapter: format!("obdkit built-in simulator ({})", scenario.name()),
            battery_volts: None,
            protocol: "ISO 15765-4 CAN 11/500 (simulated)".into(),
        },
    )))
}
