//! The vehicle worker: all I/O on its own thread, the UI side never blocks.
#![allow(missing_docs)]

mod common;
use common::socketcan_missing;

use std::time::{Duration, Instant};

use obdkit::device::DeviceError;
use obdkit::pid::Pid;
use obdkit::vehicle::{ClearConfirmation, Vehicle};
use obdkit::worker::{Event, Request, Worker};

const WAIT: Duration = Duration::from_secs(10);

type Calls = std::sync::Arc<std::sync::Mutex<Vec<String>>>;

/// A worker whose device opens `v` once; a second open fails.
fn opening_once(v: impl Vehicle + 'static) -> Worker {
    let mut v = Some(v);
    Worker::spawn(Box::new(move |_spec: &obdkit::device::Target| {
        v.take()
            .map(|v| Box::new(v) as Box<dyn Vehicle>)
            .ok_or(DeviceError::Open("already opened".into()))
    }))
}

/// A worker on the scripted vehicle, and the vehicle's calls.
fn scripted() -> (Worker, Calls) {
    let (v, calls) = common::ScriptedVehicle::new();
    (opening_once(v), calls)
}

/// [`scripted`], connected: its overview has come.
fn scripted_connected() -> (Worker, Calls) {
    let (w, calls) = scripted();
    w.send(Request::Connect("sim".parse().unwrap()));
    until(&w, |e| matches!(e, Event::Overview(_)));
    (w, calls)
}

/// How many times the vehicle was asked for PIDs.
fn pid_reads(calls: &Calls) -> usize {
    calls
        .lock()
        .unwrap()
        .iter()
        .filter(|c| *c == "read_pids")
        .count()
}

/// Wait for the first event matching `f`, collecting the ones before it.
fn until(w: &Worker, f: impl Fn(&Event) -> bool) -> (Event, Vec<Event>) {
    let deadline = Instant::now() + WAIT;
    let mut seen = Vec::new();
    while Instant::now() < deadline {
        if let Some(ev) = w.recv_timeout(Duration::from_millis(100)) {
            if f(&ev) {
                return (ev, seen);
            }
            seen.push(ev);
        }
    }
    panic!("event not seen; got {seen:?}");
}

#[test]
fn connect_reports_progress_identity_and_overview() {
    let (w, calls) = scripted();
    w.send(Request::Connect("sim".parse().unwrap()));
    let (ev, before) = until(&w, |e| matches!(e, Event::Overview(_)));
    assert!(matches!(ev, Event::Overview(Ok(o)) if o.vin.as_deref() == Some("1HGCM82633A004352")));
    assert!(
        before
            .iter()
            .any(|e| matches!(e, Event::Progress(p) if p == "opening sim:misfire3"))
    );
    assert!(
        before
            .iter()
            .any(|e| matches!(e, Event::Connected(id) if id.adapter == "ELM327 v1.5"))
    );
    assert_eq!(
        calls.lock().unwrap()[..2],
        ["identity".to_string(), "overview".to_string()]
    );
    w.shutdown();
}

#[test]
fn missing_device_fails_with_the_reason() {
    let w = Worker::spawn(Box::new(obdkit::device::open));
    w.send(Request::Connect("socketcan:obdkit-no-can".parse().unwrap()));
    let (ev, _) = until(&w, |e| matches!(e, Event::ConnectFailed(_)));
    let Event::ConnectFailed(m) = ev else {
        unreachable!()
    };
    assert!(
        m.contains("socketcan:obdkit-no-can") && m.contains(socketcan_missing()),
        "{m}"
    );
    // Requests before a connection are answered, not ignored.
    w.send(Request::Dtcs);
    until(&w, |e| matches!(e, Event::NotConnected));
    w.shutdown();
}

#[test]
fn fast_live_reads_back_to_back_and_still_serves_requests() {
    let (w, calls) = scripted_connected();
    w.send(Request::StartLive {
        pids: vec![Pid(0x0C)],
        interval: Duration::ZERO,
    });
    for _ in 0..50 {
        until(&w, |e| matches!(e, Event::Live { .. }));
    }
    // A request sent while reading back to back is answered.
    w.send(Request::Mode06);
    until(&w, |e| matches!(e, Event::Mode06(Ok(_))));
    w.send(Request::StopLive);
    let reads = pid_reads(&calls);
    assert!(reads >= 50, "{reads}");
    w.shutdown();
}

#[test]
fn live_polls_until_stopped() {
    let (w, calls) = scripted_connected();
    w.send(Request::StartLive {
        pids: vec![Pid(0x0C), Pid(0x05)],
        interval: Duration::from_millis(10),
    });
    let mut ats = Vec::new();
    for _ in 0..5 {
        let (ev, _) = until(&w, |e| matches!(e, Event::Live { .. }));
        let Event::Live { at, values, .. } = ev else {
            unreachable!()
        };
        let values = values.unwrap();
        assert_eq!(values.len(), 2);
        assert_eq!(values[0].pid, Pid(0x0C));
        ats.push(at);
    }
    assert!(ats.windows(2).all(|p| p[1] >= p[0]), "{ats:?}");
    w.send(Request::StopLive);
    // Other requests are served between live reads.
    w.send(Request::Mode06);
    let (ev, _) = until(&w, |e| matches!(e, Event::Mode06(_)));
    assert!(matches!(ev, Event::Mode06(Ok(r)) if r.len() == 4));
    let reads = pid_reads(&calls);
    assert!(reads >= 5, "{reads}");
    w.shutdown();
}

#[test]
fn dtcs_freeze_and_clear() {
    let (w, calls) = scripted_connected();
    w.send(Request::Dtcs);
    let (ev, _) = until(&w, |e| matches!(e, Event::Dtcs(..)));
    let Event::Dtcs(codes, freeze) = ev else {
        unreachable!()
    };
    assert_eq!(codes.unwrap()[0].codes.len(), 2);
    assert_eq!(freeze.unwrap()[0].dtc.as_deref(), Some("P0303"));
    w.send(Request::Clear(ClearConfirmation::typed("CLEAR").unwrap()));
    until(&w, |e| matches!(e, Event::Cleared(Ok(()))));
    assert!(calls.lock().unwrap().contains(&"clear".to_string()));
    w.shutdown();
}

#[test]
fn a_dead_adapter_never_blocks_the_ui_side() {
    let (_release, hang_rx) = std::sync::mpsc::channel::<()>();
    let w = opening_once(common::HungVehicle(hang_rx));
    w.send(Request::Connect("sim".parse().unwrap()));
    // identity answers; overview hangs forever: the worker reports Busy, the UI keeps polling.
    until(&w, |e| matches!(e, Event::Connected(_)));
    // poll() returns at once every time (a blocking poll would hang this test forever).
    for _ in 0..50 {
        for ev in w.poll() {
            assert!(!matches!(ev, Event::Overview(_)), "hung call cannot answer");
        }
    }
    w.send(Request::Dtcs); // queued, not blocking
    // shutdown does not join the stuck thread (joining would hang this test forever).
    w.shutdown();
}

#[test]
fn the_simulated_car_through_the_worker() {
    let w = Worker::spawn(Box::new(obdkit::device::open));
    w.send(Request::Connect("sim".parse().unwrap()));
    let (ev, before) = until(&w, |e| matches!(e, Event::MisfireSource(_)));
    // The simulated car's crank feeds the Misfire screen from the start.
    assert!(
        matches!(&ev, Event::MisfireSource(Ok(Some(s))) if s == "simulated car's crank (misfire3)"),
        "{ev:?}"
    );
    let Some(Event::Overview(Ok(o))) = before.iter().find(|e| matches!(e, Event::Overview(_)))
    else {
        panic!("{before:?}")
    };
    assert_eq!(o.vin.as_ref().map(String::len), Some(17));
    w.send(Request::StartLive {
        pids: vec![Pid(0x0C)],
        interval: Duration::from_millis(50),
    });
    let (ev, _) = until(&w, |e| matches!(e, Event::Live { .. }));
    let Event::Live { values, .. } = ev else {
        unreachable!()
    };
    assert_eq!(values.unwrap()[0].pid, Pid(0x0C));
    w.send(Request::StopLive);
    w.send(Request::Misfire);
    let (ev, _) = until(&w, |e| matches!(e, Event::Misfire(_)));
    let Event::Misfire(Ok(v)) = ev else {
        panic!("{ev:?}")
    };
    assert_eq!(v.source, "simulated car's crank (misfire3)");
    assert_eq!(v.transition_counts.len(), 4);
    assert!((v.threshold - 0.35).abs() < 1e-9);
    w.shutdown();
}

/// `c` on the Connect screen without a connected simulator: an error in words, at once.
#[test]
fn device_crank_as_misfire_source_needs_a_connected_simulator() {
    use obdkit::misfire_live::source::FeedSpec;
    let w = Worker::spawn(Box::new(obdkit::device::open));
    w.send(Request::OpenMisfire(FeedSpec::Vehicle));
    let (ev, _) = until(&w, |e| matches!(e, Event::MisfireSource(_)));
    let Event::MisfireSource(r) = ev else {
        unreachable!()
    };
    let e = r.unwrap_err();
    assert!(e.contains("not connected"), "{e}");
    w.shutdown();
}
