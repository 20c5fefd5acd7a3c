//! cargo-fuzz target: arbitrary bytes as a `--device` string, a Connect-screen target
//! (`sim:misfire3@iso9141`), a tap address, a PID argument and a session
//! recording (`obdkit::fuzzing::inputs_entry`). The same entry point runs under proptest in
//! `tui/src/fuzzing.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = obdkit::fuzzing::inputs_entry(data);
});
