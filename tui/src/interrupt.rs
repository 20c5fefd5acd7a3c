//! Ctrl-C (SIGINT): obdkit ends with exit code 130 (the shell's 128 + signal 2) rather than
//! being killed mid-line or reporting success. [`install`] starts a thread that waits for the
//! signal (signal-hook's iterator, no handler code of ours runs in signal context) and sets a
//! flag; the `live` loop and the terminal UI poll [`requested`] and stop cleanly, a command
//! that does not poll is ended by that thread with exit code 130 after a grace period.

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

/// Start waiting for SIGINT. On it: the flag is set; a process that does not poll is ended
/// at once with exit code 130, one that polls after [`GRACE`] if it has not stopped yet.
/// Returns `false` if the signal could not be hooked (the default action, termination by
/// the signal, stays).
pub fn install() -> bool {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([signal_hook::consts::SIGINT]) else {
        return false;
    };
    std::thread::Builder::new()
        .name("obdkit-sigint".into())
        .spawn(move || {
            if signals.forever().next().is_some() {
                request();
                if POLLED.load(Ordering::Relaxed) {
                    std::thread::sleep(GRACE);
                }
                eprintln!("obdkit: interrupted");
                std::process::exit(crate::exit::Exit::Interrupted.code());
            }
        })
        .is_ok()
}
