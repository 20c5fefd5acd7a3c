//! The built-in simulated vehicle (`sim[:SCENARIO]`, `obdkit --sim`): `ecu_sim`'s car on
//! any of its seven protocols (ISO 15765-4 CAN 11/500 unless chosen) behind
//! `devices::sim::open_sim`, on the real clock (bus and ECU
//! timing as a real car has them), through [`ServiceVehicle`]. Its crank (`ecu_sim::crank`:
//! engine-sim's model with the scenario's faults) streams tooth events to the host-side
//! misfire monitor ([`Vehicle::tooth_events`]).

use std::path::Path;
use std::sync::atomic::{AtomicU32, Ordering};

use super::open::DeviceError;
use super::recording::Link;
use super::service_vehicle::ServiceVehicle;
use crate::vehicle::{ClearConfirmation, Identity, MisfireView, Vehicle, VehicleError};
use devices::sim::SimTransport;

/// The seed of the simulated car (one fixed car, so every run shows the same VIN).
pub const SIM_SEED: u64 = 1;

/// Seconds the simulated car has been driven when obdkit opens it (`--sim-start`).
static START_OFFSET_S: AtomicU32 = AtomicU32::new(0);

/// Every simulated car opened from now on starts `secs` seconds into its drive (the car's
/// model, DTC lifecycle and crank run ahead on opening: about 1-2 s of CPU for 600 s).
/// A process-wide choice of the command line (`--sim-start`), like the device itself.
pub fn set_start_offset_s(secs: u32) {
    START_OFFSET_S.store(secs, Ordering::Relaxed);
}

/// The start offset [`set_start_offset_s`] chose.
pub fn start_offset_s() -> u32 {
    START_OFFSET_S.load(Ordering::Relaxed)
}

/// The simulated car: J1979 through [`ServiceVehicle`] plus its crank stream.
pub struct SimCar {
    inner: ServiceVehicle<Link<SimTransport>>,
}

/// Open the simulator running `scenario` (`healthy`, `misfire3`, `lean`, `o2`) on
/// `protocol`. Record the session to `record` if given.
pub fn open_sim(
    scenario: ecu_sim::Scenario,
    protocol: obd_wire::Protocol,
    realtime: bool,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    open_sim_car_on(scenario, protocol, realtime, record).map(|c| Box::new(c) as Box<dyn Vehicle>)
}

/// The simulator on ISO 15765-4 CAN 11/500, unboxed.
pub fn open_sim_car(
    scenario: ecu_sim::Scenario,
    realtime: bool,
    record: Option<&Path>,
) -> Result<SimCar, DeviceError> {
    open_sim_car_on(
        scenario,
        super::target::DEFAULT_SIM_PROTOCOL,
        realtime,
        record,
    )
}

/// [`open_sim`], unboxed. The K-line protocols initialise the bus (5-baud init takes about
/// 2.5 s of bus time) on the first request, as a real K-line car does.
pub fn open_sim_car_on(
    scenario: ecu_sim::Scenario,
    protocol: obd_wire::Protocol,
    realtime: bool,
    record: Option<&Path>,
) -> Result<SimCar, DeviceError> {
    let mut transport = devices::sim::open_sim(protocol, scenario, SIM_SEED, realtime);
    let offset = start_offset_s();
    if offset > 0 {
        transport.fast_forward(f64::from(offset));
    }
    let identity = Identity {
        adapter: format!("obdkit built-in simulator ({})", scenario.name()),
        battery_volts: None,
        protocol: format!(
            "{} (simulated)",
            protocol.description().replace(['(', ')'], "")
        ),
    };
    let (link, rec) = Link::open(
        transport,
        record,
        &format!("sim:{}", scenario.name()),
        &identity.protocol,
    )?;
    Ok(SimCar {
        inner: ServiceVehicle::new(link, identity).with_recorder(rec),
    })
}

impl SimCar {
    /// The transport (tests drive the car's clock through it).
    pub fn transport_mut(&mut self) -> &mut SimTransport {
        self.inner.transport_mut().inner_mut()
    }
}

impl Vehicle for SimCar {
    super::delegate::delegate_j1979!(inner);
    fn clear_dtcs(&mut self, c: ClearConfirmation) -> Result<(), VehicleError> {
        self.inner.clear_dtcs(c)
    }
    fn clear_module(
        &mut self,
        target: obd_service::PhysicalTarget,
        c: ClearConfirmation,
    ) -> Result<(), VehicleError> {
        self.inner.clear_module(target, c)
    }
    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        self.inner.misfire()
    }
    fn record_misfire(&mut self, view: &MisfireView) {
        self.inner.record_misfire(view);
    }
    /// The car is advanced to the bus clock's now, then its buffered crank and cam events
    /// are taken (`ecu_sim::crank::CrankSim::drain_events`).
    fn tooth_events(&mut self) -> Result<Vec<misfire::ToothEvent>, VehicleError> {
        let t = self.transport_mut();
        // A request-free way to bring the car up to the clock: fast-forward by nothing.
        t.fast_forward(0.0);
        Ok(t.car_mut().crank_mut().drain_events().collect())
    }
}
