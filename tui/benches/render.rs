//! Frame render time of every screen on ratatui's TestBackend at 120x40,
//! and the memory bound of the live-data history, printed once.
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use obdkit::app::App;
use obdkit::history::{DEFAULT_CAPACITY, History, Sample};
use obdkit::ui::live::MAX_SERIES;
use obdkit::worker::Event;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

fn app() -> App {
    let mut app = common::screen::connected_app();
    app.apply(Event::Dtcs(Ok(common::dtcs()), Ok(common::freeze())));
    app.apply(Event::Mode06(Ok(common::mode06())));
    app.apply(Event::Misfire(Ok(common::misfire())));
    // A full history: DEFAULT_CAPACITY samples of two series.
    for i in 0..DEFAULT_CAPACITY {
        let (rpm, coolant) = (800.0 + (i % 37) as f64 * 10.0, 60.0 + i as f64 * 0.05);
        app.apply(common::screen::rpm_and_coolant(
            i as f64 * 0.1,
            rpm,
            coolant,
            10.0,
        ));
    }
    app
}

fn bench(c: &mut Criterion) {
    let mut history = History::new(DEFAULT_CAPACITY);
    for i in 0..36_000 {
        history.push((i as f64, 0.0));
    }
    println!(
        "live history bound: {} samples x {} bytes = {} bytes per series (heap now {}), at most {} series = {} bytes",
        DEFAULT_CAPACITY,
        core::mem::size_of::<Sample>(),
        DEFAULT_CAPACITY * core::mem::size_of::<Sample>(),
        history.heap_bytes(),
        MAX_SERIES,
        MAX_SERIES * DEFAULT_CAPACITY * core::mem::size_of::<Sample>()
    );
    let mut app = app();
    let mut term = Terminal::new(TestBackend::new(120, 40)).unwrap();
    let mut g = c.benchmark_group("render_120x40");
    for (key, name) in [
        ('1', "connect"),
        ('2', "overview"),
        ('3', "trouble_codes"),
        ('4', "live_full_history"),
        ('5', "mode06"),
        ('6', "misfire"),
    ] {
        app.handle_key(KeyEvent::new(KeyCode::Char(key), KeyModifiers::NONE));
        g.bench_function(name, |b| {
            b.iter(|| {
                term.draw(|f| app.render(f)).unwrap();
                black_box(term.backend().buffer().area);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
