//! The reply grammar: everything an ELM327 prints between a command and its `>` prompt.

pub mod assemble;
pub mod belongs;
pub mod data;
pub mod interim;
pub mod status;
pub mod values;

pub use assemble::{Message, ReplyError, ReplyFormat, Response, parse_response};
pub use belongs::fits_command;
pub use data::{DataLine, Header, LineFormat};
pub use interim::{Interim, interim};
pub use status::{AdapterError, Line, classify};

/// The prompt byte that ends every reply (ELM327 data sheet, "Communicating with the ELM327").
pub const PROMPT: u8 = b'>';

/// The non-empty lines of a reply, split at CR and LF (`AT L1` adds LF), trimmed, with any
/// prompt and NUL padding (some clones send NULs) removed.
pub fn lines(reply: &[u8]) -> impl Iterator<Item = &[u8]> {
    reply
        .split(|c| matches!(*c, b'\r' | b'\n' | PROMPT))
        .map(status::trim)
        .filter(|l| !l.is_empty())
}
