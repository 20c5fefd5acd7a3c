//! The fuzz entry point for everything obdkit parses from users and files: `--device` strings,
//! the Connect screen's typed targets (`sim:misfire3@iso9141`) and tap addresses, PID
//! arguments and session recordings. Used by `fuzz/fuzz_targets/obdkit_inputs.rs` and by
//! a proptest in `cargo test`.

use crate::device::DeviceSpec;
use crate::pid::Pid;

/// Feed arbitrary bytes to every parser; returns how many of them accepted the input.
/// Must never panic.
pub fn inputs_entry(data: &[u8]) -> usize {
    let text = String::from_utf8_lossy(data);
    let mut ok = 0;
    if let Ok(spec) = text.parse::<DeviceSpec>() {
        // A parsed spec prints back to a string that parses to the same spec.
        let again: Result<DeviceSpec, _> = spec.to_string().parse();
        assert_eq!(again.as_ref(), Ok(&spec));
        ok += 1;
    }
    // The Connect screen's typed string: a device, or the simulator with its protocol.
    if let Ok(t) = text.parse::<crate::device::Target>() {
        let again: Result<crate::device::Target, _> = t.to_string().parse();
        assert_eq!(again.as_ref(), Ok(&t));
        ok += 1;
    }
    if crate::misfire_live::source::FeedSpec::tap(&text).is_ok() {
        ok += 1;
    }
    if text.parse::<Pid>().is_ok() {
        ok += 1;
    }
    // Session recordings (crates/session-log): the reader, and replaying what it accepted.
    if let Ok(rec) = session_log::Recording::from_bytes(data) {
        ok += 1;
        if session_log::ReplayTransport::new(&rec, session_log::Pacing::Instant).is_ok() {
            ok += 1;
        }
        for (_, s) in rec.misfire_snapshots() {
            let _ = crate::device::recording::view(s);
        }
    }
    ok
}

/// Feed arbitrary bytes to the dongle tap's line parser (`OBKT` stream) and the edge lines
/// it accepts (crank teeth, cam edges, igniter pulses) to the host misfire monitor; returns
/// the lines parsed. Must never panic.
pub fn tap_entry(data: &[u8]) -> usize {
    struct Nothing;
    impl std::io::Read for Nothing {
        fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
            Err(std::io::ErrorKind::WouldBlock.into())
        }
    }
    impl std::io::Write for Nothing {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut tap = crate::misfire_live::tap::TapStream::new(Nothing, "fuzz".into());
    let mut teeth = Vec::new();
    tap.feed(data, &mut teeth);
    if let Ok(mut m) = crate::misfire_live::HostMonitor::new(
        &crate::misfire_live::EngineSetup::sim_car(),
        "fuzz".into(),
        Vec::new(),
    ) {
        for l in &teeth {
            m.push_tap_line(l);
        }
        let _ = m.view();
    }
    teeth.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tap_lines_reach_the_monitor() {
        assert_eq!(tap_entry(b"T 00000001 0000\rT 00000002 0001\rjunk\r"), 2);
        assert_eq!(
            tap_entry(b"T 00000001 0000\rC 00000002 0001\rI 00000003 9\rM 1 0000 00000000\r"),
            3
        );
    }

    #[test]
    fn known_inputs() {
        assert!(inputs_entry(b"sim:healthy") >= 1);
        assert!(inputs_entry(b"0C") >= 1);
        // Only the Connect screen's target syntax takes `@PROTOCOL`; only the tap HOST:PORT.
        assert_eq!(inputs_entry(b"sim:misfire3@iso9141"), 1);
        assert_eq!(inputs_entry(b"192.168.0.10:35000"), 1);
        assert_eq!(inputs_entry(b"sim:misfire3@j1850"), 0);
        // A real recording: read (1) and replayable (2); a torn last line is dropped.
        let path = std::env::temp_dir().join(format!("obdkit-fuzz-{}.obdrec", std::process::id()));
        let _ = std::fs::remove_file(&path);
        let info = session_log::SessionInfo {
            device: "sim".into(),
            protocol: None,
            framing: obd_service::Framing::Can,
        };
        let rec = session_log::Recorder::append(&path, &info).unwrap();
        rec.note("hello");
        drop(rec);
        let mut bytes = std::fs::read(&path).unwrap();
        assert_eq!(inputs_entry(&bytes), 2);
        bytes.extend_from_slice(b"{\"kind\":\"no");
        assert_eq!(inputs_entry(&bytes), 2);
        std::fs::remove_file(&path).unwrap();
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(b in proptest::collection::vec(proptest::num::u8::ANY, 0..400)) {
            inputs_entry(&b);
        }

        #[test]
        fn arbitrary_tap_bytes_never_panic(b in proptest::collection::vec(proptest::num::u8::ANY, 0..400)) {
            tap_entry(&b);
        }
    }
}
