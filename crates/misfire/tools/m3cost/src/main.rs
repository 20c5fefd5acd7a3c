//! Instruction cost of `Monitor::handle` and `MarkovCounters::limiting_q30(64)` on a
//! Cortex-M3 under QEMU (see Cargo.toml for the commands): a 36-1 wheel at 3000 rpm with one
//! slow stroke per cycle, 40 cycles (2840 edges) generated in RAM, then timed with SysTick.
#![no_std]
#![no_main]
use cortex_m::peripheral::{SYST, syst::SystClkSource};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use misfire::{Monitor, MonitorConfig, ToothEvent, Wheel};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}

const CYCLES: usize = 40;
const EVENTS: usize = CYCLES * 71;

fn now() -> u32 {
    0x00FF_FFFF - SYST::get_current()
}

#[inline(never)]
fn spin(n: u32) {
    let mut i = n;
    while i > 0 {
        i = core::hint::black_box(i) - 1;
    }
}

#[entry]
fn main() -> ! {
    let mut p = cortex_m::Peripherals::take().unwrap();
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(0x00FF_FFFF);
    p.SYST.clear_current();
    p.SYST.enable_counter();
    // A 36-1 wheel at 3000 rpm (18 deg/ms: a tooth every 555 555 ns), one cam edge per cycle,
    // cylinder 3's stroke slower (a crude misfire), so that strokes and cycles are produced.
    let mut evs = [ToothEvent::crank(0); EVENTS];
    let mut t: u64 = 1_000_000;
    let mut k = 0usize;
    let mut i = 0u64;
    while k < EVENTS {
        let pos = i % 36;
        let cyc_pos = i % 72;
        if cyc_pos == 60 && k < EVENTS {
            evs[k] = ToothEvent::cam(t + 1000);
            k += 1;
        }
        if pos != 35 && k < EVENTS {
            evs[k] = ToothEvent::crank(t);
            k += 1;
        }
        let slow = (cyc_pos / 18) == 2;
        t += if slow { 570_000 } else { 555_555 };
        i += 1;
    }
    // Calibration: instructions per tick.
    let c0 = now();
    spin(100_000);
    let c1 = now();
    let cfg = MonitorConfig::<4>::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2]);
    let mut m = Monitor::new(cfg).unwrap();
    let h0 = now();
    for e in evs.iter() {
        core::hint::black_box(m.handle(*e));
    }
    let h1 = now();
    let cycles = m.complete_cycles();
    let l0 = now();
    for _ in 0..20 {
        core::hint::black_box(core::hint::black_box(m.markov()).limiting_q30(64));
    }
    let l1 = now();
    hprintln!(
        "cal_ticks={} handle_ticks={} events={} cycles={} limit_ticks_x20={}",
        c1 - c0,
        h1 - h0,
        EVENTS,
        cycles,
        l1 - l0
    );
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}
