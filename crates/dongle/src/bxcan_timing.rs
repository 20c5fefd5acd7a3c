//! bxCAN bit timing (STM32 RM0008 §24.7.7, register CAN_BTR) for the CAN bit rates the
//! ELM327 protocols use (ISO 15765-4: 500 and 250 kbit/s; ELM327 user protocols B / C:
//! 125 and 50 kbit/s) on a 36 MHz APB1 clock, with the sample point near the 87.5 % of
//! SAE J2284 / CiA 301. Kept here, outside the board crate, so the host tests can check it.
//!
//! BTR packs (each field minus one) SJW in bits 24-25, TS2 in 20-22, TS1 in 16-19 and the
//! prescaler in 0-9; a bit is `1 + TS1 + TS2` time quanta of `BRP / f_APB1`.

/// The APB1 clock these values are for (72 MHz SYSCLK / 2).
pub const APB1_HZ: u32 = 36_000_000;

/// `(bit rate, BTR)` rows: 500 k = BRP 4 × 18 tq (1 + 15 + 2, sample 88.9 %); 250 k, 125 k,
/// 50 k = BRP 9, 18, 45 × 16 tq (1 + 13 + 2, sample 87.5 %); SJW 1 throughout.
pub const TABLE: [(u32, u32); 4] = [
    (500_000, 0x001E_0003),
    (250_000, 0x001C_0008),
    (125_000, 0x001C_0011),
    (50_000, 0x001C_002C),
];

/// The BTR value for `bitrate` on [`APB1_HZ`], if it is one of [`TABLE`]'s.
pub fn btr(bitrate: u32) -> Option<u32> {
    TABLE.iter().find(|(b, _)| *b == bitrate).map(|(_, v)| *v)
}

/// The fields of a BTR value: (prescaler, TS1, TS2, SJW), each as the real count.
pub const fn fields(btr: u32) -> (u32, u32, u32, u32) {
    (
        (btr & 0x3FF) + 1,
        ((btr >> 16) & 0xF) + 1,
        ((btr >> 20) & 0x7) + 1,
        ((btr >> 24) & 0x3) + 1,
    )
}

/// The bit rate a BTR value gives on a `pclk_hz` clock (rounded down).
pub const fn bit_rate(btr: u32, pclk_hz: u32) -> u32 {
    let (brp, ts1, ts2, _) = fields(btr);
    pclk_hz / (brp * (1 + ts1 + ts2))
}

/// The sample point of a BTR value in per mille of the bit time.
pub const fn sample_point_permille(btr: u32) -> u32 {
    let (_, ts1, ts2, _) = fields(btr);
    (1 + ts1) * 1000 / (1 + ts1 + ts2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_gives_its_bit_rate_exactly_with_the_sample_point_near_87_5_percent() {
        for (rate, v) in TABLE {
            let (brp, ts1, ts2, sjw) = fields(v);
            assert_eq!(APB1_HZ % (brp * (1 + ts1 + ts2)), 0, "{rate}: not exact");
            assert_eq!(bit_rate(v, APB1_HZ), rate);
            let sp = sample_point_permille(v);
            assert!((875..=889).contains(&sp), "{rate}: sample point {sp}");
            // RM0008 §24.7.7 limits: TS1 1..16, TS2 1..8, SJW 1..4 and SJW <= TS2.
            assert!((1..=16).contains(&ts1) && (1..=8).contains(&ts2) && sjw <= ts2);
            // At least 8 quanta per bit, as bxCAN needs for its resynchronisation.
            assert!(1 + ts1 + ts2 >= 8);
        }
        assert_eq!(btr(500_000), Some(0x001E_0003));
        assert_eq!(btr(1_000_000), None);
    }
}
