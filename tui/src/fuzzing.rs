//! The fuzz entry point for everything obdkit parses from users and files: `--device` strings,
//! PID arguments and session recordings. Used by `fuzz/fuzz_targets/obdkit_inputs.rs` and by
//! a proptest in `cargo test`.

use crate::device::DeviceSpec;
use crate::pid::Pid;
use crate::record::format;

/// Feed arbitrary bytes to every parser; returns how many of them accepted the input.
/// Must never panic.
pub fn inputs_entry(data: &[u8]) -> usize {
    let text = String::from_utf8_lossy(data);
    let mut ok = 0;
    if let Ok(spec) = text.parse::<DeviceSpec>() {
        // A parsed spec prints back to a string that parses to the same spec.
        let again: Result<DeviceSpec, _> = spec.to_string().parse();
        assert_eq!(again.as_ref(), Ok(&spec));
        ok += 1;
    }
    if text.parse::<Pid>().is_ok() {
        ok += 1;
    }
    if format::parse(&text).is_ok() {
        ok += 1;
    }
    let with_header = format!("{}\n{text}", format::HEADER);
    if format::parse(&with_header).is_ok() {
        ok += 1;
    }
    ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_inputs() {
        assert!(inputs_entry(b"sim:healthy") >= 1);
        // A PID; and, after the header, a torn last line (dropped, as after a crash).
        assert_eq!(inputs_entry(b"0C"), 2);
        assert_eq!(inputs_entry(format::HEADER.as_bytes()), 2);
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_bytes_never_panic(b in proptest::collection::vec(proptest::num::u8::ANY, 0..400)) {
            inputs_entry(&b);
        }
    }
}
