//! Host links: serial, TCP, Bluetooth LE, SocketCAN, SLCAN and KKL adapters behind one
//! vehicle transport.
#![forbid(unsafe_code)]

pub mod ble;
pub mod can_connect;
pub mod can_link;
pub mod can_transport;
pub mod detect;
pub mod device;
pub mod elm327_j1939;
pub mod elm327_transport;
#[cfg(any(test, feature = "fuzzing"))]
#[doc(hidden)]
pub mod fuzzing;
pub mod j1939_detect;
pub mod j1939_tool;
pub mod kkl;
pub mod kline_link;
pub mod kline_transport;
pub mod open_error;
pub mod protocol_cache;
pub mod serial;
pub mod slcan;
pub mod socketcan_link;
pub mod tcp;
