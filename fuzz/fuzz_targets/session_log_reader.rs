//! cargo-fuzz target: the session recording reader, replay and exports of `session-log` on
//! arbitrary bytes (`session_log::fuzzing::reader`). The same entry point runs under
//! proptest in `crates/session-log/tests/reader_props.rs` as part of `cargo test`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    session_log::fuzzing::reader(data);
});
