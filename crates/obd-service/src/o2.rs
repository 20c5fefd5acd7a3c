//! Service 05: oxygen sensor monitoring test results, ISO 9141-2 / ISO 14230-4 / J1850
//! only (ISO 15031-5 §6.5; on CAN the same tests are reported through service 06).
//!
//! Request `05 TID O2S`; response `45 TID O2S value [min max]`. TIDs 01-0A are defined
//! with fixed scaling; 00 is the supported-TID bitmap; others are manufacturer-defined.

use crate::error::DecodeError;
use crate::nrc::expect_positive;
use crate::sid;
use crate::unit::Unit;

/// One service 05 result.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct O2TestResult {
    /// Test ID.
    pub tid: u8,
    /// Oxygen sensor number (bit position as in PID 13 / 1D).
    pub sensor: u8,
    /// What the test measures ("" for manufacturer TIDs).
    pub name: &'static str,
    /// Scaled test value.
    pub value: f32,
    /// Scaled minimum limit, if sent.
    pub min: Option<f32>,
    /// Scaled maximum limit, if sent.
    pub max: Option<f32>,
    /// Unit of value and limits.
    pub unit: Unit,
    /// Within the limits (true when no limits were sent).
    pub passed: bool,
}

/// One item of a service 05 response.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum O2Item {
    /// TID 00: supported TIDs 01-20.
    Supported {
        /// The four bitmap bytes.
        bitmap: [u8; 4],
    },
    /// A test result.
    Result(O2TestResult),
}

/// Name, factor and unit of a defined TID.
pub const fn tid_info(tid: u8) -> (&'static str, f32, Unit) {
    match tid {
        0x01 => ("rich to lean sensor threshold voltage", 0.005, Unit::Volt),
        0x02 => ("lean to rich sensor threshold voltage", 0.005, Unit::Volt),
        0x03 => ("low sensor voltage for switch time", 0.005, Unit::Volt),
        0x04 => ("high sensor voltage for switch time", 0.005, Unit::Volt),
        0x05 => ("rich to lean sensor switch time", 0.004, Unit::Second),
        0x06 => ("lean to rich sensor switch time", 0.004, Unit::Second),
        0x07 => ("minimum sensor voltage for test cycle", 0.005, Unit::Volt),
        0x08 => ("maximum sensor voltage for test cycle", 0.005, Unit::Volt),
        0x09 => ("time between sensor transitions", 0.04, Unit::Second),
        0x0A => ("sensor period", 0.04, Unit::Second),
        _ => ("", 1.0, Unit::None),
    }
}

/// Decode one service 05 response message.
pub fn o2_result(msg: &[u8]) -> Result<O2Item, DecodeError> {
    let rest = expect_positive(msg, sid::O2_MONITORING)?;
    let short = DecodeError::TooShort {
        needed: 4,
        found: msg.len(),
    };
    let (&tid, body) = rest.split_first().ok_or(short)?;
    if tid == 0 {
        return match body {
            [_, a, b, c, d] => Ok(O2Item::Supported {
                bitmap: [*a, *b, *c, *d],
            }),
            _ => Err(DecodeError::TooShort {
                needed: 7,
                found: msg.len(),
            }),
        };
    }
    let (name, factor, unit) = tid_info(tid);
    let (sensor, value, min, max) = match body {
        [s, v] => (*s, *v, None, None),
        [s, v, lo, hi] => (*s, *v, Some(*lo), Some(*hi)),
        [] | [_] => return Err(short),
        _ => {
            return Err(DecodeError::TrailingBytes {
                count: body.len().saturating_sub(4).max(1),
            });
        }
    };
    let passed = min.is_none_or(|m| value >= m) && max.is_none_or(|m| value <= m);
    let scale = |b: u8| f32::from(b) * factor;
    Ok(O2Item::Result(O2TestResult {
        tid,
        sensor,
        name,
        value: scale(value),
        min: min.map(scale),
        max: max.map(scale),
        unit,
        passed,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn o2_examples() {
        // 45 01 01 5A: rich-to-lean threshold of sensor 1 = 0.45 V, no limits.
        let Ok(O2Item::Result(r)) = o2_result(&[0x45, 0x01, 0x01, 0x5A]) else {
            panic!()
        };
        assert!((r.value - 0.45).abs() < 1e-6);
        assert!(r.passed);
        assert_eq!(r.unit, Unit::Volt);
        // 45 05 02 19 00 32: switch time 0.1 s within 0..0.2 s.
        let Ok(O2Item::Result(r)) = o2_result(&[0x45, 0x05, 0x02, 0x19, 0x00, 0x32]) else {
            panic!()
        };
        assert!(r.passed && (r.value - 0.1).abs() < 1e-6 && r.max == Some(0.2));
        // Value above max fails.
        let Ok(O2Item::Result(r)) = o2_result(&[0x45, 0x05, 0x02, 0x40, 0x00, 0x32]) else {
            panic!()
        };
        assert!(!r.passed);
        assert_eq!(
            o2_result(&[0x45, 0x00, 0x01, 0xFF, 0xC0, 0x00, 0x00]),
            Ok(O2Item::Supported {
                bitmap: [0xFF, 0xC0, 0, 0]
            })
        );
        assert!(o2_result(&[0x45, 0x01]).is_err());
        assert!(o2_result(&[0x45, 0x01, 1, 2, 3, 4, 5]).is_err());
    }
}
