//! Property tests: segmentation then reassembly gives the payload back under any BS and
//! STmin, CF spacing honours STmin on the virtual clock, and no input makes the parser,
//! receiver or request machine panic (ISO 15765-2 §9.6-§9.8).

mod common;

use common::{From, drive};
use obd_isotp::pci::{Frame, Repr};
use obd_isotp::{Config, Event, Receiver, SendError, Sender, StMin};
use obd_wire::{CanFrame, CanId, Instant};
use proptest::prelude::*;

const TESTER: CanId = CanId::Standard(0x7E0);
const ECU: CanId = CanId::Standard(0x7E8);

fn tx_dl() -> impl Strategy<Value = u8> {
    prop_oneof![4 => Just(8u8), 1 => Just(12u8), 1 => Just(32u8), 1 => Just(64u8)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any payload of 1-4095 bytes, any BS, any STmin byte (reserved ones included), with
    /// and without padding, classic and CAN FD: the receiver gets the payload back; every
    /// CF that follows another CF without an FC in between is at least STmin later; no
    /// block is longer than BS.
    #[test]
    fn segment_then_reassemble(
        payload in proptest::collection::vec(any::<u8>(), 1..=4095),
        block_size in any::<u8>(),
        st_min in any::<u8>(),
        pad in proptest::option::of(any::<u8>()),
        tx_dl in tx_dl(),
        start in 0u64..1_000_000_000,
    ) {
        let config = Config {
            block_size,
            st_min: StMin(st_min),
            padding: pad,
            tx_dl,
            require_full_dlc: pad.is_some(),
            ..Config::OBD
        };
        let mut s: Sender<4095> = Sender::new(config, ECU);
        let mut r: Receiver<4095> = Receiver::new(config, TESTER);
        s.send(&payload).unwrap();
        let log = drive(&mut s, &mut r, Instant(start));
        prop_assert_eq!(r.message(), Some(&payload[..]));
        prop_assert_eq!(&log.sender_events, &[Event::Sent]);
        prop_assert_eq!(log.receiver_events.last(), Some(&Event::Received { len: payload.len() }));

        let gap = StMin(st_min).duration();
        let mut in_block = 0u32;
        let mut expected_sn = 1u8;
        for pair in log.frames.windows(2) {
            let (t0, _, f0) = pair[0];
            let (t1, who, f1) = pair[1];
            if who == From::Sender && f1.data()[0] >> 4 == 2 {
                prop_assert_eq!(f1.data()[0] & 0x0F, expected_sn);
                expected_sn = (expected_sn + 1) & 0x0F;
                in_block += 1;
                if block_size != 0 {
                    prop_assert!(in_block <= u32::from(block_size));
                }
                if f0.data()[0] >> 4 == 2 {
                    prop_assert!(t1 - t0 >= gap, "CF gap {:?} < STmin {:?}", t1 - t0, gap);
                }
            }
            if who == From::Receiver {
                in_block = 0;
            }
            if pad.is_some() && !f1.is_fd() {
                prop_assert_eq!(f1.data().len(), 8);
            }
        }
    }

    /// Any bytes fed to the PCI parser: no panic, and what parses re-emits to a frame that
    /// parses to the same header and data. (Not always the same bytes: a single frame whose
    /// length is escaped (SF_DL = 0, ISO 15765-2:2016 9.6.2.1) with a payload that fits the
    /// classic form is re-emitted in the classic form.)
    #[test]
    fn parser_round_trips_what_it_accepts(bytes in proptest::collection::vec(any::<u8>(), 0..=64)) {
        let view = Frame::new_unchecked(&bytes[..]);
        if let Ok(repr) = Repr::parse(&view) {
            let mut out = [0u8; 64];
            let n = repr.emit(&mut out).unwrap();
            let again = Repr::parse(&Frame::new_unchecked(&out[..n]));
            prop_assert_eq!(again, Ok(repr));
        }
    }

    /// Arbitrary frame sequences on the receiver's ID at arbitrary times: no panic, the
    /// receiver always ends idle after its deadlines pass, and every message it reports
    /// has the length it announced.
    #[test]
    fn receiver_survives_arbitrary_frames(
        frames in proptest::collection::vec(
            (proptest::collection::vec(any::<u8>(), 0..=8), 0u64..200_000), 0..64),
    ) {
        let config = Config { require_full_dlc: false, ..Config::OBD };
        let mut r: Receiver<4095> = Receiver::new(config, TESTER);
        let mut now = Instant::ZERO;
        for (data, dt) in &frames {
            now.0 += dt;
            let _ = r.poll(now);
            r.on_frame(now, &CanFrame::new(ECU, data).unwrap());
            while let Some(e) = r.next_event() {
                if let Event::Received { len } = e {
                    prop_assert_eq!(r.message().map(<[u8]>::len), Some(len));
                }
            }
        }
        // A flow control is sent at once, then N_Cr (150 ms) ends any reception.
        let _ = r.poll(now);
        now.0 += 150_000;
        let _ = r.poll(now);
        prop_assert!(!r.is_busy());
    }

    /// The fuzz target's entry point on arbitrary bytes (same function as
    /// `fuzz/fuzz_targets/isotp_receiver.rs`).
    #[test]
    fn fuzz_entry_never_panics(data in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _ = obd_isotp::fuzzing::receiver_entry(&data);
    }
}

/// A zero-length message cannot be carried (SF_DL 0 is invalid, ISO 15765-2 §9.6.2.1): the
/// 0 end of the 0-4095 range is a typed error, not a transfer.
#[test]
fn empty_payload_is_a_typed_error() {
    let mut s: Sender<4095> = Sender::new(Config::OBD, ECU);
    assert_eq!(s.send(&[]), Err(SendError::Empty));
    assert!(!s.is_busy());
}
