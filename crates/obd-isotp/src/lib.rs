//! ISO 15765-2 transport protocol (ISO-TP) for ISO 15765-4 OBD on CAN, as a sans-IO state machine.
#![no_std]
#![forbid(unsafe_code)]
