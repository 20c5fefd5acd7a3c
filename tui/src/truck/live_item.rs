//! What `obdkit live` is asked to read: a J1979 PID (cars) or a J1939 parameter (trucks).
//! The command line accepts both; a car is read by PID, a truck by parameter (a PID with a
//! J1939 counterpart, such as `rpm` or `coolant`, is read as that parameter).

use core::fmt;
use core::str::FromStr;

use super::params::TruckParam;
use crate::pid::Pid;

/// One value `obdkit live` reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LiveItem {
    /// A service 01 PID (SAE J1979), by hex number or name.
    Pid(Pid),
    /// A J1939 parameter with no J1979 PID (`hours`, `fuel-economy`, an SPN).
    Truck(TruckParam),
}

impl LiveItem {
    /// The J1939 parameter this reads on a truck, if there is one.
    pub fn truck(self) -> Option<TruckParam> {
        match self {
            LiveItem::Truck(t) => Some(t),
            LiveItem::Pid(p) => format!("{:02x}", p.0).parse().ok(),
        }
    }

    /// The J1979 PID this reads on a car, if it is one.
    pub fn pid(self) -> Option<Pid> {
        match self {
            LiveItem::Pid(p) => Some(p),
            LiveItem::Truck(_) => None,
        }
    }
}

impl From<Pid> for LiveItem {
    fn from(p: Pid) -> Self {
        LiveItem::Pid(p)
    }
}

impl fmt::Display for LiveItem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LiveItem::Pid(p) => write!(f, "{p}"),
            LiveItem::Truck(t) => write!(f, "{t}"),
        }
    }
}

/// Neither a PID nor a J1939 parameter.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LiveItemError(String);

impl fmt::Display for LiveItemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LiveItemError {}

impl FromStr for LiveItem {
    type Err = LiveItemError;

    fn from_str(s: &str) -> Result<Self, LiveItemError> {
        match s.parse::<Pid>() {
            Ok(p) => Ok(LiveItem::Pid(p)),
            Err(pe) => s
                .parse::<TruckParam>()
                .map(LiveItem::Truck)
                .map_err(|te| LiveItemError(format!("{pe}; on a J1939 truck: {te}"))),
        }
    }
}

/// The PIDs of `items` for a car; the first J1939-only name is an error in words.
pub fn obd_pids(items: &[LiveItem]) -> Result<Vec<Pid>, String> {
    items
        .iter()
        .map(|i| {
            i.pid().ok_or_else(|| {
                format!("{i} is a J1939 (truck) parameter; a car is read by service 01 PIDs")
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pids_first_then_truck_parameters() {
        assert_eq!("rpm".parse(), Ok(LiveItem::Pid(Pid(0x0C))));
        assert_eq!(
            LiveItem::Pid(Pid(0x0C)).truck(),
            Some(TruckParam::EngineSpeed)
        );
        assert_eq!(LiveItem::Pid(Pid(0x05)).truck(), Some(TruckParam::Coolant));
        assert_eq!("hours".parse(), Ok(LiveItem::Truck(TruckParam::Hours)));
        assert_eq!(LiveItem::Pid(Pid(0x42)).truck(), None);
        assert!("revs".parse::<LiveItem>().is_err());
        assert!(obd_pids(&["hours".parse().unwrap()]).is_err());
        assert_eq!(obd_pids(&["rpm".parse().unwrap()]), Ok(vec![Pid(0x0C)]));
    }
}
