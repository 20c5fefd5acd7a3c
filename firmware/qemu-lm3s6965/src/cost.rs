//! The cost of the misfire path on the Cortex-M3, measured at boot: the monitor runs over
//! the whole generated crank table, timed with SysTick, against a calibration loop of a known
//! instruction count timed the same way in the same run. Under QEMU's `-icount shift=0`
//! (virtual time advances one fixed step per instruction) the ratio is an instruction count;
//! without `-icount` the figures follow the host's speed and mean nothing.

use dongle::sim::crank::CrankPlayer;
use dongle::tap::LIMIT_ITERATIONS;
use misfire::{Monitor, MonitorConfig};

use crate::clock::ticks;

/// Iterations of the two-instruction calibration loop (`subs; bne`).
const CAL_ITERS: u32 = 1_000_000;

/// What one measurement found.
pub struct Cost {
    /// Instructions of the calibration loop.
    pub cal_insns: u64,
    /// SysTick ticks of the calibration loop.
    pub cal_ticks: u64,
    /// Crank and cam edges fed to the monitor.
    pub events: u64,
    /// Engine cycles the monitor completed.
    pub cycles: u64,
    /// Ticks for feeding every edge through `Monitor::handle`.
    pub handle_ticks: u64,
    /// Ticks for one limiting-distribution computation per completed cycle (the tap does one
    /// per report the host asks for, at most one per cycle).
    pub limit_ticks: u64,
}

fn spin(n: u32) {
    // SAFETY: a register-only countdown loop; no memory or stack is touched.
    unsafe {
        core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) n => _, options(nomem, nostack));
    }
}

/// Runs the measurement over `table` with the monitor configuration the image uses.
pub fn measure(cfg: MonitorConfig<4>, table: &'static [u16]) -> Option<Cost> {
    let t0 = ticks();
    spin(CAL_ITERS);
    let cal_ticks = ticks() - t0;

    let mut monitor = Monitor::new(cfg).ok()?;
    let mut player = CrankPlayer::new(table);
    let events = table.len() as u64;
    let t0 = ticks();
    for _ in 0..events {
        let ev = player.next_event()?;
        // The output stays observable through a reference: `black_box` by value would add a
        // copy of the whole `Output` (about 160 bytes) into its argument, which no consumer
        // of `handle` makes.
        let out = monitor.handle(ev);
        core::hint::black_box(&out);
    }
    let handle_ticks = ticks() - t0;

    let cycles = u64::from(monitor.complete_cycles());
    let t0 = ticks();
    for _ in 0..cycles {
        core::hint::black_box(monitor.markov().limiting_q30(LIMIT_ITERATIONS));
    }
    let limit_ticks = ticks() - t0;
    Some(Cost {
        cal_insns: 2 * u64::from(CAL_ITERS),
        cal_ticks,
        events,
        cycles,
        handle_ticks,
        limit_ticks,
    })
}
