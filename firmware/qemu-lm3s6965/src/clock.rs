//! Time on the lm3s6965evb: SysTick on the core clock, extended to 64 bits by its wrap
//! interrupt. QEMU 7.2 clocks this board's core at 12.5 MHz (measured: 2 000 000
//! instructions under `-icount shift=0` = 25 000 SysTick ticks).

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::{SYST, syst::SystClkSource};
use obd_wire::Instant;

/// SysTick counts per second.
pub const TICK_HZ: u32 = 12_500_000;
/// SysTick period: 100 µs, which is also the crank-capture simulation's sampling step.
pub const RELOAD: u32 = TICK_HZ / 10_000;

static WRAPS: AtomicU32 = AtomicU32::new(0);

/// Starts SysTick with its interrupt.
pub fn start(mut syst: SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Called from the SysTick exception: one more period.
pub fn on_wrap() {
    // Only the exception writes WRAPS; load + store is race-free on a single core.
    WRAPS.store(
        WRAPS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

/// Raw 64-bit tick count (monotonic).
pub fn ticks() -> u64 {
    loop {
        let w1 = WRAPS.load(Ordering::Relaxed);
        let cur = SYST::get_current();
        let w2 = WRAPS.load(Ordering::Relaxed);
        if w1 == w2 {
            return u64::from(w1) * u64::from(RELOAD) + u64::from(RELOAD - 1 - cur);
        }
    }
}

/// Now, in the cores' microseconds.
pub fn now() -> Instant {
    Instant(ticks() * 1_000_000 / u64::from(TICK_HZ))
}
