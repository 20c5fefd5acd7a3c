//! Garbage on the K-line: whatever bytes come back, at whatever times, the dongle's K-line
//! bus returns from its blocking initialisation and request with a result, never panics,
//! and holds no more frames than its bound. The same entry point is the fuzz target
//! `fuzz/fuzz_targets/dongle_kline_bus.rs`.

use dongle::kline_bus::{MAX_RX_DATA, RX_FRAMES, request_data, response_frame};
use dongle::sim::kline_replay::exercise;
use obd_kline::{Protocol as K, decode};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_line_bytes_end_in_bounded_time(script in proptest::collection::vec(any::<u8>(), 0..600)) {
        let frames = exercise(&script);
        prop_assert!(frames <= 3 * RX_FRAMES);
    }

    /// Scripts that start like a real ISO 9141-2 exchange (two ignored bytes during the
    /// 5-baud address, sync 55, key bytes 08 08, the echo of the inverted key byte, the
    /// inverted address CC, the echoes of the request `68 6A F1 01 00 C4`, a response) and
    /// go on with noise after a quiet gap: the response is delivered, the bound holds.
    #[test]
    fn a_valid_exchange_then_noise(noise in proptest::collection::vec(any::<u8>(), 0..300)) {
        let mut script = valid_iso9141_exchange();
        script.extend_from_slice(&noise);
        // The noise starts after the P2 window that ends the request (>= 205 ms of quiet);
        // noise inside the response frame corrupts it, which is the checksum's job to catch.
        if let Some(first) = script.get_mut(valid_iso9141_exchange().len()) {
            *first |= 0x40;
        }
        let frames = exercise(&script);
        prop_assert!((1..=3 * RX_FRAMES).contains(&frames), "{}", frames);
    }

    /// A rebuilt response frame decodes (obd-kline's own decoder) to the source and data it
    /// was built from, on every protocol.
    #[test]
    fn rebuilt_frames_decode_to_what_they_carry(
        source in any::<u8>(),
        data in proptest::collection::vec(any::<u8>(), 1..=MAX_RX_DATA),
        p in prop_oneof![Just(K::Iso9141), Just(K::Kwp5Baud), Just(K::KwpFast)],
    ) {
        let data = if p == K::Iso9141 { &data[..data.len().min(7)] } else { &data[..] };
        let f = response_frame(p, source, data).expect("within MAX_RX_DATA");
        let d = decode(&f).expect("a valid frame");
        prop_assert_eq!(d.header.source(), Some(source));
        prop_assert_eq!(d.data, data);
    }

    /// Header stripping never reads past the input and only accepts the functional headers.
    #[test]
    fn request_data_is_total(frame in proptest::collection::vec(any::<u8>(), 0..12)) {
        for p in [K::Iso9141, K::Kwp5Baud, K::KwpFast] {
            if let Some(d) = request_data(p, &frame) {
                prop_assert_eq!(d, &frame[3..]);
                prop_assert!(frame[1] == 0x6A || frame[1] == 0x33);
            }
        }
    }
}

/// Gap codes: 50 c² µs, top bit = echo the last sent byte.
fn valid_iso9141_exchange() -> Vec<u8> {
    let mut s = vec![
        0x7F,
        0x00,
        0x7F,
        0x00,
        0x7F,
        0x55,
        14,
        0x08,
        14,
        0x08,
        0x80 | 28,
        0,
        28,
        0xCC,
    ];
    s.extend_from_slice(&[0x80 | 35, 0]);
    for _ in 0..5 {
        s.extend_from_slice(&[0x80 | 12, 0]);
    }
    let resp = [0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xA8, 0x13];
    let sum = resp.iter().fold(0u8, |a, b| a.wrapping_add(*b));
    for (i, b) in resp.iter().chain([sum].iter()).enumerate() {
        s.extend_from_slice(&[if i == 0 { 25 } else { 5 }, *b]);
    }
    s
}

#[test]
fn the_valid_exchange_alone_gives_its_response() {
    assert_eq!(exercise(&valid_iso9141_exchange()), 1);
}
