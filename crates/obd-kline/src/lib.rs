//! ISO 9141-2 and ISO 14230-4 (KWP2000) K-line data link, as a sans-IO state machine.
#![no_std]
#![forbid(unsafe_code)]
