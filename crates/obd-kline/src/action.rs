//! What a K-line core asks its shell (UART, GPIO, simulator) to do.

use obd_wire::Duration;

/// A level of the K-line (ISO 9141-2 §5.1: high = recessive / idle, low = dominant).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineLevel {
    /// Logic 1, the idle level.
    High,
    /// Logic 0.
    Low,
}

/// One thing the shell performs on the line, in the order the core returns them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineAction {
    /// Set the UART to this many baud (ISO 9141-2 §5.2 / ISO 14230-4 §4.2: 10400).
    SetBaud(u32),
    /// Drive the line to `level` now and hold it for `duration`: the 5-baud address bits
    /// (ISO 9141-2 §5.2.2) and the fast-init wake-up pattern (ISO 14230-2 §5.2.4.2). The
    /// core asks to be polled again when `duration` ends.
    Drive {
        /// The level to drive.
        level: LineLevel,
        /// How long to hold it.
        duration: Duration,
    },
    /// Stop driving the line (it returns high through the pull-up) and receive with the
    /// UART.
    Release,
    /// Transmit one byte now. The core waits for its echo before the next one.
    Send(u8),
}
