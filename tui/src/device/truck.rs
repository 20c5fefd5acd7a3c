//! The simulated J1939 truck as a [`Vehicle`], so the terminal UI's Overview, trouble-code
//! and Live screens show it (`obdkit --sim --sim-protocol j1939`; as a target string
//! `sim:healthy@j1939`).
//! The J1979-shaped screens get the J1939 data in their words: the active codes (DM1) as
//! "stored", the previously active ones (DM2) as "pending" with "previously active" in
//! their text, each code as `SPN n FMI m` with the SPN's name, the FMI's words and the
//! occurrence count (SAE J1939-73); the MIL from DM1's lamp; the Live screen's PIDs that
//! have a J1939 parameter (SAE J1939-71) read as that parameter. There is no VIN,
//! readiness, freeze frame or Mode 06 on J1939 here: those say "not available".
//! `obdkit scan`, `dtc` and `live` on the truck print the J1939 view itself
//! (`crate::headless::j1939`).

use super::open::DeviceError;
use crate::pid::Pid;
use crate::truck::reader::{CodeList, Truck, TruckCodes, vehicle_error};
use crate::truck::{TruckBus, TruckParam};
use crate::units::Unit;
use crate::vehicle::{
    ClearConfirmation, Dtc, DtcKind, Ecu, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView,
    Mode06Result, Overview, Vehicle, VehicleError,
};

/// The engine's source address (engine #1).
const ENGINE: u8 = 0x00;

/// The J1979 PIDs the truck answers on the Live screen, each read as a J1939 parameter.
pub const TRUCK_PIDS: [u8; 7] = [0x0C, 0x05, 0x5C, 0x5E, 0x11, 0x62, 0xA6];

/// A J1939 truck behind the [`Vehicle`] interface.
pub struct TruckVehicle<B: TruckBus + Send> {
    truck: Truck<B>,
    adapter: String,
}

/// Opens the simulated truck for the car scenario `scenario`, in real time.
pub fn open_sim_truck(scenario: ecu_sim::Scenario) -> Result<Box<dyn Vehicle>, DeviceError> {
    let tool = devices::sim_truck::open_truck(scenario, super::sim::SIM_SEED, true);
    Ok(Box::new(
        TruckVehicle::<devices::sim_truck::SimTruckTool>::new(
            Truck::new(tool),
            format!(
                "obdkit built-in simulator (J1939 truck, {})",
                scenario.name()
            ),
        ),
    ))
}

fn code_text(list: CodeList, c: &crate::truck::reader::TruckDtc) -> Dtc {
    let name = match (c.legacy_layout, c.description) {
        (true, _) => "legacy SPN layout",
        (false, Some(d)) => d,
        (false, None) => "SPN not in obdkit's table",
    };
    let oc = c
        .occurrences
        .map_or(String::new(), |n| format!(", {n} occurrence(s)"));
    let prefix = match list {
        CodeList::Active => "",
        CodeList::PreviouslyActive => "previously active: ",
    };
    Dtc {
        code: format!("SPN {} FMI {}", c.spn, c.fmi),
        description: Some(format!("{prefix}{name}: {}{oc}", c.fmi_text)),
        kind: match list {
            CodeList::Active => DtcKind::Stored,
            CodeList::PreviouslyActive => DtcKind::Pending,
        },
    }
}

fn unit_of(p: TruckParam) -> Unit {
    match p {
        TruckParam::EngineSpeed => Unit::Rpm,
        TruckParam::Coolant | TruckParam::OilTemp => Unit::Celsius,
        TruckParam::Throttle | TruckParam::Torque => Unit::Percent,
        TruckParam::Distance | TruckParam::TripDistance => Unit::Kilometre,
        _ => Unit::None,
    }
}

impl<B: TruckBus + Send> TruckVehicle<B> {
    /// The truck on `truck`, its adapter named `adapter`.
    pub fn new(truck: Truck<B>, adapter: String) -> Self {
        TruckVehicle { truck, adapter }
    }

    fn dm(&mut self, list: CodeList) -> Result<TruckCodes, VehicleError> {
        self.truck.codes(list, ENGINE).map_err(vehicle_error)
    }
}

fn not_on_j1939(what: &str) -> VehicleError {
    VehicleError::NotAvailable(format!(
        "{what} is a SAE J1979 service; this is a J1939 truck"
    ))
}

impl<B: TruckBus + Send> Vehicle for TruckVehicle<B> {
    fn identity(&mut self) -> Result<Identity, VehicleError> {
        Ok(Identity {
            adapter: self.adapter.clone(),
            battery_volts: None,
            protocol: "SAE J1939 (CAN 29/250)".into(),
        })
    }

    fn overview(&mut self) -> Result<Overview, VehicleError> {
        let ecus = self.truck.ecus().map_err(vehicle_error)?;
        let active = self.dm(CodeList::Active)?;
        Ok(Overview {
            vin: None,
            protocol: "SAE J1939 (CAN 29/250)".into(),
            ecus: ecus
                .into_iter()
                .map(|e| Ecu {
                    address: e.address,
                    name: e.role.map(str::to_string),
                })
                .collect(),
            mil_on: active.lamps.mil.status == "on",
            dtc_count: u8::try_from(active.codes.len()).unwrap_or(u8::MAX),
            ..Overview::default()
        })
    }

    fn dtcs(&mut self, kinds: &[DtcKind]) -> Result<Vec<EcuDtcs>, VehicleError> {
        let mut codes = Vec::new();
        for (kind, list) in [
            (DtcKind::Stored, CodeList::Active),
            (DtcKind::Pending, CodeList::PreviouslyActive),
        ] {
            if kinds.contains(&kind) {
                let dm = self.dm(list)?;
                codes.extend(dm.codes.iter().map(|c| code_text(list, c)));
            }
        }
        Ok(vec![EcuDtcs {
            ecu: format!("{ENGINE:02X}"),
            codes,
        }])
    }

    fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, VehicleError> {
        Err(not_on_j1939("a freeze frame (service 02)"))
    }

    fn supported_pids(&mut self) -> Result<Vec<Pid>, VehicleError> {
        Ok(TRUCK_PIDS.iter().map(|p| Pid(*p)).collect())
    }

    fn read_pids(&mut self, pids: &[Pid]) -> Result<Vec<LiveValue>, VehicleError> {
        let params: Vec<(Pid, TruckParam)> = pids
            .iter()
            .filter_map(|p| crate::truck::LiveItem::Pid(*p).truck().map(|t| (*p, t)))
            .collect();
        let only: Vec<TruckParam> = params.iter().map(|(_, t)| *t).collect();
        let values = self.truck.read(&only, ENGINE).map_err(vehicle_error)?;
        Ok(params
            .iter()
            .zip(values)
            .filter_map(|((pid, p), v)| {
                let unit = unit_of(*p);
                let name = if unit == Unit::None {
                    format!("{} ({})", p.description(), p.unit())
                } else {
                    p.description().to_string()
                };
                v.value.map(|value| LiveValue {
                    pid: *pid,
                    name,
                    value,
                    unit,
                })
            })
            .collect())
    }

    fn mode06(&mut self) -> Result<Vec<Mode06Result>, VehicleError> {
        Err(not_on_j1939("on-board monitor results (service 06)"))
    }

    fn clear_dtcs(&mut self, confirmation: ClearConfirmation) -> Result<(), VehicleError> {
        self.truck
            .clear(confirmation, ENGINE)
            .map_err(vehicle_error)
    }

    fn misfire(&mut self) -> Result<MisfireView, VehicleError> {
        Err(VehicleError::NotAvailable(
            "the simulated truck has no crank tap".into(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truck(s: ecu_sim::Scenario) -> TruckVehicle<devices::sim_truck::SimTruckTool> {
        let tool = devices::sim_truck::open_truck(s, 1, false);
        TruckVehicle::new(Truck::new(tool), "test".into())
    }

    #[test]
    fn the_screens_view_of_the_truck() {
        let mut t = truck(ecu_sim::Scenario::Misfire3);
        let ov = t.overview().unwrap();
        assert!(ov.mil_on);
        assert_eq!(ov.dtc_count, 40);
        assert_eq!(ov.ecus[0].label(), "00 (engine #1)");
        let d = t.dtcs(&[DtcKind::Stored, DtcKind::Pending]).unwrap();
        assert_eq!(d[0].codes.len(), 43);
        assert_eq!(d[0].codes[0].code, "SPN 110 FMI 0");
        assert!(
            d[0].codes[0]
                .description
                .as_deref()
                .unwrap()
                .starts_with("Engine coolant temperature: ")
        );
        assert!(
            d[0].codes[42]
                .description
                .as_deref()
                .unwrap()
                .starts_with("previously active: ")
        );
        let v = t
            .read_pids(&[Pid(0x0C), Pid(0x05), Pid(0xA6), Pid(0x42)])
            .unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[0].unit, Unit::Rpm);
        assert!(v[2].value >= 654_321.0);
        assert!(matches!(t.mode06(), Err(VehicleError::NotAvailable(_))));
        t.clear_dtcs(ClearConfirmation::typed("CLEAR").unwrap())
            .unwrap();
        assert_eq!(t.overview().unwrap().dtc_count, 0);
    }
}
