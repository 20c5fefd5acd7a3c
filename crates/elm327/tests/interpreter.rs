//! The dongle interpreter byte for byte against the ELM327 reply formats, on a fake bus.

mod common;

use common::{Dongle, FakeBus, FakeEcu, can_vehicle, vehicle};
use elm327::Protocol;
use obd_wire::{CanId, Duration, Instant};

fn quiet(bus: FakeBus) -> Dongle {
    let mut d = Dongle::new(bus);
    assert_eq!(d.send("ATE0\r"), "ATE0\rOK\r\r>");
    d
}

#[test]
fn reset_identity_and_description() {
    let mut d = Dongle::new(can_vehicle());
    assert_eq!(d.send("ATZ\r"), "ATZ\r\r\rELM327 v1.5\r\r>");
    assert_eq!(d.send("ATI\r"), "ATI\rELM327 v1.5\r\r>");
    assert_eq!(d.send("AT@1\r"), "AT@1\rOBDKIT MISFIRE TAP\r\r>");
    assert_eq!(d.send("at e0\r"), "at e0\rOK\r\r>");
    assert_eq!(d.send("ATRV\r"), "12.6V\r\r>");
    assert_eq!(d.send("ATL1\r"), "OK\r\n\r\n>");
    assert_eq!(d.send("ATWS\r"), "\r\rELM327 v1.5\r\r>");
}

#[test]
fn search_then_data_with_every_format() {
    let mut d = quiet(can_vehicle());
    assert_eq!(d.send("ATDPN\r"), "A0\r\r>");
    assert_eq!(
        d.send("0100\r"),
        "SEARCHING...\r41 00 BE 3F A8 13\r41 00 98 18 00 00\r\r>"
    );
    assert_eq!(d.send("ATDPN\r"), "A6\r\r>");
    assert_eq!(d.send("ATDP\r"), "AUTO, ISO 15765-4 (CAN 11/500)\r\r>");
    d.send("ATH1\r");
    assert_eq!(
        d.send("010D\r"),
        "7E8 03 41 0D 32\r\r>",
        "headers on: CAN ID and PCI byte shown"
    );
    d.send("ATS0\r");
    assert_eq!(d.send("010D\r"), "7E803410D32\r\r>");
    d.send("ATD1\r");
    assert_eq!(d.send("010D\r"), "7E8803410D32\r\r>");
    d.send("ATD0\r");
    d.send("ATS1\r");
    d.send("ATH0\r");
    d.send("ATCAF0\r");
    assert_eq!(
        d.send("02010D\r"),
        "03 41 0D 32 55 55 55 55\r\r>",
        "CAF off: PCI and padding shown"
    );
}

#[test]
fn multi_frame_headers_off_and_on() {
    let mut d = quiet(can_vehicle());
    assert_eq!(
        d.send("0902\r"),
        "SEARCHING...\r014\r0: 49 02 01 31 44 34\r1: 47 50 30 30 52 35 35\r2: 42 31 32 33 34 35 36\r\r>"
    );
    // The flow control went to the engine ECU's physical request ID.
    let fc = d.bus.sent.iter().find(|(_, b, _)| b[0] == 0x30).unwrap();
    assert_eq!(fc.2, Some(CanId::Standard(0x7E0)));
    d.send("ATH1\r");
    assert_eq!(
        d.send("0902\r"),
        "7E8 10 14 49 02 01 31 44 34\r7E8 21 47 50 30 30 52 35 35\r7E8 22 42 31 32 33 34 35 36\r\r>"
    );
}

#[test]
fn count_suffix_returns_without_waiting() {
    let mut d = quiet(can_vehicle());
    d.send("0100\r");
    let t0 = d.now();
    assert_eq!(d.send("010C1\r"), "41 0C 1A F8\r\r>");
    // Answered at the ECU's latency, not after the AT ST timeout (virtual clock).
    assert_eq!(d.now() - t0, Duration::from_millis(8));
    let t1 = d.now();
    d.send("ATAT0\r");
    assert_eq!(d.send("010C\r"), "41 0C 1A F8\r\r>");
    assert_eq!(d.now() - t1, Duration::from_millis(8 + 200));
}

#[test]
fn bare_cr_repeats_the_last_command() {
    let mut d = quiet(can_vehicle());
    d.send("010D1\r");
    assert_eq!(d.send("\r"), "41 0D 32\r\r>");
}

#[test]
fn kline_bus_init_and_headers() {
    let mut d = quiet(vehicle(Protocol::Iso9141));
    assert_eq!(d.send("ATSP3\r"), "OK\r\r>");
    assert_eq!(d.send("0100\r"), "BUS INIT: ...OK\r41 00 BE 3F A8 13\r\r>");
    d.send("ATH1\r");
    assert_eq!(d.send("010D\r"), "48 6B 10 41 0D 32 43\r\r>");
    let mut d = quiet(vehicle(Protocol::Iso9141));
    d.send("ATSP4\r");
    assert_eq!(d.send("0100\r"), "BUS INIT: ...ERROR\r\r>");
    let mut d = quiet(vehicle(Protocol::Iso9141));
    assert_eq!(d.send("0100\r"), "SEARCHING...\r41 00 BE 3F A8 13\r\r>");
    assert_eq!(d.send("ATDPN\r"), "A3\r\r>");
}

#[test]
fn can29_headers() {
    let mut d = quiet(vehicle(Protocol::Can29_500));
    d.send("ATH1\r");
    assert_eq!(
        d.send("010D\r"),
        "SEARCHING...\r18 DA F1 10 03 41 0D 32\r\r>"
    );
}

#[test]
fn errors_no_data_unable_to_connect_stopped_and_unknown() {
    let mut bus = can_vehicle();
    bus.silent = true;
    let mut d = quiet(bus);
    assert_eq!(d.send("0100\r"), "SEARCHING...\rUNABLE TO CONNECT\r\r>");
    d.send("ATSP6\r");
    assert_eq!(d.send("0100\r"), "NO DATA\r\r>");
    d.bus.silent = false;
    d.send("0100\r");
    assert_eq!(d.send("0105\r"), "41 05 7B\r\r>");
    // A PID no ECU answers.
    assert_eq!(d.send("0142\r"), "NO DATA\r\r>");
    // A character during a request stops it.
    let now = d.now();
    d.interp.receive(b"0100\r", now, &mut d.bus);
    d.interp.receive(b"X", now, &mut d.bus);
    assert_eq!(d.take_output(), "STOPPED\r\r>");
    assert_eq!(d.send("ATXYZ\r"), "?\r\r>");
    assert_eq!(d.send("01G0\r"), "?\r\r>");
    assert_eq!(d.send("0102030405060708\r"), "?\r\r>");
    let long = "1".repeat(100) + "\r";
    assert_eq!(d.send(&long), "?\r\r>");
    assert_eq!(
        d.send("ATSP0\r"),
        "OK\r\r>",
        "still working after the overlong line"
    );
}

#[test]
fn headers_filters_and_flow_control_settings() {
    let mut d = quiet(FakeBus::new(
        Protocol::Can11_500,
        vec![FakeEcu::engine(0x7E8), FakeEcu::transmission(0x7E9)],
    ));
    d.send("ATSP6\r");
    d.send("ATSH7E1\r");
    assert_eq!(d.send("0100\r"), "41 00 98 18 00 00\r\r>");
    assert_eq!(d.bus.sent.last().unwrap().2, Some(CanId::Standard(0x7E1)));
    d.send("ATSH7DF\r");
    d.send("ATCRA7E9\r");
    assert_eq!(d.send("0100\r"), "41 00 98 18 00 00\r\r>");
    d.send("ATCRA\r");
    d.send("ATFCSH7E0\r");
    d.send("ATFCSD300100\r");
    d.send("ATFCSM1\r");
    d.send("0902\r");
    let fc = d
        .bus
        .sent
        .iter()
        .rev()
        .find(|(_, b, _)| b[0] == 0x30)
        .unwrap();
    assert_eq!(&fc.1[..3], &[0x30, 0x01, 0x00]);
    assert_eq!(d.send("ATFCSM3\r"), "?\r\r>");
    assert_eq!(d.send("ATPC\r"), "OK\r\r>");
    assert!(d.bus.closes > 0);
    assert_eq!(d.send("ATLP\r"), "OK\r\r>");
    assert!(d.interp.take_low_power_request());
}

#[test]
fn monitor_all_prints_frames_until_a_character() {
    let mut d = quiet(can_vehicle());
    d.send("ATSP6\r");
    d.send("ATMA\r");
    assert!(!d.interp.is_idle());
    let f = obd_wire::CanFrame::new(CanId::Standard(0x123), &[1, 2, 3]).unwrap();
    d.interp
        .on_frame(elm327::dongle::RxFrame::Can(f), Instant(0), &mut d.bus);
    assert_eq!(d.take_output(), "123 01 02 03\r");
    assert_eq!(d.send("X"), "\r>");
    assert!(d.interp.is_idle());
}

#[test]
fn brown_out_prints_lv_reset_and_banner() {
    let mut d = quiet(can_vehicle());
    d.interp.brown_out(&mut d.bus);
    assert_eq!(d.take_output(), "LV RESET\r\r\rELM327 v1.5\r\r>");
    assert!(d.interp.settings().echo, "settings back to defaults");
}

struct Tap {
    teeth: Vec<elm327::tap::ToothRecord>,
    cyl: Vec<elm327::tap::CylinderRecord>,
}

impl elm327::tap::TapSource for Tap {
    fn next_tooth(&mut self) -> Option<elm327::tap::ToothRecord> {
        self.teeth.pop()
    }
    fn next_cylinder(&mut self) -> Option<elm327::tap::CylinderRecord> {
        self.cyl.pop()
    }
}

impl elm327::dongle::ObdBus for Tap {
    fn transmit(
        &mut self,
        _: Protocol,
        _: elm327::dongle::TxFrame<'_>,
        _: Instant,
    ) -> Result<(), elm327::dongle::BusFault> {
        Err(elm327::dongle::BusFault::Unsupported)
    }
    fn init(&mut self, _: Protocol, _: Instant) -> Result<(), elm327::dongle::BusFault> {
        Err(elm327::dongle::BusFault::Unsupported)
    }
    fn close(&mut self) {}
    fn supply_millivolts(&mut self) -> Option<u32> {
        None
    }
}

#[test]
fn obdkit_tap_commands() {
    let mut i = elm327::dongle::Interpreter::new();
    let mut tap = Tap {
        teeth: vec![elm327::tap::ToothRecord {
            time: Instant(0x1234),
            tooth: 7,
        }],
        cyl: vec![elm327::tap::CylinderRecord {
            cylinder: 3,
            probability: 9000,
            misfires: 2,
        }],
    };
    let mut out = [0u8; 256];
    let mut run = |i: &mut elm327::dongle::Interpreter, tap: &mut Tap, input: &[u8], t: u64| {
        i.receive(input, Instant(t), tap);
        i.poll(Instant(t), tap);
        let n = i.read_output(&mut out);
        String::from_utf8_lossy(&out[..n]).into_owned()
    };
    run(&mut i, &mut tap, b"ATE0\r", 0);
    assert_eq!(run(&mut i, &mut tap, b"OBKI\r", 0), "OBDKIT TAP 1\r\r>");
    assert_eq!(
        run(&mut i, &mut tap, b"OBKM\r", 0),
        "M 3 2328 00000002\r\r>"
    );
    assert_eq!(run(&mut i, &mut tap, b"OBKM\r", 0), "NO DATA\r\r>");
    assert_eq!(run(&mut i, &mut tap, b"OBK T\r", 10), "T 00001234 0007\r");
    assert_eq!(run(&mut i, &mut tap, b"X", 20), "\r>");
    assert_eq!(run(&mut i, &mut tap, b"OBKQ\r", 30), "?\r\r>");
    // No protocol answers on this bus: the search ends in UNABLE TO CONNECT.
    assert_eq!(
        run(&mut i, &mut tap, b"0100\r", 40),
        "SEARCHING...\rUNABLE TO CONNECT\r\r>"
    );
    assert_eq!(run(&mut i, &mut tap, b"ATRV\r", 50), "?\r\r>");
}
