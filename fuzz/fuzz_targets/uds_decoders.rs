//! cargo-fuzz target: every ISO 14229-1 / ISO 14230-3 decoder of `obd-uds` and its
//! read-only policy on arbitrary bytes (`obd_uds::fuzzing::all_decoders`). The same entry
//! point runs under proptest in `crates/obd-uds/tests/decoders_prop.rs` in `cargo test`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = obd_uds::fuzzing::all_decoders(data);
});
