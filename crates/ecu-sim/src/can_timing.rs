//! Time a classic CAN data frame occupies the bus: exact bit count including the stuff bits
//! the frame's contents cause (ISO 11898-1 §10.5 bit stuffing, §10.4.2.6 CRC-15).

use obd_wire::{CanFrame, CanId, Duration};

/// CRC-15/CAN over `bits` (generator 0x4599, ISO 11898-1 §10.4.2.6).
fn crc15(bits: &[bool]) -> u16 {
    let mut crc: u16 = 0;
    for &b in bits {
        let nxt = b ^ ((crc >> 14) & 1 == 1);
        crc = (crc << 1) & 0x7FFF;
        if nxt {
            crc ^= 0x4599;
        }
    }
    crc
}

fn push(bits: &mut Vec<bool>, value: u32, n: u32) {
    for i in (0..n).rev() {
        bits.push((value >> i) & 1 == 1);
    }
}

/// The number of bits a classic data frame takes on the wire, from SOF to the end of the
/// 3-bit intermission: stuffed region (SOF..CRC) plus stuff bits, then CRC delimiter, ACK
/// slot and delimiter, 7-bit EOF and 3-bit intermission.
pub fn frame_bits(frame: &CanFrame) -> u32 {
    let mut bits = Vec::with_capacity(160);
    bits.push(false); // SOF (dominant)
    let data = frame.data();
    let dlc = data.len().min(8) as u32;
    match frame.id() {
        CanId::Standard(id) => {
            push(&mut bits, id as u32, 11);
            bits.extend([false, false, false]); // RTR, IDE, r0
        }
        CanId::Extended(id) => {
            push(&mut bits, id >> 18, 11);
            bits.extend([true, true]); // SRR, IDE (recessive)
            push(&mut bits, id & 0x3FFFF, 18);
            bits.extend([false, false, false]); // RTR, r1, r0
        }
    }
    push(&mut bits, dlc, 4);
    for &b in &data[..dlc as usize] {
        push(&mut bits, b as u32, 8);
    }
    let crc = crc15(&bits);
    push(&mut bits, crc as u32, 15);
    // Count stuff bits: after five equal bits a complementary bit is inserted; the stuff
    // bit itself counts toward the next run.
    let mut stuffed = 0;
    let mut run = 0;
    let mut last = None;
    for &b in &bits {
        if Some(b) == last {
            run += 1;
        } else {
            run = 1;
            last = Some(b);
        }
        if run == 5 {
            stuffed += 1;
            last = Some(!b);
            run = 1;
        }
    }
    bits.len() as u32 + stuffed + 1 + 2 + 7 + 3
}

/// How long `frame` occupies a bus running at `bitrate` bit/s.
pub fn frame_time(frame: &CanFrame, bitrate: u32) -> Duration {
    Duration((frame_bits(frame) as u64 * 1_000_000).div_ceil(bitrate.max(1) as u64))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bit_counts_are_within_the_textbook_bounds() {
        // 11-bit, 8 data bytes: 111 bits unstuffed (incl. 3-bit IFS); at most 24 stuff bits.
        let f = CanFrame::new(CanId::Standard(0x7E8), &[0x55; 8]).unwrap();
        let n = frame_bits(&f);
        assert!((111..=135).contains(&n), "{n}");
        // 29-bit, 8 bytes: 131 bits unstuffed.
        let f = CanFrame::new(CanId::Extended(0x18DA_F110), &[0xAA; 8]).unwrap();
        let n = frame_bits(&f);
        assert!((131..=160).contains(&n), "{n}");
        // All-zero data stuffs heavily.
        let z = CanFrame::new(CanId::Standard(0), &[0; 8]).unwrap();
        assert!(frame_bits(&z) > 111 + 10);
        // 500 kbit/s: 2 us per bit.
        let f = CanFrame::new(CanId::Standard(0x7DF), &[0x02, 0x01, 0x00, 0, 0, 0, 0, 0]).unwrap();
        assert_eq!(frame_time(&f, 500_000).0, (frame_bits(&f) as u64) * 2);
        assert_eq!(frame_time(&f, 250_000).0, (frame_bits(&f) as u64) * 4);
    }

    #[test]
    fn crc_of_known_vector() {
        // CRC-15/CAN of the ASCII "123456789" bit stream is 0x059E (reveng catalogue).
        let mut bits = Vec::new();
        for b in b"123456789" {
            push(&mut bits, *b as u32, 8);
        }
        assert_eq!(crc15(&bits), 0x059E);
    }
}
