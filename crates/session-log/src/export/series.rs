//! Time series of decoded values: what the CSV and SVG exports draw.

use obd_service::{EcuId, PidData, PidReading, Value};

use crate::event::Event;
use crate::reader::Recording;

/// One quantity over time: one value of one PID from one ECU, or one misfire figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The ECU, for PID values.
    pub ecu: Option<EcuId>,
    /// The PID, for PID values.
    pub pid: Option<u8>,
    /// Human-readable name (`Engine speed`, `Cylinder 3 fault probability`).
    pub name: String,
    /// Short name (`rpm`, `p3`), the series' key together with the ECU and PID.
    pub short: String,
    /// Unit symbol (`rpm`, `°C`, or empty).
    pub unit: String,
    /// `(time in seconds, value)`, in the order pushed.
    pub points: Vec<(f64, f64)>,
}

/// Which series a sample belongs to, and what it is called.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesId<'a> {
    /// The ECU, for PID values.
    pub ecu: Option<EcuId>,
    /// The PID, for PID values.
    pub pid: Option<u8>,
    /// Human-readable name.
    pub name: &'a str,
    /// Short name.
    pub short: &'a str,
    /// Unit symbol.
    pub unit: &'a str,
}

impl<'a> SeriesId<'a> {
    /// The series of PID `pid` of `ecu`.
    pub const fn pid(ecu: EcuId, pid: u8, name: &'a str, short: &'a str, unit: &'a str) -> Self {
        SeriesId {
            ecu: Some(ecu),
            pid: Some(pid),
            name,
            short,
            unit,
        }
    }

    /// A series that is no ECU's PID (a note, a computed value).
    pub const fn other(name: &'a str, short: &'a str, unit: &'a str) -> Self {
        SeriesId {
            ecu: None,
            pid: None,
            name,
            short,
            unit,
        }
    }
}

/// A set of series, in the order they first appeared.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveSeries {
    series: Vec<Series>,
}

impl LiveSeries {
    /// No series yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The series.
    pub fn series(&self) -> &[Series] {
        &self.series
    }

    /// True when no series has a point.
    pub fn is_empty(&self) -> bool {
        self.series.iter().all(|s| s.points.is_empty())
    }

    /// Add one point `(t_s seconds, value)` to the series `id`; a new
    /// `(ecu, pid, short)` starts a new series.
    pub fn push_sample(&mut self, id: SeriesId<'_>, t_s: f64, value: f64) {
        let SeriesId {
            ecu,
            pid,
            name,
            short,
            unit,
        } = id;
        let idx = match self
            .series
            .iter()
            .position(|s| s.ecu == ecu && s.pid == pid && s.short == short)
        {
            Some(i) => i,
            None => {
                self.series.push(Series {
                    ecu,
                    pid,
                    name: name.into(),
                    short: short.into(),
                    unit: unit.into(),
                    points: Vec::new(),
                });
                self.series.len() - 1
            }
        };
        self.series[idx].points.push((t_s, value));
    }

    /// Add one decoded PID value (ISO 15031-5 Annex B scaling) at `t_s` seconds.
    pub fn push_value(&mut self, t_s: f64, ecu: EcuId, pid: u8, v: &Value) {
        let id = SeriesId::pid(ecu, pid, v.name, v.short, v.unit.symbol());
        self.push_sample(id, t_s, f64::from(v.value));
    }

    /// Add every scalar value of a [`obd_service::Client::read_pids`] result at `t_s`.
    pub fn push_readings(&mut self, t_s: f64, readings: &[PidReading]) {
        for r in readings {
            if let PidData::Values(values) = &r.data {
                for v in values {
                    self.push_value(t_s, r.ecu, r.pid, v);
                }
            }
        }
    }

    /// The value lines of a recording (values whose PID is not two hex digits are skipped).
    pub fn from_recording(rec: &Recording) -> Self {
        let mut out = LiveSeries::new();
        for (session, offset) in rec.sessions.iter().zip(rec.session_offsets()) {
            for (_, ev) in &session.events {
                if let Event::Value(v) = ev {
                    if v.pid.len() != 2 || !v.pid.bytes().all(|b| b.is_ascii_hexdigit()) {
                        continue;
                    }
                    let Ok(pid) = u8::from_str_radix(&v.pid, 16) else {
                        continue;
                    };
                    let id = SeriesId::pid(v.ecu, pid, &v.name, &v.short, &v.unit);
                    out.push_sample(id, offset + v.t_us as f64 / 1e6, v.value);
                }
            }
        }
        out
    }

    /// The misfire lines of a recording as one fault-probability series per cylinder
    /// (`p1`, `p2`, ...; unit empty, 0 to 1).
    pub fn misfire_from_recording(rec: &Recording) -> Self {
        let mut out = LiveSeries::new();
        for (session, offset) in rec.sessions.iter().zip(rec.session_offsets()) {
            for (_, ev) in &session.events {
                if let Event::Misfire(m) = ev {
                    let t = offset + m.t_us as f64 / 1e6;
                    for (i, &p) in m.snapshot.probability.iter().enumerate() {
                        let name = format!("Cylinder {} fault probability", i + 1);
                        let short = format!("p{}", i + 1);
                        out.push_sample(SeriesId::other(&name, &short, ""), t, p);
                    }
                }
            }
        }
        out
    }

    /// The label of a series for a legend or a column: its name, with the ECU in brackets
    /// when values from more than one ECU are present.
    pub fn label(&self, s: &Series) -> String {
        let mut ecus = self.series.iter().filter_map(|s| s.ecu);
        let first = ecus.next();
        let several = ecus.any(|e| Some(e) != first);
        match (several, s.ecu) {
            (true, Some(e)) => format!("{} [{e}]", s.name),
            _ => s.name.clone(),
        }
    }
}
