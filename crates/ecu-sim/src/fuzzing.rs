//! One entry point that feeds arbitrary bytes to every parser of the simulated vehicle
//! (the J1979 server's request decoding, the ECU's ISO-TP frame reception and flow-control
//! handling, the K-line ECU's header/checksum parsing and init detection). Used by the
//! fuzz target `fuzz/fuzz_targets/ecu_sim_request.rs` and by a proptest in `cargo test`;
//! [`feed_truck`] does the same for the J1939 truck (`fuzz/fuzz_targets/ecu_sim_truck.rs`).

use crate::can_ecu::CanEcu;
use crate::car::Car;
use crate::clock::{Clock, VirtualClock};
use crate::kline_bus::SimKLine;
use crate::scenario::Scenario;
use crate::server::{self, Addressing, EcuKind};
use obd_service::Framing;
use obd_wire::Protocol;
use obd_wire::{CanFrame, CanId, Duration, Instant};
use std::sync::Arc;

/// Feed `data` to every request parser; must never panic, and every answer must be a
/// well-formed J1979 message (positive response SID or `7F SID NRC`).
pub fn feed(data: &[u8]) {
    let mut car = Car::new(Scenario::Misfire3, 1);
    car.advance_to(1.0);
    for ecu in EcuKind::ALL {
        for framing in [Framing::Can, Framing::KLine] {
            for addressing in [Addressing::Physical, Addressing::Functional] {
                for m in server::serve(&mut car, ecu, framing, addressing, data) {
                    let ok = m.first().is_some_and(|&sid| {
                        (m.len() == 3 && sid == 0x7F)
                            || data.first() == Some(&sid.wrapping_sub(0x40))
                    });
                    assert!(ok, "bad answer {m:02X?} to {data:02X?}");
                }
            }
        }
    }
    // CAN: the bytes as a sequence of frames to the engine's node (request and FC IDs).
    let mut node = CanEcu::new(EcuKind::Engine, data.first().is_some_and(|b| b & 1 == 1));
    node.queue(vec![(Instant(0), (0..40).collect())]);
    let ids = [
        node.ids.functional,
        node.ids.physical,
        CanId::Standard(0x123),
    ];
    let mut now = Instant(0);
    for (i, chunk) in data.chunks(8).enumerate() {
        if let Some(t) = node.next_time() {
            node.act(t.max(now));
        }
        if node.staged().is_some() {
            node.sent(now);
        }
        if let Ok(f) = CanFrame::new(ids[i % 3], chunk) {
            if let Some(req) = node.on_frame(&f, now) {
                assert!(!req.data.is_empty() && req.data.len() <= 7);
            }
        }
        now += Duration::from_millis(chunk.first().copied().unwrap_or(0) as u64);
    }
    // K-line: the bytes as tester traffic on a line whose ECUs are awake or asleep.
    for p in [Protocol::Iso9141_2, Protocol::KwpFast] {
        let clock = Arc::new(VirtualClock::new());
        let mut k = SimKLine::new(clock.clone(), Car::new(Scenario::Healthy, 2), p, 2);
        for chunk in data.chunks(5) {
            if chunk[0] & 0x80 != 0 {
                k.set_break(chunk[0] & 0x40 != 0);
            }
            k.write(chunk);
            let until = clock.now() + Duration::from_millis(chunk[0] as u64);
            while k.read(until).is_some() {}
        }
    }
}

/// Feed `data` to the simulated truck's engine ECU (`crate::truck`) as a stream of frames
/// (each: a length byte, four identifier bytes, then up to 8 data bytes), polling it in
/// between; must never panic, and the engine keeps transmitting well-formed J1939 frames.
pub fn feed_truck(data: &[u8]) {
    use crate::truck::TruckScenario;
    use crate::truck::engine::{ENGINE_TP, TruckEngine};
    let mut e = TruckEngine::new(TruckScenario::ManyCodes, ENGINE_TP, 1);
    let mut now = Instant(0);
    let mut rest = data;
    let mut sent = 0usize;
    while let Some((&len, tail)) = rest.split_first() {
        let n = usize::from(len % 9);
        let Some(id) = tail.get(..4) else {
            break;
        };
        let raw = u32::from_le_bytes([id[0], id[1], id[2], id[3]]);
        let body = tail.get(4..4 + n).unwrap_or(&tail[4..]);
        rest = tail.get(4 + n..).unwrap_or(&[]);
        let cid = if raw & 0x8000_0000 != 0 {
            CanId::Standard((raw & 0x7FF) as u16)
        } else {
            CanId::Extended(raw & 0x1FFF_FFFF)
        };
        if let Ok(f) = CanFrame::new(cid, body) {
            e.on_frame(now, &f);
        }
        now += Duration::from_micros(u64::from(len) * 700);
        while let Some(f) = e.poll(now) {
            assert!(matches!(f.id(), CanId::Extended(_)), "{f:?}");
            assert!(f.data().len() <= 8);
            sent += 1;
            assert!(sent < 1_000_000, "the engine floods the bus");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn arbitrary_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..64)) {
            feed(&data);
        }

        #[test]
        fn arbitrary_j1979_requests_get_well_formed_answers(
            sid in 0u8..0x10, rest in proptest::collection::vec(any::<u8>(), 0..8)
        ) {
            let mut d = vec![sid];
            d.extend(rest);
            feed(&d);
        }

        #[test]
        fn arbitrary_frames_never_break_the_truck(
            data in proptest::collection::vec(any::<u8>(), 0..600)
        ) {
            feed_truck(&data);
        }
    }
}
