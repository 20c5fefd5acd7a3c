//! The ELM327's protocol A (SAE J1939) lines as the host reads them: the headers-on line
//! parser (typed errors, a print / parse round trip for every frame it accepts) and the
//! multi-packet reply assembler never panic on arbitrary bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    elm327::fuzzing::j1939_lines(data);
});
