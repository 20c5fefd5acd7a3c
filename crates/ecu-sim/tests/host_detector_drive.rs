//! The crank stream a host-side misfire classifier reads ([`ecu_sim::crank::CrankSim::drain_events`],
//! what the TUI's Misfire screen is fed) over ten minutes of the healthy car's drive
//! profile on a virtual clock: `misfire::detector::Detector` with the TUI's configuration
//! (the crate defaults, a reference learned over the first 150 cycles) counts (almost) no
//! misfire. Before the crank's speed was made continuous across operating-point switches,
//! the TUI's copy of this check counted 305 on seed 1, 299 of them within 0.3 s after a
//! switch to a lower rpm band.
#![allow(missing_docs)]

use ecu_sim::Scenario;
use ecu_sim::car::{Car, STEP_S};
use misfire::detector::{Detector, DetectorConfig};
use misfire::{MAX_CYLINDERS, MonitorConfig, Reference, ResidualKind};

#[test]
fn a_host_detector_counts_almost_no_misfire_on_the_healthy_drive() {
    let mut c = MonitorConfig::<MAX_CYLINDERS>::new(
        ecu_sim::crank::FIRING_ORDER.len() as u8,
        ecu_sim::crank::WHEEL,
        (ecu_sim::crank::TDC_OFFSET_DEG * 1000.0) as u32,
    )
    .with_firing_order(&ecu_sim::crank::FIRING_ORDER);
    c.residual = ResidualKind::ModelReference(Reference::Learn { cycles: 150 });
    let mut d = Detector::new(DetectorConfig::new(c), None).unwrap();
    // The TUI's simulated car is seed 1.
    let mut car = Car::new(Scenario::Healthy, 1);
    let (mut judged, mut flagged) = ([0u64; 4], [0u64; 4]);
    let mut t = 0.0;
    while t < 600.0 {
        t += STEP_S;
        car.advance_to(t);
        for e in car.crank_mut().drain_events() {
            if let Some((cyl, misfire)) = d.handle(e).committed {
                let i = usize::from(cyl).wrapping_sub(1);
                if i < 4 {
                    judged[i] += 1;
                    flagged[i] += u64::from(misfire);
                }
            }
        }
    }
    println!("judged {judged:?}, counted as misfires {flagged:?}");
    assert!(judged.iter().all(|&n| n > 5_000), "{judged:?}");
    // The TUI test's bound: no cylinder near the 0.5 % emissions rate.
    for i in 0..4 {
        assert!(
            (flagged[i] as f64) < 0.002 * judged[i] as f64,
            "{flagged:?} of {judged:?}"
        );
    }
    assert!(flagged.iter().sum::<u64>() <= 5, "{flagged:?}");
}
