//! USART1 (PA9 TX, PA10 RX) at 38400 baud 8N1, the ELM327's default: the host link to the
//! USB-serial bridge or Bluetooth SPP module. `AT BRD hh` re-programs its rate
//! ([`HostLink::set_baud`], BRR = f_PCLK2 / baud) once the bytes before the change are out.
//!
//! Interrupt-driven both ways, through bounded lock-free rings (`heapless::spsc`). The F103
//! USART has no receive FIFO (one data register, RM0008 §27.3.3): at 38400 baud a byte
//! arrives every 260 µs (20 µs at 500 kbaud), faster than one main-loop pass with the
//! misfire monitor in it, so polling would lose bytes. Transmission drains a ring on TXE so that writing a long reply never stalls the
//! main loop (and the crank queue behind it).

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;

use heapless::spsc::{Consumer, Producer, Queue};
use stm32f1xx_hal::pac::{self, interrupt};

/// Received bytes held for the main loop: two full command lines.
pub const RX_SLOTS: usize = 128;
/// Reply bytes waiting for the wire: a few reply lines.
pub const TX_SLOTS: usize = 256;

/// The interrupt's ends of the rings, handed over once by [`HostLink::start`].
static ISR: Mutex<RefCell<Option<IsrEnds>>> = Mutex::new(RefCell::new(None));

/// Received bytes in, reply bytes out.
type IsrEnds = (Producer<'static, u8>, Consumer<'static, u8>);

/// Received bytes lost: ring full, or a framing / noise / overrun error on the line.
pub static RX_LOST: AtomicU32 = AtomicU32::new(0);

fn usart1() -> &'static pac::usart1::RegisterBlock {
    // SAFETY: USART1 was configured by the HAL in `main` and is used only here afterwards;
    // each access is one register read or write.
    unsafe { &*pac::USART1::ptr() }
}

fn count_lost() {
    RX_LOST.store(
        RX_LOST.load(Ordering::Relaxed).saturating_add(1),
        Ordering::Relaxed,
    );
}

/// The main loop's side of the host link.
pub struct HostLink {
    rx: Consumer<'static, u8>,
    tx: Producer<'static, u8>,
}

impl HostLink {
    /// Splits the rings, hands the interrupt its ends and enables the receive interrupt.
    /// Call once, after the HAL configured USART1; `None` if called twice.
    pub fn start() -> Option<Self> {
        let rxq = cortex_m::singleton!(: Queue<u8, RX_SLOTS> = Queue::new())?;
        let txq = cortex_m::singleton!(: Queue<u8, TX_SLOTS> = Queue::new())?;
        let (rp, rx) = rxq.split();
        let (tx, tc) = txq.split();
        cortex_m::interrupt::free(|cs| ISR.borrow(cs).replace(Some((rp, tc))));
        usart1().cr1().modify(|_, w| w.rxneie().set_bit());
        // SAFETY: the handler only uses ISR (set above) and USART1.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::USART1) };
        Some(HostLink { rx, tx })
    }

    /// Moves received bytes into `buf`; returns how many.
    pub fn read(&mut self, buf: &mut [u8]) -> usize {
        let mut n = 0;
        while n < buf.len() {
            let Some(b) = self.rx.dequeue() else { break };
            buf[n] = b;
            n += 1;
        }
        n
    }

    /// True when every queued reply byte has left the wire (ring empty, USART1 TC set).
    pub fn tx_idle(&self) -> bool {
        self.tx.is_empty() && usart1().sr().read().tc().bit_is_set()
    }

    /// Sets USART1 to `baud` with `pclk2_hz` on APB2 (RM0008 §27.3.4: BRR = f_PCLK2 / baud,
    /// 4 fraction bits), for `AT BRD`. Call when [`tx_idle`](Self::tx_idle).
    pub fn set_baud(&mut self, pclk2_hz: u32, baud: u32) {
        let baud = baud.max(1);
        let brr = (pclk2_hz + baud / 2) / baud;
        let brr = brr.clamp(16, 0xFFFF) as u16;
        usart1().brr().write(|w| {
            w.div_mantissa().set(brr >> 4);
            w.div_fraction().set((brr & 0xF) as u8)
        });
    }

    /// Free room in the transmit ring.
    pub fn tx_room(&self) -> usize {
        self.tx.capacity() - self.tx.len()
    }

    /// Queues `bytes` for the wire (at most [`HostLink::tx_room`] of them are taken);
    /// returns how many were queued.
    pub fn write(&mut self, bytes: &[u8]) -> usize {
        let mut n = 0;
        for &b in bytes {
            if self.tx.enqueue(b).is_err() {
                break;
            }
            n += 1;
        }
        if n > 0 {
            // The handler clears TXEIE when the ring runs dry; set it inside a critical
            // section so the read-modify-write of CR1 cannot interleave with the handler's.
            cortex_m::interrupt::free(|_| usart1().cr1().modify(|_, w| w.txeie().set_bit()));
        }
        n
    }
}

#[interrupt]
fn USART1() {
    cortex_m::interrupt::free(|cs| {
        if let Some((rx, tx)) = ISR.borrow(cs).borrow_mut().as_mut() {
            service(rx, tx);
        }
    });
}

fn service(rx: &mut Producer<'static, u8>, tx: &mut Consumer<'static, u8>) {
    let u = usart1();
    let sr = u.sr().read();
    if sr.rxne().bit_is_set() || sr.ore().bit_is_set() {
        // Reading SR then DR clears RXNE and the error flags (RM0008 §27.6.1).
        let b = u.dr().read().dr().bits() as u8;
        let bad = sr.fe().bit_is_set() || sr.ne().bit_is_set() || sr.ore().bit_is_set();
        if bad || rx.enqueue(b).is_err() {
            count_lost();
        }
    }
    if sr.txe().bit_is_set() && u.cr1().read().txeie().bit_is_set() {
        match tx.dequeue() {
            Some(b) => {
                u.dr().write(|w| w.dr().set(u16::from(b)));
            }
            None => {
                u.cr1().modify(|_, w| w.txeie().clear_bit());
            }
        }
    }
}
