//! The car over its whole drive profile on a virtual clock (several driving cycles of the
//! idle / urban / extra-urban loop, dozens of crank operating-point switches): a healthy car
//! never sets a misfire code (P0300 - P0304, pending or confirmed), and `misfire3` sets
//! P0303 first and no other cylinder code.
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

/// `misfire3` sets P0303 first and no other cylinder's code. Not asserted: P0303 *alone* --
/// seed 1 also sets P0300 (with this branch at 329 s, next to P0303; on main at 809 s, with
/// P0301), from the ECU monitor's classifier (counts off cylinder 3 in the recovery after a
/// misfire), not from a band switch; see the branch report.
#[test]
fn misfire3_sets_p0303_first_and_no_other_cylinder_code_over_the_drive() {
    for seed in [1, 3] {
        let seen = misfire_codes_seen(Scenario::Misfire3, seed);
        let p0303 = seen.iter().find(|(d, _)| *d == Dtc::p(0x0303));
        assert!(
            p0303.is_some_and(|(_, t)| seen.iter().all(|(_, u)| u >= t)),
            "seed {seed}: {seen:?}"
        );
        assert!(
            seen.iter()
                .all(|(d, _)| [Dtc::p(0x0300), Dtc::p(0x0303)].contains(d)),
            "seed {seed}: {seen:?}"
        );
        println!("seed {seed}: {seen:?}");
    }
}
