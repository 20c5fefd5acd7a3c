//! Round trips through the `obd-service` J1979 client and decoders: what the simulated ECUs
//! encode (SAE J1979 formulas and layouts) decodes back to the car's own state, on every
//! protocol, through the real tester stacks.

use ecu_sim::{Protocol, Scenario};
use obd_service::client::{ClearConfirmation, Client};
use obd_service::dtc_list::DtcKind;
use obd_service::mode06::MisfireCount;
use protocol_tests::*;

fn client(p: Protocol) -> Client<backends::sim::SimTransport> {
    let mut t = open(p, Scenario::Misfire3);
    t.fast_forward(700.0);
    Client::new(t)
}

/// SAE J1979 §6.9 InfoType 02 and §6.1 PIDs 0C / 05: VIN and live values decode to the car.
#[test]
fn j1979_vin_and_live_values_round_trip_on_every_protocol() {
    for p in Protocol::ALL {
        let mut c = client(p);
        let vin = c.vin().unwrap_or_else(|e| panic!("{p}: {e}"));
        assert_eq!(&vin.0, c.transport_mut().car_mut().vin(), "{p}");
        let readings = c
            .read_pids(&[0x0C, 0x05])
            .unwrap_or_else(|e| panic!("{p}: {e}"));
        let s = c.transport_mut().car_mut().snapshot();
        let rpm = readings
            .iter()
            .find(|r| r.ecu == engine_id(p) && r.pid == 0x0C)
            .and_then(|r| r.data.first_value())
            .map(|v| v.value as f64)
            .unwrap_or_else(|| panic!("{p}: no rpm in {readings:?}"));
        assert!((rpm - s.rpm).abs() < 60.0, "{p}: {rpm} vs {}", s.rpm);
        let coolant = readings
            .iter()
            .find(|r| r.ecu == engine_id(p) && r.pid == 0x05)
            .and_then(|r| r.data.first_value())
            .map(|v| v.value as f64)
            .unwrap_or_else(|| panic!("{p}: no coolant"));
        assert!((coolant - s.coolant_c).abs() <= 1.0, "{p}");
    }
}

/// SAE J1979 §6.3 / §6.7 / §6.10, §6.2, §6.1 PID 01, §6.5: DTCs of every kind, the
/// freeze frame, MIL, and clearing, decoded by the client.
#[test]
fn j1979_dtcs_freeze_frame_readiness_and_clear_round_trip_on_every_protocol() {
    for p in Protocol::ALL {
        let mut c = client(p);
        for kind in [DtcKind::Stored, DtcKind::Pending, DtcKind::Permanent] {
            let d = c.dtcs(kind).unwrap_or_else(|e| panic!("{p}: {e}"));
            let e = d
                .iter()
                .find(|x| x.ecu == engine_id(p))
                .expect("engine answered");
            let codes: Vec<String> = e.dtcs.iter().map(|d| d.to_string()).collect();
            assert_eq!(codes, vec!["P0303"], "{p} {kind:?}");
        }
        let ff = c.freeze_frame(0).unwrap_or_else(|e| panic!("{p}: {e}"));
        let f = ff
            .iter()
            .find(|f| f.ecu == engine_id(p))
            .expect("engine freeze frame");
        assert_eq!(f.dtc.to_string(), "P0303", "{p}");
        assert!(f.values.len() >= 10, "{p}: {} PIDs", f.values.len());
        let r = c.readiness().unwrap_or_else(|e| panic!("{p}: {e}"));
        let m = r
            .iter()
            .find(|m| m.ecu == engine_id(p))
            .expect("engine readiness");
        assert_eq!(m.value.mil, Some(true), "{p}");
        assert_eq!(m.value.dtc_count, Some(1), "{p}");
        let confirm = ClearConfirmation::from_typed_answer("CLEAR").expect("typed word");
        let cleared = c.clear_dtcs(confirm).unwrap_or_else(|e| panic!("{p}: {e}"));
        assert!(cleared.contains(&engine_id(p)), "{p}");
        let d = c
            .dtcs(DtcKind::Stored)
            .unwrap_or_else(|e| panic!("{p}: {e}"));
        assert!(d.iter().all(|x| x.dtcs.is_empty()), "{p}: {d:?}");
    }
}

/// SAE J1979 §6.6 (CAN): Mode 06 misfire counts decoded per cylinder; cylinder 3 dominates.
#[test]
fn j1979_mode06_misfire_counts_round_trip_on_can() {
    for p in Protocol::ALL.into_iter().filter(|p| p.is_can()) {
        let mut c = client(p);
        let m6 = c.mode06().unwrap_or_else(|e| panic!("{p}: {e}"));
        let e = m6
            .iter()
            .find(|m| m.ecu == engine_id(p))
            .expect("engine mode 06");
        let count = |cyl: u8| {
            e.misfire()
                .iter()
                .find(|r| r.cylinder == Some(cyl) && r.count == MisfireCount::LastCycle)
                .map(|r| r.value)
                .unwrap_or_else(|| panic!("{p}: no count for cylinder {cyl}"))
        };
        // The car keeps running while the client walks the MIDs: the count read for MID A4
        // is at most the car's count afterwards, and close to it.
        let truth = c.transport_mut().car_mut().misfire().this_cycle[2] as f32;
        assert!(
            count(3) <= truth && count(3) >= 0.98 * truth,
            "{p}: {} vs {truth}",
            count(3)
        );
        assert!(count(3) > 10.0 * (count(1) + 1.0), "{p}");
    }
}
