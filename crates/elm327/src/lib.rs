//! The ELM327 dialect both ways: host driver (reply grammar) and the dongle's AT-command interpreter.
#![no_std]
#![forbid(unsafe_code)]
