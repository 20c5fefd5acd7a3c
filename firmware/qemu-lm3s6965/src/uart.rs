//! UART0 of the LM3S6965 (an ARM PL011 in QEMU): the dongle's host link.
//!
//! This is the hardware layer: the only place with `unsafe` (volatile register access).

use core::ptr::{read_volatile, write_volatile};

const UART0: usize = 0x4000_C000;
const DR: usize = 0x000;
const FR: usize = 0x018;
const FR_RXFE: u32 = 1 << 4;
const FR_TXFF: u32 = 1 << 5;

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
