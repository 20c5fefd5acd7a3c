//! Misfire screen: obdkit's per-cylinder limiting probability (thesis Eq 6.17) as bars with
//! the misfire rates, the transition-count matrix F (Eq 7.2), the convergence of pi over
//! cycles (Figure 7.7), the verdict in words with its threshold, early warnings, and the ECU's
//! own Mode 06 misfire counts beside obdkit's estimate.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph, Row, Table, Wrap};

use super::Screen;
use super::common::{header, not_connected};
use crate::vehicle::MisfireView;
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
        "pi over the threshold and at least 10 misfires counted",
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

/// The verdict in words: one line per cylinder over the threshold, or the all-clear.
pub fn verdict(v: &MisfireView) -> Vec<String> {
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

fn bar(p: f64, width: usize) -> String {
    let n = ((p.clamp(0.0, 1.0)) * width as f64).round() as usize;
    format!("{}{}", "#".repeat(n), ".".repeat(width - n))
}

impl MisfireScreen {
    fn render_view(&self, frame: &mut Frame, area: Rect, v: &MisfireView) {
        let n = v
            .limiting_probability
            .len()
            .max(v.misfire_rate.len())
            .max(v.transition_counts.len());
        let verdict = verdict(v);
        let [top, cyl, bottom] = Layout::vertical([
            Constraint::Length(
                verdict.len() as u16
                    + v.warnings.len() as u16
                    + 3
                    + u16::from(!v.status.is_empty()),
            ),
            Constraint::Length(n as u16 + 3),
            Constraint::Min(6),
        ])
        .areas(area);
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
        frame.render_widget(
            Paragraph::new(lines)
                .block(Block::bordered().title(" Misfire verdict "))
                .wrap(Wrap { trim: false }),
            top,
        );

        let bar_w = (cyl.width as usize).saturating_sub(70).clamp(10, 40);
        let rows: Vec<Row> = (0..n)
            .map(|i| {
                let p = v.limiting_probability.get(i).copied();
                let colour = if p.is_some_and(|p| p > v.threshold) {
                    Color::Red
                } else {
                    Color::Green
                };
                let rate = v
                    .misfire_rate
                    .get(i)
                    .map_or("-".into(), |r| format!("{:.1} %", r * 100.0));
                let ecu = v
                    .ecu_counts
                    .get(i)
                    .copied()
                    .flatten()
                    .map_or("-".into(), |c| c.to_string());
                Row::new(vec![
                    Span::raw(format!("{}", i + 1)),
                    Span::styled(bar(p.unwrap_or(0.0), bar_w), Style::new().fg(colour)),
                    Span::raw(p.map_or("-".into(), |p| format!("{p:.3}"))),
                    Span::raw(
                        v.every_cycle_pi
                            .get(i)
                            .map_or("-".into(), |p| format!("{p:.3}")),
                    ),
                    Span::raw(rate),
                    Span::raw(
                        v.misfire_counts
                            .get(i)
                            .map_or("-".into(), |c| c.to_string()),
                    ),
                    Span::raw(ecu),
                ])
            })
            .collect();
        let table = Table::new(
            rows,
            [
                Constraint::Length(4),
                Constraint::Length(bar_w as u16),
                Constraint::Length(6),
                Constraint::Length(9),
                Constraint::Length(9),
                Constraint::Length(9),
                Constraint::Length(12),
            ],
        )
        .header(
            Row::new(vec![
                "Cyl",
                "limiting probability",
                "pi",
                "pi thesis",
                "rate",
                "misfires",
                "ECU Mode 06",
            ])
            .style(header()),
        )
        .block(Block::bordered().title(format!(
            " Per cylinder (healthy = {:.2} each; threshold {:.2}) ",
            if n > 0 { 1.0 / n as f64 } else { 0.0 },
            v.threshold
        )));
        frame.render_widget(table, cyl);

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
