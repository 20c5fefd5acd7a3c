//! Why a device could not be opened (every backend's `open` returns this).

use obd_service::TransportError;

/// Why [`crate::device::open`] (or a backend's own `open`) failed.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum OpenError {
    /// The device (serial port, CAN interface, file) does not exist.
    NotFound(String),
    /// The operating system refused to open or configure it.
    Io(String),
    /// Nothing that speaks the adapter's protocol answered (no ELM327 identity at any
    /// baud rate, no SLCAN reply, no KKL echo).
    NoAdapter(String),
    /// The adapter answered but the vehicle connection failed (no ECU, wrong protocol).
    Vehicle(TransportError),
    /// This device kind cannot be opened here (not on this OS, or opened by the binary).
    Unsupported(String),
}

impl core::fmt::Display for OpenError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            OpenError::NotFound(w) => write!(f, "device not found: {w}"),
            OpenError::Io(w) => write!(f, "cannot open device: {w}"),
            OpenError::NoAdapter(w) => write!(f, "no adapter answered: {w}"),
            OpenError::Vehicle(e) => write!(f, "adapter found, vehicle not reached: {e}"),
            OpenError::Unsupported(w) => write!(f, "not supported here: {w}"),
        }
    }
}

impl std::error::Error for OpenError {}

impl From<crate::serial::SerialError> for OpenError {
    fn from(e: crate::serial::SerialError) -> Self {
        if e.not_found {
            OpenError::NotFound(e.to_string())
        } else {
            OpenError::Io(e.to_string())
        }
    }
}
