//! Modules screen (7): the all-modules scan, opt-in and read-only. Every module that
//! answers (engine, transmission, ABS, airbag, body, ...) with its identification and its
//! trouble codes: ISO 14229-1 (UDS) on CAN, ISO 14230-3 (KWP2000) on the K-line
//! ([`obd_uds::scan`]). Negative responses are shown next to the item they refused.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Table, TableState, Wrap};

use super::Screen;
use super::common::{error_panel, header, loading, move_cursor, not_connected, selected};
use crate::worker::Request;
use obd_uds::scan::{ModuleReport, ScanReport};

/// The Modules screen's state.
#[derive(Default)]
pub struct ModulesScreen {
    /// Whether a device is connected.
    pub connected: bool,
    /// The last scan, or why it failed.
    pub data: Option<Result<ScanReport, String>>,
    /// A scan was asked for and has not come back yet.
    pub scanning: bool,
    cursor: usize,
}

const KEYS: &[(&str, &str)] = &[
    ("s", "scan every module (read-only)"),
    ("Up / Down", "choose a module"),
];

/// What the screen says before the first scan.
pub const INTRO: &str = "The all-modules scan asks every module that answers (ABS, airbag, \
    body, transmission, ...) for its identification and its trouble codes, with read-only \
    services only: TesterPresent, ReadDataByIdentifier and ReadDTCInformation (ISO 14229-1, \
    CAN) or ReadEcuIdentification and ReadDTCByStatus (ISO 14230-3, K-line). Nothing is \
    changed or cleared. It takes a few seconds. Press s to scan.";

impl ModulesScreen {
    fn modules(&self) -> &[ModuleReport] {
        match &self.data {
            Some(Ok(r)) => &r.modules,
            _ => &[],
        }
    }

    /// Take a scan's result.
    pub fn set(&mut self, r: Result<ScanReport, String>) {
        self.scanning = false;
        self.cursor = 0;
        self.data = Some(r);
    }
}

fn detail(m: &ModuleReport) -> Vec<Line<'static>> {
    let mut lines = vec![Line::styled(
        format!(
            "{} at {} ({}), answers on {}",
            m.name.as_deref().unwrap_or("Module"),
            m.request_address,
            m.protocol,
            m.ecu
        ),
        header(),
    )];
    for i in &m.identification {
        let (text, style) = match (&i.value, &i.error) {
            (Some(v), _) => (v.clone(), Style::new()),
            (None, Some(e)) => (format!("- ({e})"), Style::new().fg(Color::DarkGray)),
            (None, None) => continue,
        };
        lines.push(Line::from(vec![
            Span::raw(format!("{:<17} ", i.label)),
            Span::styled(text, style),
        ]));
    }
    lines.push(Line::from(""));
    match (&m.dtc_error, m.dtcs.is_empty()) {
        (Some(e), _) => lines.push(Line::styled(
            format!("Codes not read: {e}"),
            Style::new().fg(Color::Red),
        )),
        (None, true) => lines.push(Line::styled(
            "No trouble codes stored.",
            Style::new().fg(Color::Green),
        )),
        (None, false) => lines.push(Line::styled(
            format!("{} trouble code(s)", m.dtcs.len()),
            header(),
        )),
    }
    for d in &m.dtcs {
        let colour = match d.summary {
            "confirmed" | "present now" => Color::Red,
            "pending" | "maturing" => Color::Yellow,
            _ => Color::Reset,
        };
        lines.push(Line::from(vec![
            Span::styled(format!("{:<9} ", d.code), Style::new().fg(colour)),
            Span::styled(format!("{:<10} ", d.summary), Style::new().fg(colour)),
            Span::raw(
                d.description
                    .clone()
                    .unwrap_or_else(|| "no description".into()),
            ),
            Span::raw(
                d.failure_type_text
                    .map(|t| format!(" / {t}"))
                    .unwrap_or_default(),
            ),
        ]));
        if !d.status_bits.is_empty() {
            lines.push(Line::from(format!(
                "          status {:02X}: {}",
                d.status,
                d.status_bits.join(", ")
            )));
        }
        for (what, v) in [("snapshot", &d.snapshot), ("extended data", &d.extended)] {
            if let Some(v) = v {
                lines.push(Line::from(format!("          {what}: {v}")));
            }
        }
    }
    lines
}

impl Screen for ModulesScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let title = " Modules (read-only) ";
        if !self.connected {
            return not_connected(frame, area, title);
        }
        let report = match &self.data {
            None if self.scanning => return loading(frame, area, title),
            None => {
                let p = Paragraph::new(INTRO)
                    .block(Block::bordered().title(title))
                    .wrap(Wrap { trim: true });
                return frame.render_widget(p, area);
            }
            Some(Err(e)) => return error_panel(frame, area, title, e),
            Some(Ok(r)) => r,
        };
        if report.modules.is_empty() {
            let mut lines = vec![Line::from("No module answered.")];
            if let Some(u) = &report.unavailable {
                lines.push(Line::from(format!("Not scanned: {u}")));
            }
            lines.push(Line::from(""));
            lines.push(Line::from("Press s to scan again."));
            let p = Paragraph::new(lines)
                .block(Block::bordered().title(title))
                .wrap(Wrap { trim: true });
            return frame.render_widget(p, area);
        }
        let [list_area, detail_area] =
            Layout::horizontal([Constraint::Length(38), Constraint::Min(30)]).areas(area);
        let rows: Vec<Row> = report
            .modules
            .iter()
            .map(|m| {
                let codes = if m.dtc_error.is_some() {
                    Span::styled("?", Style::new().fg(Color::Yellow))
                } else if m.dtcs.is_empty() {
                    Span::styled("0", Style::new().fg(Color::Green))
                } else {
                    Span::styled(m.dtcs.len().to_string(), Style::new().fg(Color::Red))
                };
                Row::new(vec![
                    Span::raw(m.request_address.clone()),
                    Span::raw(m.name.clone().unwrap_or_else(|| "-".into())),
                    codes,
                ])
            })
            .collect();
        let table = Table::new(
            rows,
            [
                Constraint::Length(9),
                Constraint::Min(12),
                Constraint::Length(5),
            ],
        )
        .header(Row::new(vec!["Address", "Module", "Codes"]).style(header()))
        .row_highlight_style(selected())
        .block(Block::bordered().title(format!("{title}- {} found ", report.modules.len())));
        let mut st = TableState::default().with_selected(Some(self.cursor));
        frame.render_stateful_widget(table, list_area, &mut st);
        if let Some(m) = report.modules.get(self.cursor) {
            let p = Paragraph::new(detail(m))
                .block(
                    Block::bordered()
                        .title(format!(" Identification and codes - {} ", report.scanned)),
                )
                .wrap(Wrap { trim: false });
            frame.render_widget(p, detail_area);
        }
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if !self.connected {
            return Vec::new();
        }
        let n = self.modules().len();
        if move_cursor(&mut self.cursor, n, key.code) {
            return Vec::new();
        }
        match key.code {
            KeyCode::Char('s') | KeyCode::Char('r') if !self.scanning => {
                self.scanning = true;
                self.data = None;
                return vec![Request::Modules];
            }
            _ => {}
        }
        Vec::new()
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
