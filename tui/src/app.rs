//! The application: which screen is shown, the help overlay, global keys, and routing worker
//! events to the screens. Pure state: the terminal loop ([`crate::terminal`]) feeds it keys,
//! events and the time, and draws it.

use std::time::{Duration, Instant};

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout};

use crate::device::Target;
use crate::device::list::DeviceChoice;
use crate::ui::Screen;
use crate::ui::connect::{ConnectScreen, ConnectStatus};
use crate::ui::dtc::DtcScreen;
use crate::ui::live::LiveScreen;
use crate::ui::misfire::MisfireScreen;
use crate::ui::mode06::Mode06Screen;
use crate::ui::modules::ModulesScreen;
use crate::ui::overview::OverviewScreen;
use crate::ui::{chrome, help};
use crate::vehicle::Mode06Result;
use crate::worker::{Event, Request};

/// The screens, in tab order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    /// 1: device choice and connection.
    Connect,
    /// 2: VIN, ECUs, MIL, readiness.
    Overview,
    /// 3: trouble codes and freeze frames.
    Dtc,
    /// 4: live data.
    Live,
    /// 5: Mode 06 results.
    Mode06,
    /// 6: the misfire monitor.
    Misfire,
    /// 7: the all-modules scan (read-only, opt-in).
    Modules,
}

/// Every tab, in order.
pub const TABS: [Tab; 7] = [
    Tab::Connect,
    Tab::Overview,
    Tab::Dtc,
    Tab::Live,
    Tab::Mode06,
    Tab::Misfire,
    Tab::Modules,
];

impl Tab {
    /// The tab's title.
    pub fn title(self) -> &'static str {
        match self {
            Tab::Connect => "Connect",
            Tab::Overview => "Overview",
            Tab::Dtc => "Trouble codes",
            Tab::Live => "Live data",
            Tab::Mode06 => "Mode 06",
            Tab::Misfire => "Misfire",
            Tab::Modules => "Modules",
        }
    }

    fn index(self) -> usize {
        TABS.iter().position(|t| *t == self).unwrap_or(0)
    }
}

/// How often the Misfire screen asks for a fresh view while shown.
pub const MISFIRE_REFRESH: Duration = Duration::from_secs(1);

/// The whole UI state.
pub struct App {
    /// The screen shown.
    pub tab: Tab,
    /// Whether the help overlay is shown.
    pub help: bool,
    /// Set when the user quit.
    pub quit: bool,
    /// Screen 1.
    pub connect: ConnectScreen,
    /// Screen 2.
    pub overview: OverviewScreen,
    /// Screen 3.
    pub dtc: DtcScreen,
    /// Screen 4.
    pub live: LiveScreen,
    /// Screen 5.
    pub mode06: Mode06Screen,
    /// Screen 6.
    pub misfire: MisfireScreen,
    /// Screen 7.
    pub modules: ModulesScreen,
    connected: bool,
    busy: Option<(&'static str, Instant)>,
    now: Instant,
    last_misfire: Option<Instant>,
    /// A misfire source was chosen on the Connect screen: show it once it opens.
    show_misfire: bool,
}

impl App {
    /// A fresh app offering these devices.
    pub fn new(choices: Vec<DeviceChoice>, list_note: Option<String>) -> Self {
        let now = Instant::now();
        App {
            tab: Tab::Connect,
            help: false,
            quit: false,
            connect: ConnectScreen::new(choices, list_note),
            overview: OverviewScreen::default(),
            dtc: DtcScreen::default(),
            live: LiveScreen::default(),
            mode06: Mode06Screen::default(),
            misfire: MisfireScreen::default(),
            modules: ModulesScreen::default(),
            connected: false,
            busy: None,
            now,
            last_misfire: None,
            show_misfire: false,
        }
    }

    /// Connect at start-up (`obdkit --sim`, `obdkit --device ...`).
    pub fn start_with(&mut self, spec: Target) -> Vec<Request> {
        self.connect.connect(spec)
    }

    /// Whether a device is connected.
    pub fn connected(&self) -> bool {
        self.connected
    }

    fn screen(&self) -> &dyn Screen {
        match self.tab {
            Tab::Connect => &self.connect,
            Tab::Overview => &self.overview,
            Tab::Dtc => &self.dtc,
            Tab::Live => &self.live,
            Tab::Mode06 => &self.mode06,
            Tab::Misfire => &self.misfire,
            Tab::Modules => &self.modules,
        }
    }

    fn screen_mut(&mut self) -> &mut dyn Screen {
        match self.tab {
            Tab::Connect => &mut self.connect,
            Tab::Overview => &mut self.overview,
            Tab::Dtc => &mut self.dtc,
            Tab::Live => &mut self.live,
            Tab::Mode06 => &mut self.mode06,
            Tab::Misfire => &mut self.misfire,
            Tab::Modules => &mut self.modules,
        }
    }

    /// Switch screens; returns the reads the new screen needs.
    pub fn select(&mut self, tab: Tab) -> Vec<Request> {
        self.tab = tab;
        if tab == Tab::Misfire && !self.connected && self.misfire.feed.is_some() {
            self.last_misfire = Some(self.now);
            return vec![Request::Misfire];
        }
        if !self.connected {
            return Vec::new();
        }
        match tab {
            Tab::Dtc if !self.dtc.loaded() => self.dtc.reload(),
            Tab::Mode06 if self.mode06.data.is_none() => vec![Request::Mode06],
            Tab::Misfire => {
                self.last_misfire = Some(self.now);
                if self.mode06.data.is_none() {
                    vec![Request::Mode06, Request::Misfire]
                } else {
                    vec![Request::Misfire]
                }
            }
            _ => Vec::new(),
        }
    }

    /// Handle one key press.
    pub fn handle_key(&mut self, key: KeyEvent) -> Vec<Request> {
        if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
            // Ctrl-C: quit, and the process exits 130 as an interrupted command does.
            crate::interrupt::request();
            self.quit = true;
            return Vec::new();
        }
        if self.help {
            if matches!(
                key.code,
                KeyCode::Char('?') | KeyCode::Esc | KeyCode::Char('q')
            ) {
                self.help = false;
            }
            return Vec::new();
        }
        if self.screen().captures_text() {
            let out = self.screen_mut().handle_key(key);
            self.note_misfire_choice(&out);
            return out;
        }
        match key.code {
            KeyCode::Char('q') => {
                self.quit = true;
                Vec::new()
            }
            KeyCode::Char('?') => {
                self.help = true;
                Vec::new()
            }
            KeyCode::Tab => self.select(TABS[(self.tab.index() + 1) % TABS.len()]),
            KeyCode::BackTab => self.select(TABS[(self.tab.index() + TABS.len() - 1) % TABS.len()]),
            KeyCode::Char(c @ '1'..='7') => self.select(TABS[(c as u8 - b'1') as usize]),
            _ => {
                let out = self.screen_mut().handle_key(key);
                self.note_misfire_choice(&out);
                out
            }
        }
    }

    fn note_misfire_choice(&mut self, out: &[Request]) {
        if out.iter().any(|r| matches!(r, Request::OpenMisfire(_))) {
            self.show_misfire = true;
        }
    }

    fn set_connected(&mut self, c: bool) {
        self.connected = c;
        self.overview.connected = c;
        self.dtc.connected = c;
        self.live.connected = c;
        self.mode06.connected = c;
        self.misfire.connected = c;
        self.modules.connected = c;
        if !c {
            self.modules.scanning = false;
            self.live.running = false;
        }
    }

    /// Apply one worker event; returns follow-up requests.
    pub fn apply(&mut self, ev: Event) -> Vec<Request> {
        match ev {
            Event::Busy(what) => self.busy = Some((what, self.now)),
            Event::Idle => self.busy = None,
            Event::Progress(s) => self.connect.progress(s),
            Event::Connected(id) => {
                self.connect.status = ConnectStatus::Connected(id);
                self.set_connected(true);
                self.overview.data = None;
                self.dtc = DtcScreen::default();
                self.dtc.connected = true;
                self.mode06.data = None;
                self.misfire.data = None;
                self.modules.data = None;
                // The screen on show (chosen while connecting, or before a reconnect) reads
                // what it needs now: its data was dropped with the old connection.
                let mut out = vec![Request::SupportedPids];
                out.extend(self.select(self.tab));
                return out;
            }
            Event::ConnectFailed(m) => {
                self.connect.status = ConnectStatus::Failed(m);
                self.set_connected(false);
            }
            Event::Disconnected => {
                self.connect.status = ConnectStatus::Idle;
                self.set_connected(false);
            }
            Event::Overview(r) => self.overview.data = Some(r.map_err(|e| e.to_string())),
            Event::Dtcs(codes, freeze) => self.dtc.set(
                codes.map_err(|e| e.to_string()),
                freeze.map_err(|e| e.to_string()),
            ),
            Event::SupportedPids(Ok(p)) => self.live.set_supported(p),
            Event::SupportedPids(Err(_)) => {}
            Event::Live {
                at,
                values,
                rate_hz,
            } => self
                .live
                .apply(at, values.map_err(|e| e.to_string()), rate_hz),
            Event::Mode06(r) => {
                let mut r = r.map_err(|e| e.to_string());
                if let Ok(results) = &mut r {
                    Mode06Result::sort_for_reading(results);
                }
                self.mode06.data = Some(r);
            }
            Event::Misfire(r) => {
                let mut r = r.map_err(|e| e.to_string());
                // The ECU's own counts beside obdkit's estimate: if the view has none, take
                // them from the Mode 06 results read on screen 5 (MIDs A2-AD, TID 0B).
                if let (Ok(v), Some(Ok(results))) = (&mut r, &self.mode06.data) {
                    if v.ecu_counts.iter().all(Option::is_none) {
                        v.ecu_counts =
                            crate::ui::mode06::ecu_counts(results, v.limiting_probability.len());
                    }
                }
                if let Ok(v) = &r {
                    self.mode06.monitor_counts = Some(v.misfire_counts.clone());
                }
                self.misfire.data = Some(r);
            }
            Event::Cleared(r) => {
                self.dtc.message = Some(match r {
                    Ok(()) => (
                        true,
                        "Codes, freeze frames and readiness cleared.".to_string(),
                    ),
                    Err(e) => (false, format!("Not cleared: {e}")),
                });
                let mut out = self.dtc.reload();
                out.push(Request::Overview);
                return out;
            }
            Event::Modules(r) => self.modules.set(r.map_err(|e| e.to_string())),
            Event::NotConnected => self.set_connected(false),
            Event::MisfireSource(r) => match r {
                Ok(src) => {
                    let opened = src.is_some();
                    if opened {
                        self.misfire.data = None;
                    }
                    self.connect.misfire_source = src.clone();
                    self.connect.misfire_error = None;
                    self.misfire.feed = src;
                    self.misfire.feed_error = None;
                    if opened && std::mem::take(&mut self.show_misfire) {
                        return self.select(Tab::Misfire);
                    }
                }
                Err(e) => {
                    self.show_misfire = false;
                    self.connect.misfire_error = Some(e.clone());
                    self.misfire.feed_error = Some(e);
                }
            },
        }
        Vec::new()
    }

    /// Advance the UI clock; returns periodic requests (the Misfire screen's refresh).
    pub fn tick(&mut self, now: Instant) -> Vec<Request> {
        self.now = now;
        if (self.connected || self.misfire.feed.is_some())
            && self.tab == Tab::Misfire
            && self.busy.is_none()
            && self
                .last_misfire
                .is_none_or(|t| now.duration_since(t) >= MISFIRE_REFRESH)
        {
            self.last_misfire = Some(now);
            return vec![Request::Misfire];
        }
        Vec::new()
    }

    /// Draw everything.
    pub fn render(&self, frame: &mut Frame) {
        let [tabs, body, status] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Min(3),
            Constraint::Length(1),
        ])
        .areas(frame.area());
        let titles: Vec<&str> = TABS.iter().map(|t| t.title()).collect();
        chrome::tabs(frame, tabs, &titles, self.tab.index());
        self.screen().render(frame, body);
        let conn = match (&self.connect.status, &self.connect.device) {
            (ConnectStatus::Connected(id), Some(d)) => format!("connected {d} ({})", id.protocol),
            (ConnectStatus::Connecting(_), Some(d)) => format!("connecting {d}"),
            (ConnectStatus::Failed(_), _) => "not connected (last attempt failed)".to_string(),
            _ => "not connected".to_string(),
        };
        let busy = self.busy.map(|(what, since)| {
            (
                what,
                self.now.saturating_duration_since(since).as_secs_f64(),
            )
        });
        chrome::status(frame, status, &conn, busy);
        if self.help {
            help::render(frame, body, self.tab.title(), self.screen().keys());
        }
    }
}
