//! What the K-line tester (`crate::tester::Tester`) reports: its events (a connection, each
//! ECU's response, "response pending" and "busy, repeat request", undecodable frames, the
//! end of a request) and errors, and the service identifiers and negative response codes it
//! acts on (ISO 14230-3 §4.4 / §5.1, SAE J1979 §6.2).

use crate::frame::{FrameError, MAX_DATA, MAX_FRAME};
use crate::protocol::Protocol;

/// ISO 14230-3 §5.1: StartCommunication service identifier.
pub const START_COMMUNICATION: u8 = 0x81;
/// ISO 14230-3 §5.1: StartCommunication positive response identifier.
pub const START_COMMUNICATION_OK: u8 = 0xC1;
/// ISO 14230-3 §4.4 / SAE J1979 §6.2: negative response service identifier.
pub const NEGATIVE_RESPONSE: u8 = 0x7F;
/// ISO 14230-3 §4.4 / SAE J1979 §6.2: "busy, repeat request".
pub const NRC_BUSY_REPEAT: u8 = 0x21;
/// ISO 14230-3 §4.4 / SAE J1979 §6.2: "request correctly received, response pending".
pub const NRC_RESPONSE_PENDING: u8 = 0x78;
/// SAE J1979 §6.2 / ISO 14230-4 §6.3: the keep-alive request, service 01 PID 00.
pub const KEEP_ALIVE_REQUEST: [u8; 2] = [0x01, 0x00];

/// What went wrong on the link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkError {
    /// No sync byte within W1 max after the address (ISO 9141-2 §5.3.1).
    NoSync,
    /// The first byte after the address was not `0x55` (ISO 9141-2 §5.2.3).
    BadSync(u8),
    /// A key byte did not arrive within W2 / W3 max (ISO 9141-2 §5.3.1).
    NoKeyBytes,
    /// Key bytes that select neither ISO 9141-2 nor ISO 14230-4 (ISO 9141-2 §5.2.4).
    UnsupportedKeyBytes([u8; 2]),
    /// The inverted address did not arrive within W4 max (ISO 9141-2 §5.3.1).
    NoInvertedAddress,
    /// The byte after the inverted key byte was not the inverted address `0xCC`.
    BadInvertedAddress(u8),
    /// A byte came back different from the one sent: a collision or line fault
    /// (ISO 9141-2 §5.1 half duplex).
    EchoMismatch {
        /// The byte sent.
        sent: u8,
        /// The byte read back.
        got: u8,
    },
    /// The echo of a sent byte never came back.
    EchoTimeout,
    /// A byte arrived when none was expected.
    UnexpectedByte(u8),
    /// StartCommunication was refused with this negative response code (ISO 14230-2 §5.2.4.2).
    StartCommunicationRejected(u8),
    /// The answer to StartCommunication was neither positive nor negative.
    BadStartCommunicationResponse,
    /// No ECU answered within P2 max (ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3).
    NoResponse,
    /// A received frame was malformed.
    Frame(FrameError),
    /// Every repeat of a request was answered `7F xx 21` (ISO 14230-4 §6.4).
    BusyRepeatExhausted {
        /// The service identifier of the request.
        service: u8,
    },
    /// The keep-alive got no answer: the ECUs have dropped the session.
    KeepAliveUnanswered,
    /// More than P3 max passed without a request (the shell polled too late); the ECUs
    /// have dropped the session (ISO 9141-2 §5.3.2).
    SessionExpired,
}

/// Why a request was not accepted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RequestError {
    /// The link is not initialised.
    NotConnected,
    /// A request is still in progress.
    Busy,
    /// The data does not fit the protocol's frame.
    Frame(FrameError),
    /// Physical addressing asked of an ISO 9141-2 session, whose header has no target
    /// address (ISO 9141-2 §6: `68 6A F1` only).
    NoPhysicalAddressing,
}

/// What the tester reports to the layer above.
// no_std without allocation: the response data lives inline (bounded by MAX_DATA).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Event {
    /// Initialisation succeeded.
    Connected {
        /// The protocol the key bytes selected.
        protocol: Protocol,
        /// Key bytes 1 and 2.
        key_bytes: [u8; 2],
    },
    /// One ECU's response frame (negative responses other than 0x21 / 0x78 included).
    Response {
        /// The responding ECU's source address.
        source: u8,
        /// The data field, service identifier first.
        data: heapless::Vec<u8, MAX_DATA>,
    },
    /// An ECU answered `7F sid 78` (ISO 14230-3 response pending): it will answer within
    /// P2*max instead of P2max, and the tester now waits that long. Reported so a shell with
    /// its own response timer (an ELM327 interpreter) can extend it too.
    ResponsePending {
        /// The ECU's source address.
        source: u8,
        /// The service identifier the ECU is still working on.
        sid: u8,
    },
    /// An ECU answered `7F sid 21` (ISO 14230-3 busy, repeat request): the tester sends the
    /// request again after P3 (at most `busy_retries` times, SAE J1979 §6.2). Reported so a
    /// shell with its own response timer (an ELM327 interpreter) can wait for the repeat.
    BusyRepeat {
        /// The ECU's source address.
        source: u8,
        /// The service identifier the ECU was too busy for.
        sid: u8,
    },
    /// A response that does not decode (bad checksum, ISO 9141-2 §6 / ISO 14230-2 §4.3, or a
    /// bad header) as it was on the line; an [`Event::Error`] with the reason follows.
    /// Reported so a shell that shows such frames (an ELM327 interpreter: `<DATA ERROR`)
    /// can.
    BadFrame {
        /// The frame's bytes, header and checksum included.
        bytes: heapless::Vec<u8, MAX_FRAME>,
    },
    /// The P2 window after the last response passed in silence: the request is over.
    RequestDone {
        /// How many response frames were reported.
        responses: u8,
    },
    /// Something went wrong; after an initialisation error the tester is idle.
    Error(LinkError),
}
