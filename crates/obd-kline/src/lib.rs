//! ISO 9141-2 and ISO 14230-4 (KWP2000) K-line data link, as a sans-IO state machine.
//!
//! The cores never touch a UART: they return [`LineAction`]s (set baud, drive the line
//! for a time, release it, send a byte) and are fed received bytes (and, on the ECU side,
//! line level changes) with their arrival time. Time is [`obd_wire::Instant`].
//!
//! - [`frame`]: the frame grammar shared by tester and ECU (ISO 9141-2 §6, ISO 14230-2 §4).
//! - [`tester`]: the scan-tool side (initialisation, requests, responses, keep-alive).
//! - [`ecu`]: the ECU side, for the simulated vehicle.
//! - [`virtual_line`]: a tester and ECUs wired together on a virtual clock.
//!
//! A shell runs the tester like this (any UART with break control, e.g. a KKL cable):
//!
//! ```text
//! tester.connect(now, InitMode::FiveBaud);
//! loop {
//!     while let Some(a) = tester.poll(now()) {
//!         match a {
//!             LineAction::SetBaud(b) => uart.set_baud(b),
//!             LineAction::Drive { level: Low, .. } => uart.set_break(true),
//!             LineAction::Drive { level: High, .. } | LineAction::Release => uart.set_break(false),
//!             LineAction::Send(b) => uart.write(b),
//!         }
//!     }
//!     while let Some(e) = tester.poll_event() { /* Connected, Response, RequestDone, Error */ }
//!     match uart.read_until(tester.next_deadline()) {
//!         Some(byte) => tester.on_byte(now(), byte), // echoes too
//!         None => {}                                 // deadline reached: poll again
//!     }
//! }
//! ```
#![no_std]
#![forbid(unsafe_code)]

pub mod action;
pub mod assembler;
pub mod checksum;
pub mod ecu;
pub mod five_baud;
pub mod frame;
pub mod protocol;
pub mod tester;
pub mod tester_event;
pub mod timing;
pub mod tx;
pub mod virtual_line;

pub use action::{LineAction, LineLevel};
pub use ecu::{EcuConfig, EcuEvent, EcuResponder};
pub use frame::{Frame, FrameError, Header, KwpAddressing, decode};
pub use protocol::{InitMode, Protocol};
pub use tester::{Event, LinkError, RequestError, Tester};
pub use timing::{EcuTiming, TesterTiming};
pub use virtual_line::{Party, Trace, VirtualLine};
