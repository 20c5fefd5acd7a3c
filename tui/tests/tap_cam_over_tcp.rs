//! The dongle's `OBKT` tap with its cam line, end to end into the TUI: the virtual dongle
//! (`devices::emulator`, what `obdkit emulate --tcp` serves) on 127.0.0.1 streams crank
//! teeth and cam edges of the simulated `misfire3` car; the TUI's tap source
//! (`FeedSpec::Tap`, opened by the worker as `--misfire-tap HOST:PORT` does) parses them and
//! its host monitor finds the 720-degree phase from the `C` lines; the Misfire screen names
//! cylinder 3.
//!
//! The car runs on a clock five times faster than the wall clock (`Fast` below), so the 75 s
//! of driving the monitor needs (learning the healthy engine over the first 60 s, then
//! cylinder 3's misfire ramping up from 60 s) take about 15 s of test time. The car, the
//! dongle's interpreter and its TCP server are the real ones; only the car's clock is
//! scaled, so the tap streams five times more lines per second than a real engine would
//! (about 5 000 lines a second at 1600 rpm), which the host must and does keep up with.
#![allow(missing_docs)]

mod common;

use std::sync::Arc;
use std::time::{Duration, Instant};

use devices::emulator::{VirtualDongle, spawn_tcp_dongle};
use ecu_sim::{Clock, Protocol, Scenario, SimVehicle};
use obdkit::app::{App, Tab};
use obdkit::device::list::fixed_choices;
use obdkit::misfire_live::source::FeedSpec;
use obdkit::vehicle::{CodeState, MisfireView};
use obdkit::worker::{Event, Request, Worker};

/// Five times real time. (Faster, a pause of the loaded test machine's dongle thread of a
/// few hundred ms is seconds on the car's clock: the emulator then starts a fresh stream,
/// `devices::emulator::sim_tap::STREAM_GAP`, and the host rightly sees an engine stop.)
const SPEED: u64 = 5;

/// A clock that runs [`SPEED`] times faster than the wall clock and sleeps for real.
struct Fast {
    origin: Instant,
}

impl Clock for Fast {
    fn now(&self) -> obd_wire::Instant {
        obd_wire::Instant(self.origin.elapsed().as_micros() as u64 * SPEED)
    }
    fn wait_until(&self, deadline: obd_wire::Instant) {
        let now = self.now();
        if deadline.0 > now.0 {
            std::thread::sleep(Duration::from_micros((deadline.0 - now.0) / SPEED));
        }
    }
}

#[test]
fn the_dongle_tap_with_its_cam_line_gives_the_misfire_screen_phase_and_cylinder_3() {
    let car = SimVehicle::with_clock(
        Protocol::Can11_500,
        Scenario::Misfire3,
        3,
        Arc::new(Fast {
            origin: Instant::now(),
        }),
    );
    // No serial byte time: a WiFi dongle's TCP link.
    let server =
        spawn_tcp_dongle("127.0.0.1:0", VirtualDongle::on_vehicle(car, 0)).expect("bind 127.0.0.1");
    let port = server.addr.expect("tcp").port();

    let w = Worker::spawn(Box::new(|_spec: &obdkit::device::Target| {
        Err(obdkit::device::DeviceError::Open(
            "no OBD device in this test: the tap alone".into(),
        ))
    }));
    let mut app = App::new(fixed_choices(), None);
    w.send(Request::OpenMisfire(
        FeedSpec::tap(&format!("127.0.0.1:{port}")).unwrap(),
    ));
    for r in app.select(Tab::Misfire) {
        w.send(r);
    }
    let named = |v: &MisfireView| {
        v.limiting_probability.get(2).is_some_and(|p| *p > 0.5)
            && v.misfire_counts.get(2).is_some_and(|m| *m >= 15)
    };
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut last: Option<MisfireView> = None;
    let mut first_phased: Option<u64> = None;
    while Instant::now() < deadline && !last.as_ref().is_some_and(named) {
        w.send(Request::Misfire);
        let t = Instant::now() + Duration::from_millis(200);
        while Instant::now() < t {
            if let Some(ev) = w.recv_timeout(Duration::from_millis(20)) {
                if let Event::Misfire(Ok(v)) = &ev {
                    if first_phased.is_none()
                        && !v.status.contains("no phase")
                        && !v.status.contains("searching")
                        && !v.status.contains("waiting")
                    {
                        first_phased = Some(v.cycles);
                    }
                    last = Some(v.clone());
                }
                app.apply(ev);
            }
        }
    }
    let v = last.expect("no misfire view from the tap");
    let text = common::screen::lines(&app, 120, 40).join("\n");
    common::capture_text("misfire-live-tap", &text);
    eprintln!(
        "{text}\nfirst phased view at cycle {first_phased:?}; sync losses {}; warnings {:?}; driving cycle {:?}",
        v.sync_losses,
        v.warnings,
        v.regulation.as_ref().map(|r| r.trip)
    );
    assert!(v.source.contains("dongle crank tap"), "{}", v.source);
    // Phase came from the tap's cam line: the monitor runs (no "no phase").
    assert!(v.status.starts_with("running"), "{}", v.status);
    assert!(!text.contains("no phase"), "{text}");
    assert!(first_phased.is_some_and(|c| c < 50), "{first_phased:?}");
    // The tap kept up well enough. (On a loaded machine the emulator's car stalls for a few
    // hundred ms where it builds the engine model of a new operating point, about 46 s into
    // the drive; at five times real speed that is a pause of over 2 s on the car's clock,
    // after which the emulator starts a fresh stream: the host sees no teeth for more than
    // 2 s and then teeth again, and rightly counts a new driving cycle. So the driving cycle
    // is not asserted here; `host::tests` check the rule itself on a virtual clock.)
    assert!(v.sync_losses <= 20, "{}", v.sync_losses);
    assert!(
        v.warnings.iter().all(|w| !w.contains("source error")),
        "{v:?}"
    );
    // Cylinder 3 is named on screen, and only it.
    assert!(named(&v), "{v:?}");
    assert!(text.contains("cylinder 3 misfires"), "{text}");
    for c in [1, 2, 4] {
        assert!(!text.contains(&format!("cylinder {c} misfires")), "{text}");
    }
    // Never confirmed in one driving cycle; the screen says confirmation needs the next one.
    assert!(!text.contains("P0303 confirmed"), "{text}");
    assert!(
        v.regulation
            .as_ref()
            .unwrap()
            .cylinders
            .iter()
            .all(|c| c.code != CodeState::Confirmed)
    );
    assert!(text.contains("next driving cycle"), "{text}");
    let (best, _) = v
        .misfire_counts
        .iter()
        .enumerate()
        .max_by_key(|(_, m)| **m)
        .unwrap();
    assert_eq!(best, 2, "{:?}", v.misfire_counts);
    w.shutdown();
    server.stop().expect("stop");
}
