//! Small rendering helpers shared by the screens.

use crossterm::event::KeyCode;
use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Paragraph, Wrap};

/// A rectangle of at most `w` x `h` centred in `area`.
pub fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let [v] = Layout::vertical([Constraint::Length(h.min(area.height))])
        .flex(Flex::Center)
        .areas(area);
    let [c] = Layout::horizontal([Constraint::Length(w.min(area.width))])
        .flex(Flex::Center)
        .areas(v);
    c
}

/// The panel a screen shows while no device is connected.
pub fn not_connected(frame: &mut Frame, area: Rect, title: &str) {
    let p = Paragraph::new(vec![
        Line::from("Not connected."),
        Line::from(""),
        Line::from("Press 1 for the Connect screen, choose the adapter and press Enter."),
    ])
    .block(Block::bordered().title(title.to_string()))
    .wrap(Wrap { trim: true });
    frame.render_widget(p, area);
}

/// A panel with an error message and a hint.
pub fn error_panel(frame: &mut Frame, area: Rect, title: &str, message: &str) {
    let p = Paragraph::new(vec![
        Line::styled(message.to_string(), Style::new().fg(Color::Red)),
        Line::from(""),
        Line::from("Press r to try again."),
    ])
    .block(Block::bordered().title(title.to_string()))
    .wrap(Wrap { trim: true });
    frame.render_widget(p, area);
}

/// A panel saying data is being read.
pub fn loading(frame: &mut Frame, area: Rect, title: &str) {
    let p = Paragraph::new("Reading from the vehicle...")
        .block(Block::bordered().title(title.to_string()));
    frame.render_widget(p, area);
}

/// What a screen shows once connected and read: `data`'s value; else the screen draws
/// why not (not connected, still reading, the read's error) and this gives `None`.
pub fn read_or_explain<'a, T>(
    frame: &mut Frame,
    area: Rect,
    title: &str,
    connected: bool,
    data: &'a Option<Result<T, String>>,
) -> Option<&'a T> {
    if !connected {
        not_connected(frame, area, title);
        return None;
    }
    match data {
        None => loading(frame, area, title),
        Some(Err(e)) => error_panel(frame, area, title, e),
        Some(Ok(v)) => return Some(v),
    }
    None
}

/// Up / `k` and Down / `j` move `cursor` through a list of `len` rows, staying on it;
/// whether `code` was one of those keys.
pub fn move_cursor(cursor: &mut usize, len: usize, code: KeyCode) -> bool {
    match code {
        KeyCode::Up | KeyCode::Char('k') => *cursor = cursor.saturating_sub(1),
        KeyCode::Down | KeyCode::Char('j') => *cursor = (*cursor + 1).min(len.saturating_sub(1)),
        _ => return false,
    }
    true
}

/// Bold style for headers.
pub fn header() -> Style {
    Style::new().add_modifier(Modifier::BOLD)
}

/// The highlight of the selected row.
pub fn selected() -> Style {
    Style::new().add_modifier(Modifier::REVERSED)
}
