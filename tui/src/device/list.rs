//! The devices the Connect screen offers: serial ports found on this machine
//! (`serialport::available_ports`), plus the kinds that cannot be enumerated (TCP, SocketCAN,
//! SLCAN, KKL) with their usual defaults, and the built-in simulator.

use super::spec::{DEFAULT_SIM_SCENARIO, DeviceSpec};

/// One row of the Connect screen's device list.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceChoice {
    /// What the mechanic reads (`USB serial /dev/ttyUSB0 (FTDI FT232R)`).
    pub label: String,
    /// The device it opens.
    pub spec: DeviceSpec,
}

/// The fixed entries after the discovered ports: WiFi ELM327 default address, `can0`, the
/// simulator.
pub fn fixed_choices() -> Vec<DeviceChoice> {
    vec![
        DeviceChoice {
            label: "WiFi ELM327 (TCP 192.168.0.10:35000)".into(),
            spec: DeviceSpec::Elm327Tcp {
                host: "192.168.0.10".into(),
                port: 35000,
            },
        },
        DeviceChoice {
            label: "SocketCAN can0".into(),
            spec: DeviceSpec::SocketCan {
                interface: "can0".into(),
            },
        },
        DeviceChoice {
            label: format!(
                "Built-in simulator ({DEFAULT_SIM_SCENARIO}: cylinder 3 starts to misfire)"
            ),
            spec: DeviceSpec::Sim {
                scenario: DEFAULT_SIM_SCENARIO.into(),
            },
        },
    ]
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
