//! The recording format: one JSON object per line, its `kind` naming what it is
//! (see `docs/session-recording.md`).
//!
//! ```text
//! {"kind":"header","format":"obdkit-session","version":2,"obdkit":"0.1.0","started":"2026-12-12T15:19:27.000Z","started_unix_ms":1796829567000,"device":"elm327:/dev/ttyUSB0","protocol":"ISO 15765-4 CAN 11/500","framing":"can"}
//! {"kind":"request","t_us":1200,"seq":1,"data":"010C"}
//! {"kind":"response","t_us":48200,"seq":1,"latency_us":47000,"replies":[{"ecu":"7E8","data":"410C1AF8"}]}
//! {"kind":"response","t_us":98000,"seq":2,"latency_us":50000,"error":{"type":"no_response"}}
//! {"kind":"value","t_us":48300,"ecu":"7E8","pid":"0C","name":"Engine speed","short":"rpm","value":1726.0,"unit":"rpm"}
//! {"kind":"misfire","t_us":50000,"probability":[0.01,0.02,0.65,0.01],"misfires":[0,1,14,0],"cycles":420}
//! ```

use obd_service::{EcuId, EcuReply, Framing, TransportError};
use serde::{Deserialize, Serialize};

use crate::hex::HexBytes;

/// The value of the header's `format` field.
pub const FORMAT: &str = "obdkit-session";

/// The format version this crate writes; it reads this and every earlier one.
///
/// - 1: the first format.
/// - 2: `misfire` lines may carry `regulation` ([`crate::RegulationSnapshot`]). A version-1
///   file has no such field and reads as before (no regulation view).
pub const VERSION: u32 = 2;

/// The first line of a recording session (a file appended to several times holds several
/// sessions, each starting with its header; `t_us` counts from the latest header).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`FORMAT`].
    pub format: String,
    /// The format version, [`VERSION`].
    pub version: u32,
    /// The obdkit version that wrote the file.
    pub obdkit: String,
    /// Wall-clock start of the session, RFC 3339 UTC (`2026-12-12T15:19:27.123Z`).
    pub started: String,
    /// The same instant as milliseconds since the Unix epoch.
    pub started_unix_ms: u64,
    /// The device specification the session was opened with (`elm327:/dev/ttyUSB0`).
    pub device: String,
    /// The protocol in words, as detected (`ISO 15765-4 CAN 11/500`), if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol: Option<String>,
    /// The J1979 framing of the replies (`can` or `kline`), what replay reports.
    pub framing: RecordedFraming,
}

/// [`Framing`] as recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedFraming {
    /// ISO 15765-4.
    Can,
    /// ISO 9141-2 / ISO 14230-4 / SAE J1850.
    Kline,
}

impl From<Framing> for RecordedFraming {
    fn from(f: Framing) -> Self {
        match f {
            Framing::Can => RecordedFraming::Can,
            Framing::KLine => RecordedFraming::Kline,
        }
    }
}

impl From<RecordedFraming> for Framing {
    fn from(f: RecordedFraming) -> Self {
        match f {
            RecordedFraming::Can => Framing::Can,
            RecordedFraming::Kline => Framing::KLine,
        }
    }
}

/// One ECU's message in a response line: [`EcuReply`] with the bytes as hex.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedReply {
    /// The ECU (`7E8`, `18DAF110`, `10`, `?`).
    pub ecu: EcuId,
    /// The J1979 message, response SID first.
    pub data: HexBytes,
}

impl From<&EcuReply> for RecordedReply {
    fn from(r: &EcuReply) -> Self {
        RecordedReply {
            ecu: r.ecu,
            data: HexBytes(r.data.clone()),
        }
    }
}

impl From<RecordedReply> for EcuReply {
    fn from(r: RecordedReply) -> Self {
        EcuReply {
            ecu: r.ecu,
            data: r.data.0,
        }
    }
}

/// A [`TransportError`] as recorded: `{"type":"no_response"}`,
/// `{"type":"protocol","detail":"ISO-TP sequence error"}`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", content = "detail", rename_all = "snake_case")]
pub enum RecordedError {
    /// [`TransportError::NoResponse`].
    NoResponse,
    /// [`TransportError::Timeout`].
    Timeout,
    /// [`TransportError::BadRequest`].
    BadRequest(String),
    /// [`TransportError::Protocol`].
    Protocol(String),
    /// [`TransportError::Disconnected`].
    Disconnected(String),
    /// [`TransportError::Io`], and any error kind added to `TransportError` later (its text).
    Io(String),
}

impl From<&TransportError> for RecordedError {
    fn from(e: &TransportError) -> Self {
        match e {
            TransportError::NoResponse => RecordedError::NoResponse,
            TransportError::Timeout => RecordedError::Timeout,
            TransportError::BadRequest(s) => RecordedError::BadRequest(s.clone()),
            TransportError::Protocol(s) => RecordedError::Protocol(s.clone()),
            TransportError::Disconnected(s) => RecordedError::Disconnected(s.clone()),
            TransportError::Io(s) => RecordedError::Io(s.clone()),
            other => RecordedError::Io(other.to_string()),
        }
    }
}

impl From<RecordedError> for TransportError {
    fn from(e: RecordedError) -> Self {
        match e {
            RecordedError::NoResponse => TransportError::NoResponse,
            RecordedError::Timeout => TransportError::Timeout,
            RecordedError::BadRequest(s) => TransportError::BadRequest(s),
            RecordedError::Protocol(s) => TransportError::Protocol(s),
            RecordedError::Disconnected(s) => TransportError::Disconnected(s),
            RecordedError::Io(s) => TransportError::Io(s),
        }
    }
}

/// A request sent to the vehicle (written before it is sent, so a crash during the
/// exchange still shows what was asked).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RequestLine {
    /// Microseconds since the session header.
    pub t_us: u64,
    /// Sequence number of the exchange in its session, from 1.
    pub seq: u64,
    /// The J1979 request bytes (`010C`).
    pub data: HexBytes,
}

/// What the transport returned for request `seq`: its replies, or the typed error.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResponseLine {
    /// Microseconds since the session header, when the answer was complete.
    pub t_us: u64,
    /// The request this answers.
    pub seq: u64,
    /// Microseconds from sending the request to the answer (what real-time replay waits).
    pub latency_us: u64,
    /// Every ECU message, in arrival order (absent when `error` is present).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replies: Option<Vec<RecordedReply>>,
    /// The transport error (absent when `replies` is present).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<RecordedError>,
}

impl ResponseLine {
    /// The outcome as the transport returned it; `None` when the line has both or neither
    /// of `replies` and `error`.
    pub fn outcome(&self) -> Option<Result<Vec<EcuReply>, TransportError>> {
        match (&self.replies, &self.error) {
            (Some(r), None) => Some(Ok(r.iter().cloned().map(EcuReply::from).collect())),
            (None, Some(e)) => Some(Err(e.clone().into())),
            _ => None,
        }
    }
}

/// One decoded scalar value (SAE J1979 service 01 PID, ISO 15031-5 Annex B scaling).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValueLine {
    /// Microseconds since the session header.
    pub t_us: u64,
    /// The ECU that sent it.
    pub ecu: EcuId,
    /// The PID, two hex digits (`0C`).
    pub pid: String,
    /// Human-readable name (`Engine speed`).
    pub name: String,
    /// Short name (`rpm`).
    pub short: String,
    /// The scaled value (`null` in the file for a non-finite value, read back as NaN).
    #[serde(deserialize_with = "crate::nullable::f64")]
    pub value: f64,
    /// The unit symbol (`rpm`, `°C`, `` for none).
    pub unit: String,
}

/// A misfire monitor line: when, and the snapshot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MisfireLine {
    /// Microseconds since the session header.
    pub t_us: u64,
    /// The monitor's state.
    #[serde(flatten)]
    pub snapshot: MisfireSnapshot,
}

/// A snapshot of the misfire monitor: the per-cylinder limiting fault probability of the
/// thesis's Markov chain (the stationary distribution of the transition-count matrix) and
/// the misfire counts so far.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MisfireSnapshot {
    /// Per-cylinder fault probability (limiting distribution), cylinder 1 first
    /// (`null` in the file for an undefined one, read back as NaN).
    #[serde(deserialize_with = "crate::nullable::f64_vec")]
    pub probability: Vec<f64>,
    /// Per-cylinder misfire counts, cylinder 1 first.
    pub misfires: Vec<u64>,
    /// Engine cycles observed.
    pub cycles: u64,
    /// The decision threshold in force, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// The transition-count matrix (row = from state, column = to state), if kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transitions: Option<Vec<Vec<u64>>>,
    /// Where the data comes from (`crank tap`, `simulator`, a file name), if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// The ECU's own Mode 06 misfire counts (MIDs A2-AD), cylinder 1 first, if read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ecu_counts: Option<Vec<u64>>,
    /// The regulation view (windows, codes, MIL, early warnings, gate, driving cycle), if
    /// the monitor had one (format version 2; absent in version 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regulation: Option<crate::RegulationSnapshot>,
    /// The monitor's one verdict (named cylinders, which view decided, the words), if it had
    /// one (absent in older recordings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<VerdictSnapshot>,
}

/// The misfire monitor's one verdict at a snapshot.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VerdictSnapshot {
    /// The named cylinders (1-based), empty when healthy.
    pub suspects: Vec<u8>,
    /// Which view decided (`regulation`, `continuous_misfire`, `counts`, `early_warning`,
    /// `chain`, `nothing`).
    pub decided_by: String,
    /// The verdict in words.
    pub words: String,
}

/// A free-text note (user action, "clear DTCs confirmed", connect progress).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct NoteLine {
    /// Microseconds since the session header.
    pub t_us: u64,
    /// The note.
    pub text: String,
}

/// One line of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// Start of a session.
    Header(Header),
    /// A request, before it is sent.
    Request(RequestLine),
    /// The transport's answer to a request.
    Response(ResponseLine),
    /// A decoded value.
    Value(ValueLine),
    /// Misfire monitor data.
    Misfire(MisfireLine),
    /// A note.
    Note(NoteLine),
}

impl Event {
    /// Microseconds since the session header (0 for a header).
    pub fn t_us(&self) -> u64 {
        match self {
            Event::Header(_) => 0,
            Event::Request(r) => r.t_us,
            Event::Response(r) => r.t_us,
            Event::Value(v) => v.t_us,
            Event::Misfire(m) => m.t_us,
            Event::Note(n) => n.t_us,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_service::EcuReply;

    #[test]
    fn lines_have_the_documented_shape() {
        let req = Event::Request(RequestLine {
            t_us: 1200,
            seq: 1,
            data: HexBytes(vec![0x01, 0x0C]),
        });
        assert_eq!(
            serde_json::to_string(&req).unwrap(),
            r#"{"kind":"request","t_us":1200,"seq":1,"data":"010C"}"#
        );
        let reply = EcuReply {
            ecu: "7E8".parse().unwrap(),
            data: vec![0x41, 0x0C, 0x1A, 0xF8],
        };
        let resp = Event::Response(ResponseLine {
            t_us: 48200,
            seq: 1,
            latency_us: 47000,
            replies: Some(vec![(&reply).into()]),
            error: None,
        });
        let json = serde_json::to_string(&resp).unwrap();
        assert_eq!(
            json,
            r#"{"kind":"response","t_us":48200,"seq":1,"latency_us":47000,"replies":[{"ecu":"7E8","data":"410C1AF8"}]}"#
        );
        assert_eq!(serde_json::from_str::<Event>(&json).unwrap(), resp);
        let err = Event::Response(ResponseLine {
            t_us: 5,
            seq: 2,
            latency_us: 4,
            replies: None,
            error: Some(RecordedError::Protocol("BUS ERROR".into())),
        });
        let json = serde_json::to_string(&err).unwrap();
        assert_eq!(
            json,
            r#"{"kind":"response","t_us":5,"seq":2,"latency_us":4,"error":{"type":"protocol","detail":"BUS ERROR"}}"#
        );
        assert_eq!(serde_json::from_str::<Event>(&json).unwrap(), err);
        let none =
            r#"{"kind":"response","t_us":5,"seq":2,"latency_us":4,"error":{"type":"no_response"}}"#;
        let Event::Response(r) = serde_json::from_str::<Event>(none).unwrap() else {
            panic!("not a response")
        };
        assert_eq!(r.outcome(), Some(Err(TransportError::NoResponse)));
    }

    #[test]
    fn every_transport_error_survives_the_format() {
        for e in [
            TransportError::NoResponse,
            TransportError::Timeout,
            TransportError::BadRequest("x".into()),
            TransportError::Protocol("y".into()),
            TransportError::Disconnected("z".into()),
            TransportError::Io("w".into()),
        ] {
            let rec = RecordedError::from(&e);
            let json = serde_json::to_string(&rec).unwrap();
            let back: RecordedError = serde_json::from_str(&json).unwrap();
            assert_eq!(TransportError::from(back), e);
        }
    }

    #[test]
    fn a_response_with_both_or_neither_has_no_outcome() {
        let mut r = ResponseLine {
            t_us: 0,
            seq: 1,
            latency_us: 0,
            replies: None,
            error: None,
        };
        assert_eq!(r.outcome(), None);
        r.replies = Some(vec![]);
        assert_eq!(r.outcome(), Some(Ok(vec![])));
        r.error = Some(RecordedError::Timeout);
        assert_eq!(r.outcome(), None);
    }
}
