//! cargo-fuzz target: arbitrary bytes into the SLCAN line splitter and parser
//! (`backends::fuzzing::slcan_bytes`). The same entry point runs under proptest in
//! `crates/backends/tests/properties.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    backends::fuzzing::slcan_bytes(data);
});
