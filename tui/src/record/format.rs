//! The recording format: JSON lines, one [`Entry`] per vehicle request, first line a header.
//!
//! ```text
//! {"obdkit_recording":1}
//! {"t_ms":0,"call":{"Identity":{"Ok":{"adapter":"ELM327 v1.5",...}}}}
//! {"t_ms":412,"call":{"ReadPids":{"pids":[12],"result":{"Ok":[...]}}}}
//! ```
//! Each line is written and flushed before the next request, so a file cut short by a crash
//! or a pulled cable is still valid up to its last complete line.

use core::fmt;

use serde::{Deserialize, Serialize};

use crate::pid::Pid;
use crate::vehicle::{
    DtcKind, EcuDtcs, FreezeFrame, Identity, LiveValue, MisfireView, Mode06Result, Overview,
    VehicleError,
};

/// The first line of every recording.
pub const HEADER: &str = r#"{"obdkit_recording":1}"#;

/// One request and what the vehicle answered (the [`crate::vehicle::Vehicle`] methods).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum Call {
    /// `Vehicle::identity`.
    Identity(Result<Identity, VehicleError>),
    /// `Vehicle::overview`.
    Overview(Result<Overview, VehicleError>),
    /// `Vehicle::dtcs`.
    Dtcs {
        kinds: Vec<DtcKind>,
        result: Result<Vec<EcuDtcs>, VehicleError>,
    },
    /// `Vehicle::freeze_frames`.
    FreezeFrames(Result<Vec<FreezeFrame>, VehicleError>),
    /// `Vehicle::supported_pids`.
    SupportedPids(Result<Vec<Pid>, VehicleError>),
    /// `Vehicle::read_pids`.
    ReadPids {
        pids: Vec<Pid>,
        result: Result<Vec<LiveValue>, VehicleError>,
    },
    /// `Vehicle::mode06`.
    Mode06(Result<Vec<Mode06Result>, VehicleError>),
    /// `Vehicle::clear_dtcs`.
    ClearDtcs(Result<(), VehicleError>),
    /// `Vehicle::misfire`.
    Misfire(Result<MisfireView, VehicleError>),
}

impl Call {
    /// Which request this is, as an index (for the replay queues).
    pub fn kind(&self) -> usize {
        match self {
            Call::Identity(_) => 0,
            Call::Overview(_) => 1,
            Call::Dtcs { .. } => 2,
            Call::FreezeFrames(_) => 3,
            Call::SupportedPids(_) => 4,
            Call::ReadPids { .. } => 5,
            Call::Mode06(_) => 6,
            Call::ClearDtcs(_) => 7,
            Call::Misfire(_) => 8,
        }
    }
}

/// Number of [`Call`] kinds.
pub const CALL_KINDS: usize = 9;

/// One line of a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Milliseconds since the recording started.
    pub t_ms: u64,
    /// The request and its answer.
    pub call: Call,
}

/// Why a recording could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ParseError {
    /// The first line is not [`HEADER`].
    NotARecording,
    /// A line that is not a valid entry (1-based line number, reason).
    BadLine(usize, String),
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::NotARecording => {
                write!(f, "not an obdkit recording (first line must be {HEADER})")
            }
            ParseError::BadLine(n, why) => write!(f, "line {n}: {why}"),
        }
    }
}

impl std::error::Error for ParseError {}

/// Parse a whole recording. A last line without its newline (cut short by a crash) is
/// ignored if it does not parse; any other bad line is an error naming it.
pub fn parse(text: &str) -> Result<Vec<Entry>, ParseError> {
    let mut lines = text.split('\n').enumerate().peekable();
    match lines.next() {
        Some((_, h)) if h.trim() == HEADER => {}
        _ => return Err(ParseError::NotARecording),
    }
    let mut out = Vec::new();
    while let Some((i, line)) = lines.next() {
        let last = lines.peek().is_none();
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Entry>(line) {
            Ok(e) => out.push(e),
            Err(_) if last && !text.ends_with('\n') => break,
            Err(e) => return Err(ParseError::BadLine(i + 1, e.to_string())),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_required() {
        assert_eq!(parse(""), Err(ParseError::NotARecording));
        assert_eq!(parse("{}\n"), Err(ParseError::NotARecording));
        assert_eq!(parse(&format!("{HEADER}\n")), Ok(vec![]));
    }

    #[test]
    fn bad_line_is_named_and_a_torn_tail_is_dropped() {
        let good = serde_json::to_string(&Entry {
            t_ms: 5,
            call: Call::ClearDtcs(Ok(())),
        })
        .unwrap();
        let text = format!("{HEADER}\n{good}\ngarbage\n{good}\n");
        assert!(matches!(parse(&text), Err(ParseError::BadLine(3, _))));
        let torn = format!("{HEADER}\n{good}\n{}", &good[..good.len() / 2]);
        assert_eq!(parse(&torn).unwrap().len(), 1);
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_text_never_panics(s in "(?s).{0,300}") {
            let _ = parse(&s);
            let _ = parse(&format!("{HEADER}\n{s}"));
        }

        #[test]
        fn arbitrary_bytes_never_panic(b in proptest::collection::vec(proptest::num::u8::ANY, 0..300)) {
            let _ = parse(&String::from_utf8_lossy(&b));
        }
    }
}
