//! Arbitrary bytes as J1979 requests, CAN frames and K-line traffic to the simulated ECUs
//! never panic and only produce well-formed answers.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    ecu_sim::fuzzing::feed(data);
});
