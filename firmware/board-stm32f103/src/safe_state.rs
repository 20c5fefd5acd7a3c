//! What the board leaves on the car when it stops: the CAN transceiver in standby (PB0
//! high) with the controller in initialisation mode (off the bus, TX recessive), and the
//! K-line TX pin released high (recessive, the L9637D's driver off). The panic handler does
//! this before halting, so a crashed dongle never holds a bus dominant.

/// Idles both bus outputs and halts with interrupts off.
pub fn halt() -> ! {
    cortex_m::interrupt::disable();
    crate::can_port::force_idle();
    crate::kline::force_idle();
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    halt()
}
