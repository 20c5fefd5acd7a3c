//! Overview screen: VIN (decoded offline: manufacturer, country, model year, check digit),
//! protocol, ECUs, MIL state, DTC count, the emissions inspection verdict (US EPA rules) and
//! the readiness monitors (SAE J1979 service 01 PID 01, service 09).

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Table, Wrap};

use super::Screen;
use super::common::{header, read_or_explain};
use crate::inspect;
use crate::vehicle::Overview;
use crate::worker::Request;

/// The Overview screen's state.
#[derive(Default)]
pub struct OverviewScreen {
    /// Whether a device is connected.
    pub connected: bool,
    /// The last overview read, or its error.
    pub data: Option<Result<Overview, String>>,
}

const KEYS: &[(&str, &str)] = &[("r", "read again")];

impl Screen for OverviewScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let title = " Overview ";
        let Some(ov) = read_or_explain(frame, area, title, self.connected, &self.data) else {
            return;
        };
        let [top, bottom] =
            // One spare line: the inspection verdict wraps when its reasons are long.
            Layout::vertical([Constraint::Length(10), Constraint::Min(3)]).areas(area);
        let ecus: Vec<String> = ov.ecus.iter().map(|e| e.label()).collect();
        let mil = if ov.mil_on {
            Span::styled("ON  (check engine lamp lit)", Style::new().fg(Color::Red))
        } else {
            Span::styled("off", Style::new().fg(Color::Green))
        };
        let verdict = inspect::verdict(ov, &obd_service::inspection::RuleSet::us_epa(), Vec::new());
        let verdict_colour = match verdict.outcome {
            obd_service::inspection::Outcome::Pass => Color::Green,
            obd_service::inspection::Outcome::Fail => Color::Red,
            obd_service::inspection::Outcome::NotSubject => Color::DarkGray,
        };
        let vin_detail = inspect::decode_vin(ov).map_or(String::new(), |d| inspect::vin_line(&d));
        let lines = vec![
            Line::from(format!(
                "VIN        {}",
                ov.vin.as_deref().unwrap_or("(not reported)")
            )),
            Line::from(format!("           {vin_detail}")),
            Line::from(format!("Protocol   {}", ov.protocol)),
            Line::from(format!("ECUs       {}", ecus.join(", "))),
            Line::from(vec![Span::raw("MIL        "), mil]),
            Line::from(format!(
                "DTCs       {} confirmed (see screen 3)",
                ov.dtc_count
            )),
            Line::from(vec![
                Span::raw("Inspection "),
                Span::styled(verdict.summary(), Style::new().fg(verdict_colour)),
                Span::styled("  (US EPA rules)", Style::new().fg(Color::DarkGray)),
            ]),
        ];
        frame.render_widget(
            Paragraph::new(lines)
                .wrap(Wrap { trim: false })
                .block(Block::bordered().title(title)),
            top,
        );
        let rows: Vec<Row> = ov
            .readiness
            .iter()
            .map(|r| {
                let (text, colour) = match (r.supported, r.complete) {
                    (false, _) => ("not on this car", Color::DarkGray),
                    (true, true) => ("complete", Color::Green),
                    (true, false) => ("NOT READY", Color::Yellow),
                };
                Row::new(vec![
                    Span::raw(r.name.clone()),
                    Span::styled(text, Style::new().fg(colour)),
                ])
            })
            .collect();
        let table = Table::new(rows, [Constraint::Length(32), Constraint::Min(10)])
            .header(Row::new(vec!["Monitor", "Status"]).style(header()))
            .block(Block::bordered().title(" Readiness monitors "));
        frame.render_widget(table, bottom);
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        match key.code {
            KeyCode::Char('r') if self.connected => {
                self.data = None;
                vec![Request::Overview]
            }
            _ => Vec::new(),
        }
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
