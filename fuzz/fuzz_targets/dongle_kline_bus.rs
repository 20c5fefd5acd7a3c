//! The dongle's K-line bus against arbitrary line bytes and timing
//! (`dongle::sim::kline_replay::exercise`; the proptest twin is
//! `crates/dongle/tests/kline_garbage.rs`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = dongle::sim::kline_replay::exercise(data);
});
