#![no_std]
#![no_main]
use cortex_m_rt::entry;
use stm32f1xx_hal as _;
#[entry]
fn main() -> ! { loop {} }
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! { loop {} }
