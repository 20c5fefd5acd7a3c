//! Byte-exact decodes of example responses for every service, written from the message
//! layouts of SAE J1979 / ISO 15031-5 (service 01 PIDs per Annex B formulas).

use obd_service::dtc_list::{DtcKind, dtcs};
use obd_service::mode06::{self, Mode06Item};
use obd_service::pid::states::{FuelSystemState, O2Location};
use obd_service::pid::{self, PidData};
use obd_service::vehinfo;
use obd_service::{DecodeError, Dtc, Framing, NegativeResponse, Nrc, Unit, request};

fn values(msg: &[u8]) -> Vec<(u8, &'static str, f32, Unit)> {
    let mut out = Vec::new();
    for item in pid::current_data(msg).unwrap() {
        let item = item.unwrap();
        match item.data {
            PidData::Values(vs) => {
                out.extend(vs.iter().map(|v| (item.pid, v.short, v.value, v.unit)));
            }
            other => panic!("not values: {other:?}"),
        }
    }
    out
}

fn one(msg: &[u8]) -> (f32, Unit) {
    let v = values(msg);
    assert_eq!(v.len(), 1, "{v:?}");
    (v[0].2, v[0].3)
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 0.005
}

#[test]
fn service01_single_value_pids() {
    let cases: &[(&[u8], f32, Unit)] = &[
        (&[0x41, 0x0C, 0x1A, 0xF8], 1726.0, Unit::Rpm),
        (&[0x41, 0x0D, 0x32], 50.0, Unit::KmPerHour),
        (&[0x41, 0x05, 0x7B], 83.0, Unit::Celsius),
        (&[0x41, 0x04, 0xFF], 100.0, Unit::Percent),
        (&[0x41, 0x06, 0x80], 0.0, Unit::Percent),
        (&[0x41, 0x07, 0x00], -100.0, Unit::Percent),
        (&[0x41, 0x0A, 0x64], 300.0, Unit::KiloPascal),
        (&[0x41, 0x0B, 0x64], 100.0, Unit::KiloPascal),
        (&[0x41, 0x0E, 0x90], 8.0, Unit::Degree),
        (&[0x41, 0x0F, 0x28], 0.0, Unit::Celsius),
        (&[0x41, 0x10, 0x01, 0xF4], 5.0, Unit::GramsPerSecond),
        (&[0x41, 0x11, 0x33], 20.0, Unit::Percent),
        (&[0x41, 0x1F, 0x00, 0x3C], 60.0, Unit::Second),
        (&[0x41, 0x21, 0x00, 0x2A], 42.0, Unit::Kilometre),
        (&[0x41, 0x23, 0x01, 0x00], 2560.0, Unit::KiloPascal),
        (&[0x41, 0x2F, 0x80], 50.196, Unit::Percent),
        (&[0x41, 0x30, 0x0C], 12.0, Unit::Count),
        (&[0x41, 0x31, 0x01, 0x2C], 300.0, Unit::Kilometre),
        (&[0x41, 0x32, 0xFF, 0xFC], -1.0, Unit::Pascal),
        (&[0x41, 0x33, 0x65], 101.0, Unit::KiloPascal),
        (&[0x41, 0x3C, 0x0F, 0xA0], 360.0, Unit::Celsius),
        (&[0x41, 0x42, 0x32, 0xC8], 13.0, Unit::Volt),
        (&[0x41, 0x43, 0x00, 0xFF], 100.0, Unit::Percent),
        (&[0x41, 0x44, 0x80, 0x00], 1.0, Unit::None),
        (&[0x41, 0x46, 0x3C], 20.0, Unit::Celsius),
        (&[0x41, 0x4D, 0x00, 0x78], 120.0, Unit::Minute),
        (&[0x41, 0x4E, 0x01, 0x00], 256.0, Unit::Minute),
        (&[0x41, 0x52, 0x33], 20.0, Unit::Percent),
        (&[0x41, 0x5C, 0x82], 90.0, Unit::Celsius),
        (&[0x41, 0x5E, 0x00, 0x64], 5.0, Unit::LitresPerHour),
        (&[0x41, 0x62, 0xAF], 50.0, Unit::Percent),
        (&[0x41, 0x63, 0x01, 0x90], 400.0, Unit::NewtonMetre),
        (
            &[0x41, 0xA6, 0x00, 0x01, 0xE2, 0x40],
            12345.6,
            Unit::Kilometre,
        ),
    ];
    for (msg, want, unit) in cases {
        let (v, u) = one(msg);
        assert!(close(v, *want), "{msg:02X?}: {v} != {want}");
        assert_eq!(u, *unit, "{msg:02X?}");
    }
}

#[test]
fn service01_multi_value_pids() {
    // O2 sensor 1: 0.45 V, trim 0 %.
    let v = values(&[0x41, 0x14, 0x5A, 0x80]);
    assert_eq!(v.len(), 2);
    assert!(close(v[0].2, 0.45) && v[0].3 == Unit::Volt && v[0].1 == "o2s1_v");
    assert!(close(v[1].2, 0.0) && v[1].3 == Unit::Percent);
    // Wide-range sensor 1: lambda 1.0 and 4.0 V; current form: lambda 1.0, 0 mA.
    let v = values(&[0x41, 0x24, 0x80, 0x00, 0x80, 0x00]);
    assert!(close(v[0].2, 1.0) && close(v[1].2, 4.0));
    let v = values(&[0x41, 0x34, 0x80, 0x00, 0x80, 0x00]);
    assert!(close(v[0].2, 1.0) && close(v[1].2, 0.0) && v[1].3 == Unit::MilliAmpere);
    // Max values PID 4F: lambda 2, 1 V, 100 mA, 2550 kPa.
    let v = values(&[0x41, 0x4F, 0x02, 0x01, 0x64, 0xFF]);
    assert_eq!(v.len(), 4);
    assert!(close(v[3].2, 2550.0));
}

#[test]
fn service01_several_pids_in_one_can_response() {
    // 01 0C 0D 05 → 41 0C 1A F8 0D 32 05 7B.
    let v = values(&[0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x32, 0x05, 0x7B]);
    let got: Vec<(u8, f32)> = v.iter().map(|x| (x.0, x.2)).collect();
    assert_eq!(got, vec![(0x0C, 1726.0), (0x0D, 50.0), (0x05, 83.0)]);
    // A truncated second PID is a typed error after the first value.
    let items: Vec<_> = pid::current_data(&[0x41, 0x0D, 0x32, 0x0C, 0x1A])
        .unwrap()
        .collect();
    assert!(items[0].is_ok());
    assert_eq!(
        items[1],
        Err(DecodeError::TooShort {
            needed: 6,
            found: 5
        })
    );
    assert_eq!(items.len(), 2);
}

#[test]
fn service01_structured_pids() {
    let item = pid::current_data(&[0x41, 0x00, 0xBE, 0x1F, 0xA8, 0x13])
        .unwrap()
        .next();
    assert_eq!(
        item.unwrap().unwrap().data,
        PidData::Supported {
            base: 0,
            bitmap: [0xBE, 0x1F, 0xA8, 0x13]
        }
    );
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x03, 0x02, 0x00]).unwrap().next() else {
        panic!()
    };
    let PidData::FuelSystem(fs) = item.data else {
        panic!()
    };
    assert_eq!(fs.system1, FuelSystemState::ClosedLoop);
    assert_eq!(fs.system2, FuelSystemState::NotPresent);
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x13, 0x03]).unwrap().next() else {
        panic!()
    };
    let PidData::O2Present(p) = item.data else {
        panic!()
    };
    assert_eq!(
        p.present.as_slice(),
        &[
            O2Location { bank: 1, sensor: 1 },
            O2Location { bank: 1, sensor: 2 }
        ]
    );
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x01, 0x81, 0x07, 0x65, 0x00])
        .unwrap()
        .next()
    else {
        panic!()
    };
    let PidData::Monitors(m) = item.data else {
        panic!()
    };
    assert_eq!((m.mil, m.dtc_count), (Some(true), Some(1)));
    assert!(m.all_complete());
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x1C, 0x06]).unwrap().next() else {
        panic!()
    };
    let PidData::ObdStandard(s) = item.data else {
        panic!()
    };
    assert_eq!(s.name(), "EOBD (Europe)");
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x51, 0x01]).unwrap().next() else {
        panic!()
    };
    assert!(matches!(item.data, PidData::FuelType(t) if t.name() == "gasoline"));
}

#[test]
fn service01_imperial() {
    let Some(Ok(item)) = pid::current_data(&[0x41, 0x05, 0x7B]).unwrap().next() else {
        panic!()
    };
    let v = item.data.first_value().unwrap().imperial();
    assert!(close(v.value, 181.4) && v.unit == Unit::Fahrenheit);
}

#[test]
fn service02_freeze_frame() {
    // 02 02 00 → 42 02 00 03 03: frame 0 was stored by P0303.
    let item = pid::freeze_frame_data(&[0x42, 0x02, 0x00, 0x03, 0x03])
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!(item.frame, Some(0));
    assert_eq!(item.data, PidData::FreezeDtc(Some(Dtc(0x0303))));
    // 42 02 00 00 00: no freeze frame stored.
    let item = pid::freeze_frame_data(&[0x42, 0x02, 0x00, 0x00, 0x00])
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!(item.data, PidData::FreezeDtc(None));
    // 42 0C 00 1A F8 05 00 7B: RPM and coolant of frame 0.
    let items: Vec<_> = pid::freeze_frame_data(&[0x42, 0x0C, 0x00, 0x1A, 0xF8, 0x05, 0x00, 0x7B])
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(items.len(), 2);
    assert_eq!(items[0].data.first_value().unwrap().value, 1726.0);
    assert_eq!(items[1].data.first_value().unwrap().value, 83.0);
    assert_eq!(
        request::freeze_frame(0x0C, 0).as_slice(),
        &[0x02, 0x0C, 0x00]
    );
}

#[test]
fn services_03_07_0a() {
    let list = |k, f, m: &[u8]| dtcs(k, f, m).map(|i| i.map(|d| d.to_string()).collect::<Vec<_>>());
    assert_eq!(
        list(
            DtcKind::Stored,
            Framing::Can,
            &[0x43, 0x02, 0x03, 0x03, 0x04, 0x20]
        )
        .unwrap(),
        ["P0303", "P0420"]
    );
    assert_eq!(
        list(DtcKind::Pending, Framing::Can, &[0x47, 0x01, 0x01, 0x71]).unwrap(),
        ["P0171"]
    );
    assert_eq!(
        list(DtcKind::Permanent, Framing::Can, &[0x4A, 0x01, 0xC1, 0x00]).unwrap(),
        ["U0100"]
    );
    assert_eq!(
        list(
            DtcKind::Stored,
            Framing::KLine,
            &[0x43, 0x03, 0x03, 0x04, 0x20, 0x01, 0x71]
        )
        .unwrap(),
        ["P0303", "P0420", "P0171"]
    );
    assert_eq!(
        list(
            DtcKind::Stored,
            Framing::KLine,
            &[0x43, 0x81, 0x23, 0x00, 0x00, 0x00, 0x00]
        )
        .unwrap(),
        ["B0123"]
    );
}

#[test]
fn service04_clear() {
    assert_eq!(request::clear_dtcs().as_slice(), &[0x04]);
    assert!(obd_service::clear::check_clear_response(&[0x44]).is_ok());
    assert_eq!(
        obd_service::clear::check_clear_response(&[0x7F, 0x04, 0x22]),
        Err(DecodeError::Negative(NegativeResponse {
            sid: 0x04,
            nrc: Nrc::ConditionsNotCorrect
        }))
    );
}

#[test]
fn service05_o2() {
    let r = obd_service::o2::o2_result(&[0x45, 0x01, 0x01, 0x5A]).unwrap();
    assert!(matches!(r, obd_service::o2::O2Item::Result(t) if (t.value - 0.45).abs() < 1e-6));
}

#[test]
fn service06_misfire_and_supported() {
    // 06 00 → 46 00 C0 00 00 01: MIDs 01, 02 and the next range.
    let first = mode06::can_results(&[0x46, 0x00, 0xC0, 0x00, 0x00, 0x01])
        .unwrap()
        .next();
    assert_eq!(
        first,
        Some(Ok(Mode06Item::Supported {
            base: 0,
            bitmap: [0xC0, 0, 0, 1]
        }))
    );
    // 06 A2 → cylinder 1, TID 0C, UASID 24, 3 misfires, limits 0..FFFF.
    let Some(Ok(Mode06Item::Result(r))) =
        mode06::can_results(&[0x46, 0xA2, 0x0C, 0x24, 0x00, 0x03, 0x00, 0x00, 0xFF, 0xFF])
            .unwrap()
            .next()
    else {
        panic!()
    };
    let m = r.misfire().unwrap();
    assert_eq!((m.cylinder, m.value), (Some(1), 3.0));
    assert_eq!(r.scaling.unit, Unit::Count);
}

#[test]
fn service08_builder_only() {
    assert_eq!(
        request::control(0x01, &[0; 5]).as_slice(),
        &[0x08, 0x01, 0, 0, 0, 0, 0]
    );
    assert_eq!(
        obd_service::clear::check_control_response(&[0x48, 0x01], 0x01),
        Ok(&[][..])
    );
}

#[test]
fn service09_vin_both_framings() {
    let mut can = vec![0x49, 0x02, 0x01];
    can.extend_from_slice(b"WVWZZZ1JZXW000001");
    assert_eq!(
        vehinfo::vin(Framing::Can, [can.as_slice()])
            .unwrap()
            .as_str(),
        "WVWZZZ1JZXW000001"
    );
    let msgs: Vec<Vec<u8>> = {
        let mut data = vec![0, 0, 0];
        data.extend_from_slice(b"WVWZZZ1JZXW000001");
        data.chunks(4)
            .enumerate()
            .map(|(i, c)| {
                let mut m = vec![0x49, 0x02, i as u8 + 1];
                m.extend_from_slice(c);
                m
            })
            .collect()
    };
    assert_eq!(msgs.len(), 5);
    assert_eq!(msgs[0], [0x49, 0x02, 0x01, 0x00, 0x00, 0x00, b'W']);
    let v = vehinfo::vin(Framing::KLine, msgs.iter().map(Vec::as_slice)).unwrap();
    assert_eq!(v.to_string(), "WVWZZZ1JZXW000001");
}

#[test]
fn negative_responses_are_typed() {
    for (nrc, want) in [
        (0x10, Nrc::GeneralReject),
        (0x11, Nrc::ServiceNotSupported),
        (0x12, Nrc::SubFunctionNotSupported),
        (0x21, Nrc::BusyRepeatRequest),
        (0x22, Nrc::ConditionsNotCorrect),
        (0x31, Nrc::RequestOutOfRange),
        (0x78, Nrc::ResponsePending),
        (0x99, Nrc::Other(0x99)),
    ] {
        let e = pid::current_data(&[0x7F, 0x01, nrc]).unwrap_err();
        assert_eq!(
            e,
            DecodeError::Negative(NegativeResponse {
                sid: 0x01,
                nrc: want
            })
        );
        assert!(!e.to_string().is_empty());
    }
}
