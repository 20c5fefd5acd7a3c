//! Replaying a recording as a device: a [`Transport`] that answers each request with what
//! the vehicle answered to the same request bytes in the recording.

use std::collections::HashMap;
use std::path::Path;
use std::time::Duration;

use obd_service::{EcuReply, Framing, Transport, TransportError};

use crate::hex;
use crate::reader::{ReadError, Recording};

/// How fast a replay answers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pacing {
    /// At once (tests, exports, scripted analysis).
    Instant,
    /// After the recorded latency of each answer divided by `speed` (1.0 = as recorded),
    /// so a UI sees the refresh rate the car gave.
    RealTime {
        /// Speed-up factor, > 0.
        speed: f64,
    },
}

/// Why a recording cannot be replayed.
#[derive(Debug)]
pub enum ReplayError {
    /// The file is not a readable recording.
    Read(ReadError),
    /// Its sessions disagree on the framing (recordings of different cars in one file).
    MixedFraming {
        /// Line of the first header whose framing differs from the first session's.
        line: usize,
    },
    /// A real-time speed that is not a positive finite number.
    BadSpeed,
}

impl core::fmt::Display for ReplayError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReplayError::Read(e) => write!(f, "{e}"),
            ReplayError::MixedFraming { line } => write!(
                f,
                "line {line}: this session uses another framing (CAN vs K-line) than the first"
            ),
            ReplayError::BadSpeed => f.write_str("replay speed must be a positive number"),
        }
    }
}

impl std::error::Error for ReplayError {}

impl From<ReadError> for ReplayError {
    fn from(e: ReadError) -> Self {
        ReplayError::Read(e)
    }
}

struct Answers {
    answers: Vec<(Duration, Result<Vec<EcuReply>, TransportError>)>,
    next: usize,
}

/// A [`Transport`] that plays back a recording. Each request gets the recorded answers to
/// the same bytes in recorded order. After the last one it wraps round to the first (so live
/// data keeps moving however long the replay runs), counting each wrap in [`Self::laps`]; or,
/// with [`Self::with_looping`]`(false)`, the replay ends there: that request then gets
/// [`TransportError::Disconnected`] saying the recording ended, and [`Self::ended`] is set.
/// A request that was never recorded gets [`TransportError::BadRequest`] naming it.
pub struct ReplayTransport {
    framing: Framing,
    table: HashMap<Vec<u8>, Answers>,
    pacing: Pacing,
    sleep: Box<dyn FnMut(Duration) + Send>,
    unrecorded: u64,
    served: u64,
    looping: bool,
    laps: u64,
    ended: bool,
}

impl core::fmt::Debug for ReplayTransport {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ReplayTransport")
            .field("framing", &self.framing)
            .field("requests", &self.table.len())
            .field("pacing", &self.pacing)
            .field("served", &self.served)
            .field("unrecorded", &self.unrecorded)
            .finish()
    }
}

impl ReplayTransport {
    /// Open the recording at `path` for replay (what `--device replay:FILE` does).
    pub fn open(path: impl AsRef<Path>, pacing: Pacing) -> Result<Self, ReplayError> {
        Self::new(&Recording::open(path)?, pacing)
    }

    /// Replay every session of `recording` (their answers pooled, in file order).
    pub fn new(recording: &Recording, pacing: Pacing) -> Result<Self, ReplayError> {
        if let Pacing::RealTime { speed } = pacing {
            if !(speed.is_finite() && speed > 0.0) {
                return Err(ReplayError::BadSpeed);
            }
        }
        let first = recording.sessions.first().ok_or(ReadError::Empty)?;
        let framing = first.header.framing;
        if let Some(s) = recording
            .sessions
            .iter()
            .find(|s| s.header.framing != framing)
        {
            return Err(ReplayError::MixedFraming { line: s.line });
        }
        let mut table: HashMap<Vec<u8>, Answers> = HashMap::new();
        for x in recording.exchanges() {
            table
                .entry(x.request.clone())
                .or_insert_with(|| Answers {
                    answers: Vec::new(),
                    next: 0,
                })
                .answers
                .push((Duration::from_micros(x.latency_us), x.outcome.clone()));
        }
        Ok(ReplayTransport {
            framing: framing.into(),
            table,
            pacing,
            sleep: Box::new(std::thread::sleep),
            unrecorded: 0,
            served: 0,
            looping: true,
            laps: 0,
            ended: false,
        })
    }

    /// Replace the function that waits in real-time pacing (a virtual clock in tests).
    pub fn with_sleeper(mut self, sleep: impl FnMut(Duration) + Send + 'static) -> Self {
        self.sleep = Box::new(sleep);
        self
    }

    /// Wrap round after a request's last recorded answer (`true`, the default) or end the
    /// replay there (`false`).
    pub fn with_looping(mut self, looping: bool) -> Self {
        self.looping = looping;
        self
    }

    /// How many times a request's recorded answers have started again from the first.
    pub fn laps(&self) -> u64 {
        self.laps
    }

    /// Whether a request asked for more answers than were recorded, without looping.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Requests answered from the recording so far.
    pub fn served(&self) -> u64 {
        self.served
    }

    /// Requests that were not in the recording.
    pub fn unrecorded(&self) -> u64 {
        self.unrecorded
    }

    /// The distinct request byte strings the recording can answer.
    pub fn requests(&self) -> impl Iterator<Item = &[u8]> {
        self.table.keys().map(Vec::as_slice)
    }
}

impl Transport for ReplayTransport {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        let Some(entry) = self.table.get_mut(req) else {
            self.unrecorded += 1;
            return Err(TransportError::BadRequest(format!(
                "request {} is not in the recording",
                hex::spaced(req)
            )));
        };
        if entry.next == entry.answers.len() {
            if !self.looping {
                self.ended = true;
                return Err(TransportError::Disconnected(format!(
                    "end of the recording: all {} recorded answers to {} were replayed",
                    entry.answers.len(),
                    hex::spaced(req)
                )));
            }
            entry.next = 0;
            self.laps += 1;
        }
        let (latency, outcome) = &entry.answers[entry.next];
        entry.next += 1;
        if let Pacing::RealTime { speed } = self.pacing {
            let wait = latency.div_f64(speed);
            if !wait.is_zero() {
                (self.sleep)(wait);
            }
        }
        self.served += 1;
        outcome.clone()
    }

    fn framing(&self) -> Framing {
        self.framing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    const HEADER: &str = r#"{"kind":"header","format":"obdkit-session","version":1,"obdkit":"0.1.0","started":"1970-01-01T00:00:00.000Z","started_unix_ms":0,"device":"sim","framing":"kline"}"#;

    fn recording() -> Recording {
        let lines = [
            HEADER,
            r#"{"kind":"request","t_us":0,"seq":1,"data":"010C"}"#,
            r#"{"kind":"response","t_us":40000,"seq":1,"latency_us":40000,"replies":[{"ecu":"10","data":"410C0FA0"}]}"#,
            r#"{"kind":"request","t_us":50000,"seq":2,"data":"010C"}"#,
            r#"{"kind":"response","t_us":110000,"seq":2,"latency_us":60000,"replies":[{"ecu":"10","data":"410C1F40"}]}"#,
            r#"{"kind":"request","t_us":120000,"seq":3,"data":"0902"}"#,
            r#"{"kind":"response","t_us":130000,"seq":3,"latency_us":10000,"error":{"type":"no_response"}}"#,
        ];
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        Recording::from_bytes(text.as_bytes()).unwrap()
    }

    #[test]
    fn repeated_requests_cycle_through_the_recorded_answers() {
        let mut t = ReplayTransport::new(&recording(), Pacing::Instant).unwrap();
        assert_eq!(t.framing(), Framing::KLine);
        let rpm = |t: &mut ReplayTransport| t.request(&[0x01, 0x0C]).unwrap()[0].data.clone();
        assert_eq!(rpm(&mut t), vec![0x41, 0x0C, 0x0F, 0xA0]);
        assert_eq!(rpm(&mut t), vec![0x41, 0x0C, 0x1F, 0x40]);
        assert_eq!(rpm(&mut t), vec![0x41, 0x0C, 0x0F, 0xA0]);
        assert_eq!(t.request(&[0x09, 0x02]), Err(TransportError::NoResponse));
        assert_eq!(t.served(), 4);
    }

    #[test]
    fn wraps_are_counted_and_without_looping_the_replay_ends() {
        let mut t = ReplayTransport::new(&recording(), Pacing::Instant).unwrap();
        for _ in 0..2 {
            t.request(&[0x01, 0x0C]).unwrap();
        }
        assert_eq!(t.laps(), 0);
        t.request(&[0x01, 0x0C]).unwrap();
        assert_eq!(t.laps(), 1);
        let mut t = ReplayTransport::new(&recording(), Pacing::Instant)
            .unwrap()
            .with_looping(false);
        t.request(&[0x01, 0x0C]).unwrap();
        t.request(&[0x01, 0x0C]).unwrap();
        assert!(!t.ended());
        let e = t.request(&[0x01, 0x0C]).unwrap_err();
        assert!(
            matches!(&e, TransportError::Disconnected(m) if m.contains("end of the recording")),
            "{e:?}"
        );
        assert!(t.ended());
        assert_eq!((t.laps(), t.served()), (0, 2));
    }

    #[test]
    fn an_unrecorded_request_is_an_error_naming_it() {
        let mut t = ReplayTransport::new(&recording(), Pacing::Instant).unwrap();
        assert_eq!(
            t.request(&[0x01, 0x0D]),
            Err(TransportError::BadRequest(
                "request 01 0D is not in the recording".into()
            ))
        );
        assert_eq!(t.unrecorded(), 1);
        let mut reqs: Vec<&[u8]> = t.requests().collect();
        reqs.sort();
        assert_eq!(reqs, vec![&[0x01, 0x0C][..], &[0x09, 0x02][..]]);
    }

    #[test]
    fn real_time_pacing_waits_the_recorded_latency() {
        let waits = Arc::new(Mutex::new(Vec::new()));
        let w = waits.clone();
        let mut t = ReplayTransport::new(&recording(), Pacing::RealTime { speed: 2.0 })
            .unwrap()
            .with_sleeper(move |d| w.lock().unwrap().push(d));
        t.request(&[0x01, 0x0C]).unwrap();
        t.request(&[0x01, 0x0C]).unwrap();
        let _ = t.request(&[0x09, 0x02]);
        let _ = t.request(&[0x01, 0x0D]);
        assert_eq!(
            *waits.lock().unwrap(),
            vec![
                Duration::from_millis(20),
                Duration::from_millis(30),
                Duration::from_millis(5)
            ]
        );
        for speed in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                ReplayTransport::new(&recording(), Pacing::RealTime { speed }),
                Err(ReplayError::BadSpeed)
            ));
        }
    }

    #[test]
    fn sessions_with_different_framings_are_refused() {
        let can = HEADER.replace("kline", "can");
        let text = format!("{HEADER}\n{can}\n");
        let r = Recording::from_bytes(text.as_bytes()).unwrap();
        assert!(matches!(
            ReplayTransport::new(&r, Pacing::Instant),
            Err(ReplayError::MixedFraming { line: 2 })
        ));
    }
}
