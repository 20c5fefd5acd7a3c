//! The TUI on ratatui's TestBackend: an app connected to the scripted data, live reads of
//! it, and the text a frame draws.

use obdkit::app::App;
use obdkit::device::list::fixed_choices;
use obdkit::units::Unit;
use obdkit::worker::Event;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

/// The text lines of one frame of `app` drawn at `w` x `h`.
pub fn lines(app: &App, w: u16, h: u16) -> Vec<String> {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| app.render(f)).unwrap();
    let buf = t.backend().buffer().clone();
    (0..h)
        .map(|y| (0..w).map(|x| buf[(x, y)].symbol()).collect())
        .collect()
}

/// [`lines`] with each line's trailing blanks trimmed.
pub fn trimmed_lines(app: &App, w: u16, h: u16) -> Vec<String> {
    lines(app, w, h)
        .into_iter()
        .map(|l| l.trim_end().to_string())
        .collect()
}

/// An app started on `sim` that has heard the scripted identity and overview.
pub fn connected_app() -> App {
    let mut app = App::new(fixed_choices(), None);
    app.start_with("sim".parse().unwrap());
    app.apply(Event::Progress("opening sim:misfire3".into()));
    app.apply(Event::Connected(super::identity()));
    app.apply(Event::Overview(Ok(super::overview())));
    app
}

/// A live read at `at` s of engine speed `rpm` and coolant temperature `coolant`, reads
/// coming at `rate_hz`.
pub fn rpm_and_coolant(at: f64, rpm: f64, coolant: f64, rate_hz: f64) -> Event {
    Event::Live {
        at,
        values: Ok(vec![
            super::value(0x0C, "Engine speed", rpm, Unit::Rpm),
            super::value(0x05, "Coolant temperature", coolant, Unit::Celsius),
        ]),
        rate_hz,
    }
}
