//! Snapshot tests of every screen on ratatui's TestBackend: render, then compare the buffer's
//! text lines. Set OBDKIT_WRITE_CAPTURES=1 to also write them to docs/captures/ for the
//! mechanics' guide.
#![allow(missing_docs)]

mod common;
use common::capture;
use common::screen::{connected_app, rpm_and_coolant, trimmed_lines as lines};

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use obdkit::app::{App, Tab};
use obdkit::device::list::fixed_choices;
use obdkit::vehicle::VehicleError;
use obdkit::worker::{Event, Request};

fn has(l: &[String], needle: &str) -> bool {
    l.iter().any(|x| x.contains(needle))
}

fn assert_has(l: &[String], needles: &[&str]) {
    for n in needles {
        assert!(has(l, n), "missing {n:?} in screen:\n{}", l.join("\n"));
    }
}

fn key(c: char) -> KeyEvent {
    KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
}

fn code(c: KeyCode) -> KeyEvent {
    KeyEvent::new(c, KeyModifiers::NONE)
}

#[test]
fn connect_screen_idle() {
    let app = App::new(fixed_choices(), None);
    let l = lines(&app, 100, 20);
    capture("connect-idle", &l);
    assert_eq!(
        l[0],
        " 1 Connect | 2 Overview | 3 Trouble codes | 4 Live data | 5 Mode 06 | 6 Misfire | 7 Modules"
    );
    let slcan = format!(
        "SLCAN USB-CAN stick ({})",
        obdkit::device::list::usual_serial_path(true)
    );
    let kkl = format!(
        "K-line KKL cable ({})",
        obdkit::device::list::usual_serial_path(false)
    );
    let mut want = vec![
        "> WiFi ELM327 (TCP 192.168.0.10:35000)",
        slcan.as_str(),
        kkl.as_str(),
        "Built-in simulator (misfire3",
        "Choose the adapter and press Enter.",
        " not connected  ? help  q quit",
    ];
    if cfg!(target_os = "linux") {
        want.push("SocketCAN can0");
    }
    assert_has(&l, &want);
}

#[test]
fn connect_screen_failure_explains() {
    let mut app = App::new(fixed_choices(), None);
    app.start_with("sim".parse().unwrap());
    app.apply(Event::ConnectFailed(
        "no ECU answered (NO DATA). Is the ignition on and the adapter plugged into the OBD socket?".into(),
    ));
    let l = lines(&app, 100, 20);
    capture("connect-car-off", &l);
    assert_has(
        &l,
        &[
            "Connection failed",
            "switch the ignition on",
            "push the plug fully into the OBD socket",
        ],
    );
}

#[test]
fn connect_screen_connected_shows_identity_and_battery() {
    let app = connected_app();
    let l = lines(&app, 100, 20);
    capture("connect-connected", &l);
    assert_has(
        &l,
        &[
            "Connected",
            "Adapter:  ELM327 v1.5",
            "Protocol: ISO 15765-4 CAN 11/500",
            "Battery:  12.6 V",
            "connected sim:misfire3 (ISO 15765-4 CAN 11/500)",
        ],
    );
}

#[test]
fn connect_screen_typed_device_string() {
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(key('e'));
    for c in "slcan".chars() {
        app.handle_key(key(c));
    }
    // `q` while typing is text, not quit.
    app.handle_key(key('q'));
    assert!(!app.quit);
    let r = app.handle_key(code(KeyCode::Enter));
    assert!(r.is_empty());
    let l = lines(&app, 100, 20);
    assert_has(&l, &["> slcanq_", "unknown device kind \"slcanq\""]);
    for _ in 0..1 {
        app.handle_key(code(KeyCode::Backspace));
    }
    for c in ":/dev/ttyACM0".chars() {
        app.handle_key(key(c));
    }
    let r = app.handle_key(code(KeyCode::Enter));
    assert!(matches!(&r[..], [Request::Connect(s)] if s.to_string() == "slcan:/dev/ttyACM0"));
}

#[test]
fn overview_screen() {
    let mut app = connected_app();
    app.handle_key(key('2'));
    assert_eq!(app.tab, Tab::Overview);
    let l = lines(&app, 100, 20);
    capture("overview", &l);
    assert_has(
        &l,
        &[
            "VIN        1HGCM82633A004352",
            "ECUs       7E8 (ECM-EngineControl), 7E9",
            "MIL        ON  (check engine lamp lit)",
            "DTCs       1 confirmed",
            "Misfire",
            "complete",
            "NOT READY",
            "not on this car",
            // The VIN decoded offline, and the inspection verdict under the EPA rules.
            "Honda, United States, model year 2003, check digit valid",
            "Inspection would FAIL: MIL commanded on with 1 stored code(s)",
        ],
    );
}

#[test]
fn screens_say_not_connected() {
    let mut app = App::new(fixed_choices(), None);
    for c in ['2', '3', '4', '5', '6'] {
        assert!(app.handle_key(key(c)).is_empty());
        let l = lines(&app, 80, 12);
        assert_has(&l, &["Not connected.", "Press 1 for the Connect screen"]);
    }
}

#[test]
fn dtc_screen_with_freeze_frame() {
    let mut app = connected_app();
    let r = app.handle_key(key('3'));
    assert!(matches!(&r[..], [Request::Dtcs]));
    app.apply(Event::Dtcs(Ok(common::dtcs()), Ok(common::freeze())));
    let l = lines(&app, 110, 16);
    capture("trouble-codes", &l);
    assert_has(
        &l,
        &[
            "Trouble codes - 2 on 2 ECUs",
            "7E8  stored    P0303  Cylinder 3 misfire detected",
            "7E8  pending   P0171  (no description)",
            "ECU 7E8, frame 0, stored by P0303",
            "Engine speed",
            "812.0 rpm",
        ],
    );
}

#[test]
fn clearing_needs_the_typed_word() {
    let mut app = connected_app();
    app.handle_key(key('3'));
    app.apply(Event::Dtcs(Ok(common::dtcs()), Ok(common::freeze())));
    app.handle_key(key('c'));
    let l = lines(&app, 110, 24);
    capture("clear-confirm", &l);
    assert_has(
        &l,
        &[
            "ERASES the freeze frames",
            "RESETS every readiness monitor",
            "ENGINE OFF",
            "type CLEAR",
        ],
    );
    // "yes" is not enough; q is typed, not quit.
    for c in "yesq".chars() {
        assert!(app.handle_key(key(c)).is_empty());
    }
    assert!(app.handle_key(code(KeyCode::Enter)).is_empty());
    assert!(!app.quit);
    assert_has(&lines(&app, 110, 24), &["Not cleared: type exactly CLEAR"]);
    for c in "CLEAR".chars() {
        app.handle_key(key(c));
    }
    let r = app.handle_key(code(KeyCode::Enter));
    assert!(matches!(&r[..], [Request::Clear(_)]));
    let follow = app.apply(Event::Cleared(Ok(())));
    assert!(matches!(&follow[..], [Request::Dtcs, Request::Overview]));
    // Esc cancels a started dialog without a request.
    app.apply(Event::Dtcs(Ok(common::dtcs()), Ok(common::freeze())));
    app.handle_key(key('c'));
    assert!(app.handle_key(code(KeyCode::Esc)).is_empty());
    assert!(!has(&lines(&app, 110, 24), "type CLEAR"));
}

#[test]
fn live_screen_values_gauges_chart() {
    let mut app = connected_app();
    app.apply(Event::SupportedPids(Ok(vec![
        obdkit::pid::Pid(0x00),
        obdkit::pid::Pid(0x05),
        obdkit::pid::Pid(0x0C),
        obdkit::pid::Pid(0x0D),
    ])));
    app.handle_key(key('4'));
    let r = app.handle_key(key('s'));
    assert!(matches!(&r[..], [Request::StartLive { pids, .. }] if pids.len() == 2));
    // `f`: fast mode restarts the reads with no wait between them, `f` again goes back.
    let r = app.handle_key(key('f'));
    assert!(
        matches!(&r[..], [Request::StartLive { interval, .. }] if interval.is_zero()),
        "{r:?}"
    );
    assert!(has(
        &lines(&app, 120, 36),
        "fast: as fast as the link answers"
    ));
    let r = app.handle_key(key('f'));
    assert!(
        matches!(&r[..], [Request::StartLive { interval, .. }] if interval.as_millis() == 250),
        "{r:?}"
    );
    for i in 0..40 {
        let rpm = 800.0 + (i % 10) as f64 * 20.0;
        app.apply(rpm_and_coolant(i as f64 * 0.25, rpm, 90.0, 4.0));
    }
    let l = lines(&app, 120, 36);
    capture("live", &l);
    assert_has(
        &l,
        &[
            "[x] 05 Engine coolant temperature",
            "[x] 0C Engine speed",
            "[ ] 0D Vehicle speed",
            "Refresh: 4.0 reads/s",
            "Units: metric",
            "Engine speed over time (rpm)",
            "Coolant temperature trend",
            "90.0 °C",
        ],
    );
    app.handle_key(key('u'));
    let l = lines(&app, 120, 36);
    assert_has(&l, &["Units: imperial", "194.0 °F"]);
    // x exports the history as CSV, in the units shown.
    let dir = std::env::temp_dir().join(format!("obdkit-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    app.live.export_dir = dir.clone();
    app.handle_key(key('x'));
    assert_has(&lines(&app, 120, 36), &["saved "]);
    let file = std::fs::read_dir(&dir)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let csv = std::fs::read_to_string(&file).unwrap();
    assert!(
        csv.starts_with("t_s,Engine speed (rpm),Coolant temperature (°F)\n0.000,800,194\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 41);
    app.handle_key(key('g'));
    let svg = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "svg"))
        .unwrap();
    let svg = std::fs::read_to_string(svg).unwrap();
    assert_eq!(svg.matches("<polyline").count(), 2);
    std::fs::remove_dir_all(dir).unwrap();
    // A failed read shows the error, not a frozen value table.
    app.apply(Event::Live {
        at: 11.0,
        values: Err(VehicleError::Adapter("port closed".into())),
        rate_hz: 4.0,
    });
    assert_has(&lines(&app, 120, 36), &["adapter error: port closed"]);
}

#[test]
fn mode06_screen_pass_fail_and_misfire_counts() {
    let mut app = connected_app();
    let r = app.handle_key(key('5'));
    assert!(matches!(&r[..], [Request::Mode06]));
    app.apply(Event::Mode06(Ok(common::mode06())));
    let l = lines(&app, 110, 20);
    capture("mode06", &l);
    assert_has(
        &l,
        &[
            "4 tests, 1 failed",
            "FAIL",
            "pass",
            "Misfire counts per cylinder",
        ],
    );
    let row3 = l.iter().find(|x| x.contains("│       3 ")).cloned();
    assert!(row3.is_some_and(|r| r.contains("41")), "{}", l.join("\n"));
}

#[test]
fn misfire_screen_verdict_bars_matrix_chart() {
    let mut app = connected_app();
    let r = app.handle_key(key('6'));
    assert!(matches!(&r[..], [Request::Mode06, Request::Misfire]));
    app.apply(Event::Misfire(Ok(common::misfire())));
    let l = lines(&app, 120, 36);
    capture("misfire", &l);
    assert_has(
        &l,
        &[
            "cylinder 3 misfires in 31.0 % of its combustions (P0303).",
            "(decided by: regulation)",
            "early warning: cylinder 3 CUSUM alarm at cycle 412",
            "engine cycles: 2000",
            "threshold 0.40",
            "0.645",
            "31.0%",
            "Transition counts F",
            "Convergence of pi over engine cycles",
        ],
    );
    let cyl3 = l.iter().find(|x| x.contains("0.645")).unwrap();
    assert!(cyl3.contains("37"), "ECU count beside estimate: {cyl3}");
}

/// The regulation view beside pi, readable in 80x24: open windows, code, CUSUM, MIL, gate.
#[test]
fn misfire_screen_regulation_view_in_80x24() {
    let mut app = connected_app();
    app.handle_key(key('6'));
    app.apply(Event::Misfire(Ok(common::misfire())));
    let l = lines(&app, 80, 24);
    capture("misfire-80x24", &l);
    assert_has(
        &l,
        &[
            "cylinder 3 misfires in 31.0 % of its combustions (P0303).",
            "regulation: P0303 pending; MIL blinking; counting",
            "windows 50/200 and 500/1000 rev",
            "200 rev",
            "1000 rev",
            "CUSUM",
            " q quit",
        ],
    );
    let cyl3 = l.iter().find(|x| x.starts_with("│3   ")).unwrap();
    for cell in [
        "0.645",
        "155",
        "7 28.0%",
        "140 28.0%",
        "P0303 pending",
        "alarm",
        "37",
    ] {
        assert!(cyl3.contains(cell), "{cell} not in {cyl3}");
    }
    let cyl1 = l.iter().find(|x| x.starts_with("│1   ")).unwrap();
    assert!(cyl1.contains("0 0.0%") && cyl1.contains(" ok "), "{cyl1}");
    // The gate in words when events are not counted.
    let mut v = common::misfire();
    v.regulation.as_mut().unwrap().gate = "counting suspended: rough road".into();
    app.apply(Event::Misfire(Ok(v)));
    assert_has(&lines(&app, 80, 24), &["counting suspended: rough road"]);
}

#[test]
fn misfire_screen_healthy_and_unavailable() {
    let mut app = connected_app();
    app.handle_key(key('6'));
    let mut v = common::misfire();
    v.limiting_probability = vec![0.25, 0.26, 0.24, 0.25];
    v.warnings.clear();
    v.verdict = Some(Box::new(obdkit::vehicle::VerdictView {
        suspects: Vec::new(),
        decided_by: "nothing".into(),
        words: "no misfiring or weak cylinder found.".into(),
    }));
    app.apply(Event::Misfire(Ok(v.clone())));
    assert_has(
        &lines(&app, 120, 36),
        &["no misfiring or weak cylinder found."],
    );
    // A recording without the verdict (older format) shows the thesis's threshold rule.
    v.verdict = None;
    app.apply(Event::Misfire(Ok(v)));
    assert_has(
        &lines(&app, 120, 36),
        &["no misfire detected: highest is cylinder 2 at 0.26, below the threshold 0.40"],
    );
    app.apply(Event::Misfire(Err(VehicleError::NotAvailable(
        "no crank tap on an ELM327".into(),
    ))));
    let l = lines(&app, 120, 20);
    capture("misfire-unavailable", &l);
    assert_has(
        &l,
        &["not available with this device: no crank tap", "crank"],
    );
}

#[test]
fn help_overlay_and_navigation() {
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(key('?'));
    let l = lines(&app, 100, 30);
    capture("help", &l);
    assert_has(
        &l,
        &[
            "Help",
            "1-7",
            "Tab / Shift-Tab",
            "q",
            "Enter",
            "connect to the chosen device",
        ],
    );
    // q closes the overlay, it does not quit.
    app.handle_key(key('q'));
    assert!(!app.quit && !app.help);
    app.handle_key(code(KeyCode::Tab));
    assert_eq!(app.tab, Tab::Overview);
    app.handle_key(code(KeyCode::BackTab));
    app.handle_key(code(KeyCode::BackTab));
    assert_eq!(app.tab, Tab::Modules);
    app.handle_key(code(KeyCode::BackTab));
    assert_eq!(app.tab, Tab::Misfire);
    app.handle_key(key('q'));
    assert!(app.quit);
}

#[test]
fn busy_and_stuck_adapter_in_status_line() {
    let mut app = connected_app();
    let t0 = std::time::Instant::now();
    app.tick(t0);
    app.apply(Event::Busy("reading trouble codes"));
    assert_has(&lines(&app, 120, 10), &["reading trouble codes..."]);
    app.tick(t0 + std::time::Duration::from_secs(12));
    assert_has(
        &lines(&app, 120, 10),
        &["no answer for 12 s (reading trouble codes) - check the cable"],
    );
    app.apply(Event::Idle);
    assert!(!has(&lines(&app, 120, 10), "no answer"));
}

#[test]
fn every_screen_renders_at_tiny_and_large_sizes() {
    let mut app = connected_app();
    app.apply(Event::Dtcs(Ok(common::dtcs()), Ok(common::freeze())));
    app.apply(Event::Mode06(Ok(common::mode06())));
    app.apply(Event::Misfire(Ok(common::misfire())));
    app.apply(Event::Modules(Ok(modules_report())));
    for c in ['1', '2', '3', '4', '5', '6', '7'] {
        app.handle_key(key(c));
        for (w, h) in [(1, 1), (20, 5), (40, 12), (80, 24), (200, 60)] {
            let _ = lines(&app, w, h);
        }
    }
}

#[test]
fn misfire_screen_takes_ecu_counts_from_mode06() {
    let mut app = connected_app();
    app.apply(Event::Mode06(Ok(common::mode06())));
    let r = app.handle_key(key('6'));
    assert!(matches!(&r[..], [Request::Misfire]));
    let mut v = common::misfire();
    v.ecu_counts = vec![];
    app.apply(Event::Misfire(Ok(v)));
    let l = lines(&app, 120, 36);
    let row = |c: &str| {
        l.iter()
            .find(|x| x.starts_with(&format!("│{c}   ")))
            .cloned()
            .unwrap()
    };
    assert!(
        row("3").trim_end_matches('│').trim_end().ends_with("37"),
        "{}",
        l.join("\n")
    );
    assert!(
        row("1").trim_end_matches('│').trim_end().ends_with(" 0"),
        "{}",
        l.join("\n")
    );
    assert!(
        row("2").trim_end_matches('│').trim_end().ends_with("-"),
        "{}",
        l.join("\n")
    );
}

/// The simulator row: Left / Right pick the protocol (all seven, wrapping), `s` the
/// scenario; Enter connects to exactly that car; `e` fills in its device string.
#[test]
fn connect_screen_simulator_protocol_and_scenario() {
    use obdkit::device::Target;
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(code(KeyCode::End));
    let l = lines(&app, 100, 24);
    assert_has(
        &l,
        &[
            "> Built-in simulator (misfire3, CAN 11/500)",
            "Protocol: < ISO 15765-4 (CAN 11/500) >",
            "Scenario: misfire3",
        ],
    );
    // Right goes through all seven protocols, the J1939 truck, and back.
    use obdkit::device::sim_protocol::{ALL, SimProtocol};
    let mut seen = Vec::new();
    for _ in 0..8 {
        app.handle_key(code(KeyCode::Right));
        seen.push(app.connect.sim_protocol);
        if app.connect.sim_protocol == SimProtocol::J1939 {
            let truck = ["(misfire3, J1939 truck)", "< SAE J1939 (CAN 29/250) >"];
            assert_has(&lines(&app, 100, 24), &truck);
        }
    }
    let can11 = SimProtocol::Obd(ecu_sim::Protocol::Can11_500);
    assert_eq!(seen.last(), Some(&can11));
    assert!(ALL.iter().all(|p| seen.contains(p)), "{seen:?}");
    // Left twice: past the truck to the last OBD protocol.
    app.handle_key(code(KeyCode::Left));
    app.handle_key(code(KeyCode::Left));
    app.handle_key(key('s'));
    let l = lines(&app, 100, 24);
    capture("connect-sim-choice", &l);
    assert_has(
        &l,
        &[
            "Built-in simulator (lean, ISO 9141-2)",
            "Protocol: < ISO 9141-2 >",
            "Scenario: lean",
        ],
    );
    let r = app.handle_key(code(KeyCode::Enter));
    let want: Target = "sim:lean@iso9141".parse().unwrap();
    assert!(
        matches!(&r[..], [Request::Connect(t)] if *t == want),
        "{r:?}"
    );
    // `e` fills in the chosen row; the first character typed replaces it, Enter parses it.
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(key('e'));
    assert_has(
        &lines(&app, 100, 24),
        &["> elm327+tcp://192.168.0.10:35000_"],
    );
    for c in "sim:o2@kwp-fast".chars() {
        app.handle_key(key(c));
    }
    let r = app.handle_key(code(KeyCode::Enter));
    let want: Target = "sim:o2@kwp-fast".parse().unwrap();
    assert!(
        matches!(&r[..], [Request::Connect(t)] if *t == want),
        "{r:?}"
    );
    assert_eq!(app.connect.sim_scenario, ecu_sim::Scenario::O2);
    // A wrong protocol is explained, nothing is opened.
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(key('e'));
    for c in "sim:misfire3@j1850".chars() {
        app.handle_key(key(c));
    }
    assert!(app.handle_key(code(KeyCode::Enter)).is_empty());
    assert_has(&lines(&app, 120, 24), &["unknown protocol \"j1850\""]);
}

/// The misfire source on the Connect screen: `f` a tooth file, `t` the dongle tap, `c` the
/// device's crank; an error stays on the Connect screen in words, an opened source shows
/// screen 6.
#[test]
fn connect_screen_misfire_source() {
    use obdkit::misfire_live::source::FeedSpec;
    let mut app = App::new(fixed_choices(), None);
    assert_has(
        &lines(&app, 100, 24),
        &[
            "Misfire screen source",
            "f tooth file, t dongle tap, c device crank",
        ],
    );
    app.handle_key(key('f'));
    assert_has(&lines(&app, 100, 24), &["Tooth-event file (CSV)"]);
    for c in "/tmp/run.csv".chars() {
        app.handle_key(key(c));
    }
    let r = app.handle_key(code(KeyCode::Enter));
    assert!(
        matches!(&r[..], [Request::OpenMisfire(FeedSpec::File { path, speed })]
            if path.to_str() == Some("/tmp/run.csv") && *speed == 1.0),
        "{r:?}"
    );
    app.apply(Event::MisfireSource(Err(
        "/tmp/run.csv: No such file or directory".into(),
    )));
    assert_eq!(app.tab, Tab::Connect);
    assert_has(
        &lines(&app, 130, 24),
        &["did not open: /tmp/run.csv: No such file or directory"],
    );
    // The tap: the usual address is filled in; a bad one is explained under the field.
    app.handle_key(key('t'));
    assert_has(&lines(&app, 100, 24), &["> 192.168.0.10:35000_"]);
    for c in "dongle".chars() {
        app.handle_key(key(c));
    }
    assert!(app.handle_key(code(KeyCode::Enter)).is_empty());
    assert_has(&lines(&app, 100, 24), &["`dongle`: expected HOST:PORT"]);
    for c in ":35000".chars() {
        app.handle_key(key(c));
    }
    let r = app.handle_key(code(KeyCode::Enter));
    assert!(
        matches!(&r[..], [Request::OpenMisfire(FeedSpec::Tap { host, port: 35000 })] if host == "dongle"),
        "{r:?}"
    );
    // Opened: the Misfire screen is shown and asked for a view.
    let r = app.apply(Event::MisfireSource(Ok(Some(
        "dongle crank tap on dongle:35000".into(),
    ))));
    assert_eq!(app.tab, Tab::Misfire);
    assert!(matches!(&r[..], [Request::Misfire]), "{r:?}");
    app.handle_key(key('1'));
    assert_has(&lines(&app, 100, 24), &["dongle crank tap on dongle:35000"]);
    let r = app.handle_key(key('c'));
    assert!(
        matches!(&r[..], [Request::OpenMisfire(FeedSpec::Vehicle)]),
        "{r:?}"
    );
}

/// `r` scans the machine again (serial ports from /sys, SocketCAN interfaces); the cursor
/// stays on the device it was on.
#[test]
fn connect_screen_rescan_keeps_the_cursor() {
    let mut app = App::new(fixed_choices(), None);
    app.handle_key(code(KeyCode::End));
    app.handle_key(key('r'));
    let (now, _) = obdkit::device::list::all_choices();
    assert!(now.len() >= fixed_choices().len());
    let l = lines(&app, 100, 30);
    assert_has(&l, &["> Built-in simulator (misfire3", "WiFi ELM327"]);
}

#[test]
fn a_screen_chosen_while_connecting_reads_its_data_once_connected() {
    let mut app = App::new(fixed_choices(), None);
    app.start_with("sim".parse().unwrap());
    // The mechanic goes to the Trouble codes screen before the connection is up.
    assert!(app.handle_key(key('3')).is_empty(), "nothing to ask yet");
    let follow = app.apply(Event::Connected(common::identity()));
    assert!(
        follow.iter().any(|r| matches!(r, Request::Dtcs)),
        "the codes are read once connected: {follow:?}"
    );
    assert_eq!(app.tab, Tab::Dtc);
}

/// The all-modules scan of the simulated car (CAN 11-bit), as the worker hands it over.
fn modules_report() -> obd_uds::scan::ScanReport {
    let mut t = devices::sim::open_sim(
        ecu_sim::Protocol::Can11_500,
        ecu_sim::Scenario::Healthy,
        3,
        false,
    );
    obd_uds::scan::scan(&mut t)
}

#[test]
fn modules_screen_is_opt_in_and_shows_every_module() {
    let mut app = connected_app();
    // Opening the screen reads nothing: the scan starts only on `s`.
    assert!(app.handle_key(key('7')).is_empty());
    let l = lines(&app, 110, 30);
    assert_has(
        &l,
        &["Modules (read-only)", "Press s to scan", "Nothing is"],
    );
    let r = app.handle_key(key('s'));
    assert!(matches!(&r[..], [Request::Modules]));
    assert_has(&lines(&app, 110, 30), &["Reading from the vehicle"]);
    app.apply(Event::Modules(Ok(modules_report())));
    app.handle_key(code(KeyCode::Down));
    app.handle_key(code(KeyCode::Down));
    let l = lines(&app, 120, 30);
    capture("modules", &l);
    assert_has(
        &l,
        &[
            "5 found",
            "7E3",
            "ABS ESP",
            "SRS ACU",
            "BCM",
            "OBDK-ABS-2210",
            "C0035-1C",
            "confirmed",
            "Left front wheel speed sensor circuit",
            "failing now",
        ],
    );
    // The body module: its refused DIDs with the NRC in words.
    app.handle_key(code(KeyCode::Down));
    app.handle_key(code(KeyCode::Down));
    let l = lines(&app, 120, 30);
    assert_has(
        &l,
        &["request out of range (NRC 31)", "No trouble codes stored."],
    );
    // A failed scan says why and how to retry.
    app.apply(Event::Modules(Err(VehicleError::NotAvailable(
        "no adapter".into(),
    ))));
    assert_has(
        &lines(&app, 110, 20),
        &["no adapter", "Press r to try again"],
    );
}
