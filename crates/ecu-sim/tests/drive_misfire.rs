//! The car over its whole drive profile on a virtual clock (several driving cycles of the
//! idle / urban / extra-urban loop, dozens of crank operating-point switches): a healthy car
//! never sets a misfire code (P0300 - P0304, pending or confirmed), and `misfire3` sets
//! P0303 alone.
#![allow(missing_docs)]

use ecu_sim::Scenario;
use ecu_sim::car::Car;
use ecu_sim::dtc::{Dtc, is_misfire_dtc};
use ecu_sim::vehicle::{DRIVE_LOOP_S, IDLE_S};

/// Four driving cycles of the profile.
const END_S: f64 = IDLE_S + 4.0 * DRIVE_LOOP_S;

/// Every misfire code the car showed (pending or confirmed) at any second of the drive,
/// with the first time it was seen.
fn misfire_codes_seen(scenario: Scenario, seed: u64) -> Vec<(Dtc, f64)> {
    let mut car = Car::new(scenario, seed);
    let mut seen: Vec<(Dtc, f64)> = Vec::new();
    let mut t = 0.0;
    while t < END_S {
        t += 1.0;
        car.advance_to(t);
        for d in car.pending_dtcs().into_iter().chain(car.confirmed_dtcs()) {
            if is_misfire_dtc(d) && !seen.iter().any(|(x, _)| *x == d) {
                seen.push((d, t));
            }
        }
    }
    assert_eq!(car.drive_cycles(), 4);
    assert_eq!(car.crank().build_errors(), 0);
    seen
}

#[test]
fn healthy_car_sets_no_misfire_code_over_four_driving_cycles_for_several_seeds() {
    for seed in [1, 2, 3, 4] {
        let seen = misfire_codes_seen(Scenario::Healthy, seed);
        assert!(seen.is_empty(), "seed {seed}: {seen:?}");
    }
}

/// `misfire3` sets P0303 and no other misfire code (before the fresh-drop rule skipped the
/// first cycle after a band switch, seed 1 also set P0300 with P0301 at 809 s on main, and
/// P0300 at 328 s once the crank's speed followed the car with a lag).
#[test]
fn misfire3_sets_p0303_alone_over_the_drive() {
    for seed in [1, 3] {
        let seen = misfire_codes_seen(Scenario::Misfire3, seed);
        let codes: Vec<Dtc> = seen.iter().map(|(d, _)| *d).collect();
        assert_eq!(codes, vec![Dtc::p(0x0303)], "seed {seed}: {seen:?}");
        println!("seed {seed}: {seen:?}");
    }
}
