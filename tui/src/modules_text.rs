//! The all-modules scan ([`obd_uds::scan::ScanReport`]) as text for `obdkit modules`: each
//! module with its identification and its trouble codes (the ISO 14229-1 D.2 status bits in
//! words), negative responses shown next to the item they refused.

use std::fmt::Write;

use obd_uds::scan::ScanReport;

/// A module address as the scan prints it: `7E0`-`7E7` (11-bit CAN), `18DAxxF1` (29-bit),
/// `xx` (K-line).
pub fn parse_address(s: &str) -> Option<obd_service::PhysicalTarget> {
    use obd_service::PhysicalTarget as P;
    let s = s.trim().to_ascii_uppercase();
    if !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let v = u32::from_str_radix(&s, 16).ok()?;
    match s.len() {
        2 => Some(P::KLine(v as u8)),
        3 if (0x7E0..=0x7E7).contains(&v) => Some(P::Can11((v - 0x7E0) as u8)),
        8 if v & 0xFFFF_00FF == 0x18DA_00F1 => Some(P::Can29((v >> 8) as u8)),
        _ => None,
    }
}

/// The report as the lines `obdkit modules` prints.
pub fn text(r: &ScanReport) -> String {
    let mut s = String::new();
    if !r.scanned.is_empty() {
        let _ = writeln!(
            s,
            "scanned       {} ({} requests, read-only)",
            r.scanned, r.requests
        );
    }
    if let Some(u) = &r.unavailable {
        let _ = writeln!(s, "not scanned   {u}");
    }
    if r.modules.is_empty() {
        let _ = writeln!(s, "no module answered");
    }
    for m in &r.modules {
        let _ = writeln!(
            s,
            "\n{} — {} at {}, answers on {}",
            m.name.as_deref().unwrap_or("module"),
            m.protocol,
            m.request_address,
            m.ecu
        );
        for i in &m.identification {
            match (&i.value, &i.error) {
                (Some(v), _) => {
                    let _ = writeln!(s, "  {:<17} {v}", i.label);
                }
                (None, Some(e)) => {
                    let _ = writeln!(s, "  {:<17} - ({e})", i.label);
                }
                (None, None) => {}
            }
        }
        if let Some(e) = &m.dtc_error {
            let _ = writeln!(s, "  codes not read: {e}");
        } else if m.dtcs.is_empty() {
            let _ = writeln!(s, "  no trouble codes");
        }
        for d in &m.dtcs {
            let desc = d.description.as_deref().unwrap_or("no description");
            let ftb = d
                .failure_type_text
                .map(|t| format!(" / {t}"))
                .unwrap_or_default();
            let _ = writeln!(s, "  {:<9} {:<10} {desc}{ftb}", d.code, d.summary);
            if !d.status_bits.is_empty() {
                let _ = writeln!(
                    s,
                    "            status {:02X}: {}",
                    d.status,
                    d.status_bits.join(", ")
                );
            }
            if let Some(x) = &d.snapshot {
                let _ = writeln!(s, "            snapshot {x}");
            }
            if let Some(x) = &d.extended {
                let _ = writeln!(s, "            extended data {x}");
            }
        }
    }
    s
}
