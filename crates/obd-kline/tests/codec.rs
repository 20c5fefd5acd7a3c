//! The frame codec, byte-exact (ISO 9141-2 §6, ISO 14230-2 §4), and its errors.

use obd_kline::frame::{FrameLength, MAX_FRAME, frame_length};
use obd_kline::tester::{frame_request, start_communication_request};
use obd_kline::{Frame, FrameError, Header, KwpAddressing, Protocol, decode};
use proptest::prelude::*;

fn enc(header: Header, data: &[u8]) -> Vec<u8> {
    Frame { header, data }.to_vec().unwrap().to_vec()
}

/// SAE J1979 §5.2.1 / ISO 9141-2 §6: `68 6A F1 01 00 C4`.
#[test]
fn iso9141_request_bytes() {
    assert_eq!(
        frame_request(Protocol::Iso9141, &[0x01, 0x00])
            .unwrap()
            .as_slice(),
        [0x68, 0x6A, 0xF1, 0x01, 0x00, 0xC4]
    );
}

/// ISO 9141-2 §6: response `48 6B 10 41 00 BE 1F B8 13 AC` decodes to source 0x10.
#[test]
fn iso9141_response_decodes() {
    let bytes = [0x48, 0x6B, 0x10, 0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13, 0xAC];
    let f = decode(&bytes).unwrap();
    assert_eq!(f.header, Header::iso9141_response(0x10));
    assert_eq!(f.header.source(), Some(0x10));
    assert_eq!(f.data, &[0x41, 0x00, 0xBE, 0x1F, 0xB8, 0x13]);
    assert_eq!(enc(f.header, f.data), bytes);
}

/// ISO 14230-4 §5.2: `C2 33 F1 01 00 E7`; StartCommunication `C1 33 F1 81 66`.
#[test]
fn kwp_request_bytes() {
    assert_eq!(
        frame_request(Protocol::KwpFast, &[0x01, 0x00])
            .unwrap()
            .as_slice(),
        [0xC2, 0x33, 0xF1, 0x01, 0x00, 0xE7]
    );
    assert_eq!(
        start_communication_request().as_slice(),
        [0xC1, 0x33, 0xF1, 0x81, 0x66]
    );
}

/// ISO 14230-2 §4.1.1: the four address modes and the separate length byte.
#[test]
fn kwp_header_forms() {
    // Physical, length in format byte.
    let b = enc(Header::kwp_response(0x10), &[0xC1, 0xE9, 0x8F]);
    assert_eq!(b, [0x83, 0xF1, 0x10, 0xC1, 0xE9, 0x8F, 0xBD]);
    // No address bytes.
    let h = Header::Kwp {
        addressing: KwpAddressing::None,
        length_byte: false,
    };
    assert_eq!(enc(h, &[0x3E]), [0x01, 0x3E, 0x3F]);
    // Separate length byte on request.
    let h = Header::Kwp {
        addressing: KwpAddressing::Functional {
            target: 0x33,
            source: 0xF1,
        },
        length_byte: true,
    };
    let b = enc(h, &[0x01, 0x00]);
    assert_eq!(b, [0xC0, 0x33, 0xF1, 0x02, 0x01, 0x00, 0xE7]);
    assert_eq!(decode(&b).unwrap().header, h);
    // Over 63 bytes forces the length byte.
    let data = [0x55u8; 64];
    let b = enc(Header::kwp_response(0x10), &data);
    assert_eq!(&b[..4], &[0x80, 0xF1, 0x10, 64]);
    assert_eq!(b.len(), 4 + 64 + 1);
    assert_eq!(decode(&b).unwrap().data, &data);
}

/// ISO 14230-2 §4.1: the header says how long the frame is.
#[test]
fn frame_length_from_header() {
    assert_eq!(frame_length(&[]), FrameLength::Unknown);
    assert_eq!(frame_length(&[0x83]), FrameLength::Known(7));
    assert_eq!(frame_length(&[0x02]), FrameLength::Known(4));
    assert_eq!(frame_length(&[0x80, 0xF1, 0x10]), FrameLength::Unknown);
    assert_eq!(frame_length(&[0x80, 0xF1, 0x10, 2]), FrameLength::Known(7));
    assert_eq!(frame_length(&[0x48]), FrameLength::UntilGap { max: 11 });
}

/// ISO 9141-2 §6 / ISO 14230-2 §4.3 typed errors.
#[test]
fn typed_errors() {
    assert_eq!(decode(&[]), Err(FrameError::Empty));
    assert_eq!(
        decode(&[0x68, 0x6A, 0xF1, 0x01, 0x00, 0xC5]),
        Err(FrameError::BadChecksum {
            computed: 0xC4,
            received: 0xC5
        })
    );
    assert_eq!(
        decode(&[0xC2, 0x33, 0xF1, 0x01]),
        Err(FrameError::Truncated { needed: 6, got: 4 })
    );
    assert_eq!(
        decode(&[0xC2, 0x33, 0xF1, 0x01, 0x00, 0xE7, 0x00]),
        Err(FrameError::BadLength {
            declared: 6,
            got: 7
        })
    );
    assert_eq!(
        decode(&[0x80, 0xF1, 0x10, 0x00, 0x81]),
        Err(FrameError::NoData)
    );
    assert_eq!(decode(&[0x68, 0x6A, 0xF1, 0xC3]), Err(FrameError::NoData));
    assert_eq!(
        decode(&[0x48, 0x6B, 0x10, 1, 2, 3, 4, 5, 6, 7, 8, 0]),
        Err(FrameError::TooLong { len: 8, max: 7 })
    );
    assert_eq!(
        Frame {
            header: Header::ISO9141_REQUEST,
            data: &[0; 8]
        }
        .to_vec(),
        Err(FrameError::TooLong { len: 8, max: 7 })
    );
    assert_eq!(
        Frame {
            header: Header::KWP_REQUEST,
            data: &[]
        }
        .to_vec(),
        Err(FrameError::NoData)
    );
    let mut small = [0u8; 4];
    assert_eq!(
        Frame {
            header: Header::KWP_REQUEST,
            data: &[1, 0]
        }
        .encode(&mut small),
        Err(FrameError::BufferTooSmall { needed: 6 })
    );
}

fn header() -> impl Strategy<Value = Header> {
    prop_oneof![
        (any::<u8>(), any::<u8>()).prop_map(|(target, source)| Header::Iso9141 {
            priority: 0x48 | (0x20 * (target & 1)),
            target,
            source
        }),
        (0u8..3, any::<u8>(), any::<u8>(), any::<bool>()).prop_map(|(m, target, source, lb)| {
            Header::Kwp {
                addressing: match m {
                    0 => KwpAddressing::None,
                    1 => KwpAddressing::Physical { target, source },
                    _ => KwpAddressing::Functional { target, source },
                },
                length_byte: lb,
            }
        }),
    ]
}

proptest! {
    /// Encoding then decoding any header form and any data it can carry gives both back.
    #[test]
    fn roundtrip(h in header(), data in proptest::collection::vec(any::<u8>(), 1..=255)) {
        let max = if matches!(h, Header::Iso9141 { .. }) { 7 } else { 255 };
        let data = &data[..data.len().min(max)];
        let bytes = enc(h, data);
        prop_assert!(bytes.len() <= MAX_FRAME);
        let f = decode(&bytes).unwrap();
        prop_assert_eq!(f.data, data);
        match h {
            Header::Kwp { addressing, length_byte } => {
                let Header::Kwp { addressing: a2, length_byte: l2 } = f.header else {
                    panic!("header form changed");
                };
                prop_assert_eq!(a2, addressing);
                prop_assert_eq!(l2, length_byte || data.len() > 63);
            }
            _ => prop_assert_eq!(f.header, h),
        }
    }

    /// Any bytes: decode returns a frame or a typed error, never panics; a frame it
    /// returns re-encodes to the same bytes.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = frame_length(&bytes);
        if let Ok(f) = decode(&bytes) {
            prop_assert_eq!(enc(f.header, f.data), bytes);
        }
    }

    /// A single flipped byte in a valid frame is always caught (checksum or length).
    #[test]
    fn corruption_is_detected(data in proptest::collection::vec(any::<u8>(), 1..=7),
                              pos in any::<proptest::sample::Index>(), flip in 1u8..=255) {
        let mut bytes = enc(Header::iso9141_response(0x10), &data);
        let i = pos.index(bytes.len());
        bytes[i] ^= flip;
        // Whatever header form a flipped format byte gives, the sum no longer matches.
        prop_assert!(decode(&bytes).is_err());
    }
}
