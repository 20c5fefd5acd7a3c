//! Connect screen: pick a device (serial ports found, TCP, SocketCAN, SLCAN, KKL, simulator),
//! watch the connection steps, see adapter identity and battery voltage, and get a plain
//! message when the car is off or the cable is wrong.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, List, ListItem, ListState, Paragraph, Wrap};

use super::Screen;
use super::common::{header, selected};
use crate::device::DeviceSpec;
use crate::device::list::DeviceChoice;
use crate::vehicle::Identity;
use crate::worker::Request;

/// Where the connection stands.
#[derive(Clone, Debug, PartialEq)]
pub enum ConnectStatus {
    /// Nothing tried yet.
    Idle,
    /// Connecting; the steps so far.
    Connecting(Vec<String>),
    /// Connected to the adapter and the car.
    Connected(Identity),
    /// The last attempt failed.
    Failed(String),
}

/// The Connect screen's state.
pub struct ConnectScreen {
    choices: Vec<DeviceChoice>,
    list_note: Option<String>,
    cursor: usize,
    editing: Option<String>,
    edit_error: Option<String>,
    /// The connection state shown on the right.
    pub status: ConnectStatus,
    /// The device of the current or last attempt.
    pub device: Option<DeviceSpec>,
}

const KEYS: &[(&str, &str)] = &[
    ("Up / Down", "choose a device"),
    ("Enter", "connect to the chosen device"),
    ("e", "type a device string (e.g. slcan:/dev/ttyACM0)"),
    ("d", "disconnect"),
];

impl ConnectScreen {
    /// A Connect screen offering these devices; `list_note` explains an enumeration problem.
    pub fn new(choices: Vec<DeviceChoice>, list_note: Option<String>) -> Self {
        ConnectScreen {
            choices,
            list_note,
            cursor: 0,
            editing: None,
            edit_error: None,
            status: ConnectStatus::Idle,
            device: None,
        }
    }

    /// Start connecting to `spec` (also used by `obdkit --sim` at start-up).
    pub fn connect(&mut self, spec: DeviceSpec) -> Vec<Request> {
        if let Some(i) = self.choices.iter().position(|c| c.spec == spec) {
            self.cursor = i;
        }
        self.device = Some(spec.clone());
        self.status = ConnectStatus::Connecting(Vec::new());
        vec![Request::Connect(spec)]
    }

    /// A connection step from the worker.
    pub fn progress(&mut self, step: String) {
        if let ConnectStatus::Connecting(steps) = &mut self.status {
            steps.push(step);
        } else {
            self.status = ConnectStatus::Connecting(vec![step]);
        }
    }

    fn hint(message: &str) -> Vec<Line<'static>> {
        let m = message.to_ascii_lowercase();
        let mut out = Vec::new();
        if m.contains("no ecu answered")
            || m.contains("no response")
            || m.contains("unable to connect")
        {
            out.push(Line::from("The adapter works but the car did not answer:"));
            out.push(Line::from(
                " - switch the ignition on (engine running or key at ON)",
            ));
            out.push(Line::from(
                " - push the plug fully into the OBD socket under the dashboard",
            ));
        } else if m.contains("not yet supported") {
            out.push(Line::from(
                "This build of obdkit cannot use this kind of device yet.",
            ));
            out.push(Line::from(
                "Choose another device, or see docs/mechanics-guide.md.",
            ));
        } else {
            out.push(Line::from(
                "Check that the cable is plugged in at both ends, that the",
            ));
            out.push(Line::from(
                "right port is chosen, and that no other program uses it.",
            ));
        }
        out
    }
}

impl Screen for ConnectScreen {
    fn render(&self, frame: &mut Frame, area: Rect) {
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(area);
        let mut items: Vec<ListItem> = self
            .choices
            .iter()
            .map(|c| ListItem::new(c.label.clone()))
            .collect();
        if self.choices.is_empty() {
            items.push(ListItem::new("(no devices)"));
        }
        let mut title = " Devices ".to_string();
        if let Some(n) = &self.list_note {
            title = format!(" Devices ({n}) ");
        }
        let list = List::new(items)
            .block(Block::bordered().title(title))
            .highlight_style(selected())
            .highlight_symbol("> ");
        let mut state = ListState::default().with_selected(Some(self.cursor));
        frame.render_stateful_widget(list, left, &mut state);

        let mut lines: Vec<Line> = Vec::new();
        if let Some(text) = &self.editing {
            lines.push(Line::styled("Device string:", header()));
            lines.push(Line::from(vec![
                Span::raw(format!("> {text}")),
                Span::styled("_", Style::new().fg(Color::Yellow)),
            ]));
            lines.push(Line::from("Enter connects, Esc cancels."));
            if let Some(e) = &self.edit_error {
                lines.push(Line::styled(e.clone(), Style::new().fg(Color::Red)));
            }
            lines.push(Line::from(""));
        }
        if let Some(d) = &self.device {
            lines.push(Line::from(format!("Device: {d}")));
        }
        match &self.status {
            ConnectStatus::Idle => {
                lines.push(Line::from("Choose the adapter and press Enter."));
                lines.push(Line::from(""));
                lines.push(Line::from(
                    "Plug the adapter into the OBD socket and switch the",
                ));
                lines.push(Line::from("ignition on before connecting."));
            }
            ConnectStatus::Connecting(steps) => {
                lines.push(Line::styled(
                    "Connecting...",
                    Style::new().fg(Color::Yellow),
                ));
                for s in steps {
                    lines.push(Line::from(format!("  {s}")));
                }
            }
            ConnectStatus::Connected(id) => {
                lines.push(Line::styled("Connected", Style::new().fg(Color::Green)));
                lines.push(Line::from(format!("Adapter:  {}", id.adapter)));
                lines.push(Line::from(format!("Protocol: {}", id.protocol)));
                let battery = match id.battery_volts {
                    Some(v) if v < 11.5 => format!("{v:.1} V (low: engine off or weak battery)"),
                    Some(v) => format!("{v:.1} V"),
                    None => "not measured by this adapter".into(),
                };
                lines.push(Line::from(format!("Battery:  {battery}")));
            }
            ConnectStatus::Failed(m) => {
                lines.push(Line::styled(
                    "Connection failed",
                    Style::new().fg(Color::Red),
                ));
                lines.push(Line::from(m.clone()));
                lines.push(Line::from(""));
                lines.extend(Self::hint(m));
            }
        }
        frame.render_widget(
            Paragraph::new(lines)
                .block(Block::bordered().title(" Connection "))
                .wrap(Wrap { trim: false }),
            right,
        );
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if let Some(text) = &mut self.editing {
            match key.code {
                KeyCode::Esc => {
                    self.editing = None;
                    self.edit_error = None;
                }
                KeyCode::Backspace => {
                    text.pop();
                }
                KeyCode::Char(c) => text.push(c),
                KeyCode::Enter => match text.parse::<DeviceSpec>() {
                    Ok(spec) => {
                        self.editing = None;
                        self.edit_error = None;
                        return self.connect(spec);
                    }
                    Err(e) => self.edit_error = Some(e.to_string()),
                },
                _ => {}
            }
            return Vec::new();
        }
        match key.code {
            KeyCode::Up | KeyCode::Char('k') => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Down | KeyCode::Char('j') => {
                self.cursor = (self.cursor + 1).min((self.choices.len()).saturating_sub(1))
            }
            KeyCode::Enter => {
                if let Some(c) = self.choices.get(self.cursor) {
                    return self.connect(c.spec.clone());
                }
            }
            KeyCode::Char('e') => {
                self.editing = Some(String::new());
                self.edit_error = None;
            }
            KeyCode::Char('d') => {
                self.status = ConnectStatus::Idle;
                return vec![Request::Disconnect];
            }
            _ => {}
        }
        Vec::new()
    }

    fn captures_text(&self) -> bool {
        self.editing.is_some()
    }

    fn keys(&self) -> &'static [(&'static str, &'static str)] {
        KEYS
    }
}
