//! The help overlay (`?`): global keys and the current screen's keys.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph};

use super::common::{centered, header};

/// Keys that work on every screen.
pub const GLOBAL_KEYS: &[(&str, &str)] = &[
    ("1-7", "go to screen"),
    ("Tab / Shift-Tab", "next / previous screen"),
    ("?", "show / hide this help"),
    ("q", "quit"),
];

/// Draw the overlay for a screen with these keys.
pub fn render(frame: &mut Frame, area: Rect, screen: &str, keys: &[(&str, &str)]) {
    let mut lines = vec![Line::styled("Everywhere", header())];
    for (k, what) in GLOBAL_KEYS {
        lines.push(key_line(k, what));
    }
    lines.push(Line::from(""));
    lines.push(Line::styled(screen.to_string(), header()));
    for (k, what) in keys {
        lines.push(key_line(k, what));
    }
    lines.push(Line::from(""));
    lines.push(Line::from("Press ? or Esc to close."));
    let h = lines.len() as u16 + 2;
    let r = centered(area, 60, h);
    frame.render_widget(Clear, r);
    frame.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" Help ")),
        r,
    );
}

fn key_line(k: &str, what: &str) -> Line<'static> {
    Line::from(vec![
        Span::styled(format!("  {k:<18}"), Style::new().fg(Color::Yellow)),
        Span::raw(what.to_string()),
    ])
}
