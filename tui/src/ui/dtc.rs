//! Trouble codes screen: stored, pending and permanent codes per ECU with descriptions
//! (services 03, 07, 0A), the freeze frame behind them (service 02), and clearing (service 04)
//! only after the user types `CLEAR` in a dialog that warns what clearing erases.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Row, Table, TableState, Wrap};

use super::Screen;
use super::common::{centered, header, move_cursor, read_or_explain, selected};
use crate::units::UnitSystem;
use crate::vehicle::{CLEAR_WORD, ClearConfirmation, Dtc, DtcKind, EcuDtcs, FreezeFrame};
use crate::worker::Request;

/// The Trouble codes screen's state.
#[derive(Default)]
pub struct DtcScreen {
    /// Whether a device is connected.
    pub connected: bool,
    codes: Option<Result<Vec<EcuDtcs>, String>>,
    freeze: Option<Result<Vec<FreezeFrame>, String>>,
    cursor: usize,
    confirm: Option<String>,
    confirm_error: bool,
    /// The outcome of the last clear, shown above the table.
    pub message: Option<(bool, String)>,
}

const KEYS: &[(&str, &str)] = &[
    (
        "Up / Down",
        "choose a code (its freeze frame shows on the right)",
    ),
    ("r", "read codes again"),
    ("c", "clear codes (asks you to type CLEAR)"),
];

impl DtcScreen {
    /// New codes and freeze frames from the worker.
    pub fn set(
        &mut self,
        codes: Result<Vec<EcuDtcs>, String>,
        freeze: Result<Vec<FreezeFrame>, String>,
    ) {
        self.codes = Some(codes);
        self.freeze = Some(freeze);
        self.cursor = 0;
    }

    /// True when codes have been read (or failed) since the last request.
    pub fn loaded(&self) -> bool {
        self.codes.is_some()
    }

    /// Mark as waiting for a fresh read.
    pub fn reload(&mut self) -> Vec<Request> {
        self.codes = None;
        self.freeze = None;
        vec![Request::Dtcs]
    }

    fn rows(&self) -> Vec<(&str, &Dtc)> {
        match &self.codes {
            Some(Ok(list)) => list
                .iter()
                .flat_map(|e| e.codes.iter().map(move |c| (e.ecu.as_str(), c)))
                .collect(),
            _ => Vec::new(),
        }
    }

    fn render_confirm(&self, frame: &mut Frame, area: Rect, typed: &str) {
        let r = centered(area, 72, 14);
        frame.render_widget(Clear, r);
        let mut lines = vec![
            Line::styled("Clear all trouble codes?", header().fg(Color::Red)),
            Line::from(""),
            Line::from("This also ERASES the freeze frames and RESETS every readiness monitor:"),
            Line::from("the car will fail an emissions inspection until it has been driven"),
            Line::from("enough for the monitors to run again. Permanent codes stay."),
            Line::from(""),
            Line::from("Switch the ENGINE OFF first (ignition on), then"),
            Line::from(vec![
                Span::raw(format!("type {CLEAR_WORD} and press Enter:  ")),
                Span::styled(format!("{typed}_"), Style::new().fg(Color::Yellow)),
            ]),
            Line::from("Esc cancels."),
        ];
        if self.confirm_error {
            lines.push(Line::styled(
                format!("Not cleared: type exactly {CLEAR_WORD} (capital letters)."),
                Style::new().fg(Color::Red),
            ));
        }
        frame.render_widget(
            Paragraph::new(lines)
                .block(Block::bordered().title(" Confirm clearing (service 04) "))
                .wrap(Wrap { trim: false }),
            r,
        );
    }
}

fn kind_style(k: DtcKind) -> Style {
    match k {
        DtcKind::Stored => Style::new().fg(Color::Red),
        DtcKind::Pending => Style::new().fg(Color::Yellow),
        DtcKind::Permanent => Style::new().fg(Color::Magenta),
    }
}

impl Screen for DtcScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let title = " Trouble codes ";
        let Some(list) = read_or_explain(frame, area, title, self.connected, &self.codes) else {
            return;
        };
        let [msg_area, body] = Layout::vertical([
            Constraint::Length(if self.message.is_some() { 1 } else { 0 }),
            Constraint::Min(3),
        ])
        .areas(area);
        if let Some((ok, m)) = &self.message {
            let colour = if *ok { Color::Green } else { Color::Red };
            frame.render_widget(
                Paragraph::new(m.clone()).style(Style::new().fg(colour)),
                msg_area,
            );
        }
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)])
                .areas(body);
        let rows = self.rows();
        let table_rows: Vec<Row> = rows
            .iter()
            .map(|(ecu, c)| {
                Row::new(vec![
                    Span::raw(ecu.to_string()),
                    Span::styled(c.kind.label(), kind_style(c.kind)),
                    Span::raw(c.code.clone()),
                    Span::raw(
                        c.description
                            .clone()
                            .unwrap_or_else(|| "(no description)".into()),
                    ),
                ])
            })
            .collect();
        let total = rows.len();
        let ecus = list.len();
        let table_title = if total == 0 {
            format!("{title}- none stored, pending or permanent ({ecus} ECUs) ")
        } else {
            format!("{title}- {total} on {ecus} ECUs ")
        };
        let table = Table::new(
            table_rows,
            [
                Constraint::Length(4),
                Constraint::Length(9),
                Constraint::Length(6),
                Constraint::Min(10),
            ],
        )
        .header(Row::new(vec!["ECU", "Kind", "Code", "Description"]).style(header()))
        .row_highlight_style(selected())
        .block(Block::bordered().title(table_title));
        let mut state = TableState::default().with_selected((total > 0).then_some(self.cursor));
        frame.render_stateful_widget(table, left, &mut state);

        // Freeze frame of the selected code's ECU (the frame names the code that stored it).
        let sel = rows.get(self.cursor);
        let mut lines: Vec<Line> = Vec::new();
        match &self.freeze {
            Some(Ok(frames)) => {
                let frame_for = sel.and_then(|(ecu, c)| {
                    frames
                        .iter()
                        .find(|f| f.ecu == *ecu && f.dtc.as_deref() == Some(c.code.as_str()))
                        .or_else(|| frames.iter().find(|f| f.ecu == *ecu))
                });
                match frame_for.or(frames.first()) {
                    None => lines.push(Line::from("No freeze frame stored.")),
                    Some(f) => {
                        lines.push(Line::styled(
                            format!(
                                "ECU {}, frame {}, stored by {}",
                                f.ecu,
                                f.frame,
                                f.dtc.as_deref().unwrap_or("unknown code")
                            ),
                            header(),
                        ));
                        for v in &f.values {
                            let (x, sym) = v.unit.display(v.value, UnitSystem::Metric);
                            lines.push(Line::from(format!("{:<24} {x:>8.1} {sym}", v.name)));
                        }
                    }
                }
            }
            Some(Err(e)) => lines.push(Line::styled(e.clone(), Style::new().fg(Color::Red))),
            None => lines.push(Line::from("Reading...")),
        }
        frame.render_widget(
            Paragraph::new(lines).block(Block::bordered().title(" Freeze frame ")),
            right,
        );
        if let Some(typed) = &self.confirm {
            self.render_confirm(frame, area, typed);
        }
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if let Some(typed) = &mut self.confirm {
            match key.code {
                KeyCode::Esc => {
                    self.confirm = None;
                    self.confirm_error = false;
                }
                KeyCode::Backspace => {
                    typed.pop();
                }
                KeyCode::Char(c) if typed.len() < 16 => typed.push(c),
                KeyCode::Enter => match ClearConfirmation::typed(typed) {
                    Some(c) => {
                        self.confirm = None;
                        self.confirm_error = false;
                        self.message = Some((true, "Clearing trouble codes...".into()));
                        return vec![Request::Clear(c)];
                    }
                    None => {
                        self.confirm_error = true;
                        typed.clear();
                    }
                },
                _ => {}
            }
            return Vec::new();
        }
        if !self.connected {
            return Vec::new();
        }
        let n = self.rows().len();
        if move_cursor(&mut self.cursor, n, key.code) {
            return Vec::new();
        }
        match key.code {
            KeyCode::Char('r') => return self.reload(),
            KeyCode::Char('c') => {
                self.confirm = Some(String::new());
                self.confirm_error = false;
            }
            _ => {}
        }
        Vec::new()
    }

    fn captures_text(&self) -> bool {
        self.confirm.is_some()
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
