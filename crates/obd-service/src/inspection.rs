//! Would this car pass an OBD emissions inspection, and why: a verdict from the readiness
//! monitors (PID 01 since codes were cleared, PID 41 this drive cycle), the MIL state and
//! the stored codes, under a named [`RuleSet`].
//!
//! The default, [`RuleSet::us_epa`], follows the US EPA's OBD inspection rules for light-duty
//! vehicles (40 CFR 85.2207 test standards, 85.2222 test procedure, 85.2231 test equipment):
//!
//! - the vehicle fails when the MIL is commanded on (PID 01 byte A bit 7);
//! - readiness: of the non-continuous monitors the car supports, model years 1996-2000 may
//!   have up to two not complete, 2001 and newer one; the continuous ones (misfire, fuel
//!   system, comprehensive components) are not counted;
//! - model years before 1996 are not subject to the OBD test;
//! - compression-ignition (diesel) vehicles are judged apart, over their own monitor set as
//!   SAE J1979 defines it for PID 01 byte B bit 3 = 1 (NMHC catalyst, NOx/SCR, boost pressure,
//!   exhaust gas sensor, particulate filter, EGR/VVT), with their own allowance table.
//!
//! Other programmes are described by a rules file (JSON, see [`RuleSet`]'s fields).

use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

use crate::monitor::{Ignition, Monitor, MonitorState, MonitorStatus};

/// One model-year band and how many non-continuous monitors may be not ready in it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Band {
    /// First model year of the band.
    pub from: u16,
    /// Last model year of the band; absent = open-ended.
    #[serde(default)]
    pub to: Option<u16>,
    /// How many supported monitors may be not complete.
    pub max_not_ready: u8,
}

impl Band {
    fn contains(&self, year: u16) -> bool {
        year >= self.from && self.to.is_none_or(|t| year <= t)
    }
}

/// An inspection programme's rules. As a JSON file:
///
/// ```json
/// { "name": "State X OBD test",
///   "first_model_year": 1996,
///   "mil_on_fails": true,
///   "stored_codes_fail": false,
///   "count_continuous": false,
///   "accept_this_drive_cycle": false,
///   "spark": [ { "from": 1996, "to": 2000, "max_not_ready": 2 },
///              { "from": 2001, "max_not_ready": 1 } ],
///   "compression": [ { "from": 1997, "max_not_ready": 2 } ] }
/// ```
///
/// Every field but `name` and `spark` may be left out (the defaults are the EPA's);
/// `compression` left out means the programme does not test diesels.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSet {
    /// The programme's name, printed with the verdict.
    pub name: String,
    /// Model years before this are not subject to the OBD test.
    #[serde(default = "default_first_year")]
    pub first_model_year: u16,
    /// A MIL commanded on fails the test.
    #[serde(default = "yes")]
    pub mil_on_fails: bool,
    /// Any stored (confirmed) code fails the test even with the MIL off.
    #[serde(default)]
    pub stored_codes_fail: bool,
    /// Count the continuous monitors (misfire, fuel system, components) as well.
    #[serde(default)]
    pub count_continuous: bool,
    /// A monitor complete this drive cycle (PID 41) counts as ready although PID 01 says not.
    #[serde(default)]
    pub accept_this_drive_cycle: bool,
    /// Allowances for spark-ignition vehicles, by model year.
    pub spark: Vec<Band>,
    /// Allowances for compression-ignition vehicles; `None`: diesels are not tested.
    #[serde(default)]
    pub compression: Option<Vec<Band>>,
}

fn default_first_year() -> u16 {
    1996
}

fn yes() -> bool {
    true
}

/// Why a rules file was refused.
#[derive(Debug)]
pub enum RulesError {
    /// The JSON does not describe a rule set (syntax, a missing field, an unknown field).
    Parse(String),
    /// The rules contradict themselves.
    Invalid(String),
}

impl core::fmt::Display for RulesError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RulesError::Parse(e) => write!(f, "rules file: {e}"),
            RulesError::Invalid(e) => write!(f, "rules file: {e}"),
        }
    }
}

impl std::error::Error for RulesError {}

impl RuleSet {
    /// The US EPA OBD inspection rules (40 CFR 85.2207 and 85.2222).
    pub fn us_epa() -> RuleSet {
        let bands = vec![
            Band {
                from: 1996,
                to: Some(2000),
                max_not_ready: 2,
            },
            Band {
                from: 2001,
                to: None,
                max_not_ready: 1,
            },
        ];
        RuleSet {
            name: "US EPA OBD inspection (40 CFR 85.2207, 85.2222)".to_string(),
            first_model_year: 1996,
            mil_on_fails: true,
            stored_codes_fail: false,
            count_continuous: false,
            accept_this_drive_cycle: false,
            spark: bands.clone(),
            compression: Some(bands),
        }
    }

    /// Check a rule set read from a file: bands in order, not overlapping.
    pub fn validate(&self) -> Result<(), RulesError> {
        let check = |what: &str, bands: &[Band]| -> Result<(), RulesError> {
            for b in bands {
                if b.to.is_some_and(|t| t < b.from) {
                    return Err(RulesError::Invalid(format!(
                        "{what} band from {} ends before it starts ({})",
                        b.from,
                        b.to.unwrap_or(0)
                    )));
                }
            }
            for w in bands.windows(2) {
                if w[0].to.is_none_or(|t| t >= w[1].from) {
                    return Err(RulesError::Invalid(format!(
                        "{what} bands from {} and {} overlap or are out of order",
                        w[0].from, w[1].from
                    )));
                }
            }
            Ok(())
        };
        if self.spark.is_empty() {
            return Err(RulesError::Invalid(
                "at least one spark-ignition band is needed".into(),
            ));
        }
        check("spark", &self.spark)?;
        if let Some(c) = &self.compression {
            check("compression", c)?;
        }
        Ok(())
    }
}

/// What the car reported, as the verdict needs it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Readings {
    /// MIL commanded on (PID 01); `None`: PID 01 was not read.
    pub mil_on: Option<bool>,
    /// Confirmed emission-related codes the car counts (PID 01 byte A).
    pub dtc_count: u8,
    /// Compression ignition (PID 01 byte B bit 3).
    pub compression: bool,
    /// Monitor states since codes were cleared (PID 01 bytes B-D).
    pub since_clear: Vec<(Monitor, MonitorState)>,
    /// Monitor states this drive cycle (PID 41), empty when not supported.
    pub this_drive_cycle: Vec<(Monitor, MonitorState)>,
    /// The stored codes (service 03), when read.
    pub stored_codes: Vec<String>,
}

impl Readings {
    /// From decoded PID 01 and, where supported, PID 41.
    pub fn from_status(pid01: &MonitorStatus, pid41: Option<&MonitorStatus>) -> Readings {
        let list = |s: &MonitorStatus| s.monitors.iter().map(|r| (r.monitor, r.state)).collect();
        Readings {
            mil_on: pid01.mil,
            dtc_count: pid01.dtc_count.unwrap_or(0),
            compression: pid01.ignition == Ignition::Compression,
            since_clear: list(pid01),
            this_drive_cycle: pid41.map(list).unwrap_or_default(),
            stored_codes: Vec::new(),
        }
    }
}

/// The verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Would pass.
    Pass,
    /// Would fail.
    Fail,
    /// The rules do not test this vehicle (too old, or a diesel the programme skips).
    NotSubject,
}

impl Outcome {
    /// The verdict in words.
    pub fn words(self) -> &'static str {
        match self {
            Outcome::Pass => "would pass",
            Outcome::Fail => "would FAIL",
            Outcome::NotSubject => "not subject to the OBD test",
        }
    }
}

/// One reason, failing or not.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Finding {
    /// True when this finding alone fails the car.
    pub fails: bool,
    /// The finding in words.
    pub text: String,
}

/// A verdict and its reasons.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Verdict {
    /// The rule set's name.
    pub rules: String,
    /// Pass, fail or not subject.
    pub outcome: Outcome,
    /// The model year judged by (from the VIN); `None` when unknown.
    pub model_year: Option<u16>,
    /// Monitors not ready that count against the allowance.
    pub not_ready: Vec<Monitor>,
    /// How many may be not ready for this model year and engine type.
    pub allowed_not_ready: Option<u8>,
    /// The reasons, failing ones first.
    pub findings: Vec<Finding>,
}

impl Verdict {
    /// One line: the verdict and its failing reasons (all reasons when none fails).
    pub fn summary(&self) -> String {
        let fails: Vec<&str> = self
            .findings
            .iter()
            .filter(|f| f.fails)
            .map(|f| f.text.as_str())
            .collect();
        let why = if fails.is_empty() {
            let all: Vec<&str> = self.findings.iter().map(|f| f.text.as_str()).collect();
            all.join("; ")
        } else {
            fails.join("; ")
        };
        if why.is_empty() {
            self.outcome.words().to_string()
        } else {
            format!("{}: {why}", self.outcome.words())
        }
    }
}

/// Judge `readings` under `rules` for a vehicle of `model_year` (from the VIN; `None` =
/// unknown, judged by the newest band, the strictest, and said so).
pub fn judge(rules: &RuleSet, model_year: Option<u16>, readings: &Readings) -> Verdict {
    let mut findings = Vec::new();
    let mut verdict = Verdict {
        rules: rules.name.clone(),
        outcome: Outcome::Pass,
        model_year,
        not_ready: Vec::new(),
        allowed_not_ready: None,
        findings: Vec::new(),
    };
    let engine = if readings.compression {
        "compression-ignition (diesel)"
    } else {
        "spark-ignition"
    };
    if let Some(y) = model_year.filter(|&y| y < rules.first_model_year) {
        verdict.outcome = Outcome::NotSubject;
        verdict.findings.push(Finding {
            fails: false,
            text: format!(
                "model year {y} is before {}, the first year these rules test",
                rules.first_model_year
            ),
        });
        return verdict;
    }
    let bands: &[Band] = if readings.compression {
        match &rules.compression {
            Some(b) => b,
            None => {
                verdict.outcome = Outcome::NotSubject;
                verdict.findings.push(Finding {
                    fails: false,
                    text: "these rules do not test compression-ignition (diesel) vehicles"
                        .to_string(),
                });
                return verdict;
            }
        }
    } else {
        &rules.spark
    };
    let band = match model_year {
        Some(y) => bands.iter().find(|b| b.contains(y)),
        None => {
            findings.push(Finding {
                fails: false,
                text: "model year unknown (no valid VIN): judged by the newest model years' rules"
                    .to_string(),
            });
            bands.last()
        }
    };
    let Some(band) = band else {
        verdict.outcome = Outcome::NotSubject;
        verdict.findings.push(Finding {
            fails: false,
            text: format!(
                "no {engine} band of these rules covers model year {}",
                model_year.unwrap_or(0)
            ),
        });
        return verdict;
    };
    verdict.allowed_not_ready = Some(band.max_not_ready);

    let Some(mil_on) = readings.mil_on else {
        verdict.outcome = Outcome::Fail;
        verdict.findings.push(Finding {
            fails: true,
            text: "the OBD system did not report readiness (PID 01 not answered)".to_string(),
        });
        return verdict;
    };
    let codes = if readings.stored_codes.is_empty() {
        String::new()
    } else {
        format!(" ({})", readings.stored_codes.join(", "))
    };
    let listed = u8::try_from(readings.stored_codes.len()).unwrap_or(u8::MAX);
    let count = readings.dtc_count.max(listed);
    if mil_on {
        findings.push(Finding {
            fails: rules.mil_on_fails,
            text: format!("MIL commanded on with {count} stored code(s){codes}"),
        });
    } else if count > 0 {
        findings.push(Finding {
            fails: rules.stored_codes_fail,
            text: format!("MIL off, {count} stored code(s){codes}"),
        });
    } else {
        findings.push(Finding {
            fails: false,
            text: "MIL off, no stored codes".to_string(),
        });
    }

    let complete_this_cycle = |m: Monitor| {
        rules.accept_this_drive_cycle
            && readings
                .this_drive_cycle
                .iter()
                .any(|&(n, s)| n == m && s == MonitorState::Complete)
    };
    let mut supported = 0;
    for &(m, state) in &readings.since_clear {
        if state == MonitorState::NotAvailable || (m.is_continuous() && !rules.count_continuous) {
            continue;
        }
        supported += 1;
        if state == MonitorState::Incomplete && !complete_this_cycle(m) {
            verdict.not_ready.push(m);
        }
    }
    let n = verdict.not_ready.len();
    let names: Vec<&str> = verdict.not_ready.iter().map(|m| m.name()).collect();
    let year_words = match (band.from, band.to) {
        (f, Some(t)) => format!("model years {f}-{t}"),
        (f, None) => format!("model years {f} and newer"),
    };
    let allowance = format!("{} allowed for {engine} {year_words}", band.max_not_ready);
    findings.push(Finding {
        fails: n > usize::from(band.max_not_ready),
        text: if n == 0 {
            format!("all {supported} supported monitors ready")
        } else {
            format!(
                "{n} of {supported} supported monitors not ready ({}); {allowance}",
                names.join(", ")
            )
        },
    });
    if !rules.accept_this_drive_cycle {
        let done: Vec<&str> = verdict
            .not_ready
            .iter()
            .filter(|m| {
                readings
                    .this_drive_cycle
                    .iter()
                    .any(|&(x, s)| x == **m && s == MonitorState::Complete)
            })
            .map(|m| m.name())
            .collect();
        if !done.is_empty() {
            findings.push(Finding {
                fails: false,
                text: format!(
                    "complete this drive cycle (PID 41) but not yet counted: {}",
                    done.join(", ")
                ),
            });
        }
    }
    findings.sort_by_key(|f| !f.fails);
    if findings.iter().any(|f| f.fails) {
        verdict.outcome = Outcome::Fail;
    }
    verdict.findings = findings;
    verdict
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spark car: MIL and count from byte A, `incomplete` the non-continuous monitors not
    /// ready (by PID 01 byte C/D bit: 0 catalyst, 2 evap, 5 O2 sensor, 6 O2 heater).
    fn spark(mil: bool, codes: u8, incomplete_bits: u8) -> Readings {
        let a = if mil { 0x80 } else { 0 } | codes;
        // Misfire, fuel and components supported and complete; catalyst, evap, O2 sensor and
        // heater supported.
        let s = MonitorStatus::from_bytes([a, 0x07, 0x65, incomplete_bits], true);
        Readings::from_status(&s, None)
    }

    fn diesel(incomplete_bits: u8) -> Readings {
        // B bit 3: compression; C: NMHC (0), NOx (1), boost (3), exhaust sensor (5), PM (6),
        // EGR (7) supported.
        let s = MonitorStatus::from_bytes([0x00, 0x0F, 0xEB, incomplete_bits], true);
        Readings::from_status(&s, None)
    }

    #[test]
    fn all_ready_passes_in_every_band() {
        for year in [1996, 2000, 2001, 2024] {
            let v = judge(&RuleSet::us_epa(), Some(year), &spark(false, 0, 0));
            assert_eq!(v.outcome, Outcome::Pass, "{year}");
            assert!(v.not_ready.is_empty());
        }
    }

    #[test]
    fn two_not_ready_pass_for_1996_to_2000_only() {
        let r = spark(false, 0, 0b0000_0101); // catalyst and evap not ready
        for year in [1996, 1998, 2000] {
            let v = judge(&RuleSet::us_epa(), Some(year), &r);
            assert_eq!(v.outcome, Outcome::Pass, "{year}: {v:?}");
            assert_eq!(v.allowed_not_ready, Some(2));
        }
        for year in [2001, 2015] {
            let v = judge(&RuleSet::us_epa(), Some(year), &r);
            assert_eq!(v.outcome, Outcome::Fail, "{year}");
            assert_eq!(v.allowed_not_ready, Some(1));
            assert_eq!(v.not_ready, vec![Monitor::Catalyst, Monitor::EvapSystem]);
            assert!(
                v.summary().contains("2 of 4 supported monitors not ready"),
                "{}",
                v.summary()
            );
        }
    }

    #[test]
    fn three_not_ready_fail_even_for_1996() {
        let v = judge(
            &RuleSet::us_epa(),
            Some(1997),
            &spark(false, 0, 0b0010_0101),
        );
        assert_eq!(v.outcome, Outcome::Fail);
        assert_eq!(v.not_ready.len(), 3);
    }

    #[test]
    fn one_not_ready_passes_2001_and_newer() {
        let v = judge(
            &RuleSet::us_epa(),
            Some(2012),
            &spark(false, 0, 0b0000_0100),
        );
        assert_eq!(v.outcome, Outcome::Pass);
        assert_eq!(v.not_ready, vec![Monitor::EvapSystem]);
    }

    #[test]
    fn mil_on_fails_whatever_the_readiness() {
        for year in [1996, 2001, 2020] {
            let v = judge(&RuleSet::us_epa(), Some(year), &spark(true, 1, 0));
            assert_eq!(v.outcome, Outcome::Fail, "{year}");
            assert!(v.findings[0].fails);
            assert!(
                v.findings[0]
                    .text
                    .starts_with("MIL commanded on with 1 stored code")
            );
        }
        let mut r = spark(true, 1, 0);
        r.stored_codes = vec!["P0303".into()];
        let v = judge(&RuleSet::us_epa(), Some(2020), &r);
        assert_eq!(
            v.summary(),
            "would FAIL: MIL commanded on with 1 stored code(s) (P0303)"
        );
    }

    #[test]
    fn stored_code_with_mil_off_passes_epa_but_not_a_strict_programme() {
        let r = spark(false, 1, 0);
        assert_eq!(
            judge(&RuleSet::us_epa(), Some(2010), &r).outcome,
            Outcome::Pass
        );
        let strict = RuleSet {
            stored_codes_fail: true,
            ..RuleSet::us_epa()
        };
        assert_eq!(judge(&strict, Some(2010), &r).outcome, Outcome::Fail);
    }

    #[test]
    fn continuous_monitors_are_not_counted() {
        // Misfire not complete (B bit 4): EPA does not count it.
        let s = MonitorStatus::from_bytes([0x00, 0x17, 0x65, 0x00], true);
        let r = Readings::from_status(&s, None);
        assert_eq!(
            judge(&RuleSet::us_epa(), Some(2010), &r).outcome,
            Outcome::Pass
        );
        let counting = RuleSet {
            count_continuous: true,
            spark: vec![Band {
                from: 1996,
                to: None,
                max_not_ready: 0,
            }],
            ..RuleSet::us_epa()
        };
        let v = judge(&counting, Some(2010), &r);
        assert_eq!(v.outcome, Outcome::Fail);
        assert_eq!(v.not_ready, vec![Monitor::Misfire]);
    }

    #[test]
    fn before_1996_is_not_subject() {
        let v = judge(&RuleSet::us_epa(), Some(1995), &spark(true, 3, 0xFF));
        assert_eq!(v.outcome, Outcome::NotSubject);
    }

    #[test]
    fn unknown_model_year_is_judged_strictly_and_said_so() {
        let v = judge(&RuleSet::us_epa(), None, &spark(false, 0, 0b101));
        assert_eq!(v.outcome, Outcome::Fail);
        assert_eq!(v.allowed_not_ready, Some(1));
        assert!(
            v.findings
                .iter()
                .any(|f| f.text.contains("model year unknown"))
        );
    }

    #[test]
    fn no_readiness_data_fails() {
        let v = judge(&RuleSet::us_epa(), Some(2010), &Readings::default());
        assert_eq!(v.outcome, Outcome::Fail);
        assert!(v.summary().contains("PID 01 not answered"));
    }

    #[test]
    fn diesel_is_judged_over_its_own_monitors() {
        // PM filter (bit 6) not ready: one allowed for 2001+.
        let v = judge(&RuleSet::us_epa(), Some(2015), &diesel(0b0100_0000));
        assert_eq!(v.outcome, Outcome::Pass);
        assert_eq!(v.not_ready, vec![Monitor::PmFilter]);
        assert!(
            v.findings
                .iter()
                .any(|f| f.text.contains("compression-ignition"))
        );
        // PM filter and NOx/SCR: fails.
        let v = judge(&RuleSet::us_epa(), Some(2015), &diesel(0b0100_0010));
        assert_eq!(v.outcome, Outcome::Fail);
        // A programme without diesel bands does not test them.
        let no_diesel = RuleSet {
            compression: None,
            ..RuleSet::us_epa()
        };
        let v = judge(&no_diesel, Some(2015), &diesel(0xFF));
        assert_eq!(v.outcome, Outcome::NotSubject);
    }

    #[test]
    fn this_drive_cycle_counts_only_where_the_rules_say() {
        let pid01 = MonitorStatus::from_bytes([0x00, 0x07, 0x65, 0b101], true);
        // PID 41: catalyst enabled and complete this cycle, evap enabled, not complete.
        let pid41 = MonitorStatus::from_bytes([0x00, 0x07, 0x05, 0b100], false);
        let r = Readings::from_status(&pid01, Some(&pid41));
        let v = judge(&RuleSet::us_epa(), Some(2010), &r);
        assert_eq!(v.outcome, Outcome::Fail);
        assert!(
            v.findings
                .iter()
                .any(|f| f.text.contains("complete this drive cycle (PID 41)"))
        );
        let lenient = RuleSet {
            accept_this_drive_cycle: true,
            ..RuleSet::us_epa()
        };
        let v = judge(&lenient, Some(2010), &r);
        assert_eq!(v.outcome, Outcome::Pass);
        assert_eq!(v.not_ready, vec![Monitor::EvapSystem]);
    }

    #[test]
    fn rules_file_round_trip_and_defaults() {
        let json = r#"{ "name": "Programme X", "spark": [
            { "from": 1996, "to": 2005, "max_not_ready": 2 },
            { "from": 2006, "max_not_ready": 0 } ] }"#;
        let r: RuleSet = serde_json::from_str(json).unwrap();
        r.validate().unwrap();
        assert!(r.mil_on_fails);
        assert_eq!(r.first_model_year, 1996);
        assert_eq!(r.compression, None);
        let v = judge(&r, Some(2010), &spark(false, 0, 0b100));
        assert_eq!(v.outcome, Outcome::Fail);
        assert_eq!(v.rules, "Programme X");
        let epa = serde_json::to_string(&RuleSet::us_epa()).unwrap();
        assert_eq!(
            serde_json::from_str::<RuleSet>(&epa).unwrap(),
            RuleSet::us_epa()
        );
    }

    #[test]
    fn bad_rules_are_refused() {
        assert!(serde_json::from_str::<RuleSet>(r#"{"name":"x","spark":[],"colour":1}"#).is_err());
        let overlap = RuleSet {
            spark: vec![
                Band {
                    from: 1996,
                    to: Some(2005),
                    max_not_ready: 2,
                },
                Band {
                    from: 2004,
                    to: None,
                    max_not_ready: 1,
                },
            ],
            ..RuleSet::us_epa()
        };
        assert!(overlap.validate().is_err());
        let empty = RuleSet {
            spark: vec![],
            ..RuleSet::us_epa()
        };
        assert!(empty.validate().is_err());
    }
}
