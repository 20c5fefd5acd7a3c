//! The J1979 wiring: `ServiceVehicle` over `obd_service::Client` on a transport that answers
//! with J1979 message bytes written from the SAE J1979 examples (test code only), and those
//! answers on the screens.
#![allow(missing_docs)]

use obd_service::{EcuId, EcuReply, Framing, Transport, TransportError};
use obd_wire::CanId;
use obdkit::device::service_vehicle::ServiceVehicle;
use obdkit::pid::Pid;
use obdkit::units::Unit;
use obdkit::vehicle::{ClearConfirmation, DtcKind, Identity, Vehicle, VehicleError};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

/// One engine ECU (7E8) answering fixed requests; anything else gets no answer.
struct Replies {
    sent: Vec<Vec<u8>>,
}

impl Transport for Replies {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        self.sent.push(req.to_vec());
        let vin: String = "1HGCM82633A004352"
            .bytes()
            .map(|b| format!(" {b:02X}"))
            .collect();
        let answer = match hex_of(req).as_str() {
            // PIDs 01, 05, 0C, 0D supported, nothing past 0x20.
            "01 00" => "41 00 88 18 00 00".to_string(),
            // MIL on, 1 DTC; spark; misfire/fuel/components complete; catalyst supported, not ready.
            "01 01" => "41 01 81 07 01 01".to_string(),
            "01 0C 05" => "41 0C 1A F8 05 7B".to_string(),
            "01 0C" => "41 0C 1A F8".to_string(),
            // Service 09: InfoType 02 (VIN) declared, nothing else.
            "09 00" => "49 00 40 00 00 00".to_string(),
            "09 02" => format!("49 02 01{vin}"),
            "03" => "43 01 03 03".to_string(),
            "07" => "47 00".to_string(),
            "02 02 00" => "42 02 00 03 03".to_string(),
            "02 00 00" => "42 00 00 40 10 00 00".to_string(),
            "02 0C 00" => "42 0C 00 0C 80".to_string(),
            // Service 06: MID ranges 00-80 each only point to the next; A0 has MID A4 (cyl 3).
            "06 00" => "46 00 00 00 00 01".to_string(),
            "06 20" => "46 20 00 00 00 01".to_string(),
            "06 40" => "46 40 00 00 00 01".to_string(),
            "06 60" => "46 60 00 00 00 01".to_string(),
            "06 80" => "46 80 00 00 00 01".to_string(),
            "06 A0" => "46 A0 10 00 00 00".to_string(),
            "06 A4" => "46 A4 0B 24 00 25 00 00 00 14".to_string(),
            "04" => "44".to_string(),
            _ => return Err(TransportError::NoResponse),
        };
        Ok(vec![EcuReply {
            ecu: EcuId::Can(CanId::Standard(0x7E8)),
            data: hex(&answer),
        }])
    }

    fn framing(&self) -> Framing {
        Framing::Can
    }
}

fn hex_of(b: &[u8]) -> String {
    b.iter()
        .map(|x| format!("{x:02X}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn vehicle() -> ServiceVehicle<Replies> {
    ServiceVehicle::new(
        Replies { sent: Vec::new() },
        Identity {
            adapter: "test transport".into(),
            battery_volts: None,
            protocol: "ISO 15765-4 CAN 11/500".into(),
        },
    )
}

#[test]
fn overview_from_pid_01_and_vin() {
    let mut v = vehicle();
    let o = v.overview().unwrap();
    assert_eq!(o.vin.as_deref(), Some("1HGCM82633A004352"));
    assert_eq!(o.ecus.len(), 1);
    assert_eq!(o.ecus[0].address, "7E8");
    assert!(o.mil_on);
    assert_eq!(o.dtc_count, 1);
    let misfire = o.readiness.iter().find(|r| r.name == "misfire").unwrap();
    assert!(misfire.supported && misfire.complete);
    let cat = o
        .readiness
        .iter()
        .find(|r| r.name.contains("catalyst") && r.supported)
        .unwrap();
    assert!(!cat.complete, "{:?}", o.readiness);
}

#[test]
fn live_values_decode_with_units() {
    let mut v = vehicle();
    assert_eq!(
        v.supported_pids().unwrap(),
        vec![Pid(0x01), Pid(0x05), Pid(0x0C), Pid(0x0D)]
    );
    let vals = v.read_pids(&[Pid(0x0C), Pid(0x05)]).unwrap();
    let rpm = vals.iter().find(|x| x.pid == Pid(0x0C)).unwrap();
    assert_eq!((rpm.value, rpm.unit), (1726.0, Unit::Rpm));
    let ect = vals.iter().find(|x| x.pid == Pid(0x05)).unwrap();
    assert_eq!((ect.value, ect.unit), (83.0, Unit::Celsius));
}

#[test]
fn codes_with_descriptions_and_freeze_frame() {
    let mut v = vehicle();
    let list = v
        .dtcs(&[DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent])
        .unwrap();
    assert_eq!(list.len(), 1);
    assert_eq!(list[0].ecu, "7E8");
    assert_eq!(
        list[0].codes.len(),
        1,
        "no pending, and 0A unanswered is not an error"
    );
    assert_eq!(list[0].codes[0].code, "P0303");
    assert_eq!(
        list[0].codes[0].description.as_deref(),
        Some("Cylinder 3 misfire detected")
    );
    let ff = v.freeze_frames().unwrap();
    assert_eq!(ff[0].dtc.as_deref(), Some("P0303"));
    let rpm = ff[0].values.iter().find(|x| x.pid == Pid(0x0C)).unwrap();
    assert_eq!(rpm.value, 800.0);
}

#[test]
fn mode06_misfire_counts_and_verdict() {
    let mut v = vehicle();
    let r = v.mode06().unwrap();
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!(
        (r[0].mid, r[0].tid, r[0].value, r[0].max),
        (0xA4, 0x0B, 37.0, 20.0)
    );
    assert_eq!(r[0].misfire_cylinder(), Some(3));
    assert!(!r[0].passed());
}

/// [`Replies`] from an ECU without service 06: it ignores every 06 request.
struct NoMode06(Replies);

impl Transport for NoMode06 {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        if req.first() == Some(&0x06) {
            return Err(TransportError::NoResponse);
        }
        self.0.request(req)
    }
    fn framing(&self) -> Framing {
        self.0.framing()
    }
}

#[test]
fn an_ecu_without_service_06_is_named_as_such_not_as_ignition_off() {
    let mut v = ServiceVehicle::new(NoMode06(Replies { sent: Vec::new() }), Identity::default());
    let e = v.mode06().unwrap_err();
    assert!(matches!(e, VehicleError::NotAvailable(_)), "{e:?}");
    let words = e.to_string();
    assert!(words.contains("does not support service 06"), "{words}");
    assert!(!words.contains("ignition"), "{words}");
}

#[test]
fn clear_and_errors() {
    let mut v = vehicle();
    v.clear_dtcs(ClearConfirmation::typed("CLEAR").unwrap())
        .unwrap();
    // The misfire view needs crank teeth, which a J1979 link does not carry.
    assert!(matches!(v.misfire(), Err(VehicleError::NotAvailable(_))));
    // A PID nobody answers is "no response", in the words of the screens.
    let e = v.read_pids(&[Pid(0x0D)]).unwrap_err();
    assert!(matches!(e, VehicleError::NoResponse(_)), "{e:?}");
}

#[test]
fn worker_and_screens_over_the_j1979_client() {
    use obdkit::app::App;
    use obdkit::device::DeviceError;
    use obdkit::worker::{Event, Request, Worker};
    use ratatui::{Terminal, backend::TestBackend};
    let mut once = Some(vehicle());
    let w = Worker::spawn(Box::new(move |_s: &obdkit::device::Target| {
        once.take()
            .map(|v| Box::new(v) as Box<dyn Vehicle>)
            .ok_or(DeviceError::Open("once".into()))
    }));
    let mut app = App::new(obdkit::device::list::fixed_choices(), None);
    for r in app.start_with("sim".parse().unwrap()) {
        w.send(r);
    }
    w.send(Request::Dtcs);
    let mut got_dtcs = false;
    while !got_dtcs {
        let ev = w
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("worker answers");
        got_dtcs = matches!(ev, Event::Dtcs(..));
        for r in app.apply(ev) {
            w.send(r);
        }
    }
    let mut t = Terminal::new(TestBackend::new(110, 20)).unwrap();
    let text = |t: &Terminal<TestBackend>| {
        let b = t.backend().buffer();
        (0..b.area.height)
            .map(|y| {
                (0..b.area.width)
                    .map(|x| b[(x, y)].symbol())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    app.handle_key(crossterm::event::KeyEvent::from(
        crossterm::event::KeyCode::Char('2'),
    ));
    t.draw(|f| app.render(f)).unwrap();
    let s = text(&t);
    assert!(
        s.contains("VIN        1HGCM82633A004352") && s.contains("MIL        ON"),
        "{s}"
    );
    app.handle_key(crossterm::event::KeyEvent::from(
        crossterm::event::KeyCode::Char('3'),
    ));
    t.draw(|f| app.render(f)).unwrap();
    let s = text(&t);
    assert!(
        s.contains("P0303  Cylinder 3 misfire detected") && s.contains("stored by P0303"),
        "{s}"
    );
    w.shutdown();
}
