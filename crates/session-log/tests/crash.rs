//! A recording survives the process dying mid-session: every line written before the crash
//! is on disk (each is flushed as written), a torn last line is reported and skipped, and
//! appending after the crash starts a new session without losing anything.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

use obd_service::{Client, EcuReply, Framing, Transport, TransportError};
use session_log::{Pacing, Recorder, Recording, RecordingTransport, ReplayTransport, SessionInfo};

const CHILD_ENV: &str = "SESSION_LOG_CRASH_CHILD_FILE";

struct Engine(u16);

impl Transport for Engine {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        match req {
            [0x01, 0x0C] => {
                self.0 += 4;
                Ok(vec![EcuReply {
                    ecu: "7E8".parse().unwrap(),
                    data: vec![0x41, 0x0C, (self.0 >> 8) as u8, self.0 as u8],
                }])
            }
            _ => Err(TransportError::NoResponse),
        }
    }
    fn framing(&self) -> Framing {
        Framing::Can
    }
}

fn info() -> SessionInfo {
    SessionInfo {
        device: "elm327:/dev/ttyUSB0".into(),
        protocol: Some("ISO 15765-4 CAN 11/500".into()),
        framing: Framing::Can,
    }
}

/// Run as a child process: record 25 exchanges with the system clock, then die without
/// unwinding or dropping anything (as on SIGKILL or a power cut of the laptop's process).
#[test]
fn crash_child() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let recorder = Recorder::append(&path, &info()).unwrap();
    let mut client = Client::new(RecordingTransport::new(Engine(3200), recorder.clone()));
    for _ in 0..25 {
        let r = client.read_pids(&[0x0C]).unwrap();
        recorder.readings(&r);
    }
    std::process::abort();
}

fn temp_path(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("session-log-{name}-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&p);
    p
}

#[test]
fn a_killed_recorder_loses_nothing_and_the_file_can_be_appended_to() {
    let path = temp_path("crash");
    let status = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "crash_child", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, &path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(!status.success(), "the child must have aborted");
    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.sessions.len(), 1);
    assert_eq!(rec.sessions[0].exchanges.len(), 25);
    assert!(rec.skipped.is_empty());
    // 1 header + 25 x (request, response, value).
    assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count(), 76);

    // Now a crash in the middle of a line: the torn line is skipped and reported.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .unwrap();
    f.write_all(br#"{"kind":"request","t_us":99999,"se"#)
        .unwrap();
    drop(f);
    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.sessions[0].exchanges.len(), 25);
    assert_eq!(rec.skipped.len(), 1);
    assert_eq!(rec.skipped[0].line, 77);

    // Appending after the crash: the torn line stays its own line, a new session follows.
    let recorder = Recorder::append(&path, &info()).unwrap();
    let mut t = RecordingTransport::new(Engine(8000), recorder);
    t.request(&[0x01, 0x0C]).unwrap();
    assert!(t.request(&[0x01, 0x0D]).is_err());
    drop(t);
    let rec = Recording::open(&path).unwrap();
    assert_eq!(rec.sessions.len(), 2);
    assert_eq!(rec.skipped.len(), 1);
    assert_eq!(rec.sessions[1].exchanges.len(), 2);
    assert_eq!(
        rec.sessions[1].exchanges[1].outcome,
        Err(TransportError::NoResponse)
    );

    // Both sessions replay: 26 distinct recorded engine speeds, then round again.
    let mut replay = ReplayTransport::new(&rec, Pacing::Instant).unwrap();
    let mut seen = Vec::new();
    for _ in 0..27 {
        seen.push(replay.request(&[0x01, 0x0C]).unwrap()[0].data.clone());
    }
    assert_eq!(seen[26], seen[0]);
    seen.truncate(26);
    seen.dedup();
    assert_eq!(seen.len(), 26);
    std::fs::remove_file(&path).unwrap();
}
