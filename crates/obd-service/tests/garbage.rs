//! Property tests: every decoder on arbitrary bytes returns a value or a typed error and
//! never panics (the fuzz targets' entry point, run under proptest in `cargo test`), plus
//! encode → decode round trips.

use obd_service::dtc_list::{DtcKind, dtcs};
use obd_service::pid;
use obd_service::vehinfo;
use obd_service::{Dtc, Framing, SupportedSet};
use proptest::prelude::*;

fn response_sid() -> impl Strategy<Value = u8> {
    prop_oneof![
        Just(0x41u8),
        Just(0x42),
        Just(0x43),
        Just(0x44),
        Just(0x45),
        Just(0x46),
        Just(0x47),
        Just(0x48),
        Just(0x49),
        Just(0x4A),
        Just(0x7F),
        any::<u8>()
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..80)) {
        let _ = obd_service::fuzzing::all_decoders(&data);
    }

    #[test]
    fn arbitrary_bodies_after_a_valid_sid_never_panic(
        sid in response_sid(),
        body in proptest::collection::vec(any::<u8>(), 0..80),
    ) {
        let mut msg = vec![sid];
        msg.extend_from_slice(&body);
        let _ = obd_service::fuzzing::all_decoders(&msg);
    }

    #[test]
    fn every_known_pid_decodes_any_data_of_its_length(
        idx in 0..pid::PIDS.len(),
        data in proptest::collection::vec(any::<u8>(), 0..8),
    ) {
        let info = &pid::PIDS[idx];
        let r = pid::decode_pid(info.pid, &data);
        prop_assert_eq!(r.is_ok(), data.len() >= info.len as usize);
        if let Ok(pid::PidData::Values(vs)) = r {
            for v in vs {
                prop_assert!(v.value.is_finite());
            }
        }
    }

    #[test]
    fn can_dtc_response_round_trips(codes in proptest::collection::vec(any::<u16>(), 0..40)) {
        let mut msg = vec![0x43, codes.len() as u8];
        for c in &codes {
            msg.extend_from_slice(&c.to_be_bytes());
        }
        let back: Vec<Dtc> = dtcs(DtcKind::Stored, Framing::Can, &msg).unwrap().collect();
        prop_assert_eq!(back, codes.iter().map(|&c| Dtc(c)).collect::<Vec<_>>());
    }

    #[test]
    fn kline_dtc_groups_round_trip(codes in proptest::collection::vec(1..=u16::MAX, 0..20)) {
        // Three per message, last message padded with 00 00.
        let mut back = Vec::new();
        for group in codes.chunks(3) {
            let mut msg = vec![0x4A];
            for c in group {
                msg.extend_from_slice(&c.to_be_bytes());
            }
            msg.resize(7, 0);
            back.extend(dtcs(DtcKind::Permanent, Framing::KLine, &msg).unwrap());
        }
        prop_assert_eq!(back, codes.iter().map(|&c| Dtc(c)).collect::<Vec<_>>());
    }

    #[test]
    fn dtc_text_round_trips(v in any::<u16>()) {
        let d = Dtc(v);
        prop_assert_eq!(d.to_string().parse::<Dtc>(), Ok(d));
        prop_assert_eq!(d.to_string().to_lowercase().parse::<Dtc>(), Ok(d));
    }

    #[test]
    fn vin_round_trips_in_both_framings(vin in "[A-HJ-NPR-Z0-9]{17}") {
        let mut can = vec![0x49, 0x02, 0x01];
        can.extend_from_slice(vin.as_bytes());
        let v = vehinfo::vin(Framing::Can, [can.as_slice()]).unwrap();
        prop_assert_eq!(v.as_str(), vin.as_str());
        let mut data = vec![0, 0, 0];
        data.extend_from_slice(vin.as_bytes());
        let msgs: Vec<Vec<u8>> = data
            .chunks(4)
            .enumerate()
            .map(|(i, c)| [&[0x49, 0x02, i as u8 + 1][..], c].concat())
            .collect();
        let v = vehinfo::vin(Framing::KLine, msgs.iter().map(Vec::as_slice)).unwrap();
        prop_assert_eq!(v.as_str(), vin.as_str());
    }

    #[test]
    fn supported_bitmaps_round_trip(mut ranges in proptest::array::uniform8(any::<[u8; 4]>())) {
        // The last bit of range E0 would be "PID 0x100", which does not exist.
        ranges[7][3] &= 0xFE;
        let mut s = SupportedSet::new();
        for (i, r) in ranges.iter().enumerate() {
            s.add_range(i as u8 * 0x20, *r);
        }
        for (i, r) in ranges.iter().enumerate() {
            prop_assert_eq!(s.range(i as u8 * 0x20), *r);
        }
        let mut t = SupportedSet::new();
        for id in s.iter(false) {
            t.insert(id);
        }
        prop_assert_eq!(s, t);
    }

    #[test]
    fn multi_pid_responses_split_back(picks in proptest::collection::vec((0..pid::PIDS.len(), any::<[u8; 4]>()), 1..6)) {
        let mut msg = vec![0x41];
        let mut want = Vec::new();
        for (idx, bytes) in &picks {
            let info = &pid::PIDS[*idx];
            msg.push(info.pid);
            msg.extend_from_slice(&bytes[..info.len as usize]);
            want.push(info.pid);
        }
        let got: Vec<u8> = pid::current_data(&msg).unwrap().map(|r| r.unwrap().pid).collect();
        prop_assert_eq!(got, want);
    }
}
