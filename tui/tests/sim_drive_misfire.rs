//! The simulated drive's false misfire flags (seen in session 1: "later in the run the live
//! classifier flags every cylinder at higher rpm"): the Misfire screen's monitor (the same
//! `HostMonitor` the screen uses, fed by the healthy car's crank on a virtual clock) must
//! count almost no misfire over ten minutes of the drive profile.
//!
//! The cause was in `ecu_sim::crank`: each rpm bin was its own cached engine-sim `Simulator`
//! at the bin's centre speed, so an operating-point switch was an instantaneous speed step of
//! one bin ratio (about 7 %, more at gear changes), always at the same crank angle, and the
//! stroke across it looked like a misfire (305 false flags on cylinders 2 and 4, 299 of them
//! within 0.3 s after a switch). The crank's tooth intervals now follow a smoothly lagged mean
//! speed (`ecu_sim::crank_speed`); this test failed before that and passes since.
#![allow(missing_docs)]

use obdkit::misfire_live::{EngineSetup, HostMonitor};
use obdkit::vehicle::Vehicle;

#[test]
fn healthy_simulated_drive_has_no_false_misfires() {
    let mut car =
        obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Healthy, false, None).unwrap();
    let mut m = HostMonitor::new(&EngineSetup::sim_car(), "sim".into(), Vec::new()).unwrap();
    let mut last_bin = 0.0;
    let mut since_down = u32::MAX;
    let mut prev = vec![0u32; 4];
    let (mut after_down, mut elsewhere) = ([0u32; 4], [0u32; 4]);
    // Ten minutes of the drive, polled every 100 ms as the worker does.
    for _ in 0..6000 {
        car.transport_mut().fast_forward(0.1);
        for e in car.tooth_events().unwrap() {
            m.push(e);
        }
        let bin = car
            .transport_mut()
            .car_mut()
            .crank()
            .model_rpm()
            .unwrap_or(0.0);
        since_down = if bin < last_bin {
            0
        } else {
            since_down.saturating_add(1)
        };
        last_bin = bin;
        let now = m.view().misfire_counts;
        for c in 0..4 {
            let new = now[c] - prev[c];
            if since_down <= 3 {
                after_down[c] += new;
            } else {
                elsewhere[c] += new;
            }
        }
        prev = now;
    }
    let v = m.view();
    println!("misfires counted within 0.3 s after a switch to a lower rpm bin: {after_down:?}");
    println!("misfires counted elsewhere: {elsewhere:?}");
    println!("rates: {:?}; cycles {}", v.misfire_rate, v.cycles);
    // The one verdict (the screen's headline) names nobody.
    let verdict = v
        .verdict
        .clone()
        .expect("a live monitor's view carries the verdict");
    assert!(
        verdict.suspects.is_empty(),
        "the healthy drive's verdict named {:?}: {}",
        verdict.suspects,
        verdict.words
    );
    // A healthy engine: no cylinder near the 0.5 % emissions rate of the regulation monitor.
    assert!(
        v.misfire_rate.iter().all(|&r| r < 0.002),
        "false misfires on the healthy simulated car: rates {:?}, {after_down:?} of the counts \
         within 0.3 s after ecu-sim's crank dropped an rpm bin, {elsewhere:?} elsewhere",
        v.misfire_rate
    );
}

/// The demo: on the simulated car's misfire3 scenario (cylinder 3 starts to misfire 60 s after
/// the start, fully by 90 s) the Misfire screen's verdict names cylinder 3 within a minute of
/// the misfire's start, and never another cylinder.
#[test]
fn misfire3_is_named_within_a_minute_and_nothing_else_ever() {
    let mut car =
        obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Misfire3, false, None).unwrap();
    let mut m = HostMonitor::new(&EngineSetup::sim_car(), "sim".into(), Vec::new()).unwrap();
    let mut first_named = None;
    for step in 0..1800u32 {
        car.transport_mut().fast_forward(0.1);
        for e in car.tooth_events().unwrap() {
            m.push(e);
        }
        let t = f64::from(step + 1) * 0.1;
        let v = m
            .view()
            .verdict
            .expect("a live monitor's view carries the verdict");
        assert!(
            v.suspects.is_empty() || v.suspects == vec![3],
            "at {t:.1} s the verdict named {:?}: {}",
            v.suspects,
            v.words
        );
        if v.suspects == vec![3] && first_named.is_none() {
            first_named = Some(t);
        }
    }
    let t = first_named.expect("cylinder 3 was never named in 180 s");
    println!("cylinder 3 named at {t:.1} s (misfire from 60 s)");
    assert!(t <= 120.0, "cylinder 3 named only at {t:.1} s");
}
