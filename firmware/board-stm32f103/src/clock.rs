//! TIM2: one free-running counter that is both the dongle's monotonic clock
//! (`obd_wire::Instant`) and the time base of the crank / cam input capture (RM0008 §15.3.5
//! "Input capture mode").
//!
//! The timer clock is 72 MHz (APB1 at 36 MHz with prescaler 2 doubles the timer clock,
//! RM0008 §7.2); PSC = 7 gives 9 MHz, a tick of 111 ns, and the 16-bit counter wraps every
//! 7.28 ms. The update interrupt extends it to 64 bits. CH1 (PA0) captures crank tooth edges,
//! CH2 (PA1) the cam edge; the capture interrupt converts the latched count to nanoseconds
//! and pushes a `misfire::ToothEvent` into the lock-free queue the main loop drains
//! (`dongle::crank_queue`).
//!
//! A capture latched just after a wrap whose update flag is still pending belongs to the
//! next wrap: with the status register read once per interrupt, a pending update and a
//! captured value below half the range mean the capture came after the wrap
//! (`dongle::capture_clock::extend`, tested on the host).

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;

use dongle::capture_clock;
use dongle::crank_queue::{self, Overruns};
use heapless::spsc::Producer;
use misfire::ToothEvent;
use obd_wire::Instant;
use stm32f1xx_hal::pac::{self, interrupt};
use stm32f1xx_hal::rcc::Enable;

/// Counter ticks per second after the prescaler.
pub const TICK_HZ: u64 = 9_000_000;
/// TIM2 prescaler: 72 MHz / (PSC + 1) = [`TICK_HZ`].
const PSC: u16 = 7;
/// Input filter: f_CK_INT, N = 8 samples (RM0008 §15.4.7 IC1F = 0011): an edge must be
/// stable for 111 ns, which rejects ringing on the VR interface output.
const INPUT_FILTER: u8 = 0b0011;

/// Counter wraps since start (written only by the interrupt).
static WRAPS: AtomicU32 = AtomicU32::new(0);
/// Edges lost because the main loop fell behind (the queue was full).
pub static OVERRUNS: Overruns = Overruns::new();
/// Edges lost because a second edge came before the interrupt read the first (CCxOF).
pub static OVERCAPTURES: AtomicU32 = AtomicU32::new(0);

/// The interrupt's queue producer, handed over once by [`start`].
static PRODUCER: Mutex<RefCell<Option<Producer<'static, ToothEvent>>>> =
    Mutex::new(RefCell::new(None));

/// Configures TIM2 (9 MHz, CH1 / CH2 input capture on rising edges, update and capture
/// interrupts) and starts it. Call once, with interrupts not yet unmasked for TIM2.
pub fn start(tim: pac::TIM2, rcc: &mut pac::RCC, producer: Producer<'static, ToothEvent>) {
    cortex_m::interrupt::free(|cs| PRODUCER.borrow(cs).replace(Some(producer)));
    pac::TIM2::enable(rcc);
    tim.psc().write(|w| w.psc().set(PSC));
    tim.arr().write(|w| w.arr().set(0xFFFF));
    tim.ccmr1_input().write(|w| {
        w.cc1s().ti1();
        w.ic1f().set(INPUT_FILTER);
        w.cc2s().ti2();
        w.ic2f().set(INPUT_FILTER)
    });
    // Rising edges (CCxP = 0): the MAX9926 output's edge at the tooth's zero crossing.
    tim.ccer().write(|w| {
        w.cc1e().set_bit();
        w.cc2e().set_bit()
    });
    // Load the prescaler now (update event), then clear the flags it raised.
    tim.egr().write(|w| w.ug().set_bit());
    tim.sr().reset();
    tim.dier().write(|w| {
        w.uie().set_bit();
        w.cc1ie().set_bit();
        w.cc2ie().set_bit()
    });
    tim.cr1().modify(|_, w| w.cen().set_bit());
    // SAFETY: unmasking cannot break a critical section here; the handler below only
    // touches TIM2, WRAPS and PRODUCER (set above).
    unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::TIM2) };
}

fn tim2() -> &'static pac::tim2::RegisterBlock {
    // SAFETY: TIM2 is owned by this module after `start`; reads of CNT/SR and the
    // flag-clearing writes below are single-register accesses.
    unsafe { &*pac::TIM2::ptr() }
}

/// The 64-bit tick count now.
pub fn ticks() -> u64 {
    cortex_m::interrupt::free(|_| {
        let t = tim2();
        let wraps = WRAPS.load(Ordering::Relaxed);
        let cnt = t.cnt().read().cnt().bits();
        // An update pending (interrupt not yet run, we are in a critical section) with a
        // small count means the wrap happened before the count was read.
        let pending = t.sr().read().uif().bit_is_set();
        capture_clock::extend(wraps, pending, cnt)
    })
}

/// Now on the dongle's clock, in microseconds since start.
pub fn now() -> Instant {
    Instant(ticks() / (TICK_HZ / 1_000_000))
}

fn ns(ticks: u64) -> u64 {
    capture_clock::ticks_to_ns(ticks, TICK_HZ)
}

#[interrupt]
fn TIM2() {
    let t = tim2();
    let sr = t.sr().read();
    let wraps = WRAPS.load(Ordering::Relaxed);
    let wrapped = sr.uif().bit_is_set();
    if wrapped {
        t.sr().write(|w| w.uif().clear_bit());
    }
    let extend = |ccr: u16| capture_clock::extend(wraps, wrapped, ccr);
    // Reading CCRx clears CCxIF.
    let crank = sr
        .cc1if()
        .bit_is_set()
        .then(|| ToothEvent::crank(ns(extend(t.ccr1().read().ccr().bits()))));
    let cam = sr
        .cc2if()
        .bit_is_set()
        .then(|| ToothEvent::cam(ns(extend(t.ccr2().read().ccr().bits()))));
    if sr.cc1of().bit_is_set() || sr.cc2of().bit_is_set() {
        t.sr().write(|w| {
            w.cc1of().clear_bit();
            w.cc2of().clear_bit()
        });
        let n = OVERCAPTURES.load(Ordering::Relaxed);
        OVERCAPTURES.store(n.saturating_add(1), Ordering::Relaxed);
    }
    // Two edges in one interrupt go in time order.
    let (first, second) = match (crank, cam) {
        (Some(a), Some(b)) if b.time_ns < a.time_ns => (Some(b), Some(a)),
        other => other,
    };
    cortex_m::interrupt::free(|cs| {
        if let Some(p) = PRODUCER.borrow(cs).borrow_mut().as_mut() {
            for ev in [first, second].into_iter().flatten() {
                crank_queue::push(p, &OVERRUNS, ev);
            }
        }
    });
    if wrapped {
        WRAPS.store(wraps.wrapping_add(1), Ordering::Relaxed);
    }
}
