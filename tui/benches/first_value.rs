//! Time from connecting to the first live value, through the real worker thread and the
//! replay device (a recorded session; the built-in simulator is not wired in yet). This is
//! obdkit's own overhead: opening, identification, overview, then the first live read.
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use obdkit::pid::Pid;
use obdkit::record::{Recorder, RecordingVehicle};
use obdkit::vehicle::Vehicle;
use obdkit::worker::{Event, Request, Worker};

fn bench(c: &mut Criterion) {
    let path = std::env::temp_dir().join(format!("obdkit-bench-{}.obdrec", std::process::id()));
    let _ = std::fs::remove_file(&path);
    {
        let (v, _) = common::ScriptedVehicle::new();
        let mut rec = RecordingVehicle::new(v, Recorder::create(&path).unwrap());
        rec.identity().unwrap();
        rec.overview().unwrap();
        rec.read_pids(&[Pid(0x0C)]).unwrap();
    }
    let spec: obdkit::device::DeviceSpec = format!("replay:{}", path.display()).parse().unwrap();
    c.bench_function("connect_to_first_live_value_replay", |b| {
        b.iter(|| {
            let w = Worker::spawn(Box::new(obdkit::device::open));
            w.send(Request::Connect(spec.clone()));
            w.send(Request::StartLive {
                pids: vec![Pid(0x0C)],
                interval: Duration::from_millis(100),
            });
            loop {
                match w.recv_timeout(Duration::from_secs(5)) {
                    Some(Event::Live { values, .. }) => {
                        assert!(values.is_ok());
                        break;
                    }
                    Some(_) => {}
                    None => panic!("no live value"),
                }
            }
            w.shutdown();
        })
    });
    let _ = std::fs::remove_file(path);
}

criterion_group!(benches, bench);
criterion_main!(benches);
