//! The terminal UI's screens: one component per screen, each with its own state, rendering and
//! key handling (the ratatui demo2 / gitui pattern), plus the chrome and the help overlay.
//! Colours are limited to the 16 ANSI colours so every terminal shows them.

pub mod chrome;
pub mod common;
pub mod connect;
pub mod dtc;
pub mod help;
pub mod live;
pub mod misfire;
pub mod mode06;
pub mod modules;
pub mod overview;

use crossterm::event::KeyEvent;
use ratatui::Frame;
use ratatui::layout::Rect;

use crate::worker::Request;

/// What every screen component does.
pub trait Screen {
    /// Draw the screen into `area`.
    fn render(&self, frame: &mut Frame, area: Rect);
    /// Handle a key the app did not take; returns requests for the worker.
    fn handle_key(&mut self, key: KeyEvent) -> Vec<Request>;
    /// True while the screen takes free text (global keys like `q` then go to the screen).
    fn captures_text(&self) -> bool {
        false
    }
    /// The screen's own key help, for the help overlay and the status line.
    fn keys(&self) -> &'static [(&'static str, &'static str)];
}
