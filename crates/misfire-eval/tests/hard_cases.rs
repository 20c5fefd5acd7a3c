//! The hard cases at idle (the speed sweep is in `docs/misfire-performance.md`).

use engine_sim::CylinderFault;
use misfire::ToothEvent;
use misfire::regulation::MisfireCode;
use misfire_eval::{run, scenarios};

const LEARN: u32 = 100;
const CYCLES: u64 = 1020;

fn flagged_per_cylinder(o: &run::Outcome) -> ([u32; 4], [u32; 4], u32) {
    let mut truth = [0; 4];
    let mut flagged = [0; 4];
    let mut fp = 0;
    for e in o.events.iter().filter(|e| !e.suspended) {
        let c = usize::from(e.cylinder) - 1;
        truth[c] += u32::from(e.truth);
        flagged[c] += u32::from(e.flagged);
        fp += u32::from(e.flagged && !e.truth);
    }
    (truth, flagged, fp)
}

#[test]
fn paired_cylinders_360_degrees_apart_are_both_named_under_p0300() {
    let base = scenarios::goal_engine(800.0, 1.0, 51);
    let p = run::learn(&base, LEARN).unwrap();
    let cfg = scenarios::with_misfire(scenarios::with_misfire(base, 1, 0.04), 4, 0.04);
    let o = run::score(&cfg, p, LEARN, CYCLES).unwrap();
    let (truth, flagged, fp) = flagged_per_cylinder(&o);
    assert_eq!(fp, 0);
    assert!(flagged[0] * 10 >= truth[0] * 9 && flagged[3] * 10 >= truth[3] * 9);
    let (set, exceeded) = o.emission_windows[0];
    assert!(exceeded);
    assert!(set.multiple);
    assert!(set.contains(MisfireCode::Cylinder(1)) && set.contains(MisfireCode::Cylinder(4)));
    assert!(!set.contains(MisfireCode::Cylinder(2)) && !set.contains(MisfireCode::Cylinder(3)));
}

#[test]
fn a_weak_cylinder_is_not_a_misfire() {
    let base = scenarios::goal_engine(800.0, 1.0, 51);
    let p = run::learn(&base, LEARN).unwrap();
    let mut cfg = base;
    cfg.set_fault(
        4,
        CylinderFault {
            misfire_probability: 0.0,
            gain: 0.9,
        },
    );
    let o = run::score(&cfg, p, LEARN, CYCLES).unwrap();
    let (_, flagged, _) = flagged_per_cylinder(&o);
    assert_eq!(flagged, [0; 4]);
    assert_eq!(o.dtc, None);
}

#[test]
fn rough_road_suspends_counting_instead_of_setting_a_code() {
    let mut cfg = scenarios::goal_engine(800.0, 1.0, 51);
    let p = run::learn(&cfg, LEARN).unwrap();
    cfg.noise.rough_road = 0.5;
    let o = run::score(&cfg, p, LEARN, CYCLES).unwrap();
    assert!(o.suspended_share() > 0.02, "{}", o.suspended_share());
    assert_eq!(o.dtc, None);
    assert!(o.emission_windows.iter().all(|(_, ex)| !ex));
}

#[test]
fn an_electrical_glitch_is_a_counted_sync_loss_and_detection_goes_on() {
    let base = scenarios::goal_engine(800.0, 1.0, 51);
    let p = run::learn(&base, LEARN).unwrap();
    let cfg = scenarios::with_misfire(base, 3, 0.04);
    let o = run::score_with(&cfg, p, LEARN, CYCLES, |sim| {
        let k = sim.events.len() * 3 / 4;
        let t = (sim.events[k].time_ns + sim.events[k + 1].time_ns) / 2;
        sim.events.insert(k + 1, ToothEvent::crank(t));
    })
    .unwrap();
    assert_eq!(o.sync_losses, 1);
    let (truth, flagged, fp) = flagged_per_cylinder(&o);
    assert_eq!(fp, 0);
    assert_eq!(flagged[2], truth[2]);
    // Flags continue after the glitch (the last quarter of the run).
    let late = o
        .events
        .iter()
        .filter(|e| e.flagged && e.cycle > (CYCLES as i64) * 4 / 5)
        .count();
    assert!(late > 0);
    assert_eq!(o.dtc, Some(MisfireCode::Cylinder(3)));
}
