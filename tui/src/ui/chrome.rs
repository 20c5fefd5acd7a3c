//! The frame around every screen: the tab bar on top and the status line at the bottom
//! (connection, the worker's busy indicator, a stuck-adapter warning, key hints).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Tabs};

use super::common::selected;

/// Seconds without an answer after which the status line warns the adapter is not answering.
pub const STUCK_AFTER_S: f64 = 5.0;

/// The busy text of the all-modules scan: many requests in one task, each with its own
/// bounded wait, so a long run is progress, not a stuck adapter (no warning, the time shown).
pub const MODULE_SCAN_BUSY: &str = "scanning every module (read-only)";

/// Draw the tab bar with `titles`, `index` selected.
pub fn tabs(frame: &mut Frame, area: Rect, titles: &[&str], index: usize) {
    let t = Tabs::new(
        titles
            .iter()
            .enumerate()
            .map(|(i, t)| format!("{} {t}", i + 1)),
    )
    .select(index)
    .highlight_style(selected())
    .divider("|");
    frame.render_widget(t, area);
}

/// Draw the status line.
pub fn status(frame: &mut Frame, area: Rect, connection: &str, busy: Option<(&str, f64)>) {
    let mut spans = vec![Span::raw(format!(" {connection} "))];
    if let Some((what, secs)) = busy {
        if what == MODULE_SCAN_BUSY {
            spans.push(Span::styled(
                format!(" {what}... {secs:.0} s "),
                Style::new().fg(Color::Yellow),
            ));
        } else if secs >= STUCK_AFTER_S {
            spans.push(Span::styled(
                format!(" no answer for {secs:.0} s ({what}) - check the cable "),
                Style::new().fg(Color::Black).bg(Color::Yellow),
            ));
        } else {
            spans.push(Span::styled(
                format!(" {what}... "),
                Style::new().fg(Color::Yellow),
            ));
        }
    }
    spans.push(Span::raw(" ? help  q quit"));
    frame.render_widget(Paragraph::new(Line::from(spans)), area);
}
