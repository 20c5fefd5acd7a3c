//! The tooth-event CSV:
//!
//! ```text
//! # wheel=36-1 cylinders=4 firing_order=1-3-4-2 tdc_offset_deg=90   (optional metadata line)
//! time_us,channel
//! 2095.0,crank
//! 148499.5,cam
//! ```
//!
//! `time_us` is decimal microseconds (any origin, non-negative, non-decreasing; fractions
//! beyond nanoseconds are truncated), `channel` is `crank`, `cam` or `ign1`..`ignN`. Blank
//! lines and further `#` comment lines are skipped. Metadata keys are defaults for the caller;
//! unknown keys are kept.

use misfire::event::{Channel, ToothEvent};
use misfire::wheel::Wheel;
use std::fmt;

/// The metadata line's known keys (all optional) and the others verbatim.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Metadata {
    /// `wheel=36-1`.
    #[serde(serialize_with = "ser_wheel")]
    pub wheel: Option<Wheel>,
    /// `cylinders=4`.
    pub cylinders: Option<u8>,
    /// `firing_order=1-3-4-2`.
    pub firing_order: Option<Vec<u8>>,
    /// `tdc_offset_deg=90`.
    pub tdc_offset_deg: Option<f64>,
    /// Other `key=value` pairs in order.
    pub other: Vec<(String, String)>,
}

fn ser_wheel<S: serde::Serializer>(w: &Option<Wheel>, s: S) -> Result<S::Ok, S::Error> {
    match w {
        Some(w) => s.serialize_some(&w.to_string()),
        None => s.serialize_none(),
    }
}

/// A parsed file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ToothFile {
    /// The metadata line, if any.
    pub meta: Metadata,
    /// The events in file order.
    pub events: Vec<ToothEvent>,
}

/// Why a tooth-event CSV was rejected. `line` is 1-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CsvError {
    /// No header and no rows.
    Empty,
    /// Not UTF-8.
    NotUtf8 {
        /// The line holding the first bad byte.
        line: usize,
    },
    /// The first non-comment line is not `time_us,channel`.
    MissingHeader {
        /// The line found instead.
        line: usize,
    },
    /// A metadata value that does not parse.
    BadMetadata {
        /// The line.
        line: usize,
        /// The key.
        key: String,
    },
    /// A row without exactly two fields.
    BadRow {
        /// The line.
        line: usize,
    },
    /// A time that is not a non-negative decimal number of microseconds that fits.
    BadTime {
        /// The line.
        line: usize,
    },
    /// A channel other than `crank`, `cam`, `ign1`..`ign255`.
    BadChannel {
        /// The line.
        line: usize,
        /// What was there.
        name: String,
    },
    /// A time earlier than the previous row's.
    DecreasingTime {
        /// The line.
        line: usize,
    },
    /// A line longer than [`crate::io::tooth_reader::MAX_LINE`] bytes (not a tooth file).
    LineTooLong {
        /// The line.
        line: usize,
    },
    /// An igniter channel of a cylinder the engine does not have.
    NoSuchCylinder {
        /// The line.
        line: usize,
        /// The channel as written.
        name: String,
        /// The engine's cylinders.
        cylinders: u8,
    },
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsvError::Empty => write!(f, "empty file: expected a `time_us,channel` header"),
            CsvError::NotUtf8 { line } => write!(f, "line {line}: not UTF-8 text"),
            CsvError::MissingHeader { line } => {
                write!(f, "line {line}: expected the header `time_us,channel`")
            }
            CsvError::BadMetadata { line, key } => {
                write!(f, "line {line}: bad metadata value for `{key}`")
            }
            CsvError::BadRow { line } => write!(f, "line {line}: expected `time_us,channel`"),
            CsvError::BadTime { line } => {
                write!(
                    f,
                    "line {line}: time_us is not a non-negative decimal number"
                )
            }
            CsvError::BadChannel { line, name } => write!(
                f,
                "line {line}: unknown channel `{name}` (expected crank, cam or ign1..ignN)"
            ),
            CsvError::DecreasingTime { line } => {
                write!(f, "line {line}: time goes backwards")
            }
            CsvError::LineTooLong { line } => write!(
                f,
                "line {line} is longer than {} bytes: not a tooth-event file",
                crate::io::tooth_reader::MAX_LINE
            ),
            CsvError::NoSuchCylinder {
                line,
                name,
                cylinders,
            } => write!(
                f,
                "line {line}: channel `{name}` names a cylinder the engine does not have (it has {cylinders})"
            ),
        }
    }
}

impl std::error::Error for CsvError {}

/// Parses decimal microseconds (`"2095"`, `"2095.5"`, `"0.001"`) into nanoseconds.
pub fn parse_time_us(s: &str) -> Option<u64> {
    let s = s.trim();
    let (int, frac) = match s.split_once('.') {
        Some((i, f)) => (i, f),
        None => (s, ""),
    };
    if int.is_empty() && frac.is_empty() {
        return None;
    }
    if !int.bytes().all(|b| b.is_ascii_digit()) || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let us: u64 = if int.is_empty() { 0 } else { int.parse().ok()? };
    let mut ns_frac = 0u64;
    for (i, b) in frac.bytes().take(3).enumerate() {
        ns_frac += u64::from(b - b'0') * [100, 10, 1][i];
    }
    us.checked_mul(1000)?.checked_add(ns_frac)
}

/// Parses a channel name.
pub fn parse_channel(s: &str) -> Option<Channel> {
    match s {
        "crank" => Some(Channel::Crank),
        "cam" => Some(Channel::Cam),
        _ => {
            let n = s.strip_prefix("ign")?;
            if n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) || n.starts_with('0') {
                return None;
            }
            let v: u8 = n.parse().ok()?;
            Some(Channel::Ignition(v))
        }
    }
}

/// The channel's name in the file.
pub fn channel_name(c: Channel) -> String {
    match c {
        Channel::Crank => "crank".into(),
        Channel::Cam => "cam".into(),
        Channel::Ignition(n) => format!("ign{n}"),
    }
}

/// Parses the metadata line's text after `#` into `meta`.
pub(crate) fn parse_meta(line_no: usize, text: &str, meta: &mut Metadata) -> Result<(), CsvError> {
    for tok in text.split_whitespace() {
        let Some((k, v)) = tok.split_once('=') else {
            continue; // free text in a comment
        };
        let bad = || CsvError::BadMetadata {
            line: line_no,
            key: k.to_string(),
        };
        match k {
            "wheel" => meta.wheel = Some(Wheel::parse(v).map_err(|_| bad())?),
            "cylinders" => meta.cylinders = Some(v.parse().map_err(|_| bad())?),
            "firing_order" => {
                let order: Result<Vec<u8>, _> = v.split('-').map(str::parse).collect();
                meta.firing_order = Some(order.map_err(|_| bad())?);
            }
            "tdc_offset_deg" => {
                let d: f64 = v.parse().map_err(|_| bad())?;
                if !d.is_finite() {
                    return Err(bad());
                }
                meta.tdc_offset_deg = Some(d);
            }
            _ => meta.other.push((k.to_string(), v.to_string())),
        }
    }
    Ok(())
}

/// Parses a whole file (UTF-8, an optional byte order mark, LF, CR LF or CR line ends): the
/// streaming reader ([`crate::io::tooth_reader::ToothReader`]) run to the end.
pub fn read_tooth_csv(bytes: &[u8]) -> Result<ToothFile, CsvError> {
    let r = crate::io::tooth_reader::ToothReader::new(bytes)?;
    let meta = r.meta().clone();
    let events = r.collect::<Result<Vec<_>, _>>()?;
    Ok(ToothFile { meta, events })
}

/// Writes `meta` (as the metadata line, when it has any key) and `events` in the same format.
pub fn write_tooth_csv<W: std::io::Write>(
    w: &mut W,
    meta: &Metadata,
    events: &[ToothEvent],
) -> std::io::Result<()> {
    let mut parts: Vec<String> = Vec::new();
    if let Some(x) = meta.wheel {
        parts.push(format!("wheel={x}"));
    }
    if let Some(x) = meta.cylinders {
        parts.push(format!("cylinders={x}"));
    }
    if let Some(x) = &meta.firing_order {
        let s: Vec<String> = x.iter().map(u8::to_string).collect();
        parts.push(format!("firing_order={}", s.join("-")));
    }
    if let Some(x) = meta.tdc_offset_deg {
        parts.push(format!("tdc_offset_deg={x}"));
    }
    for (k, v) in &meta.other {
        parts.push(format!("{k}={v}"));
    }
    if !parts.is_empty() {
        writeln!(w, "# {}", parts.join(" "))?;
    }
    writeln!(w, "time_us,channel")?;
    for e in events {
        let us = e.time_ns / 1000;
        let frac = e.time_ns % 1000;
        if frac == 0 {
            writeln!(w, "{us}.0,{}", channel_name(e.channel))?;
        } else {
            let f = format!("{frac:03}");
            writeln!(
                w,
                "{us}.{},{}",
                f.trim_end_matches('0'),
                channel_name(e.channel)
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# wheel=36-1 cylinders=4 firing_order=1-3-4-2 tdc_offset_deg=90 rpm=800\n\
        time_us,channel\n2095.0,crank\n2095.0,cam\n\n4000.125,ign1\n148499.5,crank\n";

    #[test]
    fn reads_the_issue_example_and_round_trips() {
        let f = read_tooth_csv(GOOD.as_bytes()).unwrap();
        assert_eq!(f.meta.wheel, Some(Wheel::W36_1));
        assert_eq!(f.meta.cylinders, Some(4));
        assert_eq!(f.meta.firing_order, Some(vec![1, 3, 4, 2]));
        assert_eq!(f.meta.tdc_offset_deg, Some(90.0));
        assert_eq!(f.meta.other, vec![("rpm".to_string(), "800".to_string())]);
        assert_eq!(f.events.len(), 4);
        assert_eq!(
            f.events[2],
            ToothEvent {
                time_ns: 4_000_125,
                channel: Channel::Ignition(1)
            }
        );
        assert_eq!(f.events[3].time_ns, 148_499_500);
        let mut out = Vec::new();
        write_tooth_csv(&mut out, &f.meta, &f.events).unwrap();
        assert_eq!(read_tooth_csv(&out).unwrap(), f);
    }

    #[test]
    fn bad_input_names_the_line() {
        let e = |s: &str| read_tooth_csv(s.as_bytes()).unwrap_err();
        assert_eq!(e(""), CsvError::Empty);
        assert_eq!(e("# only a comment\n"), CsvError::Empty);
        assert_eq!(e("1.0,crank\n"), CsvError::MissingHeader { line: 1 });
        assert_eq!(
            e("time_us,channel\n1,crank\n0.5,crank\n"),
            CsvError::DecreasingTime { line: 3 }
        );
        assert_eq!(
            e("time_us,channel\nabc,crank\n"),
            CsvError::BadTime { line: 2 }
        );
        assert_eq!(
            e("time_us,channel\n-1,crank\n"),
            CsvError::BadTime { line: 2 }
        );
        assert_eq!(
            e("time_us,channel\n1e3,crank\n"),
            CsvError::BadTime { line: 2 }
        );
        assert_eq!(
            e("time_us,channel\n1,crank\n2,ign0\n"),
            CsvError::BadChannel {
                line: 3,
                name: "ign0".into()
            }
        );
        assert_eq!(
            e("time_us,channel\n1,crank,x\n"),
            CsvError::BadRow { line: 2 }
        );
        assert_eq!(e("time_us,channel\n1\n"), CsvError::BadRow { line: 2 });
        assert_eq!(
            e("# wheel=36-x\ntime_us,channel\n"),
            CsvError::BadMetadata {
                line: 1,
                key: "wheel".into()
            }
        );
        assert_eq!(
            e("time_us,channel\n\u{0}\n").to_string(),
            "line 2: expected `time_us,channel`"
        );
        assert_eq!(
            read_tooth_csv(b"time_us,channel\n\xff\n").unwrap_err(),
            CsvError::NotUtf8 { line: 2 }
        );
        assert_eq!(
            e("time_us,channel\n99999999999999999999,crank\n"),
            CsvError::BadTime { line: 2 }
        );
    }

    #[test]
    fn a_byte_order_mark_and_any_line_end_are_accepted() {
        let lf = "# wheel=36-1 cylinders=4\ntime_us,channel\n0.0,crank\n100.5,crank\n200.0,cam\n";
        let want = read_tooth_csv(lf.as_bytes()).unwrap();
        assert_eq!(want.events.len(), 3);
        let crlf = lf.replace('\n', "\r\n");
        let cr = lf.replace('\n', "\r");
        let bom = format!("\u{feff}{lf}");
        let bom_cr = format!("\u{feff}{cr}");
        for text in [&crlf, &cr, &bom, &bom_cr] {
            let got = read_tooth_csv(text.as_bytes()).unwrap();
            assert_eq!(got.events, want.events, "{text:?}");
            assert_eq!(got.meta, want.meta, "{text:?}");
        }
        // Line numbers count lone-CR lines too.
        let bad = "time_us,channel\r0.0,crank\rnonsense\r";
        assert_eq!(
            read_tooth_csv(bad.as_bytes()).unwrap_err(),
            CsvError::BadRow { line: 3 }
        );
    }

    #[test]
    fn times_are_exact() {
        assert_eq!(parse_time_us("0.0015"), Some(1));
        assert_eq!(parse_time_us(".5"), Some(500));
        assert_eq!(parse_time_us("7."), Some(7000));
        assert_eq!(parse_time_us("."), None);
        assert_eq!(parse_channel("ign12"), Some(Channel::Ignition(12)));
        assert_eq!(parse_channel("ign256"), None);
    }
}
