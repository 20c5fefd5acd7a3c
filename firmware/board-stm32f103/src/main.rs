//! The obdkit dongle on an STM32F103C8 ("Blue Pill" class board, see
//! `docs/dongle-hardware.md`): the same `dongle::Dongle` application as the QEMU image and
//! the host tests, on the real peripherals through the STM32F1 HAL.
//!
//! - Clocks: 8 MHz crystal (HSE) × 9 PLL = 72 MHz SYSCLK, APB1 36 MHz, APB2 72 MHz.
//! - Host link: USART1 PA9/PA10, 38400 baud, interrupt-driven rings ([`host_uart`]).
//! - CAN: bxCAN PA11/PA12, SN65HVD230 standby on PB0 ([`can_port`]).
//! - K-line: USART2 PA2/PA3 at 10400 baud, PA2 as GPIO for the init patterns ([`kline`]).
//! - Crank / cam: TIM2 CH1 PA0 / CH2 PA1 input capture → lock-free queue → main loop →
//!   `Dongle::on_tooth`; TIM2 is also the monotonic clock ([`clock`]).
//! - Panic: CAN transceiver to standby, controller off the bus, K-line TX released high,
//!   then halt ([`safe_state`]).
#![no_std]
#![no_main]

mod can_port;
mod clock;
mod host_uart;
mod kline;
mod safe_state;

use cortex_m_rt::entry;
use dongle::{Dongle, crank_queue};
use heapless::spsc::Queue;
use misfire::{Monitor, MonitorConfig, ToothEvent, Wheel};
use stm32f1xx_hal::gpio::PinState;
use stm32f1xx_hal::pac;
use stm32f1xx_hal::prelude::*;
use stm32f1xx_hal::rcc;
use stm32f1xx_hal::serial::{Config, Serial};

use can_port::BxCanPort;
use host_uart::HostLink;
use kline::UsartKLine;

/// Crank / cam edges between the capture interrupt and the main loop: 128 edges are 3.5 ms
/// of a 36-1 wheel at 6000 rpm, 100 ms at 800 rpm.
const CRANK_SLOTS: usize = 128;
/// Edges handed to the monitor per main-loop pass.
const EDGES_PER_PASS: usize = 64;

/// The monitor's engine: 4 cylinders, firing order 1-3-4-2, 36-1 wheel, cylinder 1's TDC
/// 90 degrees after the missing tooth (the layout the QEMU image and tests use).
fn monitor_config() -> MonitorConfig<4> {
    MonitorConfig::new(4, Wheel::W36_1, 90_000).with_firing_order(&[1, 3, 4, 2])
}

/// The application, in static memory so the flash/RAM report counts it.
type App = Dongle<BxCanPort, 4, UsartKLine>;

#[entry]
fn main() -> ! {
    let Some(dp) = pac::Peripherals::take() else {
        safe_state::halt()
    };
    let mut flash = dp.FLASH.constrain();
    let mut rcc = dp.RCC.freeze(
        rcc::Config::hse(8.MHz())
            .sysclk(72.MHz())
            .hclk(72.MHz())
            .pclk1(36.MHz())
            .pclk2(72.MHz()),
        &mut flash.acr,
    );
    let pclk1 = rcc.clocks.pclk1().raw();
    let pclk2 = rcc.clocks.pclk2().raw();

    let mut gpioa = dp.GPIOA.split(&mut rcc);
    let mut gpiob = dp.GPIOB.split(&mut rcc);

    // Safe state first: CAN transceiver in standby, K-line TX high.
    let standby = gpiob
        .pb0
        .into_push_pull_output_with_state(&mut gpiob.crl, PinState::High);

    // Host link.
    let host_tx = gpioa.pa9.into_alternate_push_pull(&mut gpioa.crh);
    let host = Serial::new(
        dp.USART1,
        (host_tx, gpioa.pa10),
        Config::default().baudrate(38_400.bps()),
        &mut rcc,
    );
    let (_host_tx, _host_rx) = host.split();
    let Some(mut host) = HostLink::start() else {
        safe_state::halt()
    };

    // K-line.
    let kline_tx = gpioa.pa2.into_alternate_push_pull(&mut gpioa.crl);
    let kline = Serial::new(
        dp.USART2,
        (kline_tx, gpioa.pa3),
        Config::default().baudrate(obd_kline::timing::BAUD.bps()),
        &mut rcc,
    );
    let (kline_tx, _kline_rx) = kline.split();
    let Some(kline) = UsartKLine::start(kline_tx, pclk1) else {
        safe_state::halt()
    };

    // CAN (bxCAN shares its SRAM with USB, which stays off).
    let can = dp.CAN.can(dp.USB, (gpioa.pa12, gpioa.pa11), &mut rcc);
    let can = bxcan::Can::builder(can)
        .set_bit_timing(can_port::bit_timing(500_000).unwrap_or(0x001E_0003))
        .leave_disabled();
    let can = BxCanPort::new(can, standby);

    // Crank (PA0) and cam (PA1) stay floating inputs, their reset state: TIM2 CH1 / CH2.
    let crank_q = cortex_m::singleton!(: Queue<ToothEvent, CRANK_SLOTS> = Queue::new());
    let Some(crank_q) = crank_q else {
        safe_state::halt()
    };
    let (producer, mut edges) = crank_q.split();
    clock::start(dp.TIM2, &mut rcc, producer);

    let Ok(monitor) = Monitor::new(monitor_config()) else {
        safe_state::halt()
    };
    let app = cortex_m::singleton!(: App = Dongle::with_kline(can, kline, monitor));
    let Some(app) = app else { safe_state::halt() };

    let mut inbuf = [0u8; 32];
    let mut outbuf = [0u8; 64];
    loop {
        let n = host.read(&mut inbuf);
        if n > 0 {
            // Returns at once: a K-line request is queued and runs through `poll`.
            app.on_host_bytes(&inbuf[..n], clock::now());
        }
        crank_queue::drain(&mut edges, EDGES_PER_PASS, |ev| app.on_tooth(ev));
        let now = clock::now();
        let next = app.poll(now);
        while app.has_output() {
            let room = host.tx_room().min(outbuf.len());
            if room == 0 {
                break;
            }
            let k = app.read_output(&mut outbuf[..room]);
            host.write(&outbuf[..k]);
        }
        // `AT BRD`: once the bytes before the rate change are on the wire, switch USART1.
        if !app.has_output()
            && host.tx_idle()
            && let Some(baud) = app.take_baud_change(clock::now())
        {
            host.set_baud(pclk2, baud);
        }
        // Sleep until an interrupt (host byte, K-line byte, edge, or TIM2's 7.28 ms
        // update) unless something is due within a millisecond or work is waiting. During a
        // K-line initialisation the loop does not sleep: the wake-up pattern's 25 ms phases
        // must hold to ±1 ms (ISO 14230-2 §5.2.4.2.3) and the 5-baud bits to ±5 %, and the
        // init now runs through `poll` instead of blocking (the crank edges keep flowing
        // into the monitor meanwhile). The same holds while a K-line request's exchange runs
        // (P3, the request bytes' P4 spacing, the P2 window: ISO 14230-4 §6), which also runs
        // through `poll` and no longer blocks the loop.
        let soon = next.is_some_and(|t| t.0 <= clock::now().0 + 1_000);
        let kline_busy = app
            .kline()
            .is_some_and(|k| k.initialising() || k.exchanging());
        if n == 0 && !soon && !kline_busy && !app.has_output() && !edges.ready() {
            cortex_m::asm::wfi();
        }
    }
}
