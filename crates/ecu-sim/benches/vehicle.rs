//! CPU cost of the simulated vehicle: one simulated minute of the car model (engine-sim
//! crank model, misfire monitor, operating-point calibrations and ECU monitors included),
//! one simulated second of the crank alone at a steady operating point (what the TUI pays
//! per second of real time once the operating points are built), the first visit of a new
//! operating point with its calibration computed there (the stall a real-time session saw)
//! and with it already in `ecu_sim::calibration_cache` (what is left on the real-time path),
//! and one functional 01 00 exchange on the in-memory CAN bus (request frame, two ECU
//! answers, on a virtual clock).

use criterion::{Criterion, criterion_group, criterion_main};
use ecu_sim::can_bus::SimCan;
use ecu_sim::car::Car;
use ecu_sim::crank::CrankSim;
use ecu_sim::{Clock, Protocol, Scenario, VirtualClock};
use obd_wire::{CanFrame, CanId, Duration};
use std::hint::black_box;
use std::sync::Arc;

fn car_minute(c: &mut Criterion) {
    c.bench_function("car: 60 s of misfire3 driving", |b| {
        b.iter(|| {
            let mut car = Car::new(Scenario::Misfire3, 1);
            car.advance_to(60.0);
            black_box(car.snapshot().rpm)
        })
    });
}

fn crank_second(c: &mut Criterion) {
    for rpm in [800.0, 2400.0] {
        let mut crank = CrankSim::new(Scenario::Misfire3, 1);
        // Past the onset and the ramp: cylinder 3 misfires at its full rate.
        let mut t = 200.0;
        // Build and calibrate the operating point first.
        for _ in 0..10 {
            crank.advance(t, 0.1, rpm, 25.0);
            t += 0.1;
        }
        c.bench_function(&format!("crank: 1 s at {rpm} rpm (model + monitor)"), |b| {
            b.iter(|| {
                let mut n = 0;
                for _ in 0..10 {
                    n += crank.advance(t, 0.1, rpm, 25.0).len();
                    t += 0.1;
                }
                crank.drain_events().count();
                black_box(n)
            })
        });
    }
}

fn new_operating_point(c: &mut Criterion) {
    // A fresh seed per iteration: its tone wheel, hence its calibrations, are new.
    let mut seed = 1_000_000u64;
    c.bench_function(
        "crank: new operating point, calibration computed (stall)",
        |b| {
            b.iter(|| {
                seed += 1;
                let mut crank = CrankSim::new(Scenario::Misfire3, seed);
                crank.prepare(200.0, 1500.0, 25.0);
                black_box(crank.calibrated_points())
            })
        },
    );
    let mut warm = CrankSim::new(Scenario::Misfire3, 7);
    warm.prepare(200.0, 1500.0, 25.0);
    c.bench_function("crank: new operating point, calibration cached", |b| {
        b.iter(|| {
            let mut crank = CrankSim::new(Scenario::Misfire3, 7);
            crank.prepare(200.0, 1500.0, 25.0);
            black_box(crank.calibrated_points())
        })
    });
}

fn can_exchange(c: &mut Criterion) {
    let clock = Arc::new(VirtualClock::new());
    let mut bus = SimCan::new(
        clock.clone(),
        Car::new(Scenario::Healthy, 1),
        Protocol::Can11_500,
        1,
    );
    let req = CanFrame::new(CanId::Standard(0x7DF), &[2, 1, 0, 0, 0, 0, 0, 0]).unwrap();
    c.bench_function("can bus: functional 01 00, two answers", |b| {
        b.iter(|| {
            bus.send(req).unwrap();
            let d = clock.now() + Duration::from_millis(50);
            let mut n = 0;
            while bus.recv(d).is_some() {
                n += 1;
            }
            black_box(n)
        })
    });
}

criterion_group!(
    benches,
    car_minute,
    crank_second,
    new_operating_point,
    can_exchange
);
criterion_main!(benches);
