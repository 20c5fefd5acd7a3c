//! Wheel descriptions from the command line or a file's metadata line never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = core::str::from_utf8(data)
        && let Ok(w) = misfire::Wheel::parse(s)
    {
        for i in 0..=w.teeth() {
            let _ = w.tooth_angle_mdeg(i);
        }
    }
});
