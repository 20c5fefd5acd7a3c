//! CPU cost of the simulated vehicle: one simulated minute of the car model (misfire
//! draw, monitors included), and one functional 01 00 exchange on the in-memory CAN bus
//! (request frame, two ECU answers, on a virtual clock).

use criterion::{Criterion, criterion_group, criterion_main};
use ecu_sim::can_bus::SimCan;
use ecu_sim::car::Car;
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

criterion_group!(benches, car_minute, can_exchange);
criterion_main!(benches);
