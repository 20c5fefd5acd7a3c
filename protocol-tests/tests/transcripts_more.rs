//! The second part of the transcript corpus (`protocol-tests/transcripts/*.txt`): real
//! adapters and cars from public reports, each replayed by the fake adapter
//! (`protocol_tests::transcript::ReplayAdapter`) to the real ELM327 host driver and J1979
//! client on a virtual clock; what each must decode to is written by hand from its bytes.
#![allow(missing_docs)]

use elm327::blocking::DriverError;
use elm327::host::InitError;
use elm327::reply::AdapterError;
use obd_service::EcuId;

mod replay;
use replay::{assert_readiness_clear, client, connect_error, value};

#[test]
fn a_kline_init_that_never_succeeds_names_the_bus_init_error() {
    for name in [
        "kwp-bus-init-error-orangepi",
        "obduart-split-bus-init-freematics",
    ] {
        let e = connect_error(name);
        assert_eq!(
            e,
            DriverError::Init(InitError::NoVehicle(Some(AdapterError::BusInitError))),
            "{name}"
        );
        assert!(e.to_string().contains("BUS INIT"), "{name}: {e}");
    }
}

#[test]
fn unable_to_connect_on_a_v2_1_clone_ends_in_a_named_error() {
    // The adapter's own search says UNABLE TO CONNECT; the protocol-by-protocol fallback
    // then meets BUS INIT: ...ERROR on the K-line protocols, the more telling of the two.
    let e = connect_error("unable-to-connect-v21-rfcomm");
    assert!(
        matches!(e, DriverError::Init(InitError::NoVehicle(Some(_)))),
        "{e:?}"
    );
}

#[test]
fn a_multi_frame_vin_behind_an_echo_decodes() {
    let (mut c, s) = client("can11-echo-vin-kotlin");
    assert!(s.quirks.echo_despite_e0);
    assert_eq!(c.vin().unwrap().as_str(), "WF0DABCDEFGH01234");
}

#[test]
fn a_kline_mode_09_bitmap_after_its_message_number_decodes() {
    let (mut c, _) = client("kline-mode09-message-count-audi");
    let info = c.supported(0x09).unwrap();
    let s = &info[&EcuId::Unknown];
    for i in 1..=4 {
        assert!(s.contains(i), "InfoType {i:02X}: {s:?}");
    }
    for i in 5..=0x0C {
        assert!(!s.contains(i), "InfoType {i:02X} is not announced: {s:?}");
    }
}

#[test]
fn padding_bytes_after_a_pid_are_not_a_second_pid() {
    let (mut c, _) = client("can11-padding-bytes-elmduino");
    assert_eq!(value(&mut c, 0x0C), 748.25);
}

#[test]
fn two_ecus_of_a_clio_without_headers() {
    let (mut c, s) = client("can11-two-ecus-clio");
    assert_eq!(s.ecus, 2);
    let sets = c.supported_pids().unwrap();
    let all = &sets[&EcuId::Unknown];
    assert!(all.contains(0x01) && all.contains(0x0C) && all.contains(0x1C));
    assert_readiness_clear(&mut c);
}

#[test]
fn an_adapter_that_echoes_despite_e0_reads_the_values() {
    let (mut c, s) = client("echo-clone-obd-java");
    assert!(s.quirks.echo_despite_e0);
    assert_eq!(value(&mut c, 0x07), 0.0);
    assert_eq!(value(&mut c, 0x1F), 0.0);
    assert!((value(&mut c, 0x11) - 16.86).abs() < 0.01);
}
