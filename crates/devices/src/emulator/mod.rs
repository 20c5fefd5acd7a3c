//! The virtual dongle (`obdkit emulate`): the firmware's dongle application
//! (`crates/dongle`: the ELM327 interpreter, its CAN bus, its K-line bus on the `obd_kline`
//! tester core) run on the host with the simulated vehicle (`ecu-sim`) as its hardware,
//! served on a pseudo-terminal or TCP, so every ELM327 client (obdkit's own driver, phone
//! apps, python-OBD) can talk to a car that is not there.

pub mod car_env;
pub mod dongle;
pub mod link;
pub mod server;
pub mod sim_ports;
pub mod sim_tap;
pub mod virtual_serial;

pub use car_env::CarEnv;
pub use dongle::{Control, DongleOptions, VirtualDongle};
pub use server::{
    DongleHandle, TcpOptions, spawn_pty, spawn_tcp, spawn_tcp_dongle, spawn_tcp_with,
};
