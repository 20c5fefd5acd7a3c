//! What the simulated vehicle speaks (`--sim-protocol`): one of the seven OBD-II protocols
//! of `obd_wire::Protocol` (the car), or SAE J1939 (the truck of `ecu_sim::truck`, on its
//! own 29-bit 250 kbit/s bus). J1939 is not an OBD-II protocol, so it is not in
//! `Protocol::ALL` and the OBD protocol search never tries it.

use core::fmt;
use core::str::FromStr;

use obd_wire::Protocol;

/// The simulated vehicle's protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimProtocol {
    /// The J1979 car on one OBD-II protocol.
    Obd(Protocol),
    /// The J1939 truck (SAE J1939-21 on CAN 29-bit, 250 kbit/s).
    J1939,
}

/// The name of the J1939 choice on the command line.
pub const J1939_NAME: &str = "j1939";

/// Every choice, in the order the Connect screen offers them: the seven OBD-II protocols of
/// `Protocol::ALL`, then the J1939 truck.
pub const ALL: [SimProtocol; 8] = {
    let mut out = [SimProtocol::J1939; 8];
    let mut i = 0;
    while i < Protocol::ALL.len() {
        out[i] = SimProtocol::Obd(Protocol::ALL[i]);
        i += 1;
    }
    out
};

impl SimProtocol {
    /// The OBD-II protocol, `None` for the truck.
    pub fn obd(self) -> Option<Protocol> {
        match self {
            SimProtocol::Obd(p) => Some(p),
            SimProtocol::J1939 => None,
        }
    }

    /// Words for the screens: "SAE J1939 (CAN 29/250)".
    pub fn description(self) -> &'static str {
        match self {
            SimProtocol::Obd(p) => p.description(),
            SimProtocol::J1939 => "SAE J1939 (CAN 29/250)",
        }
    }
}

impl From<Protocol> for SimProtocol {
    fn from(p: Protocol) -> Self {
        SimProtocol::Obd(p)
    }
}

impl fmt::Display for SimProtocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimProtocol::Obd(p) => write!(f, "{p}"),
            SimProtocol::J1939 => f.write_str(J1939_NAME),
        }
    }
}

/// Neither an OBD-II protocol name nor `j1939`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownSimProtocol(String);

impl fmt::Display for UnknownSimProtocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}, or {J1939_NAME} (the simulated truck)", self.0)
    }
}

impl std::error::Error for UnknownSimProtocol {}

impl FromStr for SimProtocol {
    type Err = UnknownSimProtocol;
    fn from_str(s: &str) -> Result<Self, UnknownSimProtocol> {
        if s.trim().eq_ignore_ascii_case(J1939_NAME) {
            return Ok(SimProtocol::J1939);
        }
        s.parse::<Protocol>()
            .map(SimProtocol::Obd)
            .map_err(|e| UnknownSimProtocol(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_choice_once() {
        assert_eq!(ALL[7], SimProtocol::J1939);
        for p in Protocol::ALL {
            assert_eq!(ALL.iter().filter(|s| **s == SimProtocol::Obd(p)).count(), 1);
        }
    }

    #[test]
    fn j1939_or_an_obd_protocol() {
        assert_eq!("j1939".parse(), Ok(SimProtocol::J1939));
        assert_eq!("J1939".parse(), Ok(SimProtocol::J1939));
        assert_eq!("iso9141".parse(), Ok(SimProtocol::Obd(Protocol::Iso9141_2)));
        for p in Protocol::ALL {
            let s = SimProtocol::Obd(p);
            assert_eq!(s.to_string().parse(), Ok(s));
        }
        let e = "j1850".parse::<SimProtocol>().unwrap_err().to_string();
        assert!(e.contains("iso9141") && e.contains("j1939"), "{e}");
    }
}
