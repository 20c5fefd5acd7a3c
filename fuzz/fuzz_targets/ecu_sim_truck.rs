//! Arbitrary frames to the simulated J1939 truck's engine ECU never panic, and it keeps
//! sending well-formed 29-bit frames.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    ecu_sim::fuzzing::feed_truck(data);
});
