//! The obdkit dongle on QEMU's lm3s6965evb (Cortex-M3): the same application as the board
//! binary (`dongle::Dongle`), with the hardware behind its traits replaced by simulated
//! peripherals inside the image: UART0 is the host link (QEMU `-serial`), the CAN side is the
//! built-in simulated car, and the crank capture replays a table the engine simulator made.
//! At boot it measures the misfire path's cost and prints it on the semihosting console.
#![no_std]
#![no_main]

mod capture;
mod clock;
mod cost;
mod uart;

use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::hprintln;
use dongle::Dongle;
use dongle::crank_queue;
use dongle::sim::car::SimCar;
use dongle::sim::crank::CrankPlayer;
use embedded_io::Write;
// Linked for its interrupt vector table (cortex-m-rt's `device` feature).
use lm3s6965 as _;
use misfire::{Monitor, MonitorConfig, Wheel};

include!(concat!(env!("OUT_DIR"), "/crank_table.rs"));

/// The monitor configuration matching the generated table (4 cylinders, 1-3-4-2, 36-1,
/// cylinder 1's TDC 90 degrees after cycle angle 0).
fn monitor_config() -> MonitorConfig<4> {
    MonitorConfig::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2])
}

#[entry]
fn main() -> ! {
    let Some(p) = cortex_m::Peripherals::take() else {
        fail("peripherals taken twice")
    };
    clock::start(p.SYST);

    match cost::measure(monitor_config(), CRANK) {
        Some(c) => hprintln!(
            "obdkit-cost events={} cycles={} cal_insns={} cal_ticks={} handle_ticks={} limit_ticks={} table_cycles={}",
            c.events,
            c.cycles,
            c.cal_insns,
            c.cal_ticks,
            c.handle_ticks,
            c.limit_ticks,
            CRANK_CYCLES
        ),
        None => hprintln!("obdkit-cost unavailable"),
    }

    let Ok(monitor) = Monitor::new(monitor_config()) else {
        fail("monitor configuration")
    };
    let mut dongle: Dongle<SimCar, 4> = Dongle::new(SimCar::new(), monitor);
    let mut crank = capture::init(CrankPlayer::new(CRANK), clock::now().0 * 1_000);
    let mut host = uart::Uart0::take();
    let mut inbuf = [0u8; 32];
    let mut outbuf = [0u8; 64];
    hprintln!("obdkit-dongle ready");
    loop {
        let now = clock::now();
        let mut n = 0;
        while n < inbuf.len() {
            match host.try_read() {
                Some(b) => {
                    inbuf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        if n > 0 {
            dongle.on_host_bytes(&inbuf[..n], now);
        }
        crank_queue::drain(&mut crank, 64, |ev| dongle.on_tooth(ev));
        dongle.poll(now);
        loop {
            let k = dongle.read_output(&mut outbuf);
            if k == 0 {
                break;
            }
            let _ = host.write_all(&outbuf[..k]);
        }
        // `AT BRD`: the output before the rate change is written; switch once it is out.
        if !dongle.has_output()
            && let Some(baud) = dongle.take_baud_change(now)
        {
            host.set_baud(baud);
        }
        if n == 0 {
            // Sleep until the next SysTick (100 us) or UART activity.
            cortex_m::asm::wfi();
        }
    }
}

#[exception]
fn SysTick() {
    clock::on_wrap();
    capture::on_tick(clock::ticks() * 1_000_000_000 / u64::from(clock::TICK_HZ));
}

fn fail(why: &str) -> ! {
    hprintln!("obdkit-dongle fatal: {}", why);
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    // The simulated buses have no lines to release; the board binary idles its CAN and
    // K-line outputs here.
    fail("panic")
}
