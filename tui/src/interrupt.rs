//! Ctrl-C (SIGINT, or the Windows console's Ctrl-C event): obdkit ends with exit code 130
//! (the shell's 128 + signal 2) rather than being killed mid-line or reporting success.
//! [`install`] starts a thread that waits for the signal (signal-hook's iterator on Unix, its
//! flag on other systems: no handler code of ours runs in signal context) and sets a flag;
//! the `live` loop and the terminal UI poll [`requested`] and stop cleanly, a command that
//! does not poll is ended by that thread with exit code 130 after a grace period, the
//! terminal given back first if the UI had it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static POLLED: AtomicBool = AtomicBool::new(false);

/// How long a command that polls [`requested`] has to stop by itself after Ctrl-C before the
/// signal thread ends the process.
pub const GRACE: Duration = Duration::from_secs(2);

/// Whether Ctrl-C has been pressed (SIGINT received).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Ask for an interruption as Ctrl-C would (the terminal UI's Ctrl-C key, tests).
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Say that this process polls [`requested`] and stops by itself (the signal thread then
/// waits [`GRACE`] before ending the process).
pub fn set_polled() {
    POLLED.store(true, Ordering::Relaxed);
}

/// Whether the terminal UI has the terminal (raw mode, alternate screen); the signal thread
/// then restores it before ending the process.
static TERMINAL: AtomicBool = AtomicBool::new(false);

/// Say that the terminal UI has taken the terminal (`true`) or given it back (`false`).
pub fn set_terminal_active(active: bool) {
    TERMINAL.store(active, Ordering::Relaxed);
}

/// What the signal thread does once Ctrl-C arrives: set the flag, wait [`GRACE`] for a
/// process that polls, give the terminal back if the UI still has it, and exit 130.
fn on_interrupt() -> ! {
    request();
    if POLLED.load(Ordering::Relaxed) {
        std::thread::sleep(GRACE);
    }
    if TERMINAL.load(Ordering::Relaxed) {
        ratatui::restore();
    }
    eprintln!("obdkit: interrupted");
    std::process::exit(crate::exit::Exit::Interrupted.code());
}

/// Start waiting for Ctrl-C (SIGINT on Unix; the console's Ctrl-C event, which the C runtime
/// delivers as SIGINT, on Windows). On it: the flag is set; a process that does not poll is
/// ended at once with exit code 130, one that polls after [`GRACE`] if it has not stopped yet.
/// Returns `false` if the signal could not be hooked (the default action, termination by
/// the signal, stays).
#[cfg(unix)]
pub fn install() -> bool {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([signal_hook::consts::SIGINT]) else {
        return false;
    };
    std::thread::Builder::new()
        .name("obdkit-sigint".into())
        .spawn(move || {
            if signals.forever().next().is_some() {
                on_interrupt();
            }
        })
        .is_ok()
}

/// Start waiting for Ctrl-C (SIGINT on Unix; the console's Ctrl-C event, which the C runtime
/// delivers as SIGINT, on Windows). On it: the flag is set; a process that does not poll is
/// ended at once with exit code 130, one that polls after [`GRACE`] if it has not stopped yet.
/// Returns `false` if the signal could not be hooked (the default action, termination by
/// the signal, stays).
#[cfg(not(unix))]
pub fn install() -> bool {
    use std::sync::Arc;
    // signal-hook's iterator needs Unix; its flag works everywhere. The handler only sets the
    // flag; this thread looks at it every 20 ms and does the rest outside signal context.
    let hit = Arc::new(AtomicBool::new(false));
    if signal_hook::flag::register(signal_hook::consts::SIGINT, hit.clone()).is_err() {
        return false;
    }
    std::thread::Builder::new()
        .name("obdkit-sigint".into())
        .spawn(move || {
            loop {
                if hit.load(Ordering::Relaxed) {
                    on_interrupt();
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        })
        .is_ok()
}
