//! Service 09: vehicle information (ISO 15031-5 §6.9, InfoTypes of Annex G).
//!
//! * CAN: one message per ECU, `49 IT N data...`, `N` = number of data items.
//! * K-line / J1850: several messages per ECU, `49 IT SEQ d d d d`, four data bytes each,
//!   `SEQ` counting from 1. The VIN is 17 characters sent in 5 messages, the first
//!   message padded with three `00` bytes before the first character.

use crate::error::DecodeError;
use crate::framing::Framing;
use crate::nrc::expect_positive;
use crate::sid;

/// InfoType 00: supported InfoTypes 01-20.
pub const SUPPORTED: u8 = 0x00;
/// InfoType 01: number of VIN messages (K-line only).
pub const VIN_MESSAGE_COUNT: u8 = 0x01;
/// InfoType 02: vehicle identification number.
pub const VIN: u8 = 0x02;
/// InfoType 04: calibration IDs.
pub const CALIBRATION_ID: u8 = 0x04;
/// InfoType 06: calibration verification numbers.
pub const CVN: u8 = 0x06;
/// InfoType 08: in-use performance tracking, spark ignition.
pub const IPT_SPARK: u8 = 0x08;
/// InfoType 0A: ECU name.
pub const ECU_NAME: u8 = 0x0A;
/// InfoType 0B: in-use performance tracking, compression ignition.
pub const IPT_COMPRESSION: u8 = 0x0B;

/// The largest service 09 payload this crate assembles (bytes after the headers).
pub const MAX_PAYLOAD: usize = 512;

/// The data bytes of one ECU's service 09 answer, with the item count (CAN) or the number
/// of messages (K-line).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InfoPayload {
    /// The InfoType.
    pub info_type: u8,
    /// CAN: the count byte; K-line: messages received.
    pub count: u8,
    /// Concatenated data bytes.
    pub data: heapless::Vec<u8, MAX_PAYLOAD>,
}

/// Assemble one ECU's messages for InfoType `info_type`. On K-line the messages must carry
/// sequence numbers 1, 2, 3, ... in order.
pub fn payload<'m>(
    framing: Framing,
    info_type: u8,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<InfoPayload, DecodeError> {
    let mut data = heapless::Vec::new();
    let mut count: u8 = 0;
    let mut any = false;
    for msg in messages {
        let rest = expect_positive(msg, sid::VEHICLE_INFO)?;
        let (&it, body) = rest.split_first().ok_or(DecodeError::TooShort {
            needed: 3,
            found: msg.len(),
        })?;
        if it != info_type {
            return Err(DecodeError::WrongParameter {
                expected: info_type,
                found: it,
            });
        }
        let (&n, items) = body.split_first().ok_or(DecodeError::TooShort {
            needed: 3,
            found: msg.len(),
        })?;
        match framing {
            Framing::Can => {
                if any {
                    return Err(DecodeError::TrailingBytes { count: msg.len() });
                }
                count = n;
            }
            Framing::KLine => {
                let expected = count.wrapping_add(1);
                if n != expected {
                    return Err(DecodeError::BadSequence { expected, found: n });
                }
                count = n;
            }
        }
        any = true;
        data.extend_from_slice(items)
            .map_err(|_| DecodeError::TooMany)?;
    }
    if !any {
        return Err(DecodeError::Empty);
    }
    Ok(InfoPayload {
        info_type,
        count,
        data,
    })
}

/// The supported-InfoType bitmap from a `09 00` answer (`49 00 A B C D` on CAN,
/// `49 00 01 A B C D` on K-line).
pub fn supported(framing: Framing, msg: &[u8]) -> Result<[u8; 4], DecodeError> {
    let rest = expect_positive(msg, sid::VEHICLE_INFO)?;
    let body = match (framing, rest) {
        (_, [SUPPORTED, body @ ..]) => body,
        (_, [it, ..]) => {
            return Err(DecodeError::WrongParameter {
                expected: SUPPORTED,
                found: *it,
            });
        }
        (_, []) => &[][..],
    };
    let bits = match (framing, body) {
        (Framing::Can, [a, b, c, d]) | (Framing::KLine, [_, a, b, c, d]) => [*a, *b, *c, *d],
        _ => {
            return Err(DecodeError::TooShort {
                needed: if framing == Framing::Can { 6 } else { 7 },
                found: msg.len(),
            });
        }
    };
    Ok(bits)
}

/// A vehicle identification number (ISO 3779): 17 characters, letters I, O, Q excluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Vin(pub [u8; 17]);

impl Vin {
    /// The VIN as text.
    pub fn as_str(&self) -> &str {
        // Constructed only from validated ASCII.
        core::str::from_utf8(&self.0).unwrap_or("")
    }

    /// True if character 9 is the North American check digit of the other 16 (49 CFR 565.15;
    /// [`crate::vin`] decodes the rest). VINs from elsewhere need not satisfy it.
    pub fn check_digit_ok(&self) -> bool {
        crate::vin::check_digit(&self.0) == Some(self.0[8])
    }
}

impl core::fmt::Display for Vin {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl core::str::FromStr for Vin {
    type Err = DecodeError;
    fn from_str(s: &str) -> Result<Self, DecodeError> {
        vin_from_bytes(s.as_bytes())
    }
}

#[cfg(feature = "std")]
impl serde::Serialize for Vin {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

fn vin_from_bytes(b: &[u8]) -> Result<Vin, DecodeError> {
    if b.len() != 17 {
        return Err(DecodeError::InvalidValue);
    }
    let mut out = [0u8; 17];
    for (o, &c) in out.iter_mut().zip(b) {
        let c = c.to_ascii_uppercase();
        if !c.is_ascii_alphanumeric() || matches!(c, b'I' | b'O' | b'Q') {
            return Err(DecodeError::InvalidValue);
        }
        *o = c;
    }
    Ok(Vin(out))
}

/// Decode the VIN from one ECU's InfoType 02 messages. Leading `00` padding (K-line, and
/// some CAN ECUs) and trailing `00` bytes are removed before the 17 characters are checked.
pub fn vin<'m>(
    framing: Framing,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<Vin, DecodeError> {
    let p = payload(framing, VIN, messages)?;
    let d = p.data.as_slice();
    let start = d.iter().position(|&b| b != 0).unwrap_or(d.len());
    let end = d.iter().rposition(|&b| b != 0).map_or(start, |i| i + 1);
    vin_from_bytes(&d[start..end])
}

/// Text of a fixed-width, `00`-padded ASCII field (calibration ID, ECU name).
pub type FieldText<const N: usize> = heapless::String<N>;

fn text_field<const N: usize>(b: &[u8]) -> Result<FieldText<N>, DecodeError> {
    let mut s = FieldText::new();
    let end = b.iter().rposition(|&c| c != 0).map_or(0, |i| i + 1);
    for &c in &b[..end] {
        let c = if c == 0 { b' ' } else { c };
        if !(0x20..0x7F).contains(&c) {
            return Err(DecodeError::InvalidValue);
        }
        s.push(c as char).map_err(|_| DecodeError::TooMany)?;
    }
    Ok(s)
}

fn split_items<const M: usize, T>(
    data: &[u8],
    size: usize,
    declared: Option<u8>,
    mut f: impl FnMut(&[u8]) -> Result<T, DecodeError>,
) -> Result<heapless::Vec<T, M>, DecodeError> {
    if data.len() % size != 0 {
        return Err(DecodeError::TrailingBytes {
            count: data.len() % size,
        });
    }
    let found = data.len() / size;
    if let Some(n) = declared {
        if n as usize != found {
            return Err(DecodeError::CountMismatch {
                declared: n as usize,
                found,
            });
        }
    }
    let mut out = heapless::Vec::new();
    for chunk in data.chunks_exact(size) {
        out.push(f(chunk)?).map_err(|_| DecodeError::TooMany)?;
    }
    Ok(out)
}

/// Calibration IDs (InfoType 04): up to 16 per ECU, 16 characters each.
pub fn calibration_ids<'m>(
    framing: Framing,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<heapless::Vec<FieldText<16>, 16>, DecodeError> {
    let p = payload(framing, CALIBRATION_ID, messages)?;
    let declared = (framing == Framing::Can).then_some(p.count);
    split_items(&p.data, 16, declared, text_field::<16>)
}

/// Calibration verification numbers (InfoType 06): up to 16 per ECU, 4 bytes each.
pub fn cvns<'m>(
    framing: Framing,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<heapless::Vec<u32, 16>, DecodeError> {
    let p = payload(framing, CVN, messages)?;
    let declared = (framing == Framing::Can).then_some(p.count);
    split_items(&p.data, 4, declared, |c| {
        Ok(u32::from_be_bytes([c[0], c[1], c[2], c[3]]))
    })
}

/// The ECU name (InfoType 0A): 20 characters, conventionally a 4-letter acronym, `-`, and a
/// 15-character name (`ECM\0-EngineControl`); `00` bytes inside become spaces.
pub fn ecu_name<'m>(
    framing: Framing,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<FieldText<20>, DecodeError> {
    let p = payload(framing, ECU_NAME, messages)?;
    if p.data.len() != 20 {
        return Err(DecodeError::CountMismatch {
            declared: 20,
            found: p.data.len(),
        });
    }
    text_field::<20>(&p.data)
}

/// In-use performance tracking counters (InfoType 08 / 0B).
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct InUsePerformance {
    /// Spark (08) or compression (0B) layout.
    pub info_type: u8,
    /// Counter name and value, in message order.
    pub counters: heapless::Vec<(&'static str, u16), 20>,
}

const IPT_SPARK_NAMES: [&str; 20] = [
    "OBDCOND",
    "IGNCNTR",
    "CATCOMP1",
    "CATCOND1",
    "CATCOMP2",
    "CATCOND2",
    "O2SCOMP1",
    "O2SCOND1",
    "O2SCOMP2",
    "O2SCOND2",
    "EGRCOMP",
    "EGRCOND",
    "AIRCOMP",
    "AIRCOND",
    "EVAPCOMP",
    "EVAPCOND",
    "SO2SCOMP1",
    "SO2SCOND1",
    "SO2SCOMP2",
    "SO2SCOND2",
];

const IPT_COMPRESSION_NAMES: [&str; 18] = [
    "OBDCOND",
    "IGNCNTR",
    "HCCATCOMP",
    "HCCATCOND",
    "NCATCOMP",
    "NCATCOND",
    "NADSCOMP",
    "NADSCOND",
    "PMCOMP",
    "PMCOND",
    "EGSCOMP",
    "EGSCOND",
    "EGRCOMP",
    "EGRCOND",
    "BPCOMP",
    "BPCOND",
    "FUELCOMP",
    "FUELCOND",
];

/// Decode in-use performance tracking (InfoType 08 spark or 0B compression).
pub fn in_use_performance<'m>(
    framing: Framing,
    info_type: u8,
    messages: impl IntoIterator<Item = &'m [u8]>,
) -> Result<InUsePerformance, DecodeError> {
    let names: &[&'static str] = match info_type {
        IPT_SPARK => &IPT_SPARK_NAMES,
        IPT_COMPRESSION => &IPT_COMPRESSION_NAMES,
        other => {
            return Err(DecodeError::WrongParameter {
                expected: IPT_SPARK,
                found: other,
            });
        }
    };
    let p = payload(framing, info_type, messages)?;
    let declared = (framing == Framing::Can).then_some(p.count);
    let values: heapless::Vec<u16, 20> = split_items(&p.data, 2, declared, |c| {
        Ok(u16::from_be_bytes([c[0], c[1]]))
    })?;
    if values.len() > names.len() {
        return Err(DecodeError::TooMany);
    }
    let mut counters = heapless::Vec::new();
    for (name, v) in names.iter().zip(values) {
        let _ = counters.push((*name, v));
    }
    Ok(InUsePerformance {
        info_type,
        counters,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const VIN_TEXT: &[u8; 17] = b"1G1JC5444R7252367";

    #[test]
    fn vin_can() {
        let mut msg = heapless::Vec::<u8, 32>::new();
        msg.extend_from_slice(&[0x49, 0x02, 0x01]).unwrap();
        msg.extend_from_slice(VIN_TEXT).unwrap();
        let v = vin(Framing::Can, [msg.as_slice()]).unwrap();
        assert_eq!(v.as_str(), "1G1JC5444R7252367");
        assert!(v.check_digit_ok());
    }

    #[test]
    fn vin_kline() {
        let m1 = [0x49, 0x02, 0x01, 0x00, 0x00, 0x00, b'1'];
        let m2 = [0x49, 0x02, 0x02, b'G', b'1', b'J', b'C'];
        let m3 = [0x49, 0x02, 0x03, b'5', b'4', b'4', b'4'];
        let m4 = [0x49, 0x02, 0x04, b'R', b'7', b'2', b'5'];
        let m5 = [0x49, 0x02, 0x05, b'2', b'3', b'6', b'7'];
        let v = vin(Framing::KLine, [&m1[..], &m2, &m3, &m4, &m5]).unwrap();
        assert_eq!(v.0, *VIN_TEXT);
        assert_eq!(
            vin(Framing::KLine, [&m1[..], &m3, &m2, &m4, &m5]),
            Err(DecodeError::BadSequence {
                expected: 2,
                found: 3
            })
        );
        assert_eq!(
            vin(Framing::KLine, [&m1[..], &m2, &m3, &m4]),
            Err(DecodeError::InvalidValue)
        );
        let mut bad = "1G1JC5444R7252368".parse::<Vin>().unwrap();
        assert!(!bad.check_digit_ok());
        bad.0[3] = b'I';
        assert!(vin_from_bytes(&bad.0).is_err());
    }

    #[test]
    fn calibration_and_cvn() {
        let mut msg = heapless::Vec::<u8, 64>::new();
        msg.extend_from_slice(&[0x49, 0x04, 0x02]).unwrap();
        msg.extend_from_slice(b"JMB*36761500\0\0\0\0").unwrap();
        msg.extend_from_slice(b"JMB*47872611\0\0\0\0").unwrap();
        let ids = calibration_ids(Framing::Can, [msg.as_slice()]).unwrap();
        assert_eq!(ids.len(), 2);
        assert_eq!(ids[0].as_str(), "JMB*36761500");
        assert_eq!(ids[1].as_str(), "JMB*47872611");
        let c = cvns(
            Framing::Can,
            [&[0x49, 0x06, 0x01, 0x17, 0x91, 0xBC, 0x82][..]],
        )
        .unwrap();
        assert_eq!(c.as_slice(), &[0x1791_BC82]);
        assert_eq!(
            cvns(
                Framing::Can,
                [&[0x49, 0x06, 0x02, 0x17, 0x91, 0xBC, 0x82][..]]
            ),
            Err(DecodeError::CountMismatch {
                declared: 2,
                found: 1
            })
        );
        let k = cvns(
            Framing::KLine,
            [
                &[0x49, 0x06, 0x01, 0x17, 0x91, 0xBC, 0x82][..],
                &[0x49, 0x06, 0x02, 0, 0, 0, 1],
            ],
        )
        .unwrap();
        assert_eq!(k.as_slice(), &[0x1791_BC82, 1]);
    }

    #[test]
    fn ecu_name_and_ipt() {
        let mut msg = heapless::Vec::<u8, 32>::new();
        msg.extend_from_slice(&[0x49, 0x0A, 0x01]).unwrap();
        msg.extend_from_slice(b"ECM\0-EngineControl\0\0").unwrap();
        assert_eq!(
            ecu_name(Framing::Can, [msg.as_slice()]).unwrap().as_str(),
            "ECM -EngineControl"
        );
        let ipt = [0x49, 0x08, 0x02, 0x00, 0x64, 0x01, 0x2C];
        let p = in_use_performance(Framing::Can, IPT_SPARK, [&ipt[..]]).unwrap();
        assert_eq!(p.counters.as_slice(), &[("OBDCOND", 100), ("IGNCNTR", 300)]);
        assert_eq!(
            supported(Framing::Can, &[0x49, 0x00, 0x55, 0x40, 0x00, 0x00]),
            Ok([0x55, 0x40, 0, 0])
        );
        assert_eq!(
            supported(Framing::KLine, &[0x49, 0x00, 0x01, 0x55, 0x40, 0x00, 0x00]),
            Ok([0x55, 0x40, 0, 0])
        );
        assert_eq!(
            payload(Framing::Can, VIN, [&[0x49, 0x04, 0x01][..]]),
            Err(DecodeError::WrongParameter {
                expected: 0x02,
                found: 0x04
            })
        );
    }
}
