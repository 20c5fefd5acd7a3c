//! Live data screen: choose service 01 PIDs, see values in metric or imperial units, gauges,
//! sparklines and a chart over time, with the measured refresh rate. History is bounded
//! ([`crate::history`]), so memory does not grow with time.

use std::time::Duration;

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{
    Axis, Block, Chart, Dataset, Gauge, GraphType, List, ListItem, ListState, Paragraph, Sparkline,
};

use super::Screen;
use super::common::{move_cursor, not_connected, selected};
use crate::history::{DEFAULT_CAPACITY, History};
use crate::pid::{COMMON_PIDS, Pid};
use crate::units::{Unit, UnitSystem};
use crate::vehicle::LiveValue;
use crate::worker::Request;

/// At most this many PIDs are polled together.
pub const MAX_LIVE_PIDS: usize = 8;
/// At most this many value series are kept (multi-value PIDs give several).
pub const MAX_SERIES: usize = 16;

/// One value series.
pub struct Series {
    /// The PID it comes from.
    pub pid: Pid,
    /// Its name.
    pub name: String,
    /// Its SI unit.
    pub unit: Unit,
    /// The bounded history.
    pub history: History,
}

/// The Live data screen's state.
pub struct LiveScreen {
    /// Whether a device is connected.
    pub connected: bool,
    available: Vec<Pid>,
    cursor: usize,
    chosen: Vec<Pid>,
    /// Whether live polling runs.
    pub running: bool,
    interval_ms: u64,
    /// Fast mode: read as fast as the link answers (no wait between reads); the chart still
    /// redraws at the terminal's frame rate.
    fast: bool,
    rate_hz: f64,
    units: UnitSystem,
    series: Vec<Series>,
    error: Option<String>,
    /// Where `x` writes the CSV export (the current directory by default).
    pub export_dir: std::path::PathBuf,
    note: Option<String>,
}

const KEYS: &[(&str, &str)] = &[
    ("Up / Down", "move in the PID list"),
    ("Space", "choose / drop a PID (up to 8)"),
    ("s", "start / stop reading"),
    ("+ / -", "slower / faster refresh"),
    (
        "f",
        "fast: read as fast as the link answers / back to the interval",
    ),
    ("u", "metric / imperial units"),
    ("x", "export the history to a CSV file"),
    ("g", "export the chart to an SVG file"),
];

impl Default for LiveScreen {
    fn default() -> Self {
        LiveScreen {
            connected: false,
            available: COMMON_PIDS.iter().map(|&p| Pid(p)).collect(),
            cursor: 0,
            chosen: vec![Pid(0x0C), Pid(0x05)],
            running: false,
            interval_ms: 250,
            fast: false,
            rate_hz: 0.0,
            units: UnitSystem::Metric,
            series: Vec::new(),
            error: None,
            export_dir: std::path::PathBuf::from("."),
            note: None,
        }
    }
}

/// A gauge range for a unit (J1979 ranges clipped to what an engine shows).
fn gauge_range(unit: Unit) -> (f64, f64) {
    match unit {
        Unit::Rpm => (0.0, 8000.0),
        Unit::KmPerHour => (0.0, 250.0),
        Unit::Celsius => (-40.0, 150.0),
        Unit::Percent => (0.0, 100.0),
        Unit::KiloPascal => (0.0, 255.0),
        Unit::GramsPerSecond => (0.0, 300.0),
        Unit::Volt => (0.0, 18.0),
        Unit::Degree => (-64.0, 64.0),
        _ => (0.0, 1.0),
    }
}

impl LiveScreen {
    /// The PIDs the car supports (replaces the default list; unsupported chosen PIDs drop).
    pub fn set_supported(&mut self, pids: Vec<Pid>) {
        // Only PIDs that carry numbers (not the bitmaps, monitor status, fuel system state...).
        let pids: Vec<Pid> = pids
            .into_iter()
            .filter(|p| {
                obd_service::pid_info(p.0)
                    .is_some_and(|i| matches!(i.kind, obd_service::pid::PidKind::Linear(_)))
            })
            .collect();
        if pids.is_empty() {
            return;
        }
        self.chosen.retain(|p| pids.contains(p));
        self.available = pids;
        self.cursor = 0;
    }

    /// The chosen PIDs.
    pub fn chosen(&self) -> &[Pid] {
        &self.chosen
    }

    /// The series (for tests and the memory figure).
    pub fn series(&self) -> &[Series] {
        &self.series
    }

    /// The request that starts polling with the current choice.
    pub fn start_request(&self) -> Request {
        Request::StartLive {
            pids: self.chosen.clone(),
            interval: if self.fast {
                Duration::ZERO
            } else {
                Duration::from_millis(self.interval_ms)
            },
        }
    }

    /// Whether fast mode is on.
    pub fn fast(&self) -> bool {
        self.fast
    }

    /// One live read from the worker.
    pub fn apply(&mut self, at: f64, values: Result<Vec<LiveValue>, String>, rate_hz: f64) {
        self.rate_hz = rate_hz;
        match values {
            Err(e) => self.error = Some(e),
            Ok(values) => {
                self.error = None;
                for v in values {
                    if let Some(s) = self
                        .series
                        .iter_mut()
                        .find(|s| s.pid == v.pid && s.name == v.name)
                    {
                        s.history.push((at, v.value));
                    } else if self.series.len() < MAX_SERIES {
                        let mut h = History::new(DEFAULT_CAPACITY);
                        h.push((at, v.value));
                        self.series.push(Series {
                            pid: v.pid,
                            name: v.name,
                            unit: v.unit,
                            history: h,
                        });
                    }
                }
            }
        }
    }

    /// Write the history as CSV into [`LiveScreen::export_dir`]; returns the file written.
    pub fn export_csv(&mut self) -> std::io::Result<std::path::PathBuf> {
        let csv = crate::export::live_csv(&self.columns(), self.units);
        self.save("csv", csv)
    }

    /// Write the chart of every value as SVG into [`LiveScreen::export_dir`].
    pub fn export_svg(&mut self) -> std::io::Result<std::path::PathBuf> {
        let svg = crate::export::live_svg("obdkit live data", &self.columns(), self.units);
        self.save("svg", svg)
    }

    fn columns(&self) -> Vec<crate::export::Column<'_>> {
        self.series
            .iter()
            .map(|s| crate::export::Column {
                pid: s.pid,
                name: &s.name,
                unit: s.unit,
                history: &s.history,
            })
            .collect()
    }

    /// `contents` as `obdkit-live-<unix seconds>.<ext>` in the export directory.
    fn save(&self, ext: &str, contents: String) -> std::io::Result<std::path::PathBuf> {
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let path = self.export_dir.join(format!("obdkit-live-{stamp}.{ext}"));
        std::fs::write(&path, contents)?;
        Ok(path)
    }

    fn fmt_value(&self, s: &Series) -> String {
        match s.history.last() {
            None => "-".into(),
            Some((_, v)) => {
                let (x, sym) = s.unit.display(v, self.units);
                format!("{x:.1} {sym}")
            }
        }
    }

    fn render_values(&self, frame: &mut Frame, area: Rect) {
        let rate = if self.running && self.fast {
            format!(
                "{:.1} reads/s (fast: as fast as the link answers)",
                self.rate_hz
            )
        } else if self.running {
            format!(
                "{:.1} reads/s (every {} ms asked)",
                self.rate_hz, self.interval_ms
            )
        } else {
            "stopped - press s to start".into()
        };
        let unit_name = match self.units {
            UnitSystem::Metric => "metric",
            UnitSystem::Imperial => "imperial",
        };
        let mut lines = vec![Line::from(format!("Refresh: {rate}   Units: {unit_name}"))];
        if let Some(e) = &self.error {
            lines.push(Line::styled(e.clone(), Style::new().fg(Color::Red)));
        }
        if let Some(n) = &self.note {
            lines.push(Line::styled(n.clone(), Style::new().fg(Color::Green)));
        }
        for s in &self.series {
            lines.push(Line::from(format!(
                "{:<30} {:>14}",
                s.name,
                self.fmt_value(s)
            )));
        }
        if self.series.is_empty() && self.running {
            lines.push(Line::from("waiting for the first value..."));
        }
        frame.render_widget(
            Paragraph::new(lines).block(Block::bordered().title(" Values ")),
            area,
        );
    }

    fn render_gauges(&self, frame: &mut Frame, area: Rect) {
        let shown: Vec<&Series> = self.series.iter().take(3).collect();
        if shown.is_empty() {
            return;
        }
        let areas = Layout::vertical(shown.iter().map(|_| Constraint::Length(3))).split(area);
        for (s, a) in shown.iter().zip(areas.iter()) {
            let Some((_, v)) = s.history.last() else {
                continue;
            };
            let (lo, hi) = gauge_range(s.unit);
            let (lo, hi) = if s.unit == Unit::None || s.unit == Unit::Count {
                s.history
                    .range()
                    .map(|(a, b)| (a.min(0.0), b.max(1.0)))
                    .unwrap_or((lo, hi))
            } else {
                (lo, hi)
            };
            let ratio = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
            let g = Gauge::default()
                .block(Block::bordered().title(format!(" {} ", s.name)))
                .gauge_style(Style::new().fg(Color::Cyan))
                .ratio(if ratio.is_finite() { ratio } else { 0.0 })
                .label(self.fmt_value(s));
            frame.render_widget(g, *a);
        }
    }

    fn render_sparklines(&self, frame: &mut Frame, area: Rect) {
        let shown: Vec<&Series> = self.series.iter().take(4).collect();
        if shown.is_empty() {
            return;
        }
        let areas = Layout::vertical(shown.iter().map(|_| Constraint::Length(3))).split(area);
        for (s, a) in shown.iter().zip(areas.iter()) {
            let (lo, hi) = s.history.range().unwrap_or((0.0, 0.0));
            let span = if hi > lo { hi - lo } else { 1.0 };
            let width = a.width.saturating_sub(2) as usize;
            let skip = s.history.len().saturating_sub(width);
            // 13..=100 so a flat signal shows as a low line rather than nothing.
            let data: Vec<u64> = s
                .history
                .iter()
                .skip(skip)
                .map(|(_, v)| 13 + ((v - lo) / span * 87.0).clamp(0.0, 87.0) as u64)
                .collect();
            let sp = Sparkline::default()
                .block(Block::bordered().title(format!(" {} trend ", s.name)))
                .style(Style::new().fg(Color::Green))
                .max(100)
                .data(&data);
            frame.render_widget(sp, *a);
        }
    }

    fn render_chart(&self, frame: &mut Frame, area: Rect) {
        let Some(s) = self.series.first() else {
            frame.render_widget(Block::bordered().title(" Chart "), area);
            return;
        };
        let pts: Vec<(f64, f64)> = s
            .history
            .iter()
            .map(|&(t, v)| (t, s.unit.display(v, self.units).0))
            .collect();
        let (t0, t1) = (
            pts.first().map_or(0.0, |p| p.0),
            pts.last().map_or(1.0, |p| p.0),
        );
        let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
        let (lo, hi) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        };
        let sym = s.unit.display(0.0, self.units).1;
        let ds = Dataset::default()
            .name(s.name.clone())
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Yellow))
            .data(&pts);
        let chart = Chart::new(vec![ds])
            .block(Block::bordered().title(format!(" {} over time ({sym}) ", s.name)))
            .x_axis(
                Axis::default()
                    .bounds([t0, t1])
                    .labels([format!("{t0:.0}s"), format!("{t1:.0}s")]),
            )
            .y_axis(
                Axis::default()
                    .bounds([lo, hi])
                    .labels([format!("{lo:.0}"), format!("{hi:.0}")]),
            );
        frame.render_widget(chart, area);
    }
}

impl Screen for LiveScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        if !self.connected {
            return not_connected(frame, area, " Live data ");
        }
        let [list_area, main] =
            Layout::horizontal([Constraint::Length(40), Constraint::Min(20)]).areas(area);
        let items: Vec<ListItem> = self
            .available
            .iter()
            .map(|p| {
                let mark = if self.chosen.contains(p) {
                    "[x]"
                } else {
                    "[ ]"
                };
                ListItem::new(format!("{mark} {p} {}", p.label()))
            })
            .collect();
        let list = List::new(items)
            .block(
                Block::bordered().title(format!(" PIDs ({}/{MAX_LIVE_PIDS}) ", self.chosen.len())),
            )
            .highlight_style(selected());
        let mut st = ListState::default().with_selected(Some(self.cursor));
        frame.render_stateful_widget(list, list_area, &mut st);

        let n = self.series.len().clamp(1, 4) as u16 + u16::from(self.note.is_some());
        let [top, mid, chart] = Layout::vertical([
            Constraint::Length(n + 3),
            Constraint::Length(3 * n.min(3)),
            Constraint::Min(6),
        ])
        .areas(main);
        let [gauges, sparks] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(mid);
        self.render_values(frame, top);
        self.render_gauges(frame, gauges);
        self.render_sparklines(frame, sparks);
        self.render_chart(frame, chart);
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if !self.connected {
            return Vec::new();
        }
        let restart = |s: &Self| {
            if s.running {
                vec![s.start_request()]
            } else {
                Vec::new()
            }
        };
        if move_cursor(&mut self.cursor, self.available.len(), key.code) {
            return Vec::new();
        }
        match key.code {
            KeyCode::Char(' ') | KeyCode::Enter => {
                if let Some(&p) = self.available.get(self.cursor) {
                    if let Some(i) = self.chosen.iter().position(|&c| c == p) {
                        self.chosen.remove(i);
                        self.series.retain(|s| s.pid != p);
                    } else if self.chosen.len() < MAX_LIVE_PIDS {
                        self.chosen.push(p);
                    }
                    return restart(self);
                }
            }
            KeyCode::Char('s') => {
                self.running = !self.running;
                return if self.running {
                    vec![self.start_request()]
                } else {
                    vec![Request::StopLive]
                };
            }
            KeyCode::Char('+') => {
                self.interval_ms = (self.interval_ms * 2).min(10_000);
                return restart(self);
            }
            KeyCode::Char('-') => {
                self.interval_ms = (self.interval_ms / 2).max(50);
                return restart(self);
            }
            KeyCode::Char('f') => {
                self.fast = !self.fast;
                return restart(self);
            }
            KeyCode::Char('u') => self.units = self.units.toggled(),
            KeyCode::Char('g') => {
                self.note = Some(match self.export_svg() {
                    Ok(p) => format!("saved {}", p.display()),
                    Err(e) => format!("export failed: {e}"),
                });
            }
            KeyCode::Char('x') => {
                self.note = Some(match self.export_csv() {
                    Ok(p) => format!("saved {}", p.display()),
                    Err(e) => format!("export failed: {e}"),
                });
            }
            _ => {}
        }
        Vec::new()
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
