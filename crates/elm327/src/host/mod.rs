//! The host side's sans-IO core: the prompt-synchronised exchange, the init / protocol
//! detection / speed-up detection state machine, request building and baud search.
//! [`crate::blocking`] drives it over a real link.

pub mod baud;
pub mod exchange;
pub mod init;
pub mod j1939;
pub mod request;
pub mod session;

pub use exchange::{Exchange, ExchangeError, Progress};
pub use init::{Attempt, Config, Init, InitError, Step};
pub use session::{Capabilities, Quirks, Session};
