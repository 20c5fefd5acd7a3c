//! Connect screen: pick a device (serial ports found, TCP, SocketCAN, SLCAN, KKL, the
//! simulated car on any of its seven protocols and four scenarios), pick the Misfire
//! screen's source (the connected device's crank, a tooth file, the dongle's tap), watch the
//! connection steps, see adapter identity and battery voltage, and get a plain message when
//! the car is off or the cable is wrong.

use crossterm::event::{KeyCode, KeyEvent};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, List, ListItem, ListState, Paragraph, Wrap};

use super::Screen;
use super::common::{header, move_cursor, selected};
use crate::device::list::DeviceChoice;
use crate::device::sim_protocol::{self, SimProtocol};
use crate::device::{DeviceSpec, Target};
use crate::misfire_live::source::FeedSpec;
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

/// What a text field on the Connect screen is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// A device string (`elm327+tcp://HOST:PORT`, `sim:misfire3@iso9141`, ...).
    Device,
    /// A tooth-event CSV for the Misfire screen.
    ToothFile,
    /// The obdkit dongle's crank tap, `HOST:PORT`.
    Tap,
}

impl Field {
    fn prompt(self) -> &'static str {
        match self {
            Field::Device => "Device string:",
            Field::ToothFile => "Tooth-event file (CSV) for the Misfire screen:",
            Field::Tap => "Dongle crank tap, HOST:PORT:",
        }
    }
}

/// A text field being typed: prefilled text is replaced by the first character typed.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Edit {
    field: Field,
    text: String,
    fresh: bool,
}

/// The Connect screen's state.
pub struct ConnectScreen {
    choices: Vec<DeviceChoice>,
    list_note: Option<String>,
    cursor: usize,
    editing: Option<Edit>,
    edit_error: Option<String>,
    /// The simulated vehicle's protocol (Left / Right on the simulator row): one of the
    /// car's seven, or the J1939 truck.
    pub sim_protocol: SimProtocol,
    /// The simulated car's scenario (`s` on the simulator row).
    pub sim_scenario: ecu_sim::Scenario,
    /// The connection state shown on the right.
    pub status: ConnectStatus,
    /// The device of the current or last attempt.
    pub device: Option<Target>,
    /// The Misfire screen's live source now (its description), if any.
    pub misfire_source: Option<String>,
    /// Why the last misfire source chosen did not open.
    pub misfire_error: Option<String>,
    last_tap: String,
}

const KEYS: &[(&str, &str)] = &[
    ("Up / Down", "choose a device"),
    ("Home / End", "first / last device (simulator)"),
    ("r", "look for serial ports and CAN again"),
    ("Enter", "connect to the chosen device"),
    ("Left / Right", "simulator: its protocol (7)"),
    ("s", "simulator: its scenario (4)"),
    ("e", "type / edit a device string"),
    ("d", "disconnect"),
    ("f", "misfire source: a tooth file (CSV)"),
    ("t", "misfire source: dongle tap HOST:PORT"),
    ("c", "misfire source: the device's crank"),
];

/// The simulated vehicle's protocol in a few words.
pub fn protocol_words(p: SimProtocol) -> &'static str {
    use obd_wire::Protocol as P;
    let SimProtocol::Obd(p) = p else {
        return "J1939 truck";
    };
    match p {
        P::Can11_500 => "CAN 11/500",
        P::Can29_500 => "CAN 29/500",
        P::Can11_250 => "CAN 11/250",
        P::Can29_250 => "CAN 29/250",
        P::KwpFast => "KWP2000 fast init",
        P::Kwp5Baud => "KWP2000 5-baud init",
        P::Iso9141_2 => "ISO 9141-2",
    }
}

/// What a simulated scenario does, in words.
pub fn scenario_words(s: ecu_sim::Scenario) -> &'static str {
    use ecu_sim::Scenario as S;
    match s {
        S::Healthy => "nothing wrong: monitors complete, no code",
        S::Misfire3 => "cylinder 3 starts to misfire 60 s after start (P0303)",
        S::Lean => "intake leak: fuel trim climbs, P0171",
        S::O2 => "lazy upstream O2 sensor, P0133",
    }
}

fn cycle<T: Copy + PartialEq>(all: &[T], now: T, step: isize) -> T {
    let i = all.iter().position(|x| *x == now).unwrap_or(0) as isize;
    let n = all.len() as isize;
    all[((i + step).rem_euclid(n)) as usize]
}

impl ConnectScreen {
    /// A Connect screen offering these devices; `list_note` explains an enumeration problem.
    pub fn new(choices: Vec<DeviceChoice>, list_note: Option<String>) -> Self {
        ConnectScreen {
            choices,
            list_note,
            cursor: 0,
            editing: None,
            edit_error: None,
            sim_protocol: SimProtocol::Obd(crate::device::target::DEFAULT_SIM_PROTOCOL),
            sim_scenario: crate::device::DEFAULT_SIM_SCENARIO,
            status: ConnectStatus::Idle,
            device: None,
            misfire_source: None,
            misfire_error: None,
            last_tap: "192.168.0.10:35000".into(),
        }
    }

    /// Start connecting to `target` (also used by `obdkit --sim` at start-up).
    pub fn connect(&mut self, target: Target) -> Vec<Request> {
        let same_kind = |c: &DeviceChoice| match (&c.spec, &target.spec) {
            (DeviceSpec::Sim { .. }, DeviceSpec::Sim { .. }) => true,
            (a, b) => a == b,
        };
        if let Some(i) = self.choices.iter().position(same_kind) {
            self.cursor = i;
        }
        if let DeviceSpec::Sim { scenario } = target.spec {
            self.sim_scenario = scenario;
            self.sim_protocol = target.sim_protocol.unwrap_or(SimProtocol::Obd(
                crate::device::target::DEFAULT_SIM_PROTOCOL,
            ));
        }
        self.device = Some(target.clone());
        self.status = ConnectStatus::Connecting(Vec::new());
        vec![Request::Connect(target)]
    }

    /// Offer these devices instead (a new scan of the machine); the cursor stays on the same
    /// device when it is still there.
    pub fn set_choices(&mut self, choices: Vec<DeviceChoice>, list_note: Option<String>) {
        let at = self.choices.get(self.cursor).map(|c| c.spec.clone());
        self.cursor = at
            .and_then(|s| choices.iter().position(|c| c.spec == s))
            .unwrap_or(0);
        self.choices = choices;
        self.list_note = list_note;
    }

    fn on_sim_row(&self) -> bool {
        self.choices
            .get(self.cursor)
            .is_some_and(|c| matches!(c.spec, DeviceSpec::Sim { .. }))
    }

    /// What the chosen row connects to (the simulator row with its protocol and scenario).
    pub fn chosen(&self) -> Option<Target> {
        let c = self.choices.get(self.cursor)?;
        Some(match c.spec {
            DeviceSpec::Sim { .. } => Target::sim(self.sim_scenario, self.sim_protocol),
            _ => Target::from(c.spec.clone()),
        })
    }

    fn label(&self, c: &DeviceChoice) -> String {
        match c.spec {
            DeviceSpec::Sim { .. } => format!(
                "Built-in simulator ({}, {})",
                self.sim_scenario.name(),
                protocol_words(self.sim_protocol)
            ),
            _ => c.label.clone(),
        }
    }

    fn edit(&mut self, field: Field, text: String) {
        self.editing = Some(Edit {
            field,
            fresh: !text.is_empty(),
            text,
        });
        self.edit_error = None;
    }

    /// The typed text is done: connect, or open the misfire source.
    fn submit(&mut self, field: Field, text: &str) -> Result<Vec<Request>, String> {
        let text = text.trim();
        match field {
            Field::Device => {
                let t: Target = text.parse()?;
                Ok(self.connect(t))
            }
            Field::ToothFile => {
                if text.is_empty() {
                    return Err("type the path of a tooth-event CSV".into());
                }
                self.misfire_error = None;
                Ok(vec![Request::OpenMisfire(FeedSpec::File {
                    path: text.into(),
                    speed: 1.0,
                })])
            }
            Field::Tap => {
                let spec = FeedSpec::tap(text)?;
                self.last_tap = text.to_string();
                self.misfire_error = None;
                Ok(vec![Request::OpenMisfire(spec)])
            }
        }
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
            .map(|c| ListItem::new(self.label(c)))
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
        if let Some(edit) = &self.editing {
            lines.push(Line::styled(edit.field.prompt(), header()));
            let text = if edit.fresh {
                Span::styled(format!("> {}", edit.text), Style::new().fg(Color::Cyan))
            } else {
                Span::raw(format!("> {}", edit.text))
            };
            lines.push(Line::from(vec![
                text,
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
        if self.on_sim_row() && !matches!(self.status, ConnectStatus::Connected(_)) {
            lines.push(Line::from(""));
            lines.push(Line::styled("Simulated car", header()));
            lines.push(Line::from(format!(
                "Protocol: < {} >  (Left / Right)",
                self.sim_protocol.description()
            )));
            lines.push(Line::from(format!(
                "Scenario: {}  (s): {}",
                self.sim_scenario.name(),
                scenario_words(self.sim_scenario)
            )));
        }
        lines.push(Line::from(""));
        lines.push(Line::styled("Misfire screen source", header()));
        lines.push(Line::from(match &self.misfire_source {
            Some(s) => s.clone(),
            None => "the connected device's crank (the simulator streams one)".into(),
        }));
        if let Some(e) = &self.misfire_error {
            lines.push(Line::styled(
                format!("did not open: {e}"),
                Style::new().fg(Color::Red),
            ));
        }
        lines.push(Line::from("f tooth file, t dongle tap, c device crank"));
        frame.render_widget(
            Paragraph::new(lines)
                .block(Block::bordered().title(" Connection "))
                .wrap(Wrap { trim: false }),
            right,
        );
    }

    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if let Some(edit) = &mut self.editing {
            match key.code {
                KeyCode::Esc => {
                    self.editing = None;
                    self.edit_error = None;
                }
                KeyCode::Backspace => {
                    edit.fresh = false;
                    edit.text.pop();
                }
                KeyCode::Char(c) => {
                    if edit.fresh {
                        edit.text.clear();
                        edit.fresh = false;
                    }
                    edit.text.push(c);
                }
                KeyCode::Enter => {
                    let (field, text) = (edit.field, edit.text.clone());
                    match self.submit(field, &text) {
                        Ok(r) => {
                            self.editing = None;
                            self.edit_error = None;
                            return r;
                        }
                        Err(e) => self.edit_error = Some(e),
                    }
                }
                _ => {}
            }
            return Vec::new();
        }
        if move_cursor(&mut self.cursor, self.choices.len(), key.code) {
            return Vec::new();
        }
        match key.code {
            KeyCode::Home | KeyCode::Char('g') => self.cursor = 0,
            KeyCode::End | KeyCode::Char('G') => self.cursor = self.choices.len().saturating_sub(1),
            KeyCode::Left | KeyCode::Char('h') if self.on_sim_row() => {
                self.sim_protocol = cycle(&sim_protocol::ALL, self.sim_protocol, -1)
            }
            KeyCode::Right | KeyCode::Char('l') if self.on_sim_row() => {
                self.sim_protocol = cycle(&sim_protocol::ALL, self.sim_protocol, 1)
            }
            KeyCode::Char('s') if self.on_sim_row() => {
                self.sim_scenario = cycle(&ecu_sim::Scenario::ALL, self.sim_scenario, 1)
            }
            KeyCode::Enter => {
                if let Some(t) = self.chosen() {
                    return self.connect(t);
                }
            }
            KeyCode::Char('e') => {
                let text = self.chosen().map(|t| t.to_string()).unwrap_or_default();
                self.edit(Field::Device, text);
            }
            KeyCode::Char('r') => {
                let (choices, note) = crate::device::list::all_choices();
                self.set_choices(choices, note);
            }
            KeyCode::Char('f') => self.edit(Field::ToothFile, String::new()),
            KeyCode::Char('t') => {
                let text = self.last_tap.clone();
                self.edit(Field::Tap, text);
            }
            KeyCode::Char('c') => {
                self.misfire_error = None;
                return vec![Request::OpenMisfire(FeedSpec::Vehicle)];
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
