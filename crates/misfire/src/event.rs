//! Timed edges from the crank, cam and igniter inputs: what every source (a file, the
//! simulator, the dongle's input capture) hands to the monitor.

/// Which input an edge came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// One crank tone-wheel tooth (the same edge of every tooth).
    Crank,
    /// The cam (phase) sensor: one edge per engine cycle (720 crank degrees).
    Cam,
    /// An igniter pulse of cylinder `n` (1-based cylinder number).
    Ignition(u8),
}

/// One timed edge. Time is in nanoseconds on any monotonic time base; only differences matter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ToothEvent {
    /// Time of the edge in nanoseconds (any origin, non-decreasing within a stream).
    pub time_ns: u64,
    /// The input the edge came from.
    pub channel: Channel,
}

impl ToothEvent {
    /// A crank-tooth edge at `time_ns`.
    pub const fn crank(time_ns: u64) -> Self {
        ToothEvent {
            time_ns,
            channel: Channel::Crank,
        }
    }

    /// A cam edge at `time_ns`.
    pub const fn cam(time_ns: u64) -> Self {
        ToothEvent {
            time_ns,
            channel: Channel::Cam,
        }
    }
}
