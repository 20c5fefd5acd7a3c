//! The detection goals on the torque-balance engine (`engine_sim::Dynamics::TorqueBalance`, 2.0 l
//! four, 3 % cycle-to-cycle variation, 0.05 degree tooth error, 0.5 us timer), short runs; the
//! full tables are in `docs/misfire-performance.md` (`misfire-performance`).

use misfire::Wheel;
use misfire_eval::run;
use misfire_eval::scenarios::{Model, goal_engine_on, with_misfire};

const LEARN: u32 = 100;

fn engine(rpm: f64, load: f64, seed: u64) -> engine_sim::EngineConfig {
    goal_engine_on(Model::TorqueBalance, Wheel::W36_1, rpm, load, seed)
}

#[test]
fn per_event_detection_at_6000_rpm_light_load() {
    let base = engine(6000.0, 0.2, 21);
    let p = run::learn(&base, LEARN).unwrap();
    let o = run::score(&with_misfire(base, 3, 0.2), p, LEARN, 300).unwrap();
    let (judged, pos, tp, fp) = o.confusion();
    assert!(pos > 40, "{pos}");
    // >= 90 % detection, <= 0.1 % false events (one in a thousand healthy events).
    assert!(tp * 10 >= pos * 9, "{tp}/{pos}");
    assert!(fp * 1000 <= judged - pos, "{fp}/{}", judged - pos);
}

#[test]
fn continuous_misfire_is_isolated_within_20_cycles_at_high_speed() {
    for (rpm, load) in [(6000.0, 0.2), (4000.0, 1.0)] {
        let base = engine(rpm, load, 41);
        let p = run::learn(&base, LEARN).unwrap();
        let o = run::score(&with_misfire(base, 2, 1.0), p, LEARN, 40).unwrap();
        let c = o.continuous_cycle[1].unwrap_or_else(|| panic!("{rpm}: no decision"));
        assert!(c < 20, "{rpm}: cycle {c}");
        for (i, other) in o.continuous_cycle.iter().enumerate() {
            assert!(i == 1 || other.is_none(), "{rpm}: cylinder {} too", i + 1);
        }
    }
}

#[test]
fn a_random_misfire_is_not_continuous_and_a_healthy_engine_flags_nothing() {
    let base = engine(4000.0, 0.2, 41);
    let p = run::learn(&base, LEARN).unwrap();
    let o = run::score(&with_misfire(base.clone(), 2, 0.04), p, LEARN, 400).unwrap();
    assert!(o.continuous_cycle.iter().all(Option::is_none));
    let h = run::score(&base, p, LEARN, 400).unwrap();
    let (judged, pos, _, fp) = h.confusion();
    assert_eq!(pos, 0);
    assert!(judged > 1500, "{judged}");
    assert_eq!(fp, 0);
}

#[test]
fn a_rough_road_reported_by_the_ecu_counts_nothing() {
    let mut cfg = with_misfire(engine(2000.0, 1.0, 51), 3, 0.04);
    let p = run::learn(&engine(2000.0, 1.0, 51), LEARN).unwrap();
    cfg.noise.rough_road = 0.5;
    let o = run::score_ecu(
        &cfg,
        p,
        LEARN,
        200,
        |_| {},
        run::EcuInputs { rough_road: true },
    )
    .unwrap();
    assert!(o.counted.is_empty());
    assert!(o.events.iter().all(|e| e.suspended && !e.flagged));
}

/// A heavy random misfire (30 % of one cylinder's combustions) is counted at about its true
/// rate: the continuous decision may fire on such a cylinder (half of 16 events flagged), but
/// while it holds only the events that lost speed count, so the cylinder is not credited with
/// the combustions it did fire (it was counted at 47 % for a 30 % fault before).
#[test]
fn a_heavy_random_misfire_is_counted_at_its_rate() {
    for (rpm, load, seed) in [(800.0, 0.2, 61), (2000.0, 1.0, 62)] {
        let base = engine(rpm, load, seed);
        let p = run::learn(&base, LEARN).unwrap();
        let o = run::score(&with_misfire(base, 3, 0.3), p, LEARN, 600).unwrap();
        let mine: Vec<_> = o.counted.iter().filter(|(c, _, _)| *c == 3).collect();
        let judged = mine.len() as u32;
        let counted = mine.iter().filter(|(_, _, m)| *m).count() as u32;
        let truth = mine.iter().filter(|(_, t, _)| *t).count() as f64 / f64::from(judged.max(1));
        let rate = f64::from(counted) / f64::from(judged.max(1));
        assert!(judged > 300, "{rpm}: {judged}");
        assert!(
            (rate - truth).abs() < 0.08,
            "{rpm}: counted {rate:.3} against a true {truth:.3}"
        );
    }
}
