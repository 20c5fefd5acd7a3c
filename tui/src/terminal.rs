//! The terminal loop: crossterm input, ratatui drawing, the worker's events, ~20 frames per
//! second at most; resizing redraws on the next frame.

use std::io;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crossterm::event::{self, Event as TermEvent, KeyEventKind};

use crate::app::App;
use crate::device::{self, Target};
use crate::misfire_live::source::FeedSpec;
use crate::worker::{Request, Worker};

/// How long the loop waits for a key before drawing again.
pub const FRAME: Duration = Duration::from_millis(50);

/// Run the terminal UI until the user quits (or Ctrl-C: [`crate::interrupt::requested`] is
/// then set and the binary exits 130); connect to `start` first if given, and record
/// the session to `record` if given.
/// A Misfire screen source given on the command line (`--misfire-file`, `--misfire-tap`) is
/// opened at start and the Misfire screen shown.
pub fn run(
    start: Option<Target>,
    record: Option<PathBuf>,
    misfire: Option<FeedSpec>,
) -> io::Result<()> {
    let (choices, note) = device::list::all_choices();
    let mut app = App::new(choices, note);
    let worker = Worker::spawn(Box::new(device::open::opener(record)));
    if let Some(spec) = start {
        for r in app.start_with(spec) {
            worker.send(r);
        }
    }
    if let Some(feed) = misfire {
        worker.send(Request::OpenMisfire(feed));
        for r in app.select(crate::app::Tab::Misfire) {
            worker.send(r);
        }
    }
    let mut terminal = ratatui::try_init()?;
    crate::interrupt::set_terminal_active(true);
    let result = (|| -> io::Result<()> {
        loop {
            for ev in worker.poll() {
                for r in app.apply(ev) {
                    worker.send(r);
                }
            }
            for r in app.tick(Instant::now()) {
                worker.send(r);
            }
            terminal.draw(|f| app.render(f))?;
            if app.quit || crate::interrupt::requested() {
                return Ok(());
            }
            if event::poll(FRAME)? {
                match event::read()? {
                    TermEvent::Key(k) if k.kind == KeyEventKind::Press => {
                        for r in app.handle_key(k) {
                            worker.send(r);
                        }
                    }
                    _ => {}
                }
            }
            if app.quit {
                return Ok(());
            }
        }
    })();
    ratatui::restore();
    crate::interrupt::set_terminal_active(false);
    worker.shutdown();
    result
}
