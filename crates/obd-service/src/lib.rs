//! SAE J1979 / ISO 15031-5 diagnostic services 01-0A: requests, decoders, DTC codec.
#![no_std]
#![forbid(unsafe_code)]
