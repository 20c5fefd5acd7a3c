//! Reading a recording back, including one cut short by a crash: a torn last line (of the
//! file, or of a session that a later `append` continued) is reported and skipped, and
//! nothing before it is lost. Any other bad line is a typed error with its line number.

use std::collections::BTreeMap;
use std::io::{self, Read};
use std::path::Path;

use obd_service::{EcuReply, TransportError};

use crate::event::{Event, FORMAT, Header, MisfireSnapshot, RequestLine, VERSION};

/// Why a file is not a readable recording.
#[derive(Debug)]
pub enum ReadError {
    /// The file could not be read.
    Io(io::Error),
    /// The file holds no complete header line.
    Empty,
    /// The first line is not an obdkit session header (1-based line number).
    NotARecording {
        /// The line.
        line: usize,
    },
    /// A header with a format version newer than this reader knows.
    UnsupportedVersion {
        /// The line.
        line: usize,
        /// The version found.
        version: u32,
    },
    /// A line that is not valid UTF-8 JSON of a known kind, in the middle of a session.
    BadLine {
        /// The line.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A response whose request is not earlier in the same session.
    OrphanResponse {
        /// The line.
        line: usize,
        /// Its sequence number.
        seq: u64,
    },
    /// A request or response whose sequence number was already used in the session.
    DuplicateSeq {
        /// The line.
        line: usize,
        /// The sequence number.
        seq: u64,
    },
    /// A response with both or neither of `replies` and `error`.
    BadResponse {
        /// The line.
        line: usize,
    },
}

impl core::fmt::Display for ReadError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "cannot read the recording: {e}"),
            ReadError::Empty => f.write_str("the recording is empty (no session header)"),
            ReadError::NotARecording { line } => {
                write!(
                    f,
                    "line {line}: not an obdkit session recording (no {FORMAT} header)"
                )
            }
            ReadError::UnsupportedVersion { line, version } => write!(
                f,
                "line {line}: recording format version {version}, this obdkit reads up to {VERSION}"
            ),
            ReadError::BadLine { line, reason } => write!(f, "line {line}: {reason}"),
            ReadError::OrphanResponse { line, seq } => {
                write!(
                    f,
                    "line {line}: response to request {seq}, which is not recorded before it"
                )
            }
            ReadError::DuplicateSeq { line, seq } => {
                write!(f, "line {line}: sequence number {seq} used twice")
            }
            ReadError::BadResponse { line } => {
                write!(
                    f,
                    "line {line}: a response needs exactly one of replies and error"
                )
            }
        }
    }
}

impl std::error::Error for ReadError {}

impl From<io::Error> for ReadError {
    fn from(e: io::Error) -> Self {
        ReadError::Io(e)
    }
}

/// A line that was skipped as torn by a crash.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkippedLine {
    /// 1-based line number.
    pub line: usize,
    /// Why it did not parse.
    pub reason: String,
}

/// One request and what the transport returned for it.
#[derive(Clone, Debug, PartialEq)]
pub struct Exchange {
    /// The request's sequence number in its session.
    pub seq: u64,
    /// When the request was sent, microseconds since its session header.
    pub t_us: u64,
    /// The J1979 request bytes.
    pub request: Vec<u8>,
    /// Microseconds from the request to the answer.
    pub latency_us: u64,
    /// The replies, or the transport error.
    pub outcome: Result<Vec<EcuReply>, TransportError>,
}

/// One session: a header and what followed it until the next header.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    /// The header.
    pub header: Header,
    /// The header's line number.
    pub line: usize,
    /// Every event after the header, in file order, with its line number.
    pub events: Vec<(usize, Event)>,
    /// The answered requests, in the order of their answers.
    pub exchanges: Vec<Exchange>,
    /// Requests without an answer (the session ended, or crashed, during the exchange).
    pub unanswered: Vec<u64>,
}

/// A whole recording file.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The sessions, in file order (one per `Recorder::append`).
    pub sessions: Vec<Session>,
    /// Lines skipped as torn by a crash.
    pub skipped: Vec<SkippedLine>,
}

fn parse_line(bytes: &[u8]) -> Result<Event, String> {
    let text = core::str::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {e}"))?;
    serde_json::from_str(text).map_err(|e| e.to_string())
}

fn is_header(e: &Result<Event, String>) -> bool {
    matches!(e, Ok(Event::Header(_)))
}

impl Recording {
    /// Read the recording at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Recording, ReadError> {
        Self::from_bytes(&std::fs::read(path)?)
    }

    /// Read a recording from any reader (read to the end first).
    pub fn from_reader(mut r: impl Read) -> Result<Recording, ReadError> {
        let mut buf = Vec::new();
        r.read_to_end(&mut buf)?;
        Self::from_bytes(&buf)
    }

    /// Parse the bytes of a recording. Never panics, whatever the bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Recording, ReadError> {
        let lines: Vec<(usize, Result<Event, String>)> = bytes
            .split(|&b| b == b'\n')
            .enumerate()
            .map(|(i, l)| (i + 1, l.strip_suffix(b"\r").unwrap_or(l)))
            .filter(|(_, l)| !l.iter().all(u8::is_ascii_whitespace))
            .map(|(n, l)| (n, parse_line(l)))
            .collect();
        let mut skipped = Vec::new();
        let mut sessions: Vec<Session> = Vec::new();
        let mut requests: BTreeMap<u64, RequestLine> = BTreeMap::new();
        let mut answered: std::collections::BTreeSet<u64> = Default::default();
        for (i, (line, parsed)) in lines.iter().enumerate() {
            let line = *line;
            let event = match parsed {
                Ok(e) => e.clone(),
                Err(reason) => {
                    // Torn by a crash: the file's last line, or the last before a new header.
                    let torn = lines.get(i + 1).is_none_or(|(_, next)| is_header(next));
                    if torn {
                        skipped.push(SkippedLine {
                            line,
                            reason: reason.clone(),
                        });
                        continue;
                    }
                    if sessions.is_empty() {
                        return Err(ReadError::NotARecording { line });
                    }
                    return Err(ReadError::BadLine {
                        line,
                        reason: reason.clone(),
                    });
                }
            };
            if let Event::Header(h) = &event {
                if h.format != FORMAT {
                    return Err(ReadError::NotARecording { line });
                }
                if h.version > VERSION || h.version == 0 {
                    return Err(ReadError::UnsupportedVersion {
                        line,
                        version: h.version,
                    });
                }
                if let Some(s) = sessions.last_mut() {
                    s.unanswered = requests.keys().copied().collect();
                }
                requests.clear();
                answered.clear();
                sessions.push(Session {
                    header: h.clone(),
                    line,
                    events: Vec::new(),
                    exchanges: Vec::new(),
                    unanswered: Vec::new(),
                });
                continue;
            }
            let Some(session) = sessions.last_mut() else {
                return Err(ReadError::NotARecording { line });
            };
            match &event {
                Event::Request(r) => {
                    if answered.contains(&r.seq) || requests.contains_key(&r.seq) {
                        return Err(ReadError::DuplicateSeq { line, seq: r.seq });
                    }
                    requests.insert(r.seq, r.clone());
                }
                Event::Response(resp) => {
                    if answered.contains(&resp.seq) {
                        return Err(ReadError::DuplicateSeq {
                            line,
                            seq: resp.seq,
                        });
                    }
                    let Some(req) = requests.remove(&resp.seq) else {
                        return Err(ReadError::OrphanResponse {
                            line,
                            seq: resp.seq,
                        });
                    };
                    let outcome = resp.outcome().ok_or(ReadError::BadResponse { line })?;
                    answered.insert(resp.seq);
                    session.exchanges.push(Exchange {
                        seq: resp.seq,
                        t_us: req.t_us,
                        request: req.data.0,
                        latency_us: resp.latency_us,
                        outcome,
                    });
                }
                _ => {}
            }
            session.events.push((line, event));
        }
        let Some(last) = sessions.last_mut() else {
            return Err(ReadError::Empty);
        };
        last.unanswered = requests.keys().copied().collect();
        Ok(Recording { sessions, skipped })
    }

    /// Every exchange of every session, in file order.
    pub fn exchanges(&self) -> impl Iterator<Item = &Exchange> {
        self.sessions.iter().flat_map(|s| s.exchanges.iter())
    }

    /// Seconds from the first session's start to the start of each session (wall clock),
    /// so that appended sessions follow one another on one time axis.
    pub fn session_offsets(&self) -> Vec<f64> {
        let first = self
            .sessions
            .first()
            .map_or(0, |s| s.header.started_unix_ms);
        self.sessions
            .iter()
            .map(|s| s.header.started_unix_ms.saturating_sub(first) as f64 / 1000.0)
            .collect()
    }

    /// Every misfire snapshot with its time in seconds on the recording's time axis
    /// ([`Recording::session_offsets`]), in file order: what a misfire view replays.
    pub fn misfire_snapshots(&self) -> Vec<(f64, &MisfireSnapshot)> {
        let mut out = Vec::new();
        for (s, offset) in self.sessions.iter().zip(self.session_offsets()) {
            for (_, e) in &s.events {
                if let Event::Misfire(m) = e {
                    out.push((offset + m.t_us as f64 / 1e6, &m.snapshot));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = r#"{"kind":"header","format":"obdkit-session","version":1,"obdkit":"0.1.0","started":"1970-01-01T00:00:00.000Z","started_unix_ms":0,"device":"sim","framing":"can"}"#;
    const REQ1: &str = r#"{"kind":"request","t_us":10,"seq":1,"data":"010C"}"#;
    const RESP1: &str = r#"{"kind":"response","t_us":50,"seq":1,"latency_us":40,"replies":[{"ecu":"7E8","data":"410C1AF8"}]}"#;

    fn text(lines: &[&str]) -> String {
        lines.iter().map(|l| format!("{l}\n")).collect()
    }

    fn err(s: &str) -> ReadError {
        Recording::from_bytes(s.as_bytes()).unwrap_err()
    }

    #[test]
    fn reads_exchanges() {
        let r = Recording::from_bytes(text(&[HEADER, REQ1, RESP1]).as_bytes()).unwrap();
        assert_eq!(r.sessions.len(), 1);
        let x = &r.sessions[0].exchanges[0];
        assert_eq!((x.seq, x.t_us, x.latency_us), (1, 10, 40));
        assert_eq!(x.request, vec![0x01, 0x0C]);
        assert_eq!(
            x.outcome.as_ref().unwrap()[0].data,
            vec![0x41, 0x0C, 0x1A, 0xF8]
        );
        assert!(r.skipped.is_empty());
        assert!(r.sessions[0].unanswered.is_empty());
    }

    #[test]
    fn a_torn_last_line_is_reported_and_skipped() {
        let torn = format!("{}{}", text(&[HEADER, REQ1, RESP1]), &RESP1[..30]);
        let r = Recording::from_bytes(torn.as_bytes()).unwrap();
        assert_eq!(r.sessions[0].exchanges.len(), 1);
        assert_eq!(r.skipped.len(), 1);
        assert_eq!(r.skipped[0].line, 4);
        // A request whose answer never came is kept as unanswered.
        let r = Recording::from_bytes(
            text(&[HEADER, RESP1.replace("seq\":1", "seq\":9").as_str(), ""]).as_bytes(),
        );
        assert!(matches!(
            r,
            Err(ReadError::OrphanResponse { line: 2, seq: 9 })
        ));
        let r = Recording::from_bytes(text(&[HEADER, REQ1]).as_bytes()).unwrap();
        assert_eq!(r.sessions[0].unanswered, vec![1]);
    }

    #[test]
    fn a_torn_line_before_an_appended_session_is_skipped() {
        let s = format!(
            "{}{}\n{}",
            text(&[HEADER, REQ1]),
            &RESP1[..20],
            text(&[HEADER, REQ1, RESP1])
        );
        let r = Recording::from_bytes(s.as_bytes()).unwrap();
        assert_eq!(r.sessions.len(), 2);
        assert_eq!(r.sessions[0].unanswered, vec![1]);
        assert_eq!(r.sessions[1].exchanges.len(), 1);
        assert_eq!(r.skipped[0].line, 3);
    }

    #[test]
    fn bad_files_are_typed_errors_with_line_numbers() {
        assert!(matches!(err(""), ReadError::Empty));
        assert!(matches!(err("\n\n"), ReadError::Empty));
        assert!(matches!(
            err(&text(&[REQ1, RESP1])),
            ReadError::NotARecording { line: 1 }
        ));
        // A header torn by a crash and then appended to: the torn line is skipped.
        let r = Recording::from_bytes(text(&["{\"kind\":\"hea", HEADER]).as_bytes()).unwrap();
        assert_eq!((r.sessions.len(), r.skipped[0].line), (1, 1));
        assert!(matches!(
            err(&text(&["hello", REQ1])),
            ReadError::NotARecording { line: 1 }
        ));
        let other = HEADER.replace("obdkit-session", "something-else");
        assert!(matches!(
            err(&text(&[&other])),
            ReadError::NotARecording { line: 1 }
        ));
        let v3 = HEADER.replace("\"version\":1", "\"version\":3");
        assert!(matches!(
            err(&text(&[&v3])),
            ReadError::UnsupportedVersion {
                line: 1,
                version: 3
            }
        ));
        match err(&text(&[HEADER, "{not json", REQ1])) {
            ReadError::BadLine { line: 2, .. } => {}
            e => panic!("{e}"),
        }
        let bad_hex = REQ1.replace("010C", "01G");
        assert!(matches!(
            err(&text(&[HEADER, &bad_hex, RESP1])),
            ReadError::BadLine { line: 2, .. }
        ));
        assert!(matches!(
            err(&text(&[HEADER, RESP1])),
            ReadError::OrphanResponse { line: 2, seq: 1 }
        ));
        assert!(matches!(
            err(&text(&[HEADER, REQ1, REQ1])),
            ReadError::DuplicateSeq { line: 3, seq: 1 }
        ));
        assert!(matches!(
            err(&text(&[HEADER, REQ1, RESP1, REQ1])),
            ReadError::DuplicateSeq { line: 4, seq: 1 }
        ));
        let both = RESP1.replace("}]}", "}],\"error\":{\"type\":\"timeout\"}}");
        assert!(matches!(
            err(&text(&[HEADER, REQ1, &both])),
            ReadError::BadResponse { line: 3 }
        ));
        let mut non_utf8 = text(&[HEADER]).into_bytes();
        non_utf8.extend_from_slice(b"\xFF\xFE\n");
        non_utf8.extend_from_slice(text(&[REQ1]).as_bytes());
        assert!(matches!(
            Recording::from_bytes(&non_utf8),
            Err(ReadError::BadLine { line: 2, .. })
        ));
        assert_eq!(
            err(&text(&[HEADER, "{not json", REQ1]))
                .to_string()
                .split(':')
                .next(),
            Some("line 2")
        );
    }

    #[test]
    fn misfire_snapshots_of_appended_sessions_share_one_time_axis() {
        let m = r#"{"kind":"misfire","t_us":500000,"probability":[0.1,0.9],"misfires":[0,3],"cycles":8}"#;
        let later = HEADER.replace("\"started_unix_ms\":0", "\"started_unix_ms\":60000");
        let r = Recording::from_bytes(text(&[HEADER, m, &later, m]).as_bytes()).unwrap();
        assert_eq!(r.session_offsets(), vec![0.0, 60.0]);
        let snaps = r.misfire_snapshots();
        assert_eq!(snaps.len(), 2);
        assert_eq!((snaps[0].0, snaps[1].0), (0.5, 60.5));
        assert_eq!(snaps[1].1.misfires, vec![0, 3]);
    }

    #[test]
    fn crlf_and_blank_lines_are_accepted() {
        let s = format!("{HEADER}\r\n\r\n{REQ1}\r\n{RESP1}\r\n");
        let r = Recording::from_bytes(s.as_bytes()).unwrap();
        assert_eq!(r.exchanges().count(), 1);
        assert_eq!(r.sessions[0].events[0].0, 3);
    }
}
