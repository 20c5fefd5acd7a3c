//! cargo-fuzz target: arbitrary bytes as the obdkit dongle's `OBKT` tap stream, through the
//! host's line parser into the live misfire monitor (`obdkit::fuzzing::tap_entry`). The same
//! entry point runs under proptest in `tui/src/fuzzing.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = obdkit::fuzzing::tap_entry(data);
});
