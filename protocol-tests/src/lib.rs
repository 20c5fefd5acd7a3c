//! Conformance tests of every obdkit protocol layer against the simulated vehicle.
//! The tests live in `tests/`; this library holds shared harness code.
#![forbid(unsafe_code)]
