//! The host side of protocol A, SAE J1939 through an ELM327 (ELM327 data sheet, "Using
//! J1939"): the printed line read back into a frame ([`mod@line`]), the lines of a reply or
//! monitor reassembled into messages ([`assemble`]), and the commands that select the
//! protocol and ask for PGNs ([`commands`]). Sans-IO; `crate::blocking::j1939` drives it.

pub mod assemble;
pub mod commands;
pub mod line;

pub use assemble::{Assembler, Event, Received, ReplyLineError};
pub use line::{LineError, parse_line};
