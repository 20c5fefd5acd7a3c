//! Heavy-duty trucks (SAE J1939) in obdkit: the parameters `live` reads by name
//! ([`params`]), the `live` argument that is a PID or a J1939 parameter ([`live_item`]),
//! reading a truck's ECUs, codes and values ([`reader`]) through a raw CAN link's
//! `backends::j1939_tool` or an ELM327 on protocol A ([`bus`]). The simulated truck is opened with `--sim --sim-protocol j1939`
//! ([`crate::device::sim_protocol`]).

pub mod bus;
pub mod live_item;
pub mod params;
pub mod reader;

pub use bus::{ElmTruck, TruckBus};
pub use live_item::LiveItem;
pub use params::TruckParam;
pub use reader::{CodeList, Truck, TruckCodes, TruckValue};
