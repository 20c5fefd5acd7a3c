//! Time from connecting to the first live value, through the real worker thread: on the replay
//! device (obdkit's own overhead) and through the ELM327 driver and dongle interpreter over
//! local TCP, and on the built-in simulator in real time.
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/common/dongle.rs"]
mod dongle;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use obdkit::device::DeviceSpec;
use obdkit::pid::Pid;
use obdkit::vehicle::Vehicle;
use obdkit::worker::{Event, Request, Worker};

fn bench(c: &mut Criterion) {
    let path = std::env::temp_dir().join(format!("obdkit-bench-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    {
        // A session of the simulated car (virtual clock) recorded through session-log.
        let mut rec =
            obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Healthy, false, Some(&path))
                .unwrap();
        rec.identity().unwrap();
        rec.overview().unwrap();
        rec.read_pids(&[Pid(0x0C)]).unwrap();
    }
    let spec: DeviceSpec = format!("replay:{}", path.display()).parse().unwrap();
    c.bench_function("connect_to_first_live_value_replay", |b| {
        b.iter(|| first_live_value(spec.clone(), Duration::from_secs(5)))
    });
    let _ = std::fs::remove_file(path);
    // The built-in simulator on its real-time clock (CAN 11/500 bus and ECU timing).
    c.bench_function("connect_to_first_live_value_sim_realtime", |b| {
        b.iter(|| first_live_value("sim".parse().unwrap(), Duration::from_secs(30)))
    });
    // The same through the real ELM327 host driver and the dongle interpreter over local TCP
    // (reset, protocol search, speed-up detection, AT RV, overview, then the first 01 0C).
    c.bench_function("connect_to_first_live_value_elm327_tcp", |b| {
        b.iter(|| {
            let spec = format!("elm327+tcp://127.0.0.1:{}", dongle::serve());
            first_live_value(spec.parse().unwrap(), Duration::from_secs(30))
        })
    });
}

/// Connects a worker to `spec`, starts live 01 0C every 100 ms and waits (at most `wait`
/// between events) for the first live value.
fn first_live_value(spec: DeviceSpec, wait: Duration) {
    let w = Worker::spawn(Box::new(obdkit::device::open));
    w.send(Request::Connect(spec.into()));
    w.send(Request::StartLive {
        pids: vec![Pid(0x0C)],
        interval: Duration::from_millis(100),
    });
    loop {
        match w.recv_timeout(wait) {
            Some(Event::Live { values, .. }) => {
                assert!(values.is_ok(), "{values:?}");
                break;
            }
            Some(Event::ConnectFailed(m)) => panic!("{m}"),
            Some(_) => {}
            None => panic!("no live value"),
        }
    }
    w.shutdown();
}

criterion_group!(benches, bench);
criterion_main!(benches);
