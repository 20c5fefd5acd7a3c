//! Property tests: every decoder on arbitrary bytes gives a value or a typed error, never a
//! panic; encoders and decoders agree.

use obd_uds::{UdsDtc, kwp, policy, request, response};
use proptest::prelude::*;

proptest! {
    #[test]
    fn garbage_never_panics(data in proptest::collection::vec(any::<u8>(), 0..64)) {
        let _ = obd_uds::fuzzing::all_decoders(&data);
    }

    #[test]
    fn dtc_lists_round_trip(avail in any::<u8>(), recs in proptest::collection::vec((any::<[u8; 3]>(), any::<u8>()), 0..20)) {
        let mut msg = vec![0x59, 0x02, avail];
        for (d, s) in &recs {
            msg.extend_from_slice(d);
            msg.push(*s);
        }
        let l = response::dtcs_by_status(&msg).unwrap();
        prop_assert_eq!(l.len(), recs.len());
        for ((dtc, status), (d, s)) in l.iter().zip(&recs) {
            prop_assert_eq!(dtc, UdsDtc::from_bytes(*d));
            prop_assert_eq!(status.0, *s);
            prop_assert_eq!(UdsDtc::from_bytes(dtc.to_bytes()), dtc);
        }
    }

    #[test]
    fn did_answers_round_trip(did in any::<u16>(), data in proptest::collection::vec(any::<u8>(), 0..40)) {
        let req = request::read_did(did);
        let mut msg = vec![0x62];
        msg.extend_from_slice(&req[1..]);
        msg.extend_from_slice(&data);
        prop_assert_eq!(response::did_data(&msg, did).unwrap(), &data[..]);
    }

    #[test]
    fn kwp_lists_round_trip(recs in proptest::collection::vec((any::<u16>(), any::<u8>()), 0..30)) {
        let mut msg = vec![0x58, recs.len() as u8];
        for (d, s) in &recs {
            msg.extend_from_slice(&d.to_be_bytes());
            msg.push(*s);
        }
        let l = kwp::dtcs_by_status(&msg).unwrap();
        prop_assert_eq!(l.iter().count(), recs.len());
    }

    #[test]
    fn only_reads_pass_the_policy(req in proptest::collection::vec(any::<u8>(), 1..8)) {
        if policy::check(&req, None).is_ok() {
            prop_assert!(matches!(req[0], 0x3E | 0x22 | 0x19 | 0x10 | 0x1A | 0x18));
            if req[0] == 0x10 {
                prop_assert_eq!(req.get(1).map(|s| s & 0x7F), Some(0x01));
            }
        }
    }
}
