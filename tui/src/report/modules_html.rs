//! The visit report's "Other modules" section (`obdkit report --modules`): every module the
//! all-modules scan found ([`obd_uds::scan`]), with its identification and its trouble codes
//! in words.

use std::fmt::Write;

use super::html::esc;
use obd_uds::scan::ScanReport;

/// Append the section for `scan` (or why there is none).
pub fn section(h: &mut String, scan: &Result<ScanReport, String>) {
    h.push_str("<h2>All modules (ABS, airbag, body, ...)</h2>\n");
    let r = match scan {
        Err(e) => return super::html::unavailable_text(h, e),
        Ok(r) => r,
    };
    if let Some(u) = &r.unavailable {
        super::html::unavailable_text(h, u);
    }
    if r.modules.is_empty() {
        h.push_str("<p class=\"muted\">No module answered the read-only scan.</p>\n");
        return;
    }
    h.push_str(
        "<table>\n<tr><th>Module</th><th>Part number</th><th>Software</th><th>Code</th>\
         <th>Status</th><th>Meaning</th></tr>\n",
    );
    for m in &r.modules {
        let name = format!(
            "{} ({})",
            m.name.as_deref().unwrap_or("module"),
            m.request_address
        );
        let part = m
            .ident("part number")
            .or(m.ident("hardware number"))
            .unwrap_or("-");
        let sw = m
            .ident("software version")
            .or(m.ident("software number"))
            .unwrap_or("-");
        let cells = |code: &str, status: &str, meaning: &str| {
            format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td><b>{}</b></td><td>{}</td><td>{}</td></tr>",
                esc(&name),
                esc(part),
                esc(sw),
                esc(code),
                esc(status),
                esc(meaning)
            )
        };
        if let Some(e) = &m.dtc_error {
            let _ = writeln!(h, "{}", cells("-", "codes not read", e));
        } else if m.dtcs.is_empty() {
            let _ = writeln!(h, "{}", cells("-", "no codes", ""));
        }
        for d in &m.dtcs {
            let meaning = match (&d.description, d.failure_type_text) {
                (Some(t), Some(f)) => format!("{t}: {f}"),
                (Some(t), None) => t.clone(),
                (None, Some(f)) => f.to_string(),
                (None, None) => "(no description known)".into(),
            };
            let _ = writeln!(h, "{}", cells(&d.code, d.summary, &meaning));
        }
    }
    h.push_str("</table>\n");
    let _ = writeln!(
        h,
        "<p class=\"note\">Read with {} requests ({}), read-only services only.</p>",
        r.requests,
        esc(&r.scanned)
    );
}
