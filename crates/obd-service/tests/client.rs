//! The std client against a scripted vehicle: a table of request → replies per ECU, as a
//! real bus would deliver them (several ECUs, several K-line messages per ECU, negative
//! responses, silence).

use std::collections::HashMap;

use obd_service::client::{ClearConfirmation, ClientError};
use obd_service::pid::PidData;
use obd_service::{
    Client, DecodeError, Dtc, DtcKind, EcuId, EcuReply, Framing, Monitor, MonitorState, Nrc,
    Transport, TransportError,
};
use obd_wire::CanId;

struct Scripted {
    framing: Framing,
    script: HashMap<Vec<u8>, Vec<EcuReply>>,
    log: Vec<Vec<u8>>,
    /// Answer this many requests with NRC 0x21 first.
    busy: usize,
}

impl Scripted {
    fn new(framing: Framing) -> Self {
        Scripted {
            framing,
            script: HashMap::new(),
            log: Vec::new(),
            busy: 0,
        }
    }
    fn on(&mut self, req: &[u8], replies: &[(EcuId, &[u8])]) -> &mut Self {
        self.script
            .entry(req.to_vec())
            .or_default()
            .extend(replies.iter().map(|(ecu, data)| EcuReply {
                ecu: *ecu,
                data: data.to_vec(),
            }));
        self
    }
}

impl Transport for Scripted {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        self.log.push(req.to_vec());
        if self.busy > 0 {
            self.busy -= 1;
            return Ok(vec![EcuReply {
                ecu: ENGINE,
                data: vec![0x7F, req[0], 0x21],
            }]);
        }
        self.script
            .get(req)
            .cloned()
            .ok_or(TransportError::NoResponse)
    }
    fn framing(&self) -> Framing {
        self.framing
    }
}

const ENGINE: EcuId = EcuId::Can(CanId::Standard(0x7E8));
const GEARBOX: EcuId = EcuId::Can(CanId::Standard(0x7E9));
const K_ENGINE: EcuId = EcuId::KLine(0x10);
const K_GEARBOX: EcuId = EcuId::KLine(0x18);

#[test]
fn supported_pids_walks_ranges_per_ecu() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x01, 0x00],
        &[
            (ENGINE, &[0x41, 0x00, 0xBE, 0x1F, 0xA8, 0x13]),
            (GEARBOX, &[0x41, 0x00, 0x80, 0x08, 0x00, 0x00]),
        ],
    )
    .on(
        &[0x01, 0x20],
        &[(ENGINE, &[0x41, 0x20, 0x80, 0x00, 0x00, 0x00])],
    );
    let mut c = Client::new(t);
    let s = c.supported_pids().unwrap();
    assert!(s[&ENGINE].contains(0x0C) && s[&ENGINE].contains(0x21));
    assert!(s[&GEARBOX].contains(0x0D) && !s[&GEARBOX].contains(0x0C));
    // 0x20 announced by the engine only; 0x40 by no one.
    assert_eq!(c.into_inner().log, vec![vec![0x01, 0x00], vec![0x01, 0x20]]);
}

#[test]
fn read_pids_batches_six_per_request_on_can() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x01, 0x0C, 0x0D, 0x05, 0x04, 0x11, 0x0F],
        &[
            (
                ENGINE,
                &[
                    0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x32, 0x05, 0x7B, 0x04, 0x33, 0x11, 0x33, 0x0F,
                    0x3C,
                ],
            ),
            (GEARBOX, &[0x41, 0x0D, 0x32]),
        ],
    )
    .on(&[0x01, 0x42], &[(ENGINE, &[0x41, 0x42, 0x32, 0xC8])]);
    let mut c = Client::new(t);
    let r = c
        .read_pids(&[0x0C, 0x0D, 0x05, 0x04, 0x11, 0x0F, 0x42])
        .unwrap();
    assert_eq!(r.len(), 8);
    let rpm = r.iter().find(|x| x.pid == 0x0C).unwrap();
    assert_eq!(rpm.data.first_value().unwrap().value, 1726.0);
    assert_eq!(r.iter().filter(|x| x.pid == 0x0D).count(), 2);
    assert!(r.iter().any(|x| x.pid == 0x42 && x.ecu == ENGINE));
    assert_eq!(c.transport_mut().log.len(), 2);
}

#[test]
fn read_pids_one_per_request_on_kline() {
    let mut t = Scripted::new(Framing::KLine);
    t.on(&[0x01, 0x0C], &[(K_ENGINE, &[0x41, 0x0C, 0x0B, 0xB8])])
        .on(&[0x01, 0x05], &[(K_ENGINE, &[0x41, 0x05, 0x5A])]);
    let mut c = Client::new(t);
    let r = c.read_pids(&[0x0C, 0x05]).unwrap();
    assert_eq!(r[0].data.first_value().unwrap().value, 750.0);
    assert_eq!(r[1].data.first_value().unwrap().value, 50.0);
    assert_eq!(c.into_inner().log, vec![vec![0x01, 0x0C], vec![0x01, 0x05]]);
}

#[test]
fn readiness_and_errors() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x01, 0x01],
        &[
            (ENGINE, &[0x41, 0x01, 0x82, 0x07, 0x65, 0x04]),
            (GEARBOX, &[0x7F, 0x01, 0x12]),
        ],
    );
    t.on(&[0x01, 0x0C], &[(ENGINE, &[0x7F, 0x01, 0x12])]);
    let mut c = Client::new(t);
    let r = c.readiness().unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].ecu, ENGINE);
    assert_eq!(r[0].value.mil, Some(true));
    assert_eq!(r[0].value.dtc_count, Some(2));
    assert_eq!(
        r[0].value.get(Monitor::EvapSystem),
        Some(MonitorState::Incomplete)
    );
    // Every ECU refused: a typed rejection naming the NRC.
    match c.read_pids(&[0x0C]) {
        Err(ClientError::Rejected(f)) => {
            assert_eq!(f[0].ecu, ENGINE);
            assert!(
                matches!(f[0].error, DecodeError::Negative(n) if n.nrc == Nrc::SubFunctionNotSupported)
            );
        }
        other => panic!("{other:?}"),
    }
    // Nobody answered.
    assert_eq!(
        c.read_pids(&[0x0D]),
        Err(ClientError::Transport(TransportError::NoResponse))
    );
    assert!(c.read_pids(&[]).is_err());
}

#[test]
fn dtcs_can_and_kline() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x03],
        &[
            (ENGINE, &[0x43, 0x02, 0x03, 0x03, 0x04, 0x20]),
            (GEARBOX, &[0x43, 0x00]),
        ],
    );
    let mut c = Client::new(t);
    let d = c.dtcs(DtcKind::Stored).unwrap();
    assert_eq!(d.len(), 2);
    assert_eq!(d[0].dtcs, vec![Dtc(0x0303), Dtc(0x0420)]);
    assert!(d[1].dtcs.is_empty());

    let mut t = Scripted::new(Framing::KLine);
    t.on(
        &[0x07],
        &[
            (K_ENGINE, &[0x47, 0x01, 0x71, 0x03, 0x03, 0x04, 0x20]),
            (K_GEARBOX, &[0x47, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00]),
            (K_ENGINE, &[0x47, 0x01, 0x01, 0x00, 0x00, 0x00, 0x00]),
        ],
    );
    let mut c = Client::new(t);
    let d = c.dtcs(DtcKind::Pending).unwrap();
    let engine = d.iter().find(|e| e.ecu == K_ENGINE).unwrap();
    assert_eq!(
        engine
            .dtcs
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>(),
        ["P0171", "P0303", "P0420", "P0101"]
    );
    assert!(
        d.iter()
            .find(|e| e.ecu == K_GEARBOX)
            .unwrap()
            .dtcs
            .is_empty()
    );
    assert_eq!(d[0].kind, DtcKind::Pending);
}

#[test]
fn freeze_frame_reads_supported_pids() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x02, 0x02, 0x00],
        &[
            (ENGINE, &[0x42, 0x02, 0x00, 0x03, 0x03]),
            (GEARBOX, &[0x42, 0x02, 0x00, 0x00, 0x00]),
        ],
    )
    // Supported: 02, 05, 0C.
    .on(
        &[0x02, 0x00, 0x00],
        &[(ENGINE, &[0x42, 0x00, 0x00, 0x48, 0x10, 0x00, 0x00])],
    )
    .on(&[0x02, 0x05, 0x00], &[(ENGINE, &[0x42, 0x05, 0x00, 0x7B])])
    .on(
        &[0x02, 0x0C, 0x00],
        &[(ENGINE, &[0x42, 0x0C, 0x00, 0x1A, 0xF8])],
    );
    let mut c = Client::new(t);
    let f = c.freeze_frame(0).unwrap();
    assert_eq!(f.len(), 1);
    assert_eq!(f[0].dtc, Dtc(0x0303));
    let pids: Vec<u8> = f[0].values.iter().map(|v| v.pid).collect();
    assert_eq!(pids, vec![0x05, 0x0C]);
    assert!(matches!(&f[0].values[1].data, PidData::Values(v) if v[0].value == 1726.0));
}

#[test]
fn vin_and_vehicle_info() {
    let mut t = Scripted::new(Framing::KLine);
    t.on(
        &[0x09, 0x02],
        &[
            (K_ENGINE, &[0x49, 0x02, 0x01, 0x00, 0x00, 0x00, b'1']),
            (K_ENGINE, &[0x49, 0x02, 0x02, b'G', b'1', b'J', b'C']),
            (K_ENGINE, &[0x49, 0x02, 0x03, b'5', b'4', b'4', b'4']),
            (K_ENGINE, &[0x49, 0x02, 0x04, b'R', b'7', b'2', b'5']),
            (K_ENGINE, &[0x49, 0x02, 0x05, b'2', b'3', b'6', b'7']),
        ],
    );
    let mut c = Client::new(t);
    assert_eq!(c.vin().unwrap().as_str(), "1G1JC5444R7252367");

    let mut t = Scripted::new(Framing::Can);
    let mut vin = vec![0x49, 0x02, 0x01];
    vin.extend_from_slice(b"1G1JC5444R7252367");
    let mut name = vec![0x49, 0x0A, 0x01];
    name.extend_from_slice(b"ECM\0-EngineControl\0\0");
    t.on(
        &[0x09, 0x02],
        &[(GEARBOX, &[0x7F, 0x09, 0x12]), (ENGINE, &vin)],
    )
    .on(
        &[0x09, 0x06],
        &[(ENGINE, &[0x49, 0x06, 0x01, 0xDE, 0xAD, 0xBE, 0xEF])],
    )
    .on(&[0x09, 0x0A], &[(ENGINE, &name)]);
    let mut c = Client::new(t);
    assert_eq!(c.vin().unwrap().to_string(), "1G1JC5444R7252367");
    assert_eq!(c.cvns().unwrap()[0].value, vec![0xDEAD_BEEF]);
    assert_eq!(c.ecu_names().unwrap()[0].value, "ECM -EngineControl");
    assert!(c.calibration_ids().is_err());
}

#[test]
fn mode06_collects_misfire_counts() {
    let mut t = Scripted::new(Framing::Can);
    // Supported MIDs 00: only 20 (next range); 20: 21 + next; ... A0: A1, A4.
    t.on(
        &[0x06, 0x00],
        &[(ENGINE, &[0x46, 0x00, 0x00, 0x00, 0x00, 0x01])],
    );
    for base in [0x20u8, 0x40, 0x60, 0x80] {
        let first = if base == 0x20 { 0x80 } else { 0x00 };
        t.on(
            &[0x06, base],
            &[(ENGINE, &[0x46, base, first, 0x00, 0x00, 0x01])],
        );
    }
    t.on(
        &[0x06, 0xA0],
        &[(ENGINE, &[0x46, 0xA0, 0x90, 0x00, 0x00, 0x00])],
    );
    t.on(
        &[0x06, 0x21],
        &[(
            ENGINE,
            &[0x46, 0x21, 0x81, 0x05, 0x0B, 0x00, 0x00, 0x00, 0x08, 0x00],
        )],
    );
    t.on(
        &[0x06, 0xA1],
        &[(
            ENGINE,
            &[0x46, 0xA1, 0x0C, 0x24, 0x00, 0x10, 0x00, 0x00, 0xFF, 0xFF],
        )],
    );
    t.on(
        &[0x06, 0xA4],
        &[(
            ENGINE,
            &[
                0x46, 0xA4, 0x0B, 0x24, 0x00, 0x05, 0x00, 0x00, 0xFF, 0xFF, 0xA4, 0x0C, 0x24, 0x00,
                0x10, 0x00, 0x00, 0xFF, 0xFF,
            ],
        )],
    );
    let mut c = Client::new(t);
    let r = c.mode06().unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].results.len(), 4);
    assert!(!r[0].results[0].passed, "catalyst result fails");
    let m = r[0].misfire();
    assert_eq!(m.len(), 3);
    assert_eq!(m[2].cylinder, Some(3));
    assert_eq!(m[2].value, 16.0);
}

#[test]
fn clear_needs_confirmation_and_reports_refusals() {
    assert!(ClearConfirmation::from_typed_answer("yes").is_none());
    assert!(ClearConfirmation::from_typed_answer("clear").is_none());
    assert!(ClearConfirmation::from_command_line(true, false).is_none());
    assert!(ClearConfirmation::WARNING.contains("readiness"));

    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x04],
        &[(ENGINE, &[0x44]), (GEARBOX, &[0x7F, 0x04, 0x22])],
    );
    let mut c = Client::new(t);
    let ok = c
        .clear_dtcs(ClearConfirmation::from_typed_answer(" CLEAR\n").unwrap())
        .unwrap();
    assert_eq!(ok, vec![ENGINE]);

    let mut t = Scripted::new(Framing::Can);
    t.on(&[0x04], &[(ENGINE, &[0x7F, 0x04, 0x22])]);
    let mut c = Client::new(t);
    let e = c
        .clear_dtcs(ClearConfirmation::from_command_line(true, true).unwrap())
        .unwrap_err();
    assert!(
        matches!(e, ClientError::Rejected(ref f) if matches!(f[0].error, DecodeError::Negative(n) if n.nrc == Nrc::ConditionsNotCorrect))
    );
    assert!(e.to_string().contains("conditions not correct"));
}

#[test]
fn decoded_types_serialize_for_json() {
    let mut t = Scripted::new(Framing::Can);
    t.on(&[0x03], &[(ENGINE, &[0x43, 0x01, 0x03, 0x03])]);
    let mut c = Client::new(t);
    let d = c.dtcs(DtcKind::Stored).unwrap();
    let json = serde_json::to_string(&d).unwrap();
    assert_eq!(json, r#"[{"ecu":"7E8","kind":"Stored","dtcs":["P0303"]}]"#);
    c.transport_mut()
        .on(&[0x01, 0x0C], &[(ENGINE, &[0x41, 0x0C, 0x1A, 0xF8])]);
    c.transport_mut().on(
        &[0x01, 0x01],
        &[(ENGINE, &[0x41, 0x01, 0x81, 0x07, 0x65, 0x00])],
    );
    let r = c.read_pids(&[0x0C]).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json[0]["data"]["Values"][0]["short"], "rpm");
    assert_eq!(json[0]["data"]["Values"][0]["value"], 1726.0);
    assert_eq!(json[0]["data"]["Values"][0]["unit"], "Rpm");
    let m = serde_json::to_value(c.readiness().unwrap()).unwrap();
    assert_eq!(m[0]["value"]["mil"], true);
    assert_eq!(m[0]["value"]["monitors"][0]["monitor"], "Misfire");
}

#[test]
fn busy_repeat_is_retried_a_bounded_number_of_times() {
    let mut t = Scripted::new(Framing::Can);
    t.on(&[0x01, 0x0D], &[(ENGINE, &[0x41, 0x0D, 0x32])]);
    t.busy = 2;
    let mut c = Client::new(t);
    let r = c.read_pids(&[0x0D]).unwrap();
    assert_eq!(r[0].data.first_value().unwrap().value, 50.0);
    assert_eq!(c.transport_mut().log.len(), 3);
    // Busy for ever: the fourth answer is reported as the ECU's refusal.
    c.transport_mut().busy = usize::MAX;
    c.transport_mut().log.clear();
    match c.read_pids(&[0x0D]) {
        Err(ClientError::Rejected(f)) => {
            assert!(
                matches!(f[0].error, DecodeError::Negative(n) if n.nrc == Nrc::BusyRepeatRequest)
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        c.transport_mut().log.len(),
        1 + obd_service::client::BUSY_REPEATS
    );
}

#[test]
fn unknown_pids_are_sent_alone_and_kept_raw() {
    let mut t = Scripted::new(Framing::Can);
    t.on(
        &[0x01, 0x0C, 0x0D],
        &[(ENGINE, &[0x41, 0x0C, 0x1A, 0xF8, 0x0D, 0x32])],
    )
    .on(&[0x01, 0x9A], &[(ENGINE, &[0x41, 0x9A, 0x01, 0x02, 0x03])]);
    let mut c = Client::new(t);
    let r = c.read_pids(&[0x0C, 0x9A, 0x0D]).unwrap();
    assert_eq!(r.len(), 3);
    assert!(matches!(&r[2].data, PidData::Raw(b) if b.as_slice() == [1, 2, 3]));
    assert_eq!(
        c.into_inner().log,
        vec![vec![0x01, 0x0C, 0x0D], vec![0x01, 0x9A]]
    );
}

#[test]
fn o2_monitoring_on_kline() {
    let mut t = Scripted::new(Framing::KLine);
    // TIDs 01 and 05 supported.
    t.on(
        &[0x05, 0x00, 0x00],
        &[(K_ENGINE, &[0x45, 0x00, 0x01, 0x88, 0x00, 0x00, 0x00])],
    )
    .on(
        &[0x05, 0x01, 0x01],
        &[(K_ENGINE, &[0x45, 0x01, 0x01, 0x5A])],
    )
    .on(
        &[0x05, 0x05, 0x01],
        &[(K_ENGINE, &[0x45, 0x05, 0x01, 0x40, 0x00, 0x32])],
    );
    let mut c = Client::new(t);
    let r = c.o2_monitoring(0x01).unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].value.len(), 2);
    assert!((r[0].value[0].value - 0.45).abs() < 1e-6);
    assert!(
        !r[0].value[1].passed,
        "0.256 s switch time above the 0.2 s limit"
    );
}
