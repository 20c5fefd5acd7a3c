//! The lock-free hand-over from the crank-capture interrupt to the main loop: a
//! single-producer single-consumer ring (`heapless::spsc`) of [`ToothEvent`]s. The interrupt
//! only timestamps and enqueues; the monitor runs in the main loop. When the main loop falls
//! behind, the interrupt drops the edge and counts it: the monitor then sees a period that is
//! too long, counts a sync loss and re-syncs (it never mis-assigns a tooth silently).

use core::sync::atomic::{AtomicU32, Ordering};

use heapless::spsc::{Consumer, Producer};
use misfire::ToothEvent;

/// Edges dropped because the queue was full, since power-on.
#[derive(Debug, Default)]
pub struct Overruns(AtomicU32);

impl Overruns {
    /// No overruns yet.
    pub const fn new() -> Self {
        Overruns(AtomicU32::new(0))
    }

    /// How many edges were dropped.
    pub fn get(&self) -> u32 {
        self.0.load(Ordering::Relaxed)
    }
}

/// The interrupt's side: push one edge, or count it as dropped.
pub fn push(producer: &mut Producer<'_, ToothEvent>, overruns: &Overruns, ev: ToothEvent) {
    if producer.enqueue(ev).is_err() {
        // Single-core Cortex-M3 has no atomic RMW on all targets we build for; the interrupt
        // is the only writer, so load + store is race-free.
        let n = overruns.0.load(Ordering::Relaxed);
        overruns.0.store(n.saturating_add(1), Ordering::Relaxed);
    }
}

/// The main loop's side: take up to `max` edges and hand each to `f`.
pub fn drain(
    consumer: &mut Consumer<'_, ToothEvent>,
    max: usize,
    mut f: impl FnMut(ToothEvent),
) -> usize {
    let mut n = 0;
    while n < max {
        let Some(ev) = consumer.dequeue() else { break };
        f(ev);
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use heapless::spsc::Queue;

    #[test]
    fn full_queue_counts_overruns_and_keeps_order() {
        let mut q: Queue<ToothEvent, 4> = Queue::new();
        let (mut p, mut c) = q.split();
        let over = Overruns::new();
        for t in 0..6u64 {
            push(&mut p, &over, ToothEvent::crank(t));
        }
        let cap = 6 - over.get() as usize;
        assert!(cap >= 3, "a 4-slot queue holds at least 3");
        let mut seen = [0u64; 8];
        let n = drain(&mut c, 8, |e| seen[e.time_ns as usize] = 1 + e.time_ns);
        assert_eq!(n, cap);
        assert_eq!(over.get() as usize, 6 - cap);
        // The oldest edges are kept, the newest dropped.
        assert!(
            seen[..cap]
                .iter()
                .enumerate()
                .all(|(i, &v)| v == i as u64 + 1)
        );
    }
}
