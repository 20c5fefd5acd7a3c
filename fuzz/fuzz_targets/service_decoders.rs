//! cargo-fuzz target: every SAE J1979 decoder of `obd-service` on arbitrary bytes
//! (`obd_service::fuzzing::all_decoders`). The same entry point runs under proptest in
//! `crates/obd-service/tests/garbage.rs` as part of `cargo test`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = obd_service::fuzzing::all_decoders(data);
});
