//! Read-only ISO 14229-1 (UDS) and ISO 14230-3 (KWP2000) diagnostic services for the
//! all-modules scan: what a scan tool may ask every ECU of a car (not only the emission
//! ones SAE J1979 reaches) without changing anything in it.
//!
//! The core is `#![no_std]`, sans-IO and allocation-free: request builders ([`request`],
//! [`kwp`]) return bounded [`heapless::Vec`]s; decoders ([`response`], [`kwp`]) take the
//! bytes of one message (response service ID first, no transport bytes) and return typed
//! values or a typed [`UdsError`], never panicking on any input.
//!
//! | service | request | decoder |
//! |---|---|---|
//! | UDS 0x3E TesterPresent | [`request::tester_present`] | [`response::check_tester_present`] |
//! | UDS 0x22 ReadDataByIdentifier | [`request::read_did`] | [`response::did_data`], [`ident`] |
//! | UDS 0x19 02 DTCs by status mask | [`request::dtcs_by_status`] | [`response::dtcs_by_status`] |
//! | UDS 0x19 04 snapshot | [`request::snapshot`] | [`response::snapshot`] |
//! | UDS 0x19 06 extended data | [`request::extended_data`] | [`response::extended_data`] |
//! | UDS 0x14 ClearDiagnosticInformation | [`request::clear_all`] (needs a [`ClearToken`]) | [`response::check_clear`] |
//! | KWP 0x1A ReadEcuIdentification | [`kwp::read_ecu_identification`] | [`kwp::ecu_identification`] |
//! | KWP 0x18 ReadDTCByStatus | [`kwp::dtcs_by_status_request`] | [`kwp::dtcs_by_status`] |
//!
//! [`policy`] is the one allow-list every request of the scan passes: it refuses session
//! changes other than the default session, ECU reset, security access, writes, routines,
//! downloads and uploads, and clearing without a [`ClearToken`].
//!
//! The clause numbers cited in the documentation are from public descriptions of the
//! standards (the standards' own texts were not at hand).
//!
//! The `std` feature (default) adds [`scan`]: the all-modules scan over any
//! `obd_service::Transport` that can address one ECU physically.
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod dtc;
pub mod error;
#[cfg(any(test, feature = "fuzzing"))]
#[doc(hidden)]
pub mod fuzzing;
pub mod ident;
pub mod kwp;
pub mod nrc;
pub mod policy;
pub mod request;
pub mod response;
#[cfg(feature = "std")]
pub mod scan;
pub mod sid;
pub mod status;

pub use dtc::UdsDtc;
pub use error::UdsError;
pub use policy::ClearToken;
pub use status::DtcStatus;
