//! Charts as SVG 1.1 written by hand (no drawing dependency): a title, one panel per unit
//! with its own y axis, a shared time axis with ticks, one polyline per series and a
//! legend; and a per-cylinder misfire probability bar chart.

use std::fmt::Write as _;

use super::series::{LiveSeries, Series};
use super::ticks::nice_ticks;
use crate::event::MisfireSnapshot;

/// Size and words of a chart.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartOptions {
    /// The title at the top.
    pub title: String,
    /// Width in pixels.
    pub width: u32,
    /// Height of each panel's plot area in pixels.
    pub panel_height: u32,
    /// The y-axis label of a panel whose series have no unit (`value`, `fault probability`).
    pub unitless_label: String,
}

impl Default for ChartOptions {
    fn default() -> Self {
        ChartOptions {
            title: "Live data".into(),
            width: 800,
            panel_height: 200,
            unitless_label: "value".into(),
        }
    }
}

/// Okabe-Ito colours (distinguishable with colour-vision deficiencies), then repeats.
const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

const LEFT: f64 = 80.0;
const RIGHT: f64 = 30.0;
const TOP: f64 = 50.0;
const GAP: f64 = 45.0;
const LEGEND_ROW: f64 = 20.0;

/// Escape text for XML character data and attribute values.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // Characters XML 1.0 does not allow at all.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => o.push('\u{FFFD}'),
            '\u{FFFE}' | '\u{FFFF}' => o.push('\u{FFFD}'),
            c => o.push(c),
        }
    }
    o
}

/// A tick label with as many decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    format!("{v:.decimals$}")
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

fn header(out: &mut String, w: f64, h: f64, title: &str) {
    let _ = writeln!(
        out,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">
<title>{t}</title>
<rect x="0" y="0" width="{w}" height="{h}" fill="#ffffff"/>
<text class="title" x="{cx}" y="28" text-anchor="middle" font-size="18" font-weight="bold">{t}</text>"##,
        t = esc(title),
        cx = w / 2.0
    );
}

/// The live-data chart: one panel per unit (series in the order they appear), time in
/// seconds on the shared x axis.
pub fn svg_chart(series: &LiveSeries, opts: &ChartOptions) -> String {
    let w = f64::from(opts.width.max(200));
    let ph = f64::from(opts.panel_height.max(60));
    let plot_w = w - LEFT - RIGHT;
    // Panels: distinct units, in order of first appearance.
    let mut units: Vec<&str> = Vec::new();
    for s in series.series() {
        if !units.contains(&s.unit.as_str()) {
            units.push(&s.unit);
        }
    }
    let panels = units.len().max(1) as f64;
    let legend_rows = series.series().len() as f64;
    let h = TOP + panels * (ph + GAP) + 10.0 + legend_rows * LEGEND_ROW + 10.0;
    let mut out = String::new();
    header(&mut out, w, h, &opts.title);

    let t_range = finite_range(
        series
            .series()
            .iter()
            .flat_map(|s| s.points.iter().filter(|p| p.1.is_finite()).map(|p| p.0)),
    );
    let Some((t0, t1)) = t_range else {
        let _ = writeln!(
            out,
            r#"<text class="empty" x="{}" y="{}" text-anchor="middle">no data</text>"#,
            w / 2.0,
            TOP + ph / 2.0
        );
        out.push_str("</svg>\n");
        return out;
    };
    let (xlo, xhi, xstep) = nice_ticks(t0, t1, 8);
    let x_of = |t: f64| LEFT + (t - xlo) / (xhi - xlo) * plot_w;

    for (pi, unit) in units.iter().enumerate() {
        let top = TOP + pi as f64 * (ph + GAP);
        let members: Vec<(usize, &Series)> = series
            .series()
            .iter()
            .enumerate()
            .filter(|(_, s)| s.unit == *unit)
            .collect();
        let (vlo, vhi) = finite_range(
            members
                .iter()
                .flat_map(|(_, s)| s.points.iter().filter(|p| p.0.is_finite()).map(|p| p.1)),
        )
        .unwrap_or((0.0, 1.0));
        let (ylo, yhi, ystep) = nice_ticks(vlo, vhi, 5);
        let y_of = |v: f64| top + ph - (v - ylo) / (yhi - ylo) * ph;
        let axis_name = if unit.is_empty() {
            opts.unitless_label.as_str()
        } else {
            unit
        };
        let _ = writeln!(out, r#"<g class="panel" data-unit="{}">"#, esc(unit));
        let _ = writeln!(
            out,
            r##"<rect x="{LEFT}" y="{top}" width="{plot_w}" height="{ph}" fill="none" stroke="#444444"/>"##
        );
        // y ticks and grid
        let n = ((yhi - ylo) / ystep).round() as usize;
        for k in 0..=n {
            let v = ylo + k as f64 * ystep;
            let y = y_of(v);
            let _ = writeln!(
                out,
                r##"<line class="grid" x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#dddddd"/><line class="ytick" x1="{:.1}" y1="{y:.1}" x2="{LEFT}" y2="{y:.1}" stroke="#444444"/><text class="ytick-label" x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                LEFT + plot_w,
                LEFT - 5.0,
                LEFT - 8.0,
                y + 4.0,
                esc(&tick_label(v, ystep))
            );
        }
        let _ = writeln!(
            out,
            r#"<text class="axis-label" x="18" y="{cy:.1}" text-anchor="middle" transform="rotate(-90 18 {cy:.1})">{}</text>"#,
            esc(axis_name),
            cy = top + ph / 2.0
        );
        // x ticks
        let n = ((xhi - xlo) / xstep).round() as usize;
        for k in 0..=n {
            let t = xlo + k as f64 * xstep;
            let x = x_of(t);
            let _ = writeln!(
                out,
                r##"<line class="xtick" x1="{x:.1}" y1="{b:.1}" x2="{x:.1}" y2="{:.1}" stroke="#444444"/><text class="xtick-label" x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                top + ph + 5.0,
                top + ph + 18.0,
                esc(&tick_label(t, xstep)),
                b = top + ph
            );
        }
        let _ = writeln!(
            out,
            r#"<text class="axis-label" x="{:.1}" y="{:.1}" text-anchor="middle">time (s)</text>"#,
            LEFT + plot_w / 2.0,
            top + ph + 34.0
        );
        for (si, s) in &members {
            let colour = PALETTE[si % PALETTE.len()];
            let pts: Vec<String> = s
                .points
                .iter()
                .filter(|(t, v)| t.is_finite() && v.is_finite())
                .map(|&(t, v)| format!("{:.1},{:.1}", x_of(t), y_of(v)))
                .collect();
            let _ = writeln!(
                out,
                r#"<polyline class="series" data-series="{label}" fill="none" stroke="{colour}" stroke-width="1.5" stroke-linejoin="round" points="{}"><title>{label}</title></polyline>"#,
                pts.join(" "),
                label = esc(&series.label(s))
            );
        }
        out.push_str("</g>\n");
    }
    // Legend
    let ly0 = TOP + panels * (ph + GAP) + 10.0;
    out.push_str("<g class=\"legend\">\n");
    for (si, s) in series.series().iter().enumerate() {
        let y = ly0 + si as f64 * LEGEND_ROW;
        let colour = PALETTE[si % PALETTE.len()];
        let label = series.label(s);
        let text = if s.unit.is_empty() {
            label
        } else {
            format!("{label} ({})", s.unit)
        };
        let _ = writeln!(
            out,
            r#"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{colour}" stroke-width="3"/><text class="legend-label" x="{:.1}" y="{:.1}">{}</text>"#,
            LEFT + 24.0,
            LEFT + 30.0,
            y + 4.0,
            esc(&text)
        );
    }
    out.push_str("</g>\n</svg>\n");
    out
}

/// Per-cylinder misfire fault probability as bars (0 to 1) with the decision threshold as
/// a dashed line, each bar labelled with its probability and misfire count; bars at or over
/// the threshold are drawn in the warning colour.
pub fn svg_misfire_bars(snapshot: &MisfireSnapshot, opts: &ChartOptions) -> String {
    let w = f64::from(opts.width.max(200));
    let ph = f64::from(opts.panel_height.max(60));
    let h = TOP + ph + 60.0;
    let plot_w = w - LEFT - RIGHT;
    let mut out = String::new();
    header(&mut out, w, h, &opts.title);
    let y_of = |p: f64| TOP + ph - p.clamp(0.0, 1.0) * ph;
    let _ = writeln!(
        out,
        r##"<rect x="{LEFT}" y="{TOP}" width="{plot_w}" height="{ph}" fill="none" stroke="#444444"/>"##
    );
    for k in 0..=5 {
        let p = f64::from(k) * 0.2;
        let y = y_of(p);
        let _ = writeln!(
            out,
            r##"<line class="ytick" x1="{:.1}" y1="{y:.1}" x2="{LEFT}" y2="{y:.1}" stroke="#444444"/><text class="ytick-label" x="{:.1}" y="{:.1}" text-anchor="end">{p:.1}</text>"##,
            LEFT - 5.0,
            LEFT - 8.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        out,
        r#"<text class="axis-label" x="18" y="{cy:.1}" text-anchor="middle" transform="rotate(-90 18 {cy:.1})">fault probability</text>"#,
        cy = TOP + ph / 2.0
    );
    let n = snapshot.probability.len().max(1) as f64;
    let slot = plot_w / n;
    let threshold = snapshot.threshold.filter(|t| t.is_finite());
    for (i, &p) in snapshot.probability.iter().enumerate() {
        let x = LEFT + i as f64 * slot + slot * 0.2;
        let bw = slot * 0.6;
        let shown = if p.is_finite() {
            p.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let warn = threshold.is_some_and(|t| p.is_finite() && p >= t);
        let colour = if warn { "#D55E00" } else { "#0072B2" };
        let count = snapshot
            .misfires
            .get(i)
            .map(|c| format!(", {c} misfires"))
            .unwrap_or_default();
        let value = if p.is_finite() {
            format!("{p:.2}")
        } else {
            "n/a".into()
        };
        let _ = writeln!(
            out,
            r#"<rect class="bar" data-cylinder="{c}" x="{x:.1}" y="{:.1}" width="{bw:.1}" height="{:.1}" fill="{colour}"><title>cylinder {c}: {value}{count}</title></rect><text class="bar-label" x="{:.1}" y="{:.1}" text-anchor="middle">{value}</text><text class="xtick-label" x="{:.1}" y="{:.1}" text-anchor="middle">cyl {c}</text>"#,
            y_of(shown),
            shown * ph,
            x + bw / 2.0,
            y_of(shown) - 4.0,
            x + bw / 2.0,
            TOP + ph + 18.0,
            c = i + 1
        );
    }
    if let Some(t) = threshold {
        let y = y_of(t);
        let _ = writeln!(
            out,
            r##"<line class="threshold" x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#D55E00" stroke-dasharray="6 4"/><text class="threshold-label" x="{:.1}" y="{:.1}" text-anchor="end">threshold {t:.2}</text>"##,
            LEFT + plot_w,
            LEFT + plot_w - 4.0,
            y - 4.0
        );
    }
    let _ = writeln!(
        out,
        r#"<text class="axis-label" x="{:.1}" y="{:.1}" text-anchor="middle">cylinder ({} engine cycles)</text>"#,
        LEFT + plot_w / 2.0,
        TOP + ph + 40.0,
        snapshot.cycles
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::SeriesId;
    use obd_service::EcuId;

    fn parse(svg: &str) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("{e}\n{svg}"))
    }

    fn by_class<'a>(doc: &'a roxmltree::Document<'a>, class: &str) -> Vec<roxmltree::Node<'a, 'a>> {
        doc.descendants()
            .filter(|n| n.attribute("class") == Some(class))
            .collect()
    }

    #[test]
    fn chart_is_well_formed_and_holds_every_series() {
        let e: EcuId = "7E8".parse().unwrap();
        let mut s = LiveSeries::new();
        for i in 0..20 {
            let t = f64::from(i) * 0.5;
            s.push_sample(
                SeriesId::pid(e, 0x0C, "Engine speed", "rpm", "rpm"),
                t,
                800.0 + 100.0 * f64::from(i),
            );
            s.push_sample(
                SeriesId::pid(e, 0x05, "Coolant <temp> & \"more\"", "coolant", "°C"),
                t,
                20.0 + f64::from(i),
            );
            s.push_sample(
                SeriesId::pid(e, 0x0B, "Intake manifold pressure", "map", "kPa"),
                t,
                35.0,
            );
        }
        let svg = svg_chart(
            &s,
            &ChartOptions {
                title: "Visit 12 & co".into(),
                ..Default::default()
            },
        );
        let doc = parse(&svg);
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert_eq!(by_class(&doc, "title")[0].text(), Some("Visit 12 & co"));
        let lines = by_class(&doc, "series");
        assert_eq!(lines.len(), 3);
        for l in &lines {
            assert_eq!(l.attribute("points").unwrap().split(' ').count(), 20);
        }
        assert_eq!(
            lines[1].attribute("data-series"),
            Some("Coolant <temp> & \"more\"")
        );
        // One panel per unit, each with y ticks and the unit as its axis label.
        let panels = by_class(&doc, "panel");
        assert_eq!(
            panels
                .iter()
                .map(|p| p.attribute("data-unit").unwrap())
                .collect::<Vec<_>>(),
            ["rpm", "°C", "kPa"]
        );
        let axis: Vec<&str> = by_class(&doc, "axis-label")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert!(axis.contains(&"rpm") && axis.contains(&"°C") && axis.contains(&"time (s)"));
        assert!(by_class(&doc, "ytick-label").len() >= 9);
        let xt: Vec<&str> = by_class(&doc, "xtick-label")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert!(xt.contains(&"0") && xt.contains(&"10"), "{xt:?}");
        let legend: Vec<&str> = by_class(&doc, "legend-label")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(
            legend,
            [
                "Engine speed (rpm)",
                "Coolant <temp> & \"more\" (°C)",
                "Intake manifold pressure (kPa)"
            ]
        );
        // A flat series sits inside its panel.
        let flat = lines[2].attribute("points").unwrap();
        let y: f64 = flat
            .split(' ')
            .next()
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(y > TOP + 2.0 * (200.0 + GAP) && y < TOP + 2.0 * (200.0 + GAP) + 200.0);
    }

    #[test]
    fn empty_and_odd_data_still_make_a_valid_chart() {
        let doc_text = svg_chart(&LiveSeries::new(), &ChartOptions::default());
        let doc = parse(&doc_text);
        assert_eq!(by_class(&doc, "empty")[0].text(), Some("no data"));
        let mut s = LiveSeries::new();
        s.push_sample(SeriesId::other("x\u{1}", "x", ""), 1.0, f64::NAN);
        s.push_sample(SeriesId::other("y", "y", ""), 1.0, 5.0);
        let text = svg_chart(
            &s,
            &ChartOptions {
                width: 0,
                panel_height: 0,
                title: String::new(),
                unitless_label: "fault <p>".into(),
            },
        );
        let doc = parse(&text);
        assert_eq!(by_class(&doc, "series").len(), 2);
        let axis: Vec<&str> = by_class(&doc, "axis-label")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert!(axis.contains(&"fault <p>"), "{axis:?}");
    }

    #[test]
    fn misfire_bars_mark_the_cylinder_over_the_threshold() {
        let snap = MisfireSnapshot {
            probability: vec![0.02, 0.01, 0.65, f64::NAN],
            misfires: vec![0, 1, 14, 0],
            cycles: 420,
            threshold: Some(0.5),
            ..Default::default()
        };
        let text = svg_misfire_bars(
            &snap,
            &ChartOptions {
                title: "Misfire".into(),
                ..Default::default()
            },
        );
        let doc = parse(&text);
        let bars = by_class(&doc, "bar");
        assert_eq!(bars.len(), 4);
        assert_eq!(bars[2].attribute("fill"), Some("#D55E00"));
        assert_eq!(bars[0].attribute("fill"), Some("#0072B2"));
        assert_eq!(
            bars[2].first_child().unwrap().text(),
            Some("cylinder 3: 0.65, 14 misfires")
        );
        assert_eq!(by_class(&doc, "threshold").len(), 1);
        let labels: Vec<&str> = by_class(&doc, "bar-label")
            .iter()
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(labels, ["0.02", "0.01", "0.65", "n/a"]);
    }
}
