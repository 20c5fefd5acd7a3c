//! Property tests of the recording reader: it never panics on arbitrary bytes (the same
//! entry point as `fuzz/fuzz_targets/session_log_reader.rs`), a recording cut at any byte
//! keeps every complete line, and whatever is recorded reads back the same.

use obd_service::{EcuId, EcuReply, Framing, TransportError};
use proptest::prelude::*;
use session_log::{Recorder, Recording, SessionInfo, VirtualClock};

mod common;
use common::Shared;

fn ecu() -> impl Strategy<Value = EcuId> {
    prop_oneof![
        (0x7E8u16..=0x7EF).prop_map(|id| format!("{id:03X}").parse().unwrap()),
        any::<u8>().prop_map(EcuId::KLine),
        Just(EcuId::Unknown),
        (0u32..=0xFF).prop_map(|a| format!("18DAF1{a:02X}").parse().unwrap()),
    ]
}

fn outcome() -> impl Strategy<Value = Result<Vec<EcuReply>, TransportError>> {
    prop_oneof![
        3 => prop::collection::vec(
            (ecu(), prop::collection::vec(any::<u8>(), 0..12)).prop_map(|(ecu, data)| EcuReply { ecu, data }),
            0..3
        ).prop_map(Ok),
        1 => Just(Err(TransportError::NoResponse)),
        1 => Just(Err(TransportError::Timeout)),
        1 => ".{0,12}".prop_map(|s| Err(TransportError::Protocol(s))),
        1 => ".{0,12}".prop_map(|s| Err(TransportError::Disconnected(s))),
    ]
}

type Exchanges = Vec<(Vec<u8>, Result<Vec<EcuReply>, TransportError>, u64)>;

fn record(exchanges: &Exchanges) -> Vec<u8> {
    let out = Shared::default();
    let clock = VirtualClock::new();
    let info = SessionInfo {
        device: "prop \"test\"\n".into(),
        protocol: None,
        framing: Framing::Can,
    };
    let rec = Recorder::to_writer(out.clone(), &info, clock.clone(), 1_000_000).unwrap();
    for (req, outcome, ms) in exchanges {
        let p = rec.request(req);
        clock.advance(obd_wire::Duration::from_millis(*ms));
        rec.response(p, outcome);
        rec.note("é \u{0} ✓");
    }
    out.bytes()
}

fn exchanges() -> impl Strategy<Value = Exchanges> {
    prop::collection::vec(
        (
            prop::collection::vec(any::<u8>(), 0..8),
            outcome(),
            0u64..500,
        ),
        0..12,
    )
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(data in prop::collection::vec(any::<u8>(), 0..600)) {
        session_log::fuzzing::reader(&data);
    }

    #[test]
    fn arbitrary_lines_after_a_header_never_panic(lines in prop::collection::vec(
        prop_oneof![
            Just(r#"{"kind":"request","t_us":1,"seq":1,"data":"0100"}"#.to_string()),
            Just(r#"{"kind":"response","t_us":2,"seq":1,"latency_us":1,"replies":[{"ecu":"7E8","data":"4100BE1FA813"}]}"#.to_string()),
            Just(r#"{"kind":"value","t_us":2,"ecu":"7E8","pid":"0C","name":"Engine speed","short":"rpm","value":null,"unit":"rpm"}"#.to_string()),
            Just(r#"{"kind":"misfire","t_us":3,"probability":[null,1e308],"misfires":[],"cycles":0}"#.to_string()),
            "(?s).{0,80}",
        ], 0..10)) {
        let header = r#"{"kind":"header","format":"obdkit-session","version":1,"obdkit":"0","started":"","started_unix_ms":0,"device":"","framing":"can"}"#;
        let text = format!("{header}\n{}", lines.join("\n"));
        session_log::fuzzing::reader(text.as_bytes());
    }

    #[test]
    fn what_is_recorded_reads_back(xs in exchanges()) {
        let bytes = record(&xs);
        let rec = Recording::from_bytes(&bytes).unwrap();
        prop_assert!(rec.skipped.is_empty());
        let got: Exchanges = rec.exchanges().map(|x| (x.request.clone(), x.outcome.clone(), x.latency_us / 1000)).collect();
        prop_assert_eq!(got, xs);
        prop_assert_eq!(&rec.sessions[0].header.device, "prop \"test\"\n");
    }

    #[test]
    fn a_cut_anywhere_keeps_every_complete_line(xs in exchanges(), cut in any::<prop::sample::Index>()) {
        let bytes = record(&xs);
        let at = cut.index(bytes.len() + 1);
        let head = &bytes[..at];
        let complete_lines = head.iter().filter(|&&b| b == b'\n').count();
        match Recording::from_bytes(head) {
            Ok(rec) => {
                // Lines: header, then per exchange request, response, note; so the first
                // L complete lines hold L / 3 responses.
                let complete = (complete_lines / 3).min(xs.len());
                let got: Exchanges = rec.exchanges().map(|x| (x.request.clone(), x.outcome.clone(), x.latency_us / 1000)).collect();
                // The torn tail may itself be a whole response line without its newline.
                prop_assert!(got.len() == complete || got.len() == complete + 1);
                prop_assert_eq!(&got[..], &xs[..got.len()]);
                let tail = &head[head.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)..];
                let tail_parses = serde_json::from_slice::<serde_json::Value>(tail).is_ok();
                prop_assert!(rec.skipped.len() <= 1);
                prop_assert_eq!(rec.skipped.is_empty(), tail.is_empty() || tail_parses);
            }
            Err(session_log::ReadError::Empty) => prop_assert_eq!(complete_lines, 0),
            Err(e) => prop_assert!(false, "cut at {} of {}: {}", at, bytes.len(), e),
        }
    }
}
