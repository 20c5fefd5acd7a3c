//! cargo-fuzz target: arbitrary bytes as a sequence of CAN frames into the ISO-TP PCI
//! parser, receiver, sender and OBD request machine (`obd_isotp::fuzzing::receiver_entry`).
//! The same entry point runs under proptest in `crates/obd-isotp/tests/properties.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = obd_isotp::fuzzing::receiver_entry(data);
});
