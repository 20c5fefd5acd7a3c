//! The live Misfire screen: tooth events from a file replayed through the worker and from the
//! simulated car's crank, through the host monitor, onto the screen (ratatui TestBackend).
#![allow(missing_docs)]

mod common;
use common::capture;
use common::screen::lines;

use std::time::{Duration, Instant};

use obdkit::app::{App, Tab};
use obdkit::device::list::fixed_choices;
use obdkit::misfire_live::source::FeedSpec;
use obdkit::vehicle::{MisfireView, Vehicle};
use obdkit::worker::{Event, Request, Worker};

fn no_device() -> Worker {
    Worker::spawn(Box::new(|_spec: &obdkit::device::Target| {
        Err(obdkit::device::DeviceError::Open(
            "no device in this test".into(),
        ))
    }))
}

/// Ask for views until `f` holds or 60 s pass; returns the last view.
fn view_until(w: &Worker, app: &mut App, f: impl Fn(&MisfireView) -> bool) -> MisfireView {
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut last = None;
    while Instant::now() < deadline {
        w.send(Request::Misfire);
        let t = Instant::now() + Duration::from_millis(300);
        while Instant::now() < t {
            if let Some(ev) = w.recv_timeout(Duration::from_millis(50)) {
                if let Event::Misfire(Ok(v)) = &ev {
                    last = Some(v.clone());
                }
                app.apply(ev);
            }
        }
        if last.as_ref().is_some_and(&f) {
            break;
        }
    }
    last.expect("no misfire view")
}

#[test]
fn file_replayed_through_the_worker_names_cylinder_3_on_screen() {
    let path = common::misfire3_file("ml");
    let w = no_device();
    let mut app = App::new(fixed_choices(), None);
    // 20x real speed: 1200 cycles at 800 rpm (180 s) in about 9 s.
    w.send(Request::OpenMisfire(FeedSpec::File { path, speed: 20.0 }));
    for r in app.select(Tab::Misfire) {
        w.send(r);
    }
    let v = view_until(&w, &mut app, |v| v.cycles >= 1150);
    assert!(
        v.source.contains("misfire3.csv") && v.source.contains("20x"),
        "{}",
        v.source
    );
    assert!(v.status.starts_with("running"), "{}", v.status);
    let l = lines(&app, 120, 40);
    capture("misfire-live-file", &l);
    let text = l.join("\n");
    assert!(text.contains("cylinder 3 misfires"), "{text}");
    assert!(!text.contains("cylinder 1 misfires"), "{text}");
    assert!(text.contains("threshold 0.35"), "{text}");
    assert!(text.contains("Transition counts F"), "{text}");
    assert!(v.misfire_rate[2] > 0.05, "{:?}", v.misfire_rate);
    assert!(
        v.misfire_counts[2] >= 10 * v.misfire_counts[0].max(1),
        "{:?}",
        v.misfire_counts
    );
    assert!(v.convergence.len() > 10);
    // pi of cylinder 3 rises over the run.
    let first = v.convergence.first().unwrap().1[2];
    let last = v.convergence.last().unwrap().1[2];
    assert!(last > first + 0.3, "{first} -> {last}");
    w.shutdown();
}

#[test]
fn a_bad_file_is_explained_on_screen() {
    let dir = std::env::temp_dir().join(format!("obdkit-ml-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.csv");
    std::fs::write(&path, "time_us,channel\n1,flywheel\n").unwrap();
    let w = no_device();
    let mut app = App::new(fixed_choices(), None);
    w.send(Request::OpenMisfire(FeedSpec::File { path, speed: 1.0 }));
    app.select(Tab::Misfire);
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        if let Some(ev) = w.recv_timeout(Duration::from_millis(50)) {
            let done = matches!(ev, Event::MisfireSource(Err(_)));
            app.apply(ev);
            if done {
                break;
            }
        }
    }
    let text = lines(&app, 100, 12).join("\n");
    assert!(
        text.contains("did not open") && text.contains("flywheel"),
        "{text}"
    );
}

#[test]
fn the_simulated_car_streams_its_crank_to_the_host_monitor() {
    let mut car =
        obdkit::device::sim::open_sim_car(ecu_sim::Scenario::Misfire3, false, None).unwrap();
    // A virtual clock: drive the car 20 s ahead, then take its crank events.
    car.transport_mut().fast_forward(20.0);
    let evs = car.tooth_events().unwrap();
    assert!(evs.len() > 1000, "{}", evs.len());
    assert!(evs.windows(2).all(|w| w[0].time_ns <= w[1].time_ns));
    let mut m = obdkit::misfire_live::HostMonitor::new(
        &obdkit::misfire_live::EngineSetup::sim_car(),
        "sim".into(),
        Vec::new(),
    )
    .unwrap();
    for e in evs {
        m.push(e);
    }
    let v = m.view();
    assert!(v.cycles > 50, "{v:?}");
    assert_eq!(v.sync_losses, 0, "{v:?}");
}
