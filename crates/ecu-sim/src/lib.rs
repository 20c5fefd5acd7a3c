//! A simulated vehicle: J1979 ECUs on CAN and K-line with realistic timing and fault injection.
#![forbid(unsafe_code)]
