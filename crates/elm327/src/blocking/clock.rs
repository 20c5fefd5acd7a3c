//! The shell's clock: real time in use, a virtual clock in tests.

use obd_wire::{Duration, Instant};

/// A monotonic clock the shell reads deadlines from and waits on.
pub trait Clock {
    /// The current time.
    fn now(&self) -> Instant;
    /// Wait a little (the link had no data).
    fn wait(&self, d: Duration);
}

/// `std::time::Instant` since the clock was made, and `std::thread::sleep`.
#[derive(Clone, Copy, Debug)]
pub struct StdClock {
    origin: std::time::Instant,
}

impl Default for StdClock {
    fn default() -> Self {
        StdClock {
            origin: std::time::Instant::now(),
        }
    }
}

impl Clock for StdClock {
    fn now(&self) -> Instant {
        Instant(self.origin.elapsed().as_micros() as u64)
    }
    fn wait(&self, d: Duration) {
        std::thread::sleep(std::time::Duration::from_micros(d.as_micros()));
    }
}
