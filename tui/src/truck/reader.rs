//! Reading a J1939 truck for the screens and commands: its ECUs (address claims), trouble
//! codes with lamps (DM1 active, DM2 previously active, SAE J1939-73 §5.7.1-§5.7.2), the
//! parameters of [`TruckParam`], and the DM11 / DM3 clears behind the same
//! [`ClearConfirmation`] as service 04. Plain, serialisable data, like [`crate::vehicle`].

use backends::j1939_tool::{ClearKind, J1939Error};
use obd_j1939::dm::{FlashStatus, Lamp, LampStatus, SpnConversion};
use obd_j1939::params::Param;
use obd_j1939::{Address, DiagnosticMessage, Pgn};
use obd_wire::Duration;
use serde::Serialize;

use super::bus::TruckBus;
use super::params::TruckParam;
use crate::vehicle::ClearConfirmation;

/// How long a broadcast value stays current: 1.5 × ET1's 1 s period (SAE J1939-71).
pub const FRESH: Duration = Duration::from_millis(1500);
/// The longest a read waits for the broadcasts it needs (one ET1 / DM1 period and a bit).
pub const BROADCAST_WAIT: Duration = Duration::from_millis(1200);

/// One ECU on the truck's bus.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruckEcu {
    /// Source address, two hex digits.
    pub address: String,
    /// What the preferred-address table of SAE J1939 appendix B calls that address.
    pub role: Option<&'static str>,
    /// Its NAME (SAE J1939-81 §4.1.1) as 16 hex digits, if it claimed its address.
    pub name: Option<String>,
}

/// A lamp of DM1/DM2 in words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LampView {
    /// `on`, `off`, `reserved`, `not available`.
    pub status: &'static str,
    /// `slow`, `fast`, or none.
    pub flash: Option<&'static str>,
}

/// The four lamps (SAE J1939-73 §5.7.1).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LampsView {
    /// Malfunction indicator lamp.
    pub mil: LampView,
    /// Red stop lamp.
    pub red_stop: LampView,
    /// Amber warning lamp.
    pub amber_warning: LampView,
    /// Engine protect lamp.
    pub protect: LampView,
}

impl LampsView {
    fn of(l: &obd_j1939::Lamps) -> Self {
        LampsView {
            mil: lamp(l.mil),
            red_stop: lamp(l.red_stop),
            amber_warning: lamp(l.amber_warning),
            protect: lamp(l.protect),
        }
    }

    /// "MIL on, red stop on, amber warning on, protect off".
    pub fn summary(&self) -> String {
        let one = |n: &str, l: &LampView| match l.flash {
            Some(f) => format!("{n} {} ({f} flash)", l.status),
            None => format!("{n} {}", l.status),
        };
        [
            one("MIL", &self.mil),
            one("red stop", &self.red_stop),
            one("amber warning", &self.amber_warning),
            one("protect", &self.protect),
        ]
        .join(", ")
    }
}

fn lamp(l: Lamp) -> LampView {
    LampView {
        status: match l.status {
            LampStatus::Off => "off",
            LampStatus::On => "on",
            LampStatus::Reserved => "reserved",
            LampStatus::NotAvailable => "not available",
        },
        flash: match l.flash {
            FlashStatus::Slow => Some("slow"),
            FlashStatus::Fast => Some("fast"),
            _ => None,
        },
    }
}

/// One J1939 trouble code.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruckDtc {
    /// The SPN (suspect parameter number).
    pub spn: u32,
    /// The FMI (failure mode identifier, 0-31).
    pub fmi: u8,
    /// The occurrence count (`None`: not available).
    pub occurrences: Option<u8>,
    /// The SPN's name from `obd-j1939`'s table, if listed (never for a legacy layout).
    pub description: Option<&'static str>,
    /// The FMI in words (SAE J1939-73 appendix A).
    pub fmi_text: &'static str,
    /// True when the code uses an older SPN conversion method (CM = 1): its SPN is
    /// uncertain and not looked up.
    pub legacy_layout: bool,
}

/// Which DM list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CodeList {
    /// DM1: active.
    Active,
    /// DM2: previously active.
    PreviouslyActive,
}

impl CodeList {
    /// The words the commands use.
    pub fn label(self) -> &'static str {
        match self {
            CodeList::Active => "active",
            CodeList::PreviouslyActive => "previously active",
        }
    }

    fn pgn(self) -> Pgn {
        match self {
            CodeList::Active => Pgn::DM1,
            CodeList::PreviouslyActive => Pgn::DM2,
        }
    }
}

/// One ECU's DM1 or DM2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruckCodes {
    /// The ECU's source address.
    pub ecu: String,
    /// Which list.
    pub list: CodeList,
    /// The lamps the message carries.
    pub lamps: LampsView,
    /// The codes.
    pub codes: Vec<TruckDtc>,
}

/// One parameter's current value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruckValue {
    /// The parameter.
    pub param: TruckParam,
    /// Its name (`engine-speed`).
    pub name: &'static str,
    /// The SPN.
    pub spn: u32,
    /// The value, if valid.
    pub value: Option<f64>,
    /// Its unit.
    pub unit: &'static str,
    /// `ok`, or why there is no value: `not available`, `error`, `reserved`, `no answer`.
    pub status: String,
}

/// What a truck read failed with, in the words of [`crate::vehicle::VehicleError`].
pub fn vehicle_error(e: J1939Error) -> crate::vehicle::VehicleError {
    use crate::vehicle::VehicleError;
    match e {
        J1939Error::Link(l) => VehicleError::Adapter(l.to_string()),
        J1939Error::NoAnswer { .. } => VehicleError::NoResponse(e.to_string()),
        J1939Error::Refused { .. } => VehicleError::Refused(e.to_string()),
        J1939Error::Transport(_) => VehicleError::Adapter(e.to_string()),
    }
}

/// The preferred source addresses of SAE J1939 appendix B (industry group global) obdkit
/// names.
pub fn address_role(a: Address) -> Option<&'static str> {
    Some(match a {
        0x00 => "engine #1",
        0x01 => "engine #2",
        0x03 => "transmission #1",
        0x0B => "brakes - system controller",
        0x17 => "instrument cluster #1",
        0x21 => "body controller",
        0xF9 => "off-board diagnostic tool #1",
        _ => return None,
    })
}

/// A truck behind a J1939 tool session or an ELM327 on protocol A ([`TruckBus`]).
pub struct Truck<B: TruckBus> {
    /// The way to the truck.
    pub tool: B,
}

impl<B: TruckBus> Truck<B> {
    /// The truck on `tool`.
    pub fn new(tool: B) -> Self {
        Truck { tool }
    }

    /// The ECUs that claim an address when asked (SAE J1939-81 §4.4.1) or are heard
    /// within 300 ms.
    pub fn ecus(&mut self) -> Result<Vec<TruckEcu>, J1939Error> {
        let found = self.tool.discover(Duration::from_millis(300))?;
        Ok(found
            .into_iter()
            .filter(|(a, _)| *a != backends::j1939_tool::TOOL_ADDRESS && *a != obd_j1939::NULL)
            .map(|(a, n)| TruckEcu {
                address: format!("{a:02X}"),
                role: address_role(a),
                name: n.map(|n| format!("{:016X}", n.0)),
            })
            .collect())
    }

    /// DM1 or DM2 of the ECU at `address`, asked for directly (RTS/CTS when it is long).
    pub fn codes(&mut self, list: CodeList, address: Address) -> Result<TruckCodes, J1939Error> {
        let data = self.tool.request(list.pgn(), address)?;
        let dm = DiagnosticMessage::parse(&data).map_err(|_| J1939Error::NoAnswer {
            pgn: list.pgn(),
            address,
        })?;
        let codes = dm
            .dtcs()
            .map(|d| {
                let legacy = d.conversion == SpnConversion::Legacy;
                TruckDtc {
                    spn: d.spn.raw(),
                    fmi: d.fmi.raw(),
                    occurrences: d.occurrences,
                    description: if legacy { None } else { d.spn.name() },
                    fmi_text: d.fmi.description(),
                    legacy_layout: legacy,
                }
            })
            .collect();
        Ok(TruckCodes {
            ecu: format!("{address:02X}"),
            list,
            lamps: LampsView::of(&dm.lamps),
            codes,
        })
    }

    /// The current values of `params` from the ECU at `address`: broadcasts heard within
    /// [`FRESH`] (waiting [`BROADCAST_WAIT`] at most for the missing ones), the on-request
    /// groups (HOURS, VD) asked for.
    pub fn read(
        &mut self,
        params: &[TruckParam],
        address: Address,
    ) -> Result<Vec<TruckValue>, J1939Error> {
        let mut broadcast: Vec<Pgn> = Vec::new();
        for p in params.iter().filter(|p| !p.on_request()) {
            if !broadcast.contains(&p.pgn()) {
                broadcast.push(p.pgn());
            }
        }
        let heard = self
            .tool
            .broadcasts(&broadcast, address, FRESH, BROADCAST_WAIT)?;
        let mut asked: Vec<(Pgn, Result<Vec<u8>, J1939Error>)> = Vec::new();
        for p in params.iter().filter(|p| p.on_request()) {
            if !asked.iter().any(|(g, _)| *g == p.pgn()) {
                let r = self.tool.request(p.pgn(), address);
                if let Err(J1939Error::Link(e)) = r {
                    return Err(J1939Error::Link(e));
                }
                asked.push((p.pgn(), r));
            }
        }
        Ok(params
            .iter()
            .map(|p| {
                let data = if p.on_request() {
                    asked
                        .iter()
                        .find(|(g, _)| *g == p.pgn())
                        .and_then(|(_, r)| r.as_ref().ok().cloned())
                } else {
                    broadcast
                        .iter()
                        .position(|g| *g == p.pgn())
                        .and_then(|i| heard.get(i).cloned().flatten())
                };
                let decoded = data.map(|d| p.decode(&d));
                let (value, status) = match decoded {
                    None => (None, "no answer".to_string()),
                    Some(Param::Value(v)) => (Some(v), "ok".to_string()),
                    Some(Param::NotAvailable) => (None, "not available".to_string()),
                    Some(Param::Error) => (None, "error".to_string()),
                    Some(Param::Reserved) => (None, "reserved".to_string()),
                };
                TruckValue {
                    param: *p,
                    name: p.name(),
                    spn: p.spn(),
                    value,
                    unit: p.unit(),
                    status,
                }
            })
            .collect())
    }

    /// Clears the active (DM11) and previously active (DM3) codes of `address`, with the
    /// user's confirmation (the typed CLEAR or `--yes` that service 04 needs).
    pub fn clear(
        &mut self,
        confirmation: ClearConfirmation,
        address: Address,
    ) -> Result<(), J1939Error> {
        // The one proof of the user's answer becomes the core's two (one per request).
        let _proof: ClearConfirmation = confirmation;
        let (Some(dm11), Some(dm3)) = (
            obd_j1939::ClearConfirmation::from_command_line(true, true),
            obd_j1939::ClearConfirmation::from_command_line(true, true),
        ) else {
            return Err(J1939Error::Refused {
                pgn: Pgn::DM11,
                address,
                control: obd_j1939::request::AckControl::AccessDenied,
            });
        };
        self.tool.clear(ClearKind::Active, dm11, address)?;
        self.tool.clear(ClearKind::PreviouslyActive, dm3, address)
    }
}
