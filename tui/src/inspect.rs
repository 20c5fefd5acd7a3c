//! The VIN decoded offline and the inspection verdict, as `obdkit vin`, `obdkit inspect`,
//! `obdkit scan` and the Overview screen show them.
//!
//! The VIN decoding is [`obd_service::vin`] (ISO 3779 / 3780, 49 CFR 565.15); the verdict is
//! [`obd_service::inspection`] under the US EPA rules (40 CFR 85.2207, 85.2222) or a rules file.

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use obd_service::Monitor;
use obd_service::inspection::{self, Readings, RuleSet, RulesError, Verdict};
use obd_service::monitor::MonitorState;
use obd_service::vin::{self, VinError, VinInfo};

use crate::vehicle::{Overview, Readiness};

/// The current calendar year (UTC), which bounds the model year a VIN can have.
pub fn this_year() -> u16 {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    // Civil year from days since 1970-01-01 (proleptic Gregorian calendar).
    let days = (secs / 86_400) as i64 + 719_468;
    let era = days.div_euclid(146_097);
    let doe = days - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    u16::try_from(year).unwrap_or(u16::MAX)
}

/// Decode the overview's VIN, `None` when the car reported none.
pub fn decode_vin(ov: &Overview) -> Option<Result<VinInfo, VinError>> {
    ov.vin.as_deref().map(|v| vin::decode(v, this_year()))
}

/// One line about a decoded VIN: manufacturer, country, model year, check digit, problems.
pub fn vin_line(d: &Result<VinInfo, VinError>) -> String {
    match d {
        Err(e) => format!("not a valid VIN: {e}"),
        Ok(v) => {
            let maker = v.manufacturer.unwrap_or("unknown manufacturer");
            let place = v.country.unwrap_or(v.region);
            let year = v.model_year.map_or("model year unknown".to_string(), |y| {
                format!("model year {}", y.year)
            });
            let mut s = format!(
                "{maker}, {place}, {year}, check digit {}",
                v.check_digit.describe()
            );
            for p in &v.problems {
                s.push_str("; ");
                s.push_str(&p.to_string());
            }
            s
        }
    }
}

/// The model year to judge by: from a VIN that decodes without problems.
pub fn model_year(ov: &Overview) -> Option<u16> {
    match decode_vin(ov)? {
        Ok(v) if v.plausible() => v.model_year.map(|y| y.year),
        _ => None,
    }
}

fn states(list: &[Readiness]) -> Vec<(Monitor, MonitorState)> {
    list.iter()
        .filter_map(|r| {
            let state = match (r.supported, r.complete) {
                (false, _) => MonitorState::NotAvailable,
                (true, true) => MonitorState::Complete,
                (true, false) => MonitorState::Incomplete,
            };
            Some((Monitor::from_name(&r.name)?, state))
        })
        .collect()
}

/// What the verdict needs from an overview, plus the stored codes when they were read.
pub fn readings(ov: &Overview, stored_codes: Vec<String>) -> Readings {
    Readings {
        // An overview without readiness means PID 01 was not answered.
        mil_on: (!ov.readiness.is_empty()).then_some(ov.mil_on),
        dtc_count: ov.dtc_count,
        compression: ov.compression_ignition,
        since_clear: states(&ov.readiness),
        this_drive_cycle: states(&ov.drive_cycle),
        stored_codes,
    }
}

/// The verdict for an overview under `rules`.
pub fn verdict(ov: &Overview, rules: &RuleSet, stored_codes: Vec<String>) -> Verdict {
    inspection::judge(rules, model_year(ov), &readings(ov, stored_codes))
}

/// Read and check a rules file (JSON).
pub fn load_rules(path: &Path) -> Result<RuleSet, RulesError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RulesError::Parse(format!("{}: {e}", path.display())))?;
    let rules: RuleSet = serde_json::from_str(&text)
        .map_err(|e| RulesError::Parse(format!("{}: {e}", path.display())))?;
    rules.validate()?;
    Ok(rules)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_year_is_plausible() {
        let y = this_year();
        assert!((2024..2100).contains(&y), "{y}");
    }

    fn overview(vin: &str, mil: bool, not_ready: &[&str]) -> Overview {
        let names = ["misfire", "catalyst", "evaporative system", "oxygen sensor"];
        Overview {
            vin: Some(vin.into()),
            mil_on: mil,
            dtc_count: u8::from(mil),
            readiness: names
                .iter()
                .map(|n| Readiness {
                    name: n.to_string(),
                    supported: true,
                    complete: !not_ready.contains(n),
                })
                .collect(),
            ..Overview::default()
        }
    }

    #[test]
    fn model_year_from_the_vin_selects_the_band() {
        // 4T1BE46K19U856421: a 2009 Toyota, one not-ready monitor allowed.
        let ov = overview("4T1BE46K19U856421", false, &["catalyst"]);
        assert_eq!(model_year(&ov), Some(2009));
        let v = verdict(&ov, &RuleSet::us_epa(), Vec::new());
        assert_eq!(v.outcome, inspection::Outcome::Pass);
        let ov = overview("4T1BE46K19U856421", false, &["catalyst", "oxygen sensor"]);
        let v = verdict(&ov, &RuleSet::us_epa(), Vec::new());
        assert_eq!(v.outcome, inspection::Outcome::Fail);
        assert_eq!(v.not_ready, vec![Monitor::Catalyst, Monitor::O2Sensor]);
    }

    #[test]
    fn mil_on_fails_and_names_the_codes() {
        let ov = overview("1HGCM82633A004352", true, &[]);
        let v = verdict(&ov, &RuleSet::us_epa(), vec!["P0303".into()]);
        assert_eq!(v.outcome, inspection::Outcome::Fail);
        assert!(
            v.summary()
                .contains("MIL commanded on with 1 stored code(s) (P0303)")
        );
    }

    #[test]
    fn a_bad_vin_gives_no_model_year() {
        let ov = overview("1HGCM82643A004352", false, &[]);
        assert_eq!(model_year(&ov), None);
        let line = vin_line(&decode_vin(&ov).unwrap());
        assert!(line.contains("check digit WRONG"), "{line}");
        assert!(
            line.starts_with("Honda, United States, model year 2003"),
            "{line}"
        );
    }

    #[test]
    fn no_readiness_means_no_answer() {
        let ov = Overview::default();
        assert_eq!(readings(&ov, Vec::new()).mil_on, None);
    }
}
