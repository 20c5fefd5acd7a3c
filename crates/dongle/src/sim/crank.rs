//! A crank and cam signal replayed from a table, as the capture interrupt would see it.
//!
//! The table is generated on the host by `engine-sim` (the thesis's hybrid engine model) at
//! build time; each entry is the time since the previous edge in [`TICK_NS`] units (15 bits)
//! with bit 15 set for a cam edge (bit clear: a crank tooth). The table holds whole engine
//! cycles, so replaying it in a loop gives a continuous signal.

use misfire::{Channel, ToothEvent};

/// Resolution of the table: 0.5 µs, a typical input-capture tick (thesis section 7.2 sampled
/// at 50 kS/s, i.e. 20 µs; a timer capture is far finer).
pub const TICK_NS: u64 = 500;
/// Bit 15 of an entry marks a cam edge.
pub const CAM_FLAG: u16 = 0x8000;

/// Replays a table in a loop.
#[derive(Clone, Debug)]
pub struct CrankPlayer {
    table: &'static [u16],
    index: usize,
    time_ns: u64,
    laps: u32,
}

impl CrankPlayer {
    /// A player starting at time 0 at the table's first entry.
    pub const fn new(table: &'static [u16]) -> Self {
        CrankPlayer {
            table,
            index: 0,
            time_ns: 0,
            laps: 0,
        }
    }

    /// The time of the next edge, ns, or `None` for an empty table.
    pub fn next_time_ns(&self) -> Option<u64> {
        let e = *self.table.get(self.index)?;
        Some(self.time_ns + u64::from(e & !CAM_FLAG) * TICK_NS)
    }

    /// How many times the whole table has been replayed.
    pub fn laps(&self) -> u32 {
        self.laps
    }

    /// The next edge, advancing the player.
    pub fn next_event(&mut self) -> Option<ToothEvent> {
        let e = *self.table.get(self.index)?;
        self.time_ns += u64::from(e & !CAM_FLAG) * TICK_NS;
        self.index += 1;
        if self.index == self.table.len() {
            self.index = 0;
            self.laps += 1;
        }
        let channel = if e & CAM_FLAG != 0 {
            Channel::Cam
        } else {
            Channel::Crank
        };
        Some(ToothEvent {
            time_ns: self.time_ns,
            channel,
        })
    }
}

/// Encodes edges (sorted by time) into a table: what the QEMU image's build script does with
/// the simulator's output. Returns `None` if a gap does not fit 15 bits of [`TICK_NS`].
pub fn encode(events: &[ToothEvent], out: &mut [u16]) -> Option<usize> {
    let mut last = events.first()?.time_ns;
    for (i, ev) in events.iter().enumerate() {
        let slot = out.get_mut(i)?;
        let ticks = ev.time_ns.checked_sub(last)? / TICK_NS;
        if ticks >= u64::from(CAM_FLAG) {
            return None;
        }
        last += ticks * TICK_NS;
        *slot = ticks as u16
            | if ev.channel == Channel::Cam {
                CAM_FLAG
            } else {
                0
            };
    }
    Some(events.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_and_replays() {
        let evs = [
            ToothEvent::crank(1_000),
            ToothEvent::cam(2_000),
            ToothEvent::crank(4_500),
        ];
        let mut t = [0u16; 3];
        assert_eq!(encode(&evs, &mut t), Some(3));
        assert_eq!(t, [0, CAM_FLAG | 2, 5]);
        let table: &'static [u16] = &[3, CAM_FLAG | 1, 2];
        let mut p = CrankPlayer::new(table);
        assert_eq!(p.next_event(), Some(ToothEvent::crank(1_500)));
        assert_eq!(p.next_event(), Some(ToothEvent::cam(2_000)));
        assert_eq!(p.next_event(), Some(ToothEvent::crank(3_000)));
        assert_eq!(p.laps(), 1);
        assert_eq!(p.next_time_ns(), Some(4_500));
        assert_eq!(
            encode(&[ToothEvent::crank(0), ToothEvent::crank(u64::MAX)], &mut t),
            None
        );
    }
}
