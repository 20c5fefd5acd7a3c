//! A 16-bit capture timer extended to 64 bits by its update (overflow) interrupt, as the
//! board's crank-capture interrupt does it (RM0008 §15.3.5 input capture, §15.3.2 update
//! event), and the conversion of timer ticks to the nanoseconds `misfire::ToothEvent`
//! carries.
//!
//! The interrupt reads the status register once; if the update flag is set in that
//! snapshot, the counter wrapped since the last accounted wrap, and a captured value in the
//! lower half of the range was latched after that wrap (one in the upper half before it).
//! This holds as long as the interrupt runs within half a wrap period of the edge.

/// The 64-bit tick count of a capture value `ccr`, given the wraps already accounted
/// (`wraps`) and whether an update was pending in the status snapshot (`update_pending`).
pub const fn extend(wraps: u32, update_pending: bool, ccr: u16) -> u64 {
    let w = if update_pending && ccr < 0x8000 {
        wraps as u64 + 1
    } else {
        wraps as u64
    };
    (w << 16) | ccr as u64
}

/// Timer ticks at `tick_hz` to nanoseconds, rounded down to the nanosecond (9 MHz ticks:
/// 111 ns, 222 ns, 333 ns, ...; whole microseconds exact). Saturates instead of
/// overflowing; 0 for a zero rate.
pub const fn ticks_to_ns(ticks: u64, tick_hz: u64) -> u64 {
    if tick_hz == 0 {
        return 0;
    }
    let whole = ticks / tick_hz;
    let rest = ticks % tick_hz;
    whole
        .saturating_mul(1_000_000_000)
        .saturating_add(rest * 1_000_000_000 / tick_hz)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Simulates the interrupt seeing an edge latched at true tick `t`, with the timer at
    /// `t + delay` when the status is read, and `wraps` accounted up to the last handled
    /// update.
    fn observe(t: u64, delay: u64, handled_wraps: u64) -> u64 {
        let now = t + delay;
        let pending = (now >> 16) > handled_wraps;
        extend(handled_wraps as u32, pending, (t & 0xFFFF) as u16)
    }

    #[test]
    fn captures_on_both_sides_of_a_pending_wrap_are_placed_right() {
        // Edge just before the wrap, interrupt after it: upper half, not yet wrapped.
        let t = (5 << 16) | 0xFFF0;
        assert_eq!(observe(t, 0x40, 5), t);
        // Edge just after the wrap, the update not yet handled: lower half, next wrap.
        let t = (6 << 16) | 0x0010;
        assert_eq!(observe(t, 0x10, 5), t);
        // No wrap pending.
        let t = (7 << 16) | 0x1234;
        assert_eq!(observe(t, 0x100, 7), t);
    }

    #[test]
    fn every_latency_under_half_a_wrap_recovers_the_time() {
        for t in [
            0u64,
            1,
            0x7FFF,
            0x8000,
            0xFFFF,
            0x1_0000,
            0x12_FFF0,
            0xFFFF_FFFF,
        ] {
            for delay in [0u64, 1, 0x100, 0x7FFF] {
                // The interrupt has handled every wrap before the edge.
                let handled = t >> 16;
                assert_eq!(observe(t, delay, handled), t, "t={t:#x} delay={delay:#x}");
            }
        }
    }

    proptest::proptest! {
        /// Any edge time, any interrupt latency under half a wrap, with or without the
        /// update flag pending in the snapshot: the extension gives back the edge's time.
        #[test]
        fn extension_recovers_any_edge(t in 0u64..(1u64 << 47), delay in 0u64..0x8000) {
            proptest::prop_assert_eq!(observe(t, delay, t >> 16), t);
        }
    }

    #[test]
    fn nine_mhz_ticks_convert_exactly() {
        assert_eq!(ticks_to_ns(9, 9_000_000), 1_000);
        assert_eq!(ticks_to_ns(9_000_000, 9_000_000), 1_000_000_000);
        assert_eq!(ticks_to_ns(1, 9_000_000), 111);
        // A year of ticks does not overflow.
        let year = 9_000_000u64 * 3600 * 24 * 365;
        assert_eq!(
            ticks_to_ns(year, 9_000_000),
            1_000_000_000 * 3600 * 24 * 365
        );
        assert_eq!(ticks_to_ns(5, 0), 0);
    }
}
