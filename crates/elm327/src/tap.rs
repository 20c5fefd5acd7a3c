//! obdkit's own commands for the misfire tap, spoken over the same serial link as ELM327.
//!
//! # Why the `OBK` prefix
//! An ELM327 reads a line starting with `AT` as a command and every other line as hex
//! request bytes (`0-9`, `A-F`); STN11xx chips add the `ST` commands. A line starting with
//! `O` is neither: a genuine ELM327 or STN answers it `?`, so no existing app sends one and
//! no existing command can be mistaken for ours, nor ours for theirs. (`OK` is avoided as
//! it is a reply; `X` commands exist on some clones.)
//!
//! # Commands and replies (spaces in commands are ignored, as for AT commands)
//! - `OBKI`: identity, one line `OBDKIT TAP 1`.
//! - `OBKT`: stream the capture's edges in time order, one line each, until any character
//!   is received:
//!   - `T tttttttt nnnn`: a crank tooth: time in µs (low 32 bits, hex) and tooth index or
//!     running crank-edge counter (hex, wraps at 2^16).
//!   - `C tttttttt nnnn`: a cam (phase) edge, one per engine cycle: time in µs (low 32
//!     bits, hex, the same time base as the teeth) and a running cam-edge counter (hex,
//!     wraps at 2^16).
//!   - `I tttttttt c`: an igniter pulse of cylinder `c` (1-based, one hex digit), for boards
//!     that tap an igniter instead of a cam sensor.
//!
//!   All three lines are three space-separated fields with a one-letter tag. A host that
//!   knows only `T` lines skips `C` / `I` lines as it skips any line it does not parse (the
//!   echo, `BUFFER FULL`); a dongle that has no cam input never sends them, and the host's
//!   monitor then has no phase (status `NoPhase`) until it gets one from elsewhere.
//! - `OBKM`: the monitor's latest per-cylinder results, one line each, then the prompt
//!   (`NO DATA` when there are none): `M c pppp nnnnnnnn`: cylinder (1-based, hex digit),
//!   misfire probability in 1/10000 (hex), misfires counted (hex).
//!   After them, `V ssss d`: the monitor's one verdict (misfire::verdict): the named
//!   cylinders as a bit mask (hex, bit `c - 1`) and which view decided, one letter: `N`
//!   nothing, `R` regulation code, `C` continuous misfire, `K` counts, `E` early warning,
//!   `M` the Markov chain (a dongle that runs the chain alone decides with it).
//! - `OBKMS`: the `M` lines streamed as the monitor produces them, until any character.
//!
//! Streams stop with `BUFFER FULL` when the host does not read fast enough: for `OBKT`,
//! when the output the previous stream tick left in a full buffer has not been taken; the
//! edges that did not fit wait in the source ([`TapSource::next_edge`]), whose bounded
//! backlog drops (and counts) the oldest.

use obd_wire::Instant;

use crate::hex::digit_value;

/// One crank tooth event, as the tap streams it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ToothRecord {
    /// When the tooth edge was seen.
    pub time: Instant,
    /// Tooth index on the wheel (0 = first tooth after the gap).
    pub tooth: u16,
}

/// One edge of the tap's stream: a crank tooth, a cam edge or an igniter pulse, in the
/// time order the capture saw them (`OBKT`, see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TapEdge {
    /// A crank tooth (`T` line).
    Crank(ToothRecord),
    /// A cam edge (`C` line); `tooth` is the running cam-edge counter.
    Cam(ToothRecord),
    /// An igniter pulse (`I` line).
    Ignition {
        /// When the pulse was seen.
        time: Instant,
        /// Cylinder number, 1-based (1-15).
        cylinder: u8,
    },
}

/// One cylinder's monitor result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CylinderRecord {
    /// Cylinder number, 1-based (1-15).
    pub cylinder: u8,
    /// Misfire probability in units of 1/10000.
    pub probability: u16,
    /// Misfires counted since the monitor started.
    pub misfires: u32,
}

/// The monitor's one verdict as the tap reports it (`V` line).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VerdictRecord {
    /// Named cylinders, bit `c - 1`.
    pub suspects: u16,
    /// Which view decided: `N`, `R`, `C`, `K`, `E` or `M` (module documentation).
    pub decided_by: u8,
}

/// Where the tap's data comes from (the firmware implements it over the misfire monitor).
pub trait TapSource {
    /// The next tooth event not yet streamed, if any (a source with crank teeth only).
    fn next_tooth(&mut self) -> Option<ToothRecord> {
        None
    }
    /// The next edge (crank, cam or igniter) not yet streamed, oldest first. The default
    /// streams [`next_tooth`](Self::next_tooth) as crank edges, so a crank-only source needs
    /// nothing more.
    fn next_edge(&mut self) -> Option<TapEdge> {
        self.next_tooth().map(TapEdge::Crank)
    }
    /// The next per-cylinder result not yet reported, if any.
    fn next_cylinder(&mut self) -> Option<CylinderRecord> {
        None
    }
    /// The monitor's verdict, reported after an `OBKM` report's cylinder lines.
    fn verdict(&mut self) -> Option<VerdictRecord> {
        None
    }
}

/// One obdkit tap command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TapCommand {
    /// `OBKI`.
    Identify,
    /// `OBKT`.
    StreamTeeth,
    /// `OBKM`.
    Monitor,
    /// `OBKMS`.
    StreamMonitor,
}

/// The identity line `OBKI` prints.
pub const TAP_IDENTITY: &str = "OBDKIT TAP 1";

impl TapCommand {
    /// Parse a normalised (upper-case, spaces removed) command line; `None` if it is not
    /// an `OBK` line, `Some(Err(()))` for an unknown `OBK` command.
    pub fn parse(norm: &[u8]) -> Option<Result<TapCommand, ()>> {
        let rest = norm.strip_prefix(b"OBK")?;
        Some(match rest {
            b"I" => Ok(TapCommand::Identify),
            b"T" => Ok(TapCommand::StreamTeeth),
            b"M" => Ok(TapCommand::Monitor),
            b"MS" => Ok(TapCommand::StreamMonitor),
            _ => Err(()),
        })
    }

    /// The command text the host sends (without the CR).
    pub const fn encode(self) -> &'static str {
        match self {
            TapCommand::Identify => "OBKI",
            TapCommand::StreamTeeth => "OBKT",
            TapCommand::Monitor => "OBKM",
            TapCommand::StreamMonitor => "OBKMS",
        }
    }
}

/// One line of tap output, as the host reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TapLine {
    /// `T ...`.
    Tooth {
        /// Time in µs, low 32 bits.
        time_low: u32,
        /// Tooth index.
        tooth: u16,
    },
    /// `C ...`: a cam edge.
    Cam {
        /// Time in µs, low 32 bits.
        time_low: u32,
        /// Running cam-edge counter.
        edge: u16,
    },
    /// `I ...`: an igniter pulse.
    Ignition {
        /// Time in µs, low 32 bits.
        time_low: u32,
        /// Cylinder number, 1-based (1-15; 0 is refused).
        cylinder: u8,
    },
    /// `M ...`.
    Cylinder(CylinderRecord),
    /// `V ...`.
    Verdict(VerdictRecord),
}

fn hex_field(f: &[u8], n: usize) -> Option<u32> {
    if f.len() != n {
        return None;
    }
    f.iter()
        .try_fold(0u32, |a, c| Some(a << 4 | digit_value(*c)? as u32))
}

/// Read one tap output line (the grammar in the module documentation): `None` for any
/// line that is not exactly one of them (wrong tag, field width, non-hex digit, extra field,
/// cylinder 0), so garbage is skipped, never trusted.
pub fn parse_tap_line(line: &[u8]) -> Option<TapLine> {
    let mut f = crate::reply::status::trim(line).split(|c| *c == b' ');
    match f.next()? {
        b"T" => {
            let time_low = hex_field(f.next()?, 8)?;
            let tooth = hex_field(f.next()?, 4)? as u16;
            f.next()
                .is_none()
                .then_some(TapLine::Tooth { time_low, tooth })
        }
        b"C" => {
            let time_low = hex_field(f.next()?, 8)?;
            let edge = hex_field(f.next()?, 4)? as u16;
            f.next()
                .is_none()
                .then_some(TapLine::Cam { time_low, edge })
        }
        b"I" => {
            let time_low = hex_field(f.next()?, 8)?;
            let cylinder = hex_field(f.next()?, 1)? as u8;
            (cylinder != 0 && f.next().is_none())
                .then_some(TapLine::Ignition { time_low, cylinder })
        }
        b"M" => {
            let cylinder = hex_field(f.next()?, 1)? as u8;
            let probability = hex_field(f.next()?, 4)? as u16;
            let misfires = hex_field(f.next()?, 8)?;
            f.next()
                .is_none()
                .then_some(TapLine::Cylinder(CylinderRecord {
                    cylinder,
                    probability,
                    misfires,
                }))
        }
        b"V" => {
            let suspects = hex_field(f.next()?, 4)? as u16;
            let d = f.next()?;
            let decided_by = match d {
                [c @ (b'N' | b'R' | b'C' | b'K' | b'E' | b'M')] => *c,
                _ => return None,
            };
            f.next()
                .is_none()
                .then_some(TapLine::Verdict(VerdictRecord {
                    suspects,
                    decided_by,
                }))
        }
        _ => None,
    }
}

/// Write a verdict line (without the line end).
pub fn write_verdict(out: &mut crate::dongle::output::Output, r: &VerdictRecord) {
    out.raw(b"V ");
    write_hex(out, u32::from(r.suspects), 4);
    out.raw(b" ");
    out.raw(&[r.decided_by]);
}

/// Write a tooth line (without the line end).
pub fn write_tooth(out: &mut crate::dongle::output::Output, r: &ToothRecord) {
    out.raw(b"T ");
    write_hex(out, r.time.as_micros() as u32, 8);
    out.raw(b" ");
    write_hex(out, r.tooth as u32, 4);
}

/// Write the line of one stream edge (`T`, `C` or `I`, without the line end). An igniter
/// cylinder outside 1-15 is written as its low hex digit (the source's bug, not a panic).
pub fn write_edge(out: &mut crate::dongle::output::Output, e: &TapEdge) {
    match e {
        TapEdge::Crank(r) => write_tooth(out, r),
        TapEdge::Cam(r) => {
            out.raw(b"C ");
            write_hex(out, r.time.as_micros() as u32, 8);
            out.raw(b" ");
            write_hex(out, r.tooth as u32, 4);
        }
        TapEdge::Ignition { time, cylinder } => {
            out.raw(b"I ");
            write_hex(out, time.as_micros() as u32, 8);
            out.raw(b" ");
            write_hex(out, *cylinder as u32 & 0xF, 1);
        }
    }
}

/// The line a stream edge parses back to (what the host reads from [`write_edge`]'s line).
pub fn edge_line(e: &TapEdge) -> TapLine {
    match e {
        TapEdge::Crank(r) => TapLine::Tooth {
            time_low: r.time.as_micros() as u32,
            tooth: r.tooth,
        },
        TapEdge::Cam(r) => TapLine::Cam {
            time_low: r.time.as_micros() as u32,
            edge: r.tooth,
        },
        TapEdge::Ignition { time, cylinder } => TapLine::Ignition {
            time_low: time.as_micros() as u32,
            cylinder: *cylinder & 0xF,
        },
    }
}

/// Write a cylinder line (without the line end).
pub fn write_cylinder(out: &mut crate::dongle::output::Output, r: &CylinderRecord) {
    out.raw(b"M ");
    write_hex(out, r.cylinder as u32, 1);
    out.raw(b" ");
    write_hex(out, r.probability as u32, 4);
    out.raw(b" ");
    write_hex(out, r.misfires, 8);
}

fn write_hex(out: &mut crate::dongle::output::Output, v: u32, n: usize) {
    let mut buf = [0u8; 8];
    for (k, slot) in buf[..n].iter_mut().enumerate() {
        *slot = crate::hex::nibble((v >> (4 * (n - 1 - k))) as u8);
    }
    out.raw(&buf[..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_and_lines_round_trip() {
        for c in [
            TapCommand::Identify,
            TapCommand::StreamTeeth,
            TapCommand::Monitor,
            TapCommand::StreamMonitor,
        ] {
            assert_eq!(TapCommand::parse(c.encode().as_bytes()), Some(Ok(c)));
        }
        assert_eq!(TapCommand::parse(b"OBKX"), Some(Err(())));
        assert_eq!(TapCommand::parse(b"ATZ"), None);
        let mut out = crate::dongle::output::Output::default();
        let rec = CylinderRecord {
            cylinder: 3,
            probability: 9_000,
            misfires: 17,
        };
        write_cylinder(&mut out, &rec);
        let mut buf = [0u8; 64];
        let n = out.drain_into(&mut buf);
        assert_eq!(&buf[..n], b"M 3 2328 00000011");
        assert_eq!(parse_tap_line(&buf[..n]), Some(TapLine::Cylinder(rec)));
        assert_eq!(
            parse_tap_line(b"V 0004 M"),
            Some(TapLine::Verdict(VerdictRecord {
                suspects: 4,
                decided_by: b'M'
            }))
        );
        assert_eq!(parse_tap_line(b"V 0004 X"), None);
        assert_eq!(parse_tap_line(b"V 004 M"), None);
        assert_eq!(parse_tap_line(b"V 0004 M 1"), None);
        assert_eq!(
            parse_tap_line(b"T 0001E240 0023"),
            Some(TapLine::Tooth {
                time_low: 123_456,
                tooth: 0x23
            })
        );
        assert_eq!(parse_tap_line(b"T 1 2"), None);
    }

    #[test]
    fn cam_and_igniter_lines_round_trip() {
        let edges = [
            TapEdge::Cam(ToothRecord {
                time: Instant(0x1_0000_0123),
                tooth: 0xBEEF,
            }),
            TapEdge::Ignition {
                time: Instant(77),
                cylinder: 12,
            },
            TapEdge::Crank(ToothRecord {
                time: Instant(5),
                tooth: 1,
            }),
        ];
        let want: [&[u8]; 3] = [b"C 00000123 BEEF", b"I 0000004D C", b"T 00000005 0001"];
        for (e, w) in edges.iter().zip(want) {
            let mut out = crate::dongle::output::Output::default();
            write_edge(&mut out, e);
            let mut buf = [0u8; 64];
            let n = out.drain_into(&mut buf);
            assert_eq!(&buf[..n], w);
            assert_eq!(parse_tap_line(&buf[..n]), Some(edge_line(e)));
        }
        // Cylinder 0, a short time, an extra field, a lower-case tag: refused.
        assert_eq!(parse_tap_line(b"I 0000004D 0"), None);
        assert_eq!(parse_tap_line(b"C 0123 BEEF"), None);
        assert_eq!(parse_tap_line(b"C 00000123 BEEF 1"), None);
        assert_eq!(parse_tap_line(b"c 00000123 BEEF"), None);
    }
}
