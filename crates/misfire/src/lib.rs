//! Markov-chain misfire monitor (crank tooth timing -> per-cylinder fault probability), no_std core with std analysis.
#![no_std]
#![forbid(unsafe_code)]
