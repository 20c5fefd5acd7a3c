//! Mode 06 screen: on-board monitor test results with min / max, pass / fail and the margin
//! to the nearer limit, failed and near-limit tests first (SAE J1979 service 06), and the
//! misfire counts per cylinder (MIDs A2-AD, TIDs 0B / 0C) beside obdkit's crank monitor's.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Table, TableState};

use super::Screen;
use super::common::{header, move_cursor, read_or_explain, selected};
use crate::vehicle::Mode06Result;
use crate::worker::Request;
use obd_service::mode06::Standing;

/// TID of the EWMA misfire count over the last 10 driving cycles (J1979 Appendix E).
pub const TID_MISFIRE_EWMA: u8 = 0x0B;
/// TID of the misfire count of the last / current driving cycle.
pub const TID_MISFIRE_CYCLE: u8 = 0x0C;

/// The Mode 06 screen's state.
#[derive(Default)]
pub struct Mode06Screen {
    /// Whether a device is connected.
    pub connected: bool,
    /// The last results read, or the error.
    pub data: Option<Result<Vec<Mode06Result>, String>>,
    /// Misfires counted per cylinder 1..N by obdkit's crank monitor (the Misfire screen's
    /// source), when one runs.
    pub monitor_counts: Option<Vec<u32>>,
    cursor: usize,
}

const KEYS: &[(&str, &str)] = &[("Up / Down", "scroll"), ("r", "read again")];

/// Per-cylinder misfire counts from Mode 06 results: `(cylinder, ewma, this cycle)`.
pub fn misfire_counts(results: &[Mode06Result]) -> Vec<(u8, Option<f64>, Option<f64>)> {
    let mut out: Vec<(u8, Option<f64>, Option<f64>)> = Vec::new();
    for r in results {
        let Some(cyl) = r.misfire_cylinder() else {
            continue;
        };
        let entry = match out.iter_mut().find(|e| e.0 == cyl) {
            Some(e) => e,
            None => {
                out.push((cyl, None, None));
                out.last_mut().expect("just pushed")
            }
        };
        match r.tid {
            TID_MISFIRE_EWMA => entry.1 = Some(r.value),
            TID_MISFIRE_CYCLE => entry.2 = Some(r.value),
            _ => {}
        }
    }
    out.sort_by_key(|e| e.0);
    out
}

/// The ECU's misfire count (TID $0B, the EWMA over ten driving cycles) of cylinders 1..=n,
/// as the Misfire screen shows it beside obdkit's estimate.
pub fn ecu_counts(results: &[Mode06Result], n: usize) -> Vec<Option<u32>> {
    let counts = misfire_counts(results);
    (1..=n.min(12) as u8)
        .map(|c| {
            counts
                .iter()
                .find(|e| e.0 == c)
                .and_then(|e| e.1)
                .map(|x| x as u32)
        })
        .collect()
}

impl Screen for Mode06Screen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let title = " Mode 06 monitor results ";
        let Some(results) = read_or_explain(frame, area, title, self.connected, &self.data) else {
            return;
        };
        let counts = misfire_counts(results);
        let [table_area, mis_area] = Layout::vertical([
            Constraint::Min(5),
            Constraint::Length(counts.len() as u16 + 3),
        ])
        .areas(area);
        let rows: Vec<Row> = results
            .iter()
            .map(|r| {
                let verdict = match r.standing() {
                    Standing::Passed => Span::styled("pass", Style::new().fg(Color::Green)),
                    Standing::NearLimit => Span::styled("near", Style::new().fg(Color::Yellow)),
                    Standing::Failed => Span::styled("FAIL", Style::new().fg(Color::Red)),
                };
                let margin = r
                    .margin
                    .map_or("-".to_string(), |m| format!("{:.0} %", m * 100.0));
                Row::new(vec![
                    Span::raw(r.ecu.clone()),
                    Span::raw(format!("{:02X}", r.mid)),
                    Span::raw(format!("{:02X}", r.tid)),
                    Span::raw(r.name.clone()),
                    Span::raw(format!("{:.3}", r.value)),
                    Span::raw(format!("{:.3}", r.min)),
                    Span::raw(format!("{:.3}", r.max)),
                    Span::raw(margin),
                    verdict,
                ])
            })
            .collect();
        let failed = results.iter().filter(|r| !r.passed()).count();
        let near = results
            .iter()
            .filter(|r| r.standing() == Standing::NearLimit)
            .count();
        let table = Table::new(
            rows,
            [
                Constraint::Length(4),
                Constraint::Length(3),
                Constraint::Length(3),
                Constraint::Min(20),
                Constraint::Length(10),
                Constraint::Length(10),
                Constraint::Length(10),
                Constraint::Length(7),
                Constraint::Length(6),
            ],
        )
        .header(
            Row::new(vec![
                "ECU", "MID", "TID", "Test", "Value", "Min", "Max", "Margin", "Result",
            ])
            .style(header()),
        )
        .row_highlight_style(selected())
        .block(Block::bordered().title(format!(
            "{title}- {} tests, {failed} failed, {near} near a limit ",
            results.len()
        )));
        let mut st =
            TableState::default().with_selected((!results.is_empty()).then_some(self.cursor));
        frame.render_stateful_widget(table, table_area, &mut st);

        let mut lines = vec![Line::styled(
            "Cylinder   ECU: misfires (avg of last 10 cycles)   ECU: misfires (this cycle)   obdkit crank monitor",
            header(),
        )];
        if counts.is_empty() {
            lines.push(Line::from(
                "The ECU reports no per-cylinder misfire counts (MIDs A2-AD).",
            ));
        }
        for (cyl, ewma, cur) in &counts {
            let f = |v: &Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0}"));
            let ours = self
                .monitor_counts
                .as_ref()
                .and_then(|c| c.get(usize::from(*cyl).wrapping_sub(1)))
                .map_or("-".to_string(), |n| n.to_string());
            lines.push(Line::from(format!(
                "{cyl:>8}   {:>39}   {:>26}   {ours:>20}",
                f(ewma),
                f(cur)
            )));
        }
        frame.render_widget(
            Paragraph::new(lines).block(Block::bordered().title(" Misfire counts per cylinder ")),
            mis_area,
        );
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if !self.connected {
            return Vec::new();
        }
        let n = match &self.data {
            Some(Ok(r)) => r.len(),
            _ => 0,
        };
        if move_cursor(&mut self.cursor, n, key.code) {
            return Vec::new();
        }
        if key.code == KeyCode::Char('r') {
            self.data = None;
            return vec![Request::Mode06];
        }
        Vec::new()
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
