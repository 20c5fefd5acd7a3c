//! Live data as CSV (RFC 4180): the long form `time_s,pid,name,value,unit`, one row per
//! value, and the wide form, one row per instant and one column per series.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::series::LiveSeries;

/// Quote a field when it holds a comma, a quote or a line break (RFC 4180 §2).
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A value as a person would write it: the shortest text that reads back as the same
/// `f32` when the value came from one (every J1979 PID value does), else as the same
/// `f64`; empty for NaN or infinity.
pub fn format_number(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let as_f32 = v as f32;
    if f64::from(as_f32) == v {
        format!("{as_f32}")
    } else {
        format!("{v}")
    }
}

fn time(t: f64) -> String {
    format!("{t:.3}")
}

/// The long form: header `time_s,pid,name,value,unit`, one row per value in time order
/// (stable for equal times). `pid` is two hex digits, empty for non-PID series; `name` is
/// [`LiveSeries::label`].
pub fn csv_long(series: &LiveSeries) -> String {
    let mut rows: Vec<(f64, usize, usize)> = Vec::new();
    for (si, s) in series.series().iter().enumerate() {
        for (pi, &(t, _)) in s.points.iter().enumerate() {
            rows.push((t, si, pi));
        }
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let labels: Vec<String> = series.series().iter().map(|s| series.label(s)).collect();
    let mut out = String::from("time_s,pid,name,value,unit\n");
    for (t, si, pi) in rows {
        let s = &series.series()[si];
        let pid = s.pid.map(|p| format!("{p:02X}")).unwrap_or_default();
        let _ = writeln!(
            out,
            "{},{},{},{},{}",
            time(t),
            pid,
            field(&labels[si]),
            format_number(s.points[pi].1),
            field(&s.unit)
        );
    }
    out
}

/// The wide form: header `time_s` then one column per series (`label (unit)`), one row per
/// distinct time (to the microsecond), an empty cell where a series has no value then.
pub fn csv_wide(series: &LiveSeries) -> String {
    csv_wide_as(series, "time_s", format_number)
}

/// [`csv_wide`] with another name for the time column and another way to write a value.
pub fn csv_wide_as(
    series: &LiveSeries,
    time_header: &str,
    number: impl Fn(f64) -> String,
) -> String {
    let mut out = String::from(time_header);
    for s in series.series() {
        let label = series.label(s);
        let head = if s.unit.is_empty() {
            label
        } else {
            format!("{label} ({})", s.unit)
        };
        out.push(',');
        out.push_str(&field(&head));
    }
    out.push('\n');
    let n = series.series().len();
    let mut rows: BTreeMap<i64, Vec<Option<f64>>> = BTreeMap::new();
    for (si, s) in series.series().iter().enumerate() {
        for &(t, v) in &s.points {
            if !t.is_finite() {
                continue;
            }
            let key = (t * 1e6).round() as i64;
            rows.entry(key).or_insert_with(|| vec![None; n])[si] = Some(v);
        }
    }
    for (key, cells) in rows {
        out.push_str(&time(key as f64 / 1e6));
        for c in cells {
            out.push(',');
            if let Some(v) = c {
                out.push_str(&number(v));
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::SeriesId;
    use obd_service::EcuId;

    fn series() -> LiveSeries {
        let e: EcuId = "7E8".parse().unwrap();
        let rpm = SeriesId::pid(e, 0x0C, "Engine speed", "rpm", "rpm");
        let coolant = SeriesId::pid(e, 0x05, "Coolant, engine", "coolant", "°C");
        let note = SeriesId::other("Note \"x\"", "n", "");
        let mut s = LiveSeries::new();
        for (id, t, v) in [
            (rpm, 0.5, 800.0),
            (coolant, 0.5, 90.0),
            (rpm, 1.0, 1726.25),
            (note, 0.25, f64::NAN),
        ] {
            s.push_sample(id, t, v);
        }
        s
    }

    #[test]
    fn long_form() {
        assert_eq!(
            csv_long(&series()),
            "time_s,pid,name,value,unit\n\
             0.250,,\"Note \"\"x\"\"\",,\n\
             0.500,0C,Engine speed,800,rpm\n\
             0.500,05,\"Coolant, engine\",90,°C\n\
             1.000,0C,Engine speed,1726.25,rpm\n"
        );
    }

    #[test]
    fn wide_form() {
        assert_eq!(
            csv_wide(&series()),
            "time_s,Engine speed (rpm),\"Coolant, engine (°C)\",\"Note \"\"x\"\"\"\n\
             0.250,,,\n\
             0.500,800,90,\n\
             1.000,1726.25,,\n"
        );
    }

    #[test]
    fn numbers_read_back() {
        assert_eq!(format_number(f64::from(0.1f32)), "0.1");
        assert_eq!(format_number(0.1), "0.1");
        assert_eq!(format_number(1.0 / 3.0), "0.3333333333333333");
        assert_eq!(format_number(f64::INFINITY), "");
    }

    #[test]
    fn several_ecus_are_named() {
        let mut s = LiveSeries::new();
        s.push_sample(
            SeriesId::pid(
                "7E8".parse().unwrap(),
                0x0D,
                "Vehicle speed",
                "speed",
                "km/h",
            ),
            0.0,
            50.0,
        );
        s.push_sample(
            SeriesId::pid(
                "7E9".parse().unwrap(),
                0x0D,
                "Vehicle speed",
                "speed",
                "km/h",
            ),
            0.0,
            51.0,
        );
        assert_eq!(
            csv_long(&s),
            "time_s,pid,name,value,unit\n0.000,0D,Vehicle speed [7E8],50,km/h\n0.000,0D,Vehicle speed [7E9],51,km/h\n"
        );
    }
}
