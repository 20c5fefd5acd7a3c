//! UART0 of the LM3S6965 (an ARM PL011 in QEMU): the dongle's host link.
//!
//! This is the hardware layer: the only place with `unsafe` (volatile register access).

use core::ptr::{read_volatile, write_volatile};

const UART0: usize = 0x4000_C000;
const DR: usize = 0x000;
const FR: usize = 0x018;
const FR_RXFE: u32 = 1 << 4;
const FR_TXFF: u32 = 1 << 5;
const FR_BUSY: u32 = 1 << 3;
const IBRD: usize = 0x024;
const FBRD: usize = 0x028;
const LCR_H: usize = 0x02C;
/// The UART clock: the LM3S6965 system clock at its 50 MHz maximum.
pub const UART_CLOCK_HZ: u32 = 50_000_000;

/// The host-link UART. Non-blocking receive, blocking transmit (the FIFO drains at line rate).
pub struct Uart0 {
    _private: (),
}

impl Uart0 {
    /// Takes the UART. QEMU's model needs no clock gating or baud setup.
    pub fn take() -> Self {
        Uart0 { _private: () }
    }

    fn fr() -> u32 {
        // SAFETY: UART0 FR is a read-only status register at a fixed MMIO address.
        unsafe { read_volatile((UART0 + FR) as *const u32) }
    }

    /// One received byte, if any is waiting.
    pub fn try_read(&mut self) -> Option<u8> {
        if Self::fr() & FR_RXFE != 0 {
            return None;
        }
        // SAFETY: reading DR pops one byte of the RX FIFO; fixed MMIO address.
        Some(unsafe { read_volatile((UART0 + DR) as *const u32) } as u8)
    }

    /// True when the transmitter has sent everything (PL011 FR.BUSY clear).
    pub fn tx_idle(&self) -> bool {
        Self::fr() & FR_BUSY == 0
    }

    /// Sets the rate (`AT BRD`): PL011 TRM §3.3.6, divisor = UARTCLK / (16 × baud) as a
    /// 16-bit integer (IBRD) and 6-bit fraction (FBRD), latched by a write of LCR_H. QEMU's
    /// model has no line timing, so this only keeps the registers true.
    pub fn set_baud(&mut self, baud: u32) {
        while !self.tx_idle() {}
        let baud = u64::from(baud.max(1));
        // Divisor × 64, rounded: 4 × UARTCLK / baud.
        let div64 = (4 * u64::from(UART_CLOCK_HZ) + baud / 2) / baud;
        let ibrd = ((div64 >> 6) as u32).clamp(1, 0xFFFF);
        let fbrd = (div64 & 0x3F) as u32;
        // SAFETY: IBRD, FBRD and LCR_H are UART0 configuration registers at fixed MMIO
        // addresses; the transmitter is idle (checked above).
        unsafe {
            write_volatile((UART0 + IBRD) as *mut u32, ibrd);
            write_volatile((UART0 + FBRD) as *mut u32, fbrd);
            let lcr = read_volatile((UART0 + LCR_H) as *const u32);
            write_volatile((UART0 + LCR_H) as *mut u32, lcr);
        }
    }

    /// Sends one byte, waiting while the TX FIFO is full.
    pub fn write_byte(&mut self, b: u8) {
        while Self::fr() & FR_TXFF != 0 {}
        // SAFETY: writing DR pushes one byte into the TX FIFO; fixed MMIO address.
        unsafe { write_volatile((UART0 + DR) as *mut u32, b as u32) }
    }
}

impl embedded_io::ErrorType for Uart0 {
    type Error = core::convert::Infallible;
}

impl embedded_io::Write for Uart0 {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        for &b in buf {
            self.write_byte(b);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl embedded_io::ReadReady for Uart0 {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        Ok(Self::fr() & FR_RXFE == 0)
    }
}

impl embedded_io::Read for Uart0 {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        if buf.is_empty() {
            return Ok(0);
        }
        // Blocking read of at least one byte, then whatever else is already waiting.
        let first = loop {
            if let Some(b) = self.try_read() {
                break b;
            }
        };
        buf[0] = first;
        let mut n = 1;
        while n < buf.len() {
            match self.try_read() {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        Ok(n)
    }
}
