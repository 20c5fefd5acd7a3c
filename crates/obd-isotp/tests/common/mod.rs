//! A virtual-clock harness that drives a sender and a receiver against each other.
#![allow(dead_code)]

use obd_isotp::{Event, Receiver, Sender};
use obd_wire::{CanFrame, Instant};

/// Which side put a frame on the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum From {
    Sender,
    Receiver,
}

/// Everything observed during one transfer.
#[derive(Debug, Default)]
pub struct Log {
    pub frames: Vec<(Instant, From, CanFrame)>,
    pub sender_events: Vec<Event>,
    pub receiver_events: Vec<Event>,
}

/// Runs until both sides are idle, jumping the virtual clock to the next deadline.
pub fn drive<const TX: usize, const RX: usize>(
    sender: &mut Sender<TX>,
    receiver: &mut Receiver<RX>,
    start: Instant,
) -> Log {
    let mut log = Log::default();
    let mut now = start;
    for _ in 0..1_000_000 {
        loop {
            let mut progress = false;
            if let Some(f) = sender.poll(now) {
                log.frames.push((now, From::Sender, f));
                receiver.on_frame(now, &f);
                progress = true;
            }
            if let Some(f) = receiver.poll(now) {
                log.frames.push((now, From::Receiver, f));
                sender.on_frame(now, &f);
                progress = true;
            }
            if !progress {
                break;
            }
        }
        while let Some(e) = sender.next_event() {
            log.sender_events.push(e);
        }
        while let Some(e) = receiver.next_event() {
            log.receiver_events.push(e);
        }
        let next = match (sender.next_deadline(), receiver.next_deadline()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        match next {
            None => return log,
            Some(t) => now = now.max(t),
        }
    }
    panic!("transfer did not finish: {log:?}");
}
