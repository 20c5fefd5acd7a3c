//! Clocks the simulated buses run on: a virtual clock that jumps to the next deadline
//! (tests: exact, instantaneous) and a real-time clock that sleeps until it (the tools).

use obd_wire::Instant;
use std::sync::atomic::{AtomicU64, Ordering};

/// A monotonic clock in [`Instant`] microseconds that can wait until a deadline.
pub trait Clock: Send + Sync {
    /// The current time.
    fn now(&self) -> Instant;
    /// Block (real time) or jump (virtual time) until `deadline`; returns at once if it is past.
    fn wait_until(&self, deadline: Instant);
    /// True if time passes by itself (work done on a request delays the answer in real
    /// time); the simulated car then prepares its crank calibrations ahead of time.
    fn is_real_time(&self) -> bool {
        false
    }
}

/// A virtual clock: `wait_until` jumps to the deadline, so a 2 s 5-baud init costs no wall time.
#[derive(Debug, Default)]
pub struct VirtualClock {
    now: AtomicU64,
}

impl VirtualClock {
    /// A virtual clock at time zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// A virtual clock starting at `t`.
    pub fn starting_at(t: Instant) -> Self {
        VirtualClock {
            now: AtomicU64::new(t.0),
        }
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> Instant {
        Instant(self.now.load(Ordering::SeqCst))
    }
    fn wait_until(&self, deadline: Instant) {
        self.now.fetch_max(deadline.0, Ordering::SeqCst);
    }
}

/// The host's monotonic clock; `wait_until` sleeps the calling thread.
#[derive(Debug)]
pub struct RealClock {
    origin: std::time::Instant,
}

impl Default for RealClock {
    fn default() -> Self {
        Self::new()
    }
}

impl RealClock {
    /// A real-time clock whose origin is now.
    pub fn new() -> Self {
        RealClock {
            origin: std::time::Instant::now(),
        }
    }
}

impl Clock for RealClock {
    fn now(&self) -> Instant {
        Instant(self.origin.elapsed().as_micros() as u64)
    }
    fn wait_until(&self, deadline: Instant) {
        let now = self.now();
        if deadline > now {
            std::thread::sleep(std::time::Duration::from_micros((deadline - now).0));
        }
    }
    fn is_real_time(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_wire::Duration;

    #[test]
    fn virtual_clock_jumps_forward_only() {
        let c = VirtualClock::new();
        c.wait_until(Instant::ZERO + Duration::from_millis(50));
        assert_eq!(c.now(), Instant(50_000));
        c.wait_until(Instant(10));
        assert_eq!(c.now(), Instant(50_000));
    }

    #[test]
    fn real_clock_is_monotonic() {
        let c = RealClock::new();
        let a = c.now();
        c.wait_until(a + Duration::from_micros(100));
        assert!(c.now() >= a + Duration::from_micros(100));
    }
}
