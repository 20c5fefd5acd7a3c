//! The K-line on USART2 (PA2 TX, PA3 RX) through an L9637D, as a `dongle::KLinePort`.
//!
//! - 10400 baud 8N1 (ISO 9141-2 §5.2, ISO 14230-4 §4.2); `set_baud` rewrites BRR.
//! - For the 5-baud address (ISO 9141-2 §5.2.2) and the fast-init wake-up
//!   (ISO 14230-2 §5.2.4.2.3: 25 ms low, 25 ms high) PA2 is switched from alternate-function
//!   push-pull to general-purpose push-pull and driven with BSRR; `release` switches it back,
//!   and the idle USART holds the line high (recessive).
//! - Every received byte is time-stamped in the USART2 interrupt with the TIM2 clock and
//!   queued; bytes with a framing or noise error (the receiver sees the tester's own 5-baud
//!   bits and wake-up pulse as breaks) are dropped and counted. The L9637D echoes the
//!   dongle's own bytes, which the `obd_kline` tester expects.
//! - `wait_until` busy-waits on the clock: the wake-up's 25 ms low phase must be held to
//!   ±1 ms (ISO 14230-2 §5.2.4.2.3), finer than the main loop's sleep granularity.

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;

use dongle::KLinePort;
use heapless::spsc::{Consumer, Producer, Queue};
use obd_kline::LineLevel;
use obd_wire::{Duration, Instant};
use stm32f1xx_hal::pac::{self, interrupt};
use stm32f1xx_hal::serial::Tx;

use crate::clock;

/// Received bytes held for the tester (a K-line OBD response is at most 11 bytes per ECU).
pub const RX_SLOTS: usize = 32;

/// The interrupt's end of the receive ring, handed over once by [`UsartKLine::start`].
static ISR: Mutex<RefCell<Option<RxProducer>>> = Mutex::new(RefCell::new(None));

/// Time-stamped received bytes in.
type RxProducer = Producer<'static, (Instant, u8)>;

/// Bytes dropped: ring full, framing / noise error (breaks while the line is driven), overrun.
pub static RX_DROPPED: AtomicU32 = AtomicU32::new(0);

fn usart2() -> &'static pac::usart1::RegisterBlock {
    // SAFETY: USART2 was configured by the HAL in `main`; afterwards only this module
    // touches it, one register access at a time.
    unsafe { &*pac::USART2::ptr() }
}

fn gpioa() -> &'static pac::gpioa::RegisterBlock {
    // SAFETY: the only GPIOA accesses after boot are PA2's mode bits (CRL, from the main
    // loop only, never from an interrupt) and BSRR writes, which are atomic by design.
    unsafe { &*pac::GPIOA::ptr() }
}

/// The board's K-line.
pub struct UsartKLine {
    tx: Tx<pac::USART2>,
    rx: Consumer<'static, (Instant, u8)>,
    pclk1_hz: u32,
}

impl UsartKLine {
    /// Takes USART2's transmitter (configured by the HAL with PA2 in alternate-function
    /// mode) and starts the time-stamping receive interrupt. Call once; `None` if called
    /// twice.
    pub fn start(tx: Tx<pac::USART2>, pclk1_hz: u32) -> Option<Self> {
        let q = cortex_m::singleton!(: Queue<(Instant, u8), RX_SLOTS> = Queue::new())?;
        let (p, rx) = q.split();
        cortex_m::interrupt::free(|cs| ISR.borrow(cs).replace(Some(p)));
        usart2().cr1().modify(|_, w| w.rxneie().set_bit());
        // SAFETY: the handler only uses ISR (set above), USART2 and the clock.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::USART2) };
        Some(UsartKLine { tx, rx, pclk1_hz })
    }
}

/// Sets PA2 high (recessive) and makes it a general-purpose push-pull output: the K-line is
/// released whatever the USART was doing. Also the panic path's K-line half.
pub fn force_idle() {
    let g = gpioa();
    g.bsrr().write(|w| w.bs2().set_bit());
    g.crl().modify(|_, w| {
        w.mode2().output2();
        w.cnf2().push_pull()
    });
}

impl KLinePort for UsartKLine {
    fn now(&mut self) -> Instant {
        clock::now()
    }

    fn set_baud(&mut self, baud: u32) {
        if baud == 0 {
            return;
        }
        // Wait for the last byte to leave, then BRR = f_PCLK1 / baud (RM0008 §27.3.4).
        for _ in 0..100_000 {
            if usart2().sr().read().tc().bit_is_set() {
                break;
            }
        }
        let brr = (self.pclk1_hz + baud / 2) / baud;
        let brr = brr.clamp(16, 0xFFFF) as u16;
        usart2().brr().write(|w| {
            w.div_mantissa().set(brr >> 4);
            w.div_fraction().set((brr & 0xF) as u8)
        });
    }

    /// The pin changes now; the tester polls again when `_hold` has passed.
    fn drive(&mut self, level: LineLevel, _hold: Duration) {
        let g = gpioa();
        match level {
            LineLevel::High => {
                g.bsrr().write(|w| w.bs2().set_bit());
            }
            LineLevel::Low => {
                g.bsrr().write(|w| w.br2().set_bit());
            }
        }
        g.crl().modify(|_, w| {
            w.mode2().output2();
            w.cnf2().push_pull()
        });
    }

    fn release(&mut self) {
        // Output data high first, so the pin is high in either mode.
        let g = gpioa();
        g.bsrr().write(|w| w.bs2().set_bit());
        g.crl().modify(|_, w| {
            w.mode2().output2();
            w.cnf2().alt_push_pull()
        });
    }

    fn send(&mut self, byte: u8) {
        // The tester waits for each echo before the next byte, so the data register is
        // empty; the bound only guards against a stuck peripheral.
        for _ in 0..100_000 {
            if self.tx.write_u8(byte).is_ok() {
                return;
            }
        }
    }

    fn receive(&mut self) -> Option<(Instant, u8)> {
        self.rx.dequeue()
    }

    fn wait_until(&mut self, deadline: Instant) {
        while !self.rx.ready() && clock::now() < deadline {
            core::hint::spin_loop();
        }
    }
}

#[interrupt]
fn USART2() {
    let u = usart2();
    let sr = u.sr().read();
    if !(sr.rxne().bit_is_set() || sr.ore().bit_is_set()) {
        return;
    }
    let at = clock::now();
    // Reading SR then DR clears RXNE and the error flags (RM0008 §27.6.1).
    let b = u.dr().read().dr().bits() as u8;
    let bad = sr.fe().bit_is_set() || sr.ne().bit_is_set() || sr.ore().bit_is_set();
    let kept = !bad
        && cortex_m::interrupt::free(|cs| {
            ISR.borrow(cs)
                .borrow_mut()
                .as_mut()
                .is_some_and(|p| p.enqueue((at, b)).is_ok())
        });
    if !kept {
        RX_DROPPED.store(
            RX_DROPPED.load(Ordering::Relaxed).saturating_add(1),
            Ordering::Relaxed,
        );
    }
}
