//! The obdkit dongle on QEMU's lm3s6965evb: UART0 is the host link.
#![no_std]
#![no_main]

mod uart;

use cortex_m_rt::entry;
use embedded_io::Write;

#[entry]
fn main() -> ! {
    let mut host = uart::Uart0::take();
    let _ = host.write_all(b"\r\nobdkit dongle (qemu)\r\n>");
    loop {
        if let Some(b) = host.try_read() {
            host.write_byte(b);
            if b == b'q' {
                cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_SUCCESS);
            }
        }
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {}
}
