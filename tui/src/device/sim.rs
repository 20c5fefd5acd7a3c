//! The built-in simulated vehicle (`sim[:SCENARIO]`, `obdkit --sim`): `ecu_sim`'s car on
//! ISO 15765-4 CAN 11/500 behind `backends::sim::open_sim`, on the real clock (bus and ECU
//! timing as a real car has them), through [`ServiceVehicle`]. Its crank (`ecu_sim::crank`:
//! engine-sim's model with the scenario's faults) streams tooth events to the host-side
//! misfire monitor ([`Vehicle::tooth_events`]).

use std::path::Path;

use super::open::DeviceError;
use super::recording::Link;
use super::service_vehicle::ServiceVehicle;
use crate::pid::Pid;
use crate::vehicle::{
    ClearConfirmation, DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};
use backends::sim::SimTransport;

/// The seed of the simulated car (one fixed car, so every run shows the same VIN).
pub const SIM_SEED: u64 = 1;

/// The simulated car: J1979 through [`ServiceVehicle`] plus its crank stream.
pub struct SimCar {
    inner: ServiceVehicle<Link<SimTransport>>,
}

/// Open the simulator running `scenario` (`healthy`, `misfire3`, `lean`, `o2`).
/// Record the session to `record` if given.
pub fn open_sim(
    scenario: ecu_sim::Scenario,
    realtime: bool,
    record: Option<&Path>,
) -> Result<Box<dyn Vehicle>, DeviceError> {
    open_sim_car(scenario, realtime, record).map(|c| Box::new(c) as Box<dyn Vehicle>)
}

/// [`open_sim`], unboxed.
pub fn open_sim_car(
    scenario: ecu_sim::Scenario,
    realtime: bool,
    record: Option<&Path>,
) -> Result<SimCar, DeviceError> {
    let protocol = ecu_sim::Protocol::Can11_500;
    let transport = backends::sim::open_sim(protocol, scenario, SIM_SEED, realtime);
    let identity = Identity {
        adapter: format!("obdkit built-in simulator ({})", scenario.name()),
        battery_volts: None,
        protocol: "ISO 15765-4 CAN 11/500 (simulated)".into(),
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
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        self.inner.identity()
    }
    fn overview(&mut self) -> Result<Overview, VehicleError> {
        self.inner.overview()
    }
    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        self.inner.dtcs(kinds)
    }
    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        self.inner.freeze_frames()
    }
    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        self.inner.supported_pids()
    }
    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        self.inner.read_pids(pids)
    }
    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        self.inner.mode06()
    }
    fn clear_dtcs(&mut self, c: ClearConfirmation) -> Result<(), VehicleError> {
        self.inner.clear_dtcs(c)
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
