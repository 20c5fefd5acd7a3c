//! The `--device` string of issue 5 item 2, parsed into a typed [`DeviceSpec`].
//!
//! Syntax: `elm327:/dev/ttyUSB0[@38400]`, `elm327+tcp://HOST:PORT`, `socketcan:can0`,
//! `slcan:/dev/ttyACM0[@BAUD]`, `kkl:/dev/ttyUSB0`, `sim[:SCENARIO]`, `replay:FILE`.

use core::fmt;
use core::str::FromStr;

/// The scenario `obdkit --sim` runs: a car whose cylinder 3 starts to misfire after a while.
pub const DEFAULT_SIM_SCENARIO: &str = "misfire3";

/// One device, as named on the command line (issue 5 item 2 syntax).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceSpec {
    /// An ELM327 compatible on a serial port (USB, Bluetooth SPP); `baud` `None` = auto search.
    Elm327Serial {
        /// Serial device path, e.g. `/dev/ttyUSB0` or `COM3`.
        path: String,
        /// Fixed baud rate, or `None` to search.
        baud: Option<u32>,
    },
    /// An ELM327 compatible WiFi adapter reached over TCP.
    Elm327Tcp {
        /// Host name or address.
        host: String,
        /// TCP port (35000 on most WiFi clones).
        port: u16,
    },
    /// A Linux SocketCAN interface.
    SocketCan {
        /// Interface name, e.g. `can0`.
        interface: String,
    },
    /// An SLCAN (Lawicel) USB-CAN stick on a serial port.
    Slcan {
        /// Serial device path.
        path: String,
        /// Serial baud rate, `None` = the stick's default.
        baud: Option<u32>,
    },
    /// A raw K-line (KKL) cable on a serial port.
    Kkl {
        /// Serial device path.
        path: String,
    },
    /// The built-in simulated vehicle.
    Sim {
        /// Scenario name (`healthy`, `misfire3`, ...).
        scenario: String,
    },
    /// A recorded session replayed as a device.
    Replay {
        /// Path of the recording.
        file: String,
    },
}

/// Why a `--device` string was rejected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SpecError {
    /// The part before `:` is not a known device kind.
    UnknownKind(String),
    /// The kind needs a path, interface, host or file after `:`.
    MissingTarget(&'static str),
    /// The `@BAUD` suffix is not a positive number.
    BadBaud(String),
    /// `elm327+tcp://` needs `HOST:PORT` with a numeric port.
    BadTcpAddress(String),
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpecError::UnknownKind(k) => write!(
                f,
                "unknown device kind `{k}` (expected elm327, elm327+tcp, socketcan, slcan, kkl, sim or replay)"
            ),
            SpecError::MissingTarget(kind) => {
                write!(
                    f,
                    "`{kind}` needs a target after the colon, e.g. {}",
                    example(kind)
                )
            }
            SpecError::BadBaud(b) => write!(f, "baud rate `{b}` is not a positive number"),
            SpecError::BadTcpAddress(a) => {
                write!(
                    f,
                    "TCP address `{a}` must be HOST:PORT, e.g. elm327+tcp://192.168.0.10:35000"
                )
            }
        }
    }
}

impl std::error::Error for SpecError {}

fn example(kind: &str) -> &'static str {
    match kind {
        "elm327" => "elm327:/dev/ttyUSB0@38400",
        "socketcan" => "socketcan:can0",
        "slcan" => "slcan:/dev/ttyACM0",
        "kkl" => "kkl:/dev/ttyUSB0",
        "replay" => "replay:session.obdrec",
        _ => "elm327:/dev/ttyUSB0",
    }
}

fn non_empty<'a>(kind: &'static str, s: &'a str) -> Result<&'a str, SpecError> {
    if s.is_empty() {
        Err(SpecError::MissingTarget(kind))
    } else {
        Ok(s)
    }
}

/// Split `PATH[@BAUD]`. The baud is taken after the last `@` only if it is all digits, so a
/// path containing `@` without a baud is still accepted.
fn path_and_baud(kind: &'static str, s: &str) -> Result<(String, Option<u32>), SpecError> {
    let s = non_empty(kind, s)?;
    if let Some((path, baud)) = s.rsplit_once('@') {
        let path = non_empty(kind, path)?;
        match baud.parse::<u32>() {
            Ok(b) if b > 0 => Ok((path.to_string(), Some(b))),
            _ => Err(SpecError::BadBaud(baud.to_string())),
        }
    } else {
        Ok((s.to_string(), None))
    }
}

impl FromStr for DeviceSpec {
    type Err = SpecError;

    fn from_str(s: &str) -> Result<Self, SpecError> {
        let s = s.trim();
        if let Some(rest) = s.strip_prefix("elm327+tcp://") {
            let (host, port) = rest
                .rsplit_once(':')
                .ok_or_else(|| SpecError::BadTcpAddress(rest.to_string()))?;
            let port: u16 = port
                .parse()
                .ok()
                .filter(|p| *p > 0)
                .ok_or_else(|| SpecError::BadTcpAddress(rest.to_string()))?;
            if host.is_empty() {
                return Err(SpecError::BadTcpAddress(rest.to_string()));
            }
            return Ok(DeviceSpec::Elm327Tcp {
                host: host.to_string(),
                port,
            });
        }
        let (kind, target) = match s.split_once(':') {
            Some((k, t)) => (k, t),
            None => (s, ""),
        };
        match kind {
            "elm327" => {
                let (path, baud) = path_and_baud("elm327", target)?;
                Ok(DeviceSpec::Elm327Serial { path, baud })
            }
            "socketcan" => Ok(DeviceSpec::SocketCan {
                interface: non_empty("socketcan", target)?.to_string(),
            }),
            "slcan" => {
                let (path, baud) = path_and_baud("slcan", target)?;
                Ok(DeviceSpec::Slcan { path, baud })
            }
            "kkl" => Ok(DeviceSpec::Kkl {
                path: non_empty("kkl", target)?.to_string(),
            }),
            "sim" => Ok(DeviceSpec::Sim {
                scenario: if target.is_empty() {
                    DEFAULT_SIM_SCENARIO.to_string()
                } else {
                    target.to_string()
                },
            }),
            "replay" => Ok(DeviceSpec::Replay {
                file: non_empty("replay", target)?.to_string(),
            }),
            other => Err(SpecError::UnknownKind(other.to_string())),
        }
    }
}

impl fmt::Display for DeviceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceSpec::Elm327Serial { path, baud: None } => write!(f, "elm327:{path}"),
            DeviceSpec::Elm327Serial {
                path,
                baud: Some(b),
            } => write!(f, "elm327:{path}@{b}"),
            DeviceSpec::Elm327Tcp { host, port } => write!(f, "elm327+tcp://{host}:{port}"),
            DeviceSpec::SocketCan { interface } => write!(f, "socketcan:{interface}"),
            DeviceSpec::Slcan { path, baud: None } => write!(f, "slcan:{path}"),
            DeviceSpec::Slcan {
                path,
                baud: Some(b),
            } => write!(f, "slcan:{path}@{b}"),
            DeviceSpec::Kkl { path } => write!(f, "kkl:{path}"),
            DeviceSpec::Sim { scenario } => write!(f, "sim:{scenario}"),
            DeviceSpec::Replay { file } => write!(f, "replay:{file}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<DeviceSpec, SpecError> {
        s.parse()
    }

    #[test]
    fn elm327_serial_with_and_without_baud() {
        assert_eq!(
            p("elm327:/dev/ttyUSB0@38400"),
            Ok(DeviceSpec::Elm327Serial {
                path: "/dev/ttyUSB0".into(),
                baud: Some(38400)
            })
        );
        assert_eq!(
            p("elm327:COM3"),
            Ok(DeviceSpec::Elm327Serial {
                path: "COM3".into(),
                baud: None
            })
        );
        assert_eq!(
            p("elm327:/dev/ttyUSB0@fast"),
            Err(SpecError::BadBaud("fast".into()))
        );
        assert_eq!(
            p("elm327:/dev/ttyUSB0@0"),
            Err(SpecError::BadBaud("0".into()))
        );
        assert_eq!(p("elm327:"), Err(SpecError::MissingTarget("elm327")));
        assert_eq!(p("elm327"), Err(SpecError::MissingTarget("elm327")));
        assert_eq!(p("elm327:@38400"), Err(SpecError::MissingTarget("elm327")));
    }

    #[test]
    fn elm327_tcp() {
        assert_eq!(
            p("elm327+tcp://192.168.0.10:35000"),
            Ok(DeviceSpec::Elm327Tcp {
                host: "192.168.0.10".into(),
                port: 35000
            })
        );
        assert!(matches!(
            p("elm327+tcp://host"),
            Err(SpecError::BadTcpAddress(_))
        ));
        assert!(matches!(
            p("elm327+tcp://host:x"),
            Err(SpecError::BadTcpAddress(_))
        ));
        assert!(matches!(
            p("elm327+tcp://:35000"),
            Err(SpecError::BadTcpAddress(_))
        ));
        assert!(matches!(
            p("elm327+tcp://h:0"),
            Err(SpecError::BadTcpAddress(_))
        ));
        assert!(matches!(
            p("elm327+tcp://h:70000"),
            Err(SpecError::BadTcpAddress(_))
        ));
    }

    #[test]
    fn can_kline_sim_replay() {
        assert_eq!(
            p("socketcan:can0"),
            Ok(DeviceSpec::SocketCan {
                interface: "can0".into()
            })
        );
        assert_eq!(
            p("slcan:/dev/ttyACM0@115200"),
            Ok(DeviceSpec::Slcan {
                path: "/dev/ttyACM0".into(),
                baud: Some(115200)
            })
        );
        assert_eq!(
            p("kkl:/dev/ttyUSB1"),
            Ok(DeviceSpec::Kkl {
                path: "/dev/ttyUSB1".into()
            })
        );
        assert_eq!(
            p("sim"),
            Ok(DeviceSpec::Sim {
                scenario: "misfire3".into()
            })
        );
        assert_eq!(
            p("sim:healthy"),
            Ok(DeviceSpec::Sim {
                scenario: "healthy".into()
            })
        );
        assert_eq!(
            p("replay:run.obdrec"),
            Ok(DeviceSpec::Replay {
                file: "run.obdrec".into()
            })
        );
        assert_eq!(p("replay:"), Err(SpecError::MissingTarget("replay")));
        assert_eq!(p("socketcan"), Err(SpecError::MissingTarget("socketcan")));
        assert_eq!(
            p("bluetooth:x"),
            Err(SpecError::UnknownKind("bluetooth".into()))
        );
        assert_eq!(p(""), Err(SpecError::UnknownKind("".into())));
    }

    #[test]
    fn display_round_trips() {
        for s in [
            "elm327:/dev/ttyUSB0",
            "elm327:/dev/ttyUSB0@38400",
            "elm327+tcp://10.0.0.1:35000",
            "socketcan:vcan0",
            "slcan:/dev/ttyACM0@115200",
            "kkl:/dev/ttyUSB0",
            "sim:healthy",
            "replay:a.rec",
        ] {
            assert_eq!(p(s).unwrap().to_string(), s);
        }
    }

    #[test]
    fn errors_explain_themselves() {
        let e = p("elm327:").unwrap_err().to_string();
        assert!(e.contains("elm327:/dev/ttyUSB0@38400"), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_strings_never_panic_and_round_trip(s in ".{0,40}") {
            if let Ok(spec) = s.parse::<DeviceSpec>() {
                let again: DeviceSpec = spec.to_string().parse().unwrap();
                proptest::prop_assert_eq!(again, spec);
            }
        }
    }
}
