//! Checked output for the headless commands: the first failed write (a closed pipe, EPIPE,
//! as from `| head -2`; a full disk, ENOSPC, as from `> /dev/full`) is kept, every later
//! write fails at once without touching the stream, and the command stops with
//! [`crate::exit::Exit::Output`] and a message on stderr instead of reporting success.
//!
//! The Rust runtime ignores SIGPIPE, so a write to a closed pipe returns EPIPE rather than
//! killing the process; `println!` would panic on it. Data output therefore goes through
//! [`Checked`], never through `println!`.

use core::fmt;
use std::io::{self, Write};

/// A writer that remembers its first error and refuses every write after it.
pub struct Checked<'a> {
    inner: &'a mut dyn Write,
    error: Option<io::ErrorKind>,
    message: Option<String>,
}

impl<'a> Checked<'a> {
    /// Wrap `inner`.
    pub fn new(inner: &'a mut dyn Write) -> Self {
        Checked {
            inner,
            error: None,
            message: None,
        }
    }

    /// The first write error, if any, in words.
    pub fn failure(&self) -> Option<OutputError> {
        self.message.as_ref().map(|m| OutputError {
            kind: self.error.unwrap_or(io::ErrorKind::Other),
            message: m.clone(),
        })
    }

    /// Whether a write has failed.
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    fn latch(&mut self, e: io::Error) -> io::Error {
        if self.error.is_none() {
            self.error = Some(e.kind());
            self.message = Some(e.to_string());
        }
        e
    }

    fn refused(&self) -> io::Error {
        io::Error::new(
            self.error.unwrap_or(io::ErrorKind::Other),
            "an earlier write to this output failed",
        )
    }
}

impl Write for Checked<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.failed() {
            return Err(self.refused());
        }
        match self.inner.write(buf) {
            // A writer that accepts nothing of a non-empty buffer is as good as full.
            Ok(0) if !buf.is_empty() => Err(self.latch(io::ErrorKind::WriteZero.into())),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Err(e),
            Err(e) => Err(self.latch(e)),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        if self.failed() {
            return Err(self.refused());
        }
        self.inner.flush().map_err(|e| self.latch(e))
    }
}

/// The output could not be written: what the operating system said.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputError {
    /// The I/O error kind (`BrokenPipe`, `StorageFull`, ...).
    pub kind: io::ErrorKind,
    /// The operating system's message.
    pub message: String,
}

impl OutputError {
    /// From an I/O error.
    pub fn from_io(e: &io::Error) -> Self {
        OutputError {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let why = match self.kind {
            io::ErrorKind::BrokenPipe => "the reader closed the pipe",
            io::ErrorKind::StorageFull => "the disk is full",
            _ => "the write failed",
        };
        write!(
            f,
            "cannot write the output: {why} ({}); stopped",
            self.message
        )
    }
}

impl std::error::Error for OutputError {}

/// Write all of `text` to standard output and flush it, as an [`OutputError`] on failure
/// (the misfire commands' reports).
pub fn stdout_all(text: &str) -> Result<(), OutputError> {
    let stdout = io::stdout();
    let mut lock = stdout.lock();
    lock.write_all(text.as_bytes())
        .and_then(|()| lock.flush())
        .map_err(|e| OutputError::from_io(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accepts `room` bytes, then fails every write with `kind`.
    struct Full {
        room: usize,
        kind: io::ErrorKind,
        calls: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.calls += 1;
            if self.room == 0 {
                return Err(self.kind.into());
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_first_error_is_kept_and_later_writes_do_not_reach_the_stream() {
        let mut full = Full {
            room: 4,
            kind: io::ErrorKind::BrokenPipe,
            calls: 0,
        };
        let mut c = Checked::new(&mut full);
        assert!(writeln!(c, "abc").is_ok());
        assert!(!c.failed());
        assert!(writeln!(c, "def").is_err());
        assert!(c.failed());
        assert!(writeln!(c, "ghi").is_err());
        assert!(c.flush().is_err());
        let f = c.failure().unwrap();
        assert_eq!(f.kind, io::ErrorKind::BrokenPipe);
        assert!(f.to_string().contains("closed the pipe"), "{f}");
        drop(c);
        // abc\n, then one refused write; "ghi" never reached the stream.
        assert_eq!(full.calls, 2);
    }

    #[test]
    fn a_writer_that_takes_nothing_is_an_error() {
        struct Zero;
        impl Write for Zero {
            fn write(&mut self, _: &[u8]) -> io::Result<usize> {
                Ok(0)
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let mut z = Zero;
        let mut c = Checked::new(&mut z);
        assert!(write!(c, "x").is_err());
        assert_eq!(c.failure().unwrap().kind, io::ErrorKind::WriteZero);
    }
}
