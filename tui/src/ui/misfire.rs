//! Misfire screen: obdkit's per-cylinder limiting probability (thesis Eq 6.17) as bars, next
//! to the regulation view (`misfire::RegulationMonitor`, CARB 13 CCR 1968.2(e)(3)): misfires
//! and rates in the current 200- and 1000-revolution windows, the P030n / P0300 code the
//! monitor would set (pending / confirmed), the MIL, the CUSUM early warning and whether
//! events are counted now ("learning profile", "counting suspended: rough road"); the
//! transition-count matrix F (Eq 7.2), the convergence of pi over cycles (Figure 7.7), the
//! verdict in words with its threshold, and the ECU's own Mode 06 misfire counts. Readable
//! in 80x24 (the bar, then the thesis columns, are dropped when narrow).

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph, Row, Table, Wrap};

use super::Screen;
use super::common::{header, not_connected};
use crate::vehicle::{CodeState, CylinderRegulation, MisfireView, RegulationView};
use crate::worker::Request;

/// The Misfire screen's state.
#[derive(Default)]
pub struct MisfireScreen {
    /// Whether a device is connected.
    pub connected: bool,
    /// The last view read, or why there is none.
    pub data: Option<Result<MisfireView, String>>,
    /// The live source feeding the view (`simulated car's crank (misfire3)`), if any.
    pub feed: Option<String>,
    /// Why the last source named by the user did not open.
    pub feed_error: Option<String>,
}

const KEYS: &[(&str, &str)] = &[
    ("r", "read again (the screen also refreshes every second)"),
    (
        "pi",
        "limiting probability (thesis Eq 6.17) of the chain of misfire-flagged cycles",
    ),
    (
        "pi thesis",
        "the same over every cycle (biased by tooth error; for comparison)",
    ),
    (
        "rate",
        "misfires / judged combustions of the cylinder (per-event classifier)",
    ),
    (
        "verdict",
        "one decision: regulation code, continuous misfire, counts, CUSUM, then the chain",
    ),
    (
        "200 / 1000 rev",
        "misfires and rate in the open regulation windows (catalyst / emissions)",
    ),
    (
        "code",
        "the P030n the regulation monitor sets: pending, then confirmed next trip",
    ),
    (
        "CUSUM",
        "early warning: alarm when the cylinder's flags drift up",
    ),
    (
        "--sim",
        "cylinder 3 starts to misfire 60 s after start, fully by 90 s",
    ),
];

/// Colours of cylinders 1..8 in the chart (16-colour palette).
const CYL_COLOURS: [Color; 8] = [
    Color::Cyan,
    Color::Yellow,
    Color::Red,
    Color::Green,
    Color::Magenta,
    Color::Blue,
    Color::White,
    Color::LightRed,
];

/// The verdict in words: the monitor's one verdict (`misfire::verdict`, the same decision as
/// `obdkit misfire analyze`) when the view carries it; for older recordings, one line per
/// cylinder over the threshold, or the all-clear.
pub fn verdict(v: &MisfireView) -> Vec<String> {
    if let Some(d) = &v.verdict {
        let mut lines: Vec<String> = d.words.lines().map(str::to_string).collect();
        if d.decided_by != "nothing" {
            lines.push(format!("(decided by: {})", d.decided_by.replace('_', " ")));
        }
        return lines;
    }
    let over: Vec<String> = v
        .limiting_probability
        .iter()
        .enumerate()
        .filter(|(i, p)| {
            **p > v.threshold
                && (v.verdict_min_events == 0
                    || v.misfire_counts.get(*i).copied().unwrap_or(0) >= v.verdict_min_events)
        })
        .map(|(i, p)| {
            format!(
                "cylinder {}: misfire likely, {p:.2} (threshold {:.2})",
                i + 1,
                v.threshold
            )
        })
        .collect();
    if !over.is_empty() {
        return over;
    }
    if v.limiting_probability.is_empty() && !v.status.is_empty() {
        return vec![format!("no verdict yet: {}", v.status)];
    }
    match v
        .limiting_probability
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
    {
        None => vec!["no data yet".into()],
        Some((i, p)) => vec![format!(
            "no misfire detected: highest is cylinder {} at {p:.2}, below the threshold {:.2}",
            i + 1,
            v.threshold
        )],
    }
}

/// Whether cylinder `i + 1`'s bar is drawn as named: by the one verdict when the view carries
/// it (the chain's share alone may lean towards a healthy cylinder, for instance on a profile
/// learned at another speed, and the verdict then names none), else, for older recordings, by
/// the thesis's threshold on the limiting probability `p`.
fn named(v: &MisfireView, i: usize, p: Option<f64>) -> bool {
    match &v.verdict {
        Some(d) => d.suspects.iter().any(|&c| usize::from(c) == i + 1),
        None => p.is_some_and(|p| p > v.threshold),
    }
}

fn bar(p: f64, width: usize) -> String {
    let n = ((p.clamp(0.0, 1.0)) * width as f64).round() as usize;
    format!("{}{}", "#".repeat(n), ".".repeat(width - n))
}

/// The regulation monitor's line: P0300, MIL, and whether events are counted now.
pub fn regulation_line(r: &RegulationView) -> String {
    let mut codes: Vec<String> = r
        .cylinders
        .iter()
        .enumerate()
        .filter(|(_, c)| c.code != CodeState::Clear)
        .map(|(i, c)| format!("P030{} {}", i + 1, c.code.word()))
        .collect();
    if r.multiple != CodeState::Clear {
        codes.insert(0, format!("P0300 {}", r.multiple.word()));
    }
    let codes = if codes.is_empty() {
        "no code".to_string()
    } else {
        codes.join(", ")
    };
    let mil = match (r.mil_on, r.mil_blinking) {
        (_, true) => "MIL blinking",
        (true, false) => "MIL on",
        (false, false) => "MIL off",
    };
    format!("regulation: {codes}; {mil}; {}", r.gate)
}

/// One cylinder's code cell: `P0303 pending`, `P0303 confirmed`, or `-`.
fn code_cell(cyl: usize, c: &CylinderRegulation) -> String {
    match c.code {
        CodeState::Clear => "-".into(),
        s => format!("P030{} {}", cyl, s.word()),
    }
}

impl MisfireScreen {
    fn render_view(&self, frame: &mut Frame, area: Rect, v: &MisfireView) {
        let n = v
            .limiting_probability
            .len()
            .max(v.misfire_rate.len())
            .max(v.transition_counts.len());
        let verdict = verdict(v);
        let mut lines: Vec<Line> = verdict
            .iter()
            .map(|s| {
                let colour = if s.contains("likely") {
                    Color::Red
                } else {
                    Color::Green
                };
                Line::styled(s.clone(), header().fg(colour))
            })
            .collect();
        if let Some(r) = &v.regulation {
            let colour = if r.mil_on || r.mil_blinking {
                Color::Red
            } else if r.gate == "counting" {
                Color::Reset
            } else {
                Color::Yellow
            };
            lines.push(Line::styled(regulation_line(r), Style::new().fg(colour)));
            if !r.trip_note.is_empty() {
                lines.push(Line::from(r.trip_note.clone()));
            }
        }
        for w in &v.warnings {
            lines.push(Line::styled(w.clone(), Style::new().fg(Color::Yellow)));
        }
        lines.push(Line::from(format!(
            "source: {}   engine cycles: {}   sync losses: {}",
            v.source, v.cycles, v.sync_losses
        )));
        if !v.status.is_empty() {
            lines.push(Line::from(format!("monitor: {}", v.status)));
        }
        // Lines wrap in narrow terminals: count what they take.
        let inner_w = area.width.saturating_sub(2).max(1) as usize;
        let top_h: usize = lines
            .iter()
            .map(|l| l.width().max(1).div_ceil(inner_w))
            .sum();
        let [top, cyl, bottom] = Layout::vertical([
            Constraint::Length(top_h as u16 + 2),
            Constraint::Length(n as u16 + 3),
            Constraint::Min(6),
        ])
        .areas(area);
        frame.render_widget(
            Paragraph::new(lines)
                .block(Block::bordered().title(" Misfire verdict "))
                .wrap(Wrap { trim: false }),
            top,
        );
        self.render_table(frame, cyl, v, n);
        self.render_history(frame, bottom, v, n);
    }

    /// Per cylinder: pi (bar and number), misfires counted, the current 200- and
    /// 1000-revolution windows, the code, the CUSUM warning, the ECU's Mode 06 count; on wide
    /// terminals also the thesis's every-cycle pi and the rate over the whole run.
    fn render_table(&self, frame: &mut Frame, area: Rect, v: &MisfireView, n: usize) {
        let inner = area.width.saturating_sub(2);
        let wide = inner >= 110;
        // Fixed columns: cyl, pi, misfires, 200 rev, 1000 rev, code, CUSUM, ECU (+ gaps).
        let fixed = 3 + 5 + 8 + 10 + 10 + 15 + 5 + 5 + 8 + if wide { 9 + 7 + 2 } else { 0 };
        let bar_w = inner.saturating_sub(fixed).min(40);
        let show_bar = bar_w >= 5;
        let reg = v.regulation.as_ref();
        let rows: Vec<Row> = (0..n)
            .map(|i| {
                let p = v.limiting_probability.get(i).copied();
                let colour = if named(v, i, p) {
                    Color::Red
                } else {
                    Color::Green
                };
                let c = reg.and_then(|r| r.cylinders.get(i));
                let window = |m: Option<(u32, f64)>| {
                    m.map_or("-".into(), |(m, r)| format!("{m} {:.1}%", r * 100.0))
                };
                let mut cells = vec![Span::raw(format!("{}", i + 1))];
                if show_bar {
                    cells.push(Span::styled(
                        bar(p.unwrap_or(0.0), bar_w as usize),
                        Style::new().fg(colour),
                    ));
                }
                cells.push(Span::styled(
                    p.map_or("-".into(), |p| format!("{p:.3}")),
                    Style::new().fg(colour),
                ));
                if wide {
                    cells.push(Span::raw(
                        v.every_cycle_pi
                            .get(i)
                            .map_or("-".into(), |p| format!("{p:.3}")),
                    ));
                    cells.push(Span::raw(
                        v.misfire_rate
                            .get(i)
                            .map_or("-".into(), |r| format!("{:.1}%", r * 100.0)),
                    ));
                }
                cells.push(Span::raw(
                    v.misfire_counts
                        .get(i)
                        .map_or("-".into(), |c| c.to_string()),
                ));
                cells.push(Span::raw(window(c.map(|c| (c.misfires_200, c.rate_200)))));
                cells.push(Span::raw(window(c.map(|c| (c.misfires_1000, c.rate_1000)))));
                let code = c.map_or("-".into(), |c| code_cell(i + 1, c));
                let code_style = match c.map(|c| c.code) {
                    Some(CodeState::Confirmed) => Style::new().fg(Color::Red),
                    Some(CodeState::Pending) => Style::new().fg(Color::Yellow),
                    _ => Style::new(),
                };
                cells.push(Span::styled(code, code_style));
                cells.push(match c {
                    Some(c) if c.early_warning => {
                        Span::styled("alarm", Style::new().fg(Color::Yellow))
                    }
                    Some(_) => Span::raw("ok"),
                    None => Span::raw("-"),
                });
                cells.push(Span::raw(
                    v.ecu_counts
                        .get(i)
                        .copied()
                        .flatten()
                        .map_or("-".into(), |c| c.to_string()),
                ));
                Row::new(cells)
            })
            .collect();
        // (header, width) of each column, in the order of the cells above.
        let mut columns: Vec<(&str, u16)> = vec![("Cyl", 3)];
        if show_bar {
            let name = if bar_w >= 20 {
                "limiting probability"
            } else {
                "pi"
            };
            columns.push((name, bar_w));
        }
        columns.push((if show_bar { "" } else { "pi" }, 5));
        if wide {
            columns.extend([("pi thesis", 9), ("rate", 7)]);
        }
        columns.extend([
            ("misfires", 8),
            ("200 rev", 10),
            ("1000 rev", 10),
            ("code", 15),
            ("CUSUM", 5),
            ("ECU", 5),
        ]);
        let head: Vec<&str> = columns.iter().map(|c| c.0).collect();
        let widths: Vec<Constraint> = columns.iter().map(|c| Constraint::Length(c.1)).collect();
        let windows = reg.map_or(String::new(), |r| {
            format!(
                " windows {}/{} and {}/{} rev;",
                r.revs_200,
                misfire::regulation::CATALYST_REVS,
                r.revs_1000,
                misfire::regulation::EMISSION_REVS
            )
        });
        let table = Table::new(rows, widths)
            .header(Row::new(head).style(header()))
            .block(Block::bordered().title(format!(
                " Per cylinder:{windows} threshold {:.2} ",
                v.threshold
            )));
        frame.render_widget(table, area);
    }

    /// The transition counts F and the convergence chart of pi.
    fn render_history(&self, frame: &mut Frame, bottom: Rect, v: &MisfireView, n: usize) {
        let [matrix, chart] =
            Layout::horizontal([Constraint::Length((n as u16) * 8 + 8), Constraint::Min(20)])
                .areas(bottom);
        let mut mrows: Vec<Row> = Vec::new();
        for (i, row) in v.transition_counts.iter().enumerate() {
            let mut cells = vec![format!("{}", i + 1)];
            cells.extend(row.iter().map(|c| c.to_string()));
            mrows.push(Row::new(cells));
        }
        let mut head = vec!["from\\to".to_string()];
        head.extend((1..=n).map(|i| i.to_string()));
        let mut widths = vec![Constraint::Length(7)];
        widths.extend((0..n).map(|_| Constraint::Length(7)));
        frame.render_widget(
            Table::new(mrows, widths)
                .header(Row::new(head).style(header()))
                .block(Block::bordered().title(" Transition counts F ")),
            matrix,
        );

        let series: Vec<Vec<(f64, f64)>> = (0..n)
            .map(|c| {
                v.convergence
                    .iter()
                    .filter_map(|(cycle, pi)| pi.get(c).map(|p| (*cycle as f64, *p)))
                    .collect()
            })
            .collect();
        let x_max = v.convergence.last().map_or(1.0, |c| c.0.max(1) as f64);
        let datasets: Vec<Dataset> = series
            .iter()
            .enumerate()
            .map(|(i, pts)| {
                Dataset::default()
                    .name(format!("cyl {}", i + 1))
                    .marker(Marker::Braille)
                    .graph_type(GraphType::Line)
                    .style(Style::new().fg(CYL_COLOURS[i % CYL_COLOURS.len()]))
                    .data(pts)
            })
            .collect();
        let chart_w = Chart::new(datasets)
            .block(Block::bordered().title(" Convergence of pi over engine cycles "))
            .hidden_legend_constraints((Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)))
            .x_axis(
                Axis::default()
                    .bounds([0.0, x_max])
                    .labels(["0".to_string(), format!("{x_max:.0}")]),
            )
            .y_axis(Axis::default().bounds([0.0, 1.0]).labels(["0", "0.5", "1"]));
        frame.render_widget(chart_w, chart);
    }
}

impl Screen for MisfireScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let title = " Misfire monitor ";
        if let Some(e) = &self.feed_error {
            if self.data.is_none() {
                return frame.render_widget(
                    Paragraph::new(vec![Line::styled(
                        format!("The misfire source did not open: {e}"),
                        Style::new().fg(Color::Yellow),
                    )])
                    .block(Block::bordered().title(title))
                    .wrap(Wrap { trim: false }),
                    area,
                );
            }
        }
        if !self.connected && self.feed.is_none() {
            return not_connected(frame, area, title);
        }
        match &self.data {
            None => frame.render_widget(
                Paragraph::new("Reading the misfire monitor...")
                    .block(Block::bordered().title(title)),
                area,
            ),
            Some(Err(e)) => frame.render_widget(
                Paragraph::new(vec![
                    Line::styled(e.clone(), Style::new().fg(Color::Yellow)),
                    Line::from(""),
                    Line::from(
                        "The misfire view needs crank tooth events: the obdkit dongle's crank",
                    ),
                    Line::from(
                        "tap, a recorded tooth file, or the simulator. The ECU's own counts are",
                    ),
                    Line::from("on the Mode 06 screen (5)."),
                ])
                .block(Block::bordered().title(title))
                .wrap(Wrap { trim: false }),
                area,
            ),
            Some(Ok(v)) => self.render_view(frame, area, v),
        }
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        match key.code {
            KeyCode::Char('r') if self.connected || self.feed.is_some() => vec![Request::Misfire],
            _ => Vec::new(),
        }
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
