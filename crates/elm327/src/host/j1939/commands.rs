//! The commands the host sends for SAE J1939 through an ELM327 (ELM327 data sheet, "Using
//! J1939", "SP h", "SH xx yy zz", "MP hhhh", "DM1"): protocol A with headers on, the request
//! header `EA dd F9` (PGN 59904 to `dd` from the tool at F9, priority 6 from `AT CP 18`), and
//! the PGN request typed as the data sheet prints PGNs (`00FECA`: the ELM327's JE format
//! sends the three bytes reversed, SAE J1939-21 §5.4.2) with a response count.

use core::fmt::Write;

use heapless::String;
use obd_j1939::{Address, Pgn};

use crate::at::{AtCommand, HeaderBytes};
use crate::protocol::Protocol;

/// The source address the ELM327 requests come from (its default header `18 EA FF F9`).
pub const TOOL_ADDRESS: Address = 0xF9;
/// The response timeout set for J1939 (`AT ST FF`, 1.02 s, the longest): an ECU answers a
/// request within Tr = 200 ms (SAE J1939-21 §5.12.3), but an answer that goes out by BAM
/// waits until the node's running BAM has ended (one BAM per sender at a time, §5.10.3.5; a
/// 24-packet DM1 at 50 ms takes 1.2 s), and BAM packets may be 200 ms apart. With adaptive
/// timing (`AT AT1`) the adapter still ends a reply soon after its last frame.
pub const J1939_TIMEOUT: u8 = 0xFF;

/// The commands that put the adapter on protocol A with what the parser needs: headers on,
/// CAN formatting on (J1939 formatting on protocol A), the J1939 ELM data format, and the
/// response timeout.
pub fn setup() -> [AtCommand; 5] {
    [
        AtCommand::SetProtocol {
            auto: false,
            protocol: Some(Protocol::J1939),
        },
        AtCommand::Headers(true),
        AtCommand::CanAutoFormat(true),
        AtCommand::J1939ElmFormat(true),
        AtCommand::SetTimeout(J1939_TIMEOUT),
    ]
}

/// `AT SH EA dd F9`: requests go to `destination` (the global address FF for all nodes).
pub fn request_header(destination: Address) -> AtCommand {
    AtCommand::SetHeader(HeaderBytes {
        digits: 6,
        value: 0xEA << 16 | u32::from(destination) << 8 | u32::from(TOOL_ADDRESS),
    })
}

/// The request line for `pgn`: its six hex digits, most significant first (`00FECA`), and
/// the response count 1 (`00FECA1`: the adapter returns after the first whole answer,
/// data sheet "Response count"), because a PGN that is also broadcast periodically would
/// keep a request without a count open for as long as its broadcasts come.
pub fn request_line(pgn: Pgn) -> String<7> {
    let mut s = request_all(pgn);
    // Seven characters always fit.
    let _ = s.push('1');
    s
}

/// The request line for `pgn` without a response count (`00EE00`): every answer the
/// adapter hears until its timeout after the last one, for a PGN nobody broadcasts
/// unasked (the address claims of every node, SAE J1939-81 §4.4.1).
pub fn request_all(pgn: Pgn) -> String<7> {
    let mut s = String::new();
    // Six digits always fit.
    let _ = write!(s, "{:06X}", pgn.raw());
    s
}

/// `AT MP hhhh n` (or `hhhhhh` when the data page bits are set): monitor `pgn` until
/// `count` whole messages came (1-15), or until stopped.
pub fn monitor(pgn: Pgn, count: Option<u8>) -> AtCommand {
    AtCommand::MonitorPgn {
        pgn: pgn.raw(),
        count: count.map(|n| n.clamp(1, 15)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_commands_as_sent() {
        let s = setup().map(|c| c.encode());
        let s: [&str; 5] = core::array::from_fn(|i| s[i].as_str());
        assert_eq!(s, ["ATSPA", "ATH1", "ATCAF1", "ATJE", "ATSTFF"]);
        assert_eq!(request_header(0x00).encode().as_str(), "ATSHEA00F9");
        assert_eq!(request_header(0xFF).encode().as_str(), "ATSHEAFFF9");
        assert_eq!(request_line(Pgn::DM1).as_str(), "00FECA1");
        assert_eq!(request_line(Pgn::EEC1).as_str(), "00F0041");
        assert_eq!(request_all(Pgn::ADDRESS_CLAIMED).as_str(), "00EE00");
        assert_eq!(monitor(Pgn::ET1, Some(1)).encode().as_str(), "ATMPFEEE1");
        assert_eq!(monitor(Pgn::DM1, None).encode().as_str(), "ATMPFECA");
    }
}
