//! The devices the Connect screen offers: serial ports found on this machine
//! (`serialport::available_ports`), plus the kinds that cannot be enumerated (TCP, SocketCAN,
//! SLCAN, KKL) with their usual defaults, and the built-in simulator.

use super::{DEFAULT_SIM_SCENARIO, DeviceSpec};

/// One row of the Connect screen's device list.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceChoice {
    /// What the mechanic reads (`USB serial /dev/ttyUSB0 (FTDI FT232R)`).
    pub label: String,
    /// The device it opens.
    pub spec: DeviceSpec,
}

/// SocketCAN interfaces on this machine (`/sys/class/net/*/type` = 280, ARPHRD_CAN), or
/// `can0` when none is found (the usual name once a CAN adapter is set up).
pub fn socketcan_choices() -> Vec<DeviceChoice> {
    let mut names: Vec<String> = std::fs::read_dir("/sys/class/net")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| std::fs::read_to_string(e.path().join("type")).is_ok_and(|t| t.trim() == "280"))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if names.is_empty() {
        names.push("can0".into());
    }
    names
        .into_iter()
        .map(|interface| DeviceChoice {
            label: format!("SocketCAN {interface}"),
            spec: DeviceSpec::SocketCan { interface },
        })
        .collect()
}

/// The fixed entries after the discovered ports: WiFi ELM327 default address, SocketCAN
/// interfaces, SLCAN and KKL at their usual paths, the simulator (every kind is opened
/// through `backends::device`).
pub fn fixed_choices() -> Vec<DeviceChoice> {
    let mut out = vec![DeviceChoice {
        label: "WiFi ELM327 (TCP 192.168.0.10:35000)".into(),
        spec: DeviceSpec::Elm327Tcp {
            host: "192.168.0.10".into(),
            port: 35000,
        },
    }];
    out.extend(socketcan_choices());
    out.extend(vec![
        DeviceChoice {
            label: "SLCAN USB-CAN stick (/dev/ttyACM0)".into(),
            spec: DeviceSpec::Slcan {
                path: "/dev/ttyACM0".into(),
                baud: None,
            },
        },
        DeviceChoice {
            label: "K-line KKL cable (/dev/ttyUSB0)".into(),
            spec: DeviceSpec::Kkl {
                path: "/dev/ttyUSB0".into(),
            },
        },
        DeviceChoice {
            label: format!(
                "Built-in simulator ({DEFAULT_SIM_SCENARIO}: cylinder 3 starts to misfire)"
            ),
            spec: DeviceSpec::Sim {
                scenario: DEFAULT_SIM_SCENARIO,
            },
        },
    ]);
    out
}

/// Every row of the Connect screen: the serial ports found now, then [`fixed_choices`];
/// with the enumeration problem, if any.
pub fn all_choices() -> (Vec<DeviceChoice>, Option<String>) {
    let (mut choices, note) = serial_choices();
    choices.extend(fixed_choices());
    (choices, note)
}

/// Serial ports found on this machine, each offered as an ELM327 (the common case); SLCAN and
/// KKL cables on the same port are chosen by typing the device string (`e` on the Connect
/// screen). An enumeration error gives an empty list and the message.
pub fn serial_choices() -> (Vec<DeviceChoice>, Option<String>) {
    match serialport::available_ports() {
        Ok(ports) => (
            ports
                .into_iter()
                .map(|p| {
                    let what = match &p.port_type {
                        serialport::SerialPortType::UsbPort(u) => format!(
                            "USB serial {}{}",
                            p.port_name,
                            u.product
                                .as_deref()
                                .map(|s| format!(" ({s})"))
                                .unwrap_or_default()
                        ),
                        serialport::SerialPortType::BluetoothPort => {
                            format!("Bluetooth serial {}", p.port_name)
                        }
                        _ => format!("Serial {}", p.port_name),
                    };
                    DeviceChoice {
                        label: format!("ELM327 on {what}"),
                        spec: DeviceSpec::Elm327Serial {
                            path: p.port_name,
                            baud: None,
                        },
                    }
                })
                .collect(),
            None,
        ),
        Err(e) => (Vec::new(), Some(format!("cannot list serial ports: {e}"))),
    }
}
