//! The ELM327 transport against the virtual dongle over TCP on 127.0.0.1.

use backends::elm327_transport::open_tcp;
use backends::emulator::{DongleOptions, spawn_tcp};
use ecu_sim::{Protocol, Scenario};
use elm327::host::Config;
use obd_service::{EcuId, Transport};
use obd_wire::CanId;

#[test]
fn can_session_over_tcp() {
    let d = spawn_tcp("127.0.0.1:0", DongleOptions::default()).unwrap();
    let addr = d.addr.unwrap();
    let t0 = std::time::Instant::now();
    let mut elm = open_tcp("127.0.0.1", addr.port(), Config::default()).unwrap();
    eprintln!("connect {:?} session {:?}", t0.elapsed(), elm.session());
    let r = Transport::request(&mut elm, &[0x01, 0x00]).unwrap();
    eprintln!("{r:?}");
    assert!(
        r.iter()
            .any(|m| m.ecu == EcuId::Can(CanId::Standard(0x7E8)) && m.data[..2] == [0x41, 0x00])
    );
    let vin = Transport::request(&mut elm, &[0x09, 0x02]).unwrap();
    eprintln!("{vin:?}");
    let dtc = Transport::request(&mut elm, &[0x03]).unwrap();
    eprintln!("{dtc:?}");
    let _ = (Protocol::Can11_500, Scenario::Healthy);
}
