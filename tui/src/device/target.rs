//! What obdkit connects to: a [`DeviceSpec`] (the one `--device` syntax of
//! `devices::spec`), and for the built-in simulator the protocol its car speaks (any of
//! the seven of SAE J1979 §5 / `obd_wire::Protocol`; `backends::device::OpenOptions::protocol`
//! names the same choice). Written `sim:SCENARIO@PROTOCOL` on the Connect screen
//! (`sim:misfire3@iso9141`), `--sim-protocol PROTOCOL` on the command line.

use core::fmt;
use core::str::FromStr;

use obd_wire::Protocol;

use super::DeviceSpec;
use super::sim_protocol::SimProtocol;

/// A device, plus the simulated car's protocol when the device is the simulator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Target {
    /// The device.
    pub spec: DeviceSpec,
    /// The protocol the simulated car speaks; `None` = ISO 15765-4 CAN 11/500;
    /// [`SimProtocol::J1939`] = the simulated truck. Only the simulator uses it (a real
    /// car's protocol is detected).
    pub sim_protocol: Option<SimProtocol>,
}

/// The simulated car's protocol when none is chosen.
pub const DEFAULT_SIM_PROTOCOL: Protocol = Protocol::Can11_500;

impl Target {
    /// The simulator running `scenario` on `protocol`.
    pub fn sim(scenario: ecu_sim::Scenario, protocol: impl Into<SimProtocol>) -> Self {
        Target {
            spec: DeviceSpec::Sim { scenario },
            sim_protocol: Some(protocol.into()),
        }
    }

    /// The protocol the simulated vehicle speaks, if this is the simulator.
    pub fn simulated_protocol(&self) -> Option<SimProtocol> {
        matches!(self.spec, DeviceSpec::Sim { .. }).then(|| {
            self.sim_protocol
                .unwrap_or(SimProtocol::Obd(DEFAULT_SIM_PROTOCOL))
        })
    }
}

impl From<DeviceSpec> for Target {
    fn from(spec: DeviceSpec) -> Self {
        Target {
            spec,
            sim_protocol: None,
        }
    }
}

impl fmt::Display for Target {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.spec, self.sim_protocol) {
            (DeviceSpec::Sim { .. }, Some(p)) => write!(f, "{}@{p}", self.spec),
            _ => write!(f, "{}", self.spec),
        }
    }
}

impl FromStr for Target {
    type Err = String;

    /// A `--device` string; for the simulator an optional `@PROTOCOL` (`can11-500`,
    /// `can29-500`, `can11-250`, `can29-250`, `kwp-fast`, `kwp-5baud`, `iso9141`, or
    /// `j1939` for the truck).
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.starts_with("sim")
            && let Some((dev, proto)) = s.rsplit_once('@')
        {
            let spec: DeviceSpec = dev.parse().map_err(|e| format!("{e}"))?;
            let p: SimProtocol = proto.parse().map_err(|e| format!("{e}"))?;
            return Ok(Target {
                spec,
                sim_protocol: Some(p),
            });
        }
        s.parse::<DeviceSpec>()
            .map(Target::from)
            .map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_with_every_protocol_round_trips() {
        for p in Protocol::ALL {
            for sc in ecu_sim::Scenario::ALL {
                let t = Target::sim(sc, p);
                assert_eq!(t.to_string().parse::<Target>(), Ok(t.clone()), "{t}");
                assert_eq!(t.simulated_protocol(), Some(p.into()));
            }
        }
        let t: Target = "sim:misfire3@iso9141".parse().unwrap();
        assert_eq!(t.simulated_protocol(), Some(Protocol::Iso9141_2.into()));
        let t: Target = "sim:healthy@j1939".parse().unwrap();
        assert_eq!(t.simulated_protocol(), Some(SimProtocol::J1939));
        assert_eq!(t.to_string(), "sim:healthy@j1939");
        let t: Target = "sim".parse().unwrap();
        assert_eq!(t.simulated_protocol(), Some(DEFAULT_SIM_PROTOCOL.into()));
    }

    #[test]
    fn other_devices_keep_their_syntax_and_errors_are_words() {
        let t: Target = "elm327:/dev/ttyUSB0@38400".parse().unwrap();
        assert_eq!(t.to_string(), "elm327:/dev/ttyUSB0@38400");
        assert_eq!(t.simulated_protocol(), None);
        let e = "sim:misfire3@j1850".parse::<Target>().unwrap_err();
        assert!(e.contains("j1850") && e.contains("iso9141"), "{e}");
        let e = "sim:flat-tyre@iso9141".parse::<Target>().unwrap_err();
        assert!(e.contains("flat-tyre"), "{e}");
        assert!("bluetooth:x".parse::<Target>().is_err());
    }
}
