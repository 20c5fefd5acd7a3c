//! Session recording (issue 6 item 4): every vehicle request and its decoded answer, appended
//! to a file as it happens, and replayed as a device (`--device replay:FILE`).

pub mod format;
pub mod replay;
pub mod writer;

pub use format::{Call, Entry, ParseError};
pub use replay::ReplayVehicle;
pub use writer::{Recorder, RecordingVehicle};
