//! The simulated crank capture: the SysTick exception plays the role of the timer
//! input-capture interrupt of the real board, enqueuing every edge of the generated crank
//! table that is due (with the table's exact time stamp, as a capture register would latch
//! it) into the lock-free queue the main loop drains.
//!
//! `&mut *(&raw mut X)` is how edition 2024 takes a reference to a `static mut` without the
//! `static_mut_refs` error; clippy's `deref_addrof` suggestion would reintroduce it.
#![allow(clippy::deref_addrof)]

use dongle::crank_queue::{self, Overruns};
use dongle::sim::crank::CrankPlayer;
use heapless::spsc::{Consumer, Producer, Queue};
use misfire::ToothEvent;

/// Queue slots: 64 edges is 90 ms of a 36-1 wheel at 800 rpm, 5 ms at 6000 rpm.
const SLOTS: usize = 64;

static mut QUEUE: Queue<ToothEvent, SLOTS> = Queue::new();
static mut ISR: Option<(Producer<'static, ToothEvent>, CrankPlayer, u64)> = None;
/// Edges the main loop was too slow to take.
pub static OVERRUNS: Overruns = Overruns::new();

/// Splits the queue, hands the producer and the player to the interrupt, returns the consumer.
/// Call once, before SysTick is started.
pub fn init(player: CrankPlayer, start_ns: u64) -> Consumer<'static, ToothEvent> {
    // SAFETY: called once at boot before the SysTick exception is enabled, so nothing else
    // holds a reference to QUEUE or ISR; afterwards only the exception touches ISR.
    unsafe {
        let q: &'static mut Queue<ToothEvent, SLOTS> = &mut *(&raw mut QUEUE);
        let (p, c) = q.split();
        *(&raw mut ISR) = Some((p, player, start_ns));
        c
    }
}

/// From the SysTick exception: enqueue the edges due by `now_ns`.
pub fn on_tick(now_ns: u64) {
    // SAFETY: only this exception handler accesses ISR after `init`.
    let Some((producer, player, start)) = (unsafe { &mut *(&raw mut ISR) }) else {
        return;
    };
    while let Some(t) = player.next_time_ns() {
        if *start + t > now_ns {
            break;
        }
        if let Some(mut ev) = player.next_event() {
            ev.time_ns += *start;
            crank_queue::push(producer, &OVERRUNS, ev);
        }
    }
}
