//! The transcript tests' fixtures: a corpus transcript replayed by the fake adapter
//! (`protocol_tests::transcript::ReplayAdapter`) to the real ELM327 host driver on a
//! virtual clock, and the J1979 client on that driver.
#![allow(dead_code)]

use elm327::blocking::{DriverError, Elm327};
use elm327::host::{Config, Session};
use obd_service::{Client, PidData};
use protocol_tests::transcript::{ReplayAdapter, Transcript};

/// The virtual clock the replays run on.
pub type VClock = obd_wire::clock::VirtualClock;

/// The ELM327 host driver on a replayed transcript.
pub type Driver = Elm327<ReplayAdapter, VClock>;

/// The driver on `t`, not yet initialised, and its clock.
pub fn driver(t: Transcript) -> (Driver, VClock) {
    let clock = VClock::default();
    (
        Elm327::with_clock(ReplayAdapter::new(t), Config::default(), clock.clone()),
        clock,
    )
}

/// The driver on the corpus transcript `name`, initialised, and its session.
pub fn connect(name: &str) -> (Driver, Session) {
    let (mut d, _) = driver(Transcript::corpus(name));
    let s = d.init().unwrap_or_else(|e| panic!("{name}: {e}")).clone();
    (d, s)
}

/// The J1979 client on [`connect`]'s driver, and the session.
pub fn client(name: &str) -> (Client<Driver>, Session) {
    let (d, s) = connect(name);
    (Client::new(d), s)
}

/// What initialising the driver on the corpus transcript `name` fails with.
pub fn connect_error(name: &str) -> DriverError {
    driver(Transcript::corpus(name)).0.init().unwrap_err()
}

/// The first value of the first answer to reading `pid`.
pub fn value(c: &mut Client<Driver>, pid: u8) -> f32 {
    let r = c.read_pids(&[pid]).unwrap();
    match &r.first().unwrap().data {
        PidData::Values(v) => v[0].value,
        other => panic!("{other:?}"),
    }
}

/// Every ECU reports its readiness with the MIL off and no stored code.
pub fn assert_readiness_clear(c: &mut Client<Driver>) {
    let r = c.readiness().unwrap();
    assert!(!r.is_empty());
    assert!(
        r.iter()
            .all(|s| s.value.mil == Some(false) && s.value.dtc_count == Some(0))
    );
}
