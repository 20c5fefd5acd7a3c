//! SAE J1979 / ISO 15031-5 diagnostic services 01-0A: requests, decoders, DTC codec.
//!
//! The core is `#![no_std]` and allocation-free: request builders ([`request`]) return
//! bounded [`heapless::Vec`]s; decoders take the bytes of one J1979 message (starting with
//! the response service ID, e.g. `41 0C 1A F8`) and return typed values or a typed
//! [`DecodeError`], never panicking on any input.
//!
//! | service | request | decoder |
//! |---|---|---|
//! | 01 current data | [`request::current_data`] | [`pid::current_data`], [`pid::decode_pid`] |
//! | 02 freeze frame | [`request::freeze_frame`] | [`pid::freeze_frame_data`] |
//! | 03 / 07 / 0A DTCs | [`request::dtcs`] | [`dtc_list::dtcs`] |
//! | 04 clear | [`request::clear_dtcs`] | [`clear::check_clear_response`] |
//! | 05 O2 monitoring | [`request::o2_monitoring`] | [`o2::o2_result`] |
//! | 06 monitor results | [`request::on_board_monitoring`] | [`mode06::can_results`], [`mode06::kline_result`] |
//! | 08 control | [`request::control`] | [`clear::check_control_response`] |
//! | 09 vehicle info | [`request::vehicle_info`] | [`vehinfo`]; offline VIN decoding in [`vin`] |
//!
//! The `std` feature (default) adds the [`Transport`] trait every backend implements, the
//! [`Client`] that drives it, user DTC description files and serde `Serialize` on the
//! decoded types. Firmware uses `default-features = false`.
//!
//! ```
//! # #[cfg(feature = "std")] {
//! use obd_service::{Client, EcuId, EcuReply, Framing, Transport, TransportError};
//!
//! /// A one-ECU vehicle that only knows engine speed.
//! struct OneEcu;
//! impl Transport for OneEcu {
//!     fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
//!         match req {
//!             [0x01, 0x0C] => Ok(vec![EcuReply { ecu: EcuId::KLine(0x10), data: vec![0x41, 0x0C, 0x1A, 0xF8] }]),
//!             _ => Err(TransportError::NoResponse),
//!         }
//!     }
//!     fn framing(&self) -> Framing {
//!         Framing::KLine
//!     }
//! }
//!
//! let mut client = Client::new(OneEcu);
//! let readings = client.read_pids(&[obd_service::parse_pid("rpm").unwrap()]).unwrap();
//! let rpm = readings[0].data.first_value().unwrap();
//! assert_eq!((rpm.value, rpm.unit.symbol()), (1726.0, "rpm"));
//! # }
//! ```
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod bitmap;
pub mod clear;
pub mod describe;
pub mod dtc;
pub mod dtc_list;
pub mod error;
pub mod framing;
#[cfg(any(test, feature = "fuzzing"))]
#[doc(hidden)]
pub mod fuzzing;
#[cfg(feature = "std")]
pub mod inspection;
pub mod mode06;
pub mod monitor;
pub mod nrc;
pub mod o2;
pub mod pid;
pub mod request;
pub mod scaling;
pub mod sid;
pub mod unit;
pub mod vehinfo;
pub mod vin;

#[cfg(feature = "std")]
pub mod client;
#[cfg(feature = "std")]
pub mod describe_user;
#[cfg(feature = "std")]
pub mod responders;
#[cfg(feature = "std")]
pub mod transport;

pub use bitmap::SupportedSet;
pub use describe::{Description, describe};
pub use dtc::{Dtc, DtcSystem, ParseDtcError};
pub use dtc_list::DtcKind;
pub use error::DecodeError;
pub use framing::Framing;
pub use monitor::{Ignition, Monitor, MonitorState, MonitorStatus};
pub use nrc::{NegativeResponse, Nrc};
pub use pid::{PidData, PidInfo, Value, decode_pid, parse_pid, pid_info};
pub use unit::Unit;
pub use vehinfo::Vin;

#[cfg(feature = "std")]
pub use client::{
    ClearConfirmation, Client, ClientError, EcuDtcs, EcuFailure, EcuMode06, EcuValue, FreezeFrame,
    PidReading,
};
#[cfg(feature = "std")]
pub use describe_user::DtcDescriptions;
#[cfg(feature = "std")]
pub use responders::Responders;
#[cfg(feature = "std")]
pub use transport::{
    EcuId, EcuReply, PHYSICAL_UNSUPPORTED, PhysicalTarget, Transport, TransportError,
};
