//! The dongle side: a `no_std`, allocation-free, sans-IO ELM327 command interpreter (the
//! firmware and `obdkit emulate` run it). Bytes from the serial link go in with the current
//! time; bytes to send back come out; bus traffic goes through the caller's [`ObdBus`].

pub mod bus;
pub mod interpreter;
pub mod output;
pub mod settings;

pub use bus::{BusFault, InitStart, ObdBus, RxFrame, TxFrame, TxStatus};
pub use interpreter::{
    BRD_CLOCK, DEFAULT_BAUD, DESCRIPTION, IDENTITY, INIT_DOT_PERIOD, INIT_TIMEOUT, Interpreter,
    QUEUE_TIMEOUT,
};
pub use settings::Settings;
