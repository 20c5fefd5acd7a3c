//! Process exit codes of the `obdkit` binary, as documented in `obdkit --help`.

/// The exit status of an `obdkit` command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// 0: the command did what was asked.
    Ok = 0,
    /// 1: the vehicle or the adapter failed (no answer, car off, cable, unsupported device).
    Vehicle = 1,
    /// 2: the command line was wrong (clap's own usage errors also exit 2).
    Usage = 2,
    /// 3: refused for the car's safety (e.g. `dtc --clear` without `--yes`).
    Refused = 3,
    /// 4: a check found a fault: `obdkit inspect` says the car would fail (also `obdkit
    /// misfire analyze`'s "a cylinder is flagged").
    Fault = 4,
    /// 5: the output could not be written (a closed pipe, a full disk): the command stopped
    /// at the first failed write.
    Output = 5,
    /// 130: interrupted by Ctrl-C (SIGINT), the shell convention 128 + signal 2.
    Interrupted = 130,
}

impl Exit {
    /// The numeric process status.
    pub const fn code(self) -> i32 {
        self as i32
    }
}

/// The exit-code table printed at the end of `obdkit --help`.
pub const EXIT_CODES_HELP: &str = "Exit codes:
  0  ok
  1  vehicle or adapter error (no answer, car off, cable wrong, device not supported)
  2  usage error (bad option, bad device string, unknown PID)
  3  refused for safety (e.g. clearing codes without --yes)
  4  obdkit inspect: the car would fail; obdkit misfire analyze: a cylinder is flagged
  5  the output could not be written (closed pipe, disk full)
  130  interrupted (Ctrl-C)";
