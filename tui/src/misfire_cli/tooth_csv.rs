//! Writes the tooth-event CSV of issue 2 (`docs/tooth-event-csv.md`): an optional
//! `# key=value ...` metadata line, the header `time_us,channel`, one row per edge.

use std::io::Write;

use misfire::{Channel, ToothEvent};

/// The channel column's name of `c` (`crank`, `cam`, `ign1`..).
pub fn channel_name(c: Channel) -> String {
    match c {
        Channel::Crank => "crank".to_string(),
        Channel::Cam => "cam".to_string(),
        Channel::Ignition(n) => format!("ign{n}"),
    }
}

/// Decimal microseconds of `ns`, exact (`2095.0`, `2095.5`, `0.125`).
pub fn format_us(ns: u64) -> String {
    let (us, frac) = (ns / 1000, ns % 1000);
    if frac == 0 {
        format!("{us}.0")
    } else {
        let f = format!("{frac:03}");
        format!("{us}.{}", f.trim_end_matches('0'))
    }
}

/// Writes the metadata line (`meta` pairs, in order), the header and `events`.
pub fn write<W: Write>(
    w: &mut W,
    meta: &[(&str, String)],
    events: &[ToothEvent],
) -> std::io::Result<()> {
    if !meta.is_empty() {
        let parts: Vec<String> = meta.iter().map(|(k, v)| format!("{k}={v}")).collect();
        writeln!(w, "# {}", parts.join(" "))?;
    }
    writeln!(w, "time_us,channel")?;
    for e in events {
        writeln!(w, "{},{}", format_us(e.time_ns), channel_name(e.channel))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_the_issue_example() {
        let mut out = Vec::new();
        let ev = [
            ToothEvent::crank(2_095_000),
            ToothEvent::cam(148_499_500),
            ToothEvent {
                time_ns: 125,
                channel: Channel::Ignition(3),
            },
        ];
        write(
            &mut out,
            &[("wheel", "36-1".into()), ("cylinders", "4".into())],
            &ev,
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "# wheel=36-1 cylinders=4\ntime_us,channel\n2095.0,crank\n148499.5,cam\n0.125,ign3\n"
        );
    }
}
