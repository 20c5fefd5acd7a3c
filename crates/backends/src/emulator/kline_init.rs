//! The dongle's K-line initialisations, performed on the simulated line in real time:
//! the ISO 9141-2 §8.2.1 / ISO 14230-2 §5.2.4.2.2 5-baud address (address 0x33 bit-banged
//! with the break condition, 200 ms per bit, then sync 0x55, key bytes, inverted key byte 2
//! after W4, inverted address) and the ISO 14230-2 §5.2.4.2.3 fast init (TiniL 25 ms low,
//! 25 ms high, StartCommunication `C1 33 F1 81`, positive response `C1`).

use ecu_sim::kline_bus::{BAUD, FIVE_BAUD_BIT, SimKLine};
use obd_wire::{Duration, Instant};

/// The OBD functional address sent in the 5-baud init (ISO 9141-2 §8.2.1).
pub const OBD_ADDRESS: u8 = 0x33;
/// W1 max: address end to sync byte (ISO 9141-2: 300 ms).
pub const W1_MAX: Duration = Duration::from_millis(300);
/// W2 / W3 max plus a byte time: the gap allowed before each key byte.
pub const W23_MAX: Duration = Duration::from_millis(25);
/// W4 used by the dongle: key byte 2 to its inverted copy (ISO 9141-2: 25-50 ms).
pub const W4: Duration = Duration::from_millis(30);
/// Time allowed for the ECU's inverted address (W4 max plus a byte time).
pub const INV_ADDR_MAX: Duration = Duration::from_millis(55);
/// TiniL and TWuP/2 of the fast-init wake-up pattern (ISO 14230-2: 25 ms each).
pub const TINIL: Duration = Duration::from_millis(25);
/// Time allowed for the StartCommunication response (P2 max of ISO 14230-2: 50 ms).
pub const START_COMM_MAX: Duration = Duration::from_millis(100);

/// What the 5-baud init learned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyBytes {
    /// Key byte 1.
    pub kb1: u8,
    /// Key byte 2 (0x08 / 0x94: ISO 9141-2; 0x8F: ISO 14230-4).
    pub kb2: u8,
}

impl KeyBytes {
    /// True for the ISO 9141-2 key bytes (08 08 or 94 94).
    pub fn is_iso9141(self) -> bool {
        self.kb1 == self.kb2 && matches!(self.kb2, 0x08 | 0x94)
    }
    /// True for ISO 14230-4 KWP key bytes (key byte 2 = 0x8F).
    pub fn is_kwp(self) -> bool {
        self.kb2 == 0x8F
    }
}

fn read_ecu(line: &mut SimKLine, deadline: Instant) -> Option<u8> {
    line.read(deadline).map(|b| b.byte)
}

/// Bit-bang the 5-baud address `addr` (start bit, 8 data bits LSB first, stop bit).
pub fn send_five_baud(line: &mut SimKLine, addr: u8) {
    let clock = line.clock().clone();
    let t0 = clock.now();
    // bit 0 = start (low), bits 1..=8 data (0 = low), bit 9 = stop (high).
    for i in 0..10u64 {
        let low = match i {
            0 => true,
            9 => false,
            _ => addr >> (i - 1) & 1 == 0,
        };
        clock.wait_until(t0 + Duration(FIVE_BAUD_BIT.0 * i));
        line.set_break(low);
    }
    clock.wait_until(t0 + Duration(FIVE_BAUD_BIT.0 * 10));
}

/// The ISO 9141-2 / ISO 14230-4 5-baud init; `None` when the ECU did not complete it.
pub fn five_baud_init(line: &mut SimKLine) -> Option<KeyBytes> {
    line.set_baud(BAUD);
    line.set_break(false);
    send_five_baud(line, OBD_ADDRESS);
    let clock = line.clock().clone();
    let sync = read_ecu(line, clock.now() + W1_MAX)?;
    if sync != 0x55 {
        return None;
    }
    let kb1 = read_ecu(line, clock.now() + W23_MAX)?;
    let kb2 = read_ecu(line, clock.now() + W23_MAX)?;
    clock.wait_until(clock.now() + W4);
    line.write(&[!kb2]);
    // The half-duplex line reads our own byte back first.
    let echo = read_ecu(line, clock.now() + INV_ADDR_MAX)?;
    if echo != !kb2 {
        return None;
    }
    let inv = read_ecu(line, clock.now() + INV_ADDR_MAX)?;
    (inv == !OBD_ADDRESS).then_some(KeyBytes { kb1, kb2 })
}

fn checksum(b: &[u8]) -> u8 {
    b.iter().fold(0u8, |a, x| a.wrapping_add(*x))
}

/// The ISO 14230-2 fast init; true when the ECU answered StartCommunication positively.
pub fn fast_init(line: &mut SimKLine) -> bool {
    line.set_baud(BAUD);
    let clock = line.clock().clone();
    line.set_break(true);
    clock.wait_until(clock.now() + TINIL);
    line.set_break(false);
    clock.wait_until(clock.now() + TINIL);
    let mut req = [0xC1, 0x33, 0xF1, 0x81, 0];
    req[4] = checksum(&req[..4]);
    line.write(&req);
    let deadline = clock.now() + START_COMM_MAX + Duration::from_millis(10);
    let mut seen = 0usize;
    let mut got: Vec<u8> = Vec::new();
    while let Some(b) = read_ecu(line, deadline) {
        seen += 1;
        if seen <= req.len() {
            continue; // echo
        }
        got.push(b);
        // Format byte 0x8L / 0xCL: header 3 bytes + L data + checksum (L = 0: a length byte).
        let fmt = got[0];
        let (hdr, len) = match fmt & 0x3F {
            0 => match got.get(3) {
                Some(&l) => (4, l as usize),
                None => continue,
            },
            l => (3, l as usize),
        };
        let total = hdr + len + 1;
        if got.len() >= total {
            let body = &got[..total - 1];
            return checksum(body) == got[total - 1] && body.get(hdr) == Some(&0xC1);
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use ecu_sim::{Protocol as SimProtocol, Scenario, SimVehicle};

    fn line(p: SimProtocol) -> SimKLine {
        SimVehicle::new(p, Scenario::Healthy, 7).into_buses().1
    }

    #[test]
    fn five_baud_init_reads_the_key_bytes_of_each_protocol() {
        let k = five_baud_init(&mut line(SimProtocol::Iso9141_2)).expect("ISO 9141-2 init");
        assert!(k.is_iso9141() && !k.is_kwp());
        let k = five_baud_init(&mut line(SimProtocol::Kwp5Baud)).expect("KWP 5-baud init");
        assert!(k.is_kwp() && !k.is_iso9141());
        assert_eq!(five_baud_init(&mut line(SimProtocol::KwpFast)), None);
    }

    #[test]
    fn five_baud_init_takes_the_bit_times() {
        let mut l = line(SimProtocol::Iso9141_2);
        let t0 = l.clock().now();
        five_baud_init(&mut l).unwrap();
        let took = l.clock().now() - t0;
        // 10 bits of 200 ms, W1 + W2 + W3 + W4 + 5 byte times at 10400 baud.
        assert!(
            took >= Duration::from_millis(2_000 + 80 + 10 + 5 + 25),
            "{took:?}"
        );
        assert!(
            took <= Duration::from_millis(2_000 + 300 + 50 + 100),
            "{took:?}"
        );
    }

    #[test]
    fn fast_init_wakes_only_a_fast_init_ecu() {
        assert!(fast_init(&mut line(SimProtocol::KwpFast)));
        assert!(!fast_init(&mut line(SimProtocol::Iso9141_2)));
    }
}
