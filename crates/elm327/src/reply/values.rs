//! Replies that are not bus data: the identity line (`ATZ`, `ATI`, `STI`), the supply
//! voltage (`AT RV`) and the protocol number / description (`AT DPN`, `AT DP`).

use super::status::trim;
use crate::protocol::{ALL, Protocol};

/// An identity line such as `ELM327 v1.5`, `ELM327 v2.1` or `STN1110 v4.0.1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Identity<'a> {
    /// The chip name (`ELM327`, `STN1110`, `OBDII`).
    pub chip: &'a [u8],
    /// The version text after ` v` (`1.5`, `2.1`, `4.0.1`).
    pub version: &'a [u8],
}

impl Identity<'_> {
    /// Major and minor version numbers (`1.4b` → (1, 4)), if they are digits.
    pub fn version_number(&self) -> Option<(u8, u8)> {
        let mut it = self.version.split(|c| *c == b'.');
        let num = |s: &[u8]| -> Option<u8> {
            let digits: &[u8] = &s[..s.iter().take_while(|c| c.is_ascii_digit()).count()];
            if digits.is_empty() || digits.len() > 2 {
                return None;
            }
            Some(digits.iter().fold(0u8, |a, d| a * 10 + (d - b'0')))
        };
        Some((num(it.next()?)?, num(it.next()?)?))
    }

    /// True for an STN11xx / STN21xx (OBDLink) chip, which understands `ST` commands.
    pub fn is_stn(&self) -> bool {
        self.chip.starts_with(b"STN")
    }
}

/// Read an identity line (`<chip> v<version>`), as ELM327 prints it after `ATZ` / `ATI`.
pub fn parse_identity(line: &[u8]) -> Option<Identity<'_>> {
    let line = trim(line);
    let at = line.windows(2).position(|w| w == b" v" || w == b" V")?;
    let chip = &line[..at];
    let version = &line[at + 2..];
    let chip_ok = !chip.is_empty() && chip.iter().all(|c| c.is_ascii_alphanumeric());
    let ver_ok = version.first().is_some_and(u8::is_ascii_digit)
        && version
            .iter()
            .all(|c| c.is_ascii_alphanumeric() || *c == b'.');
    (chip_ok && ver_ok).then_some(Identity { chip, version })
}

/// Find the identity line in a whole reply (after `ATZ` there may be garbage before it).
pub fn find_identity(reply: &[u8]) -> Option<Identity<'_>> {
    super::lines(reply).find_map(parse_identity)
}

/// `AT RV` reply such as `12.6V` or `12.63V`, in millivolts.
pub fn parse_voltage(line: &[u8]) -> Option<u32> {
    let line = trim(line);
    let body = line
        .strip_suffix(b"V")
        .or_else(|| line.strip_suffix(b"v"))?;
    let (int, frac) = match body.iter().position(|c| *c == b'.') {
        Some(p) => (&body[..p], &body[p + 1..]),
        None => (body, &b""[..]),
    };
    if int.is_empty() || int.len() > 2 || frac.len() > 3 {
        return None;
    }
    if !int.iter().chain(frac).all(u8::is_ascii_digit) {
        return None;
    }
    let whole = int.iter().fold(0u32, |a, d| a * 10 + (d - b'0') as u32);
    let mut milli = 0u32;
    for i in 0..3 {
        milli = milli * 10 + frac.get(i).map_or(0, |d| (d - b'0') as u32);
    }
    Some(whole * 1000 + milli)
}

/// A protocol as `AT DPN` / `AT DP` report it: `A` / `AUTO, ` means chosen by the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProtocolReport {
    /// Automatic search is on (the number or name is prefixed `A` / `AUTO, `).
    pub auto: bool,
    /// The protocol, `None` for `0` / `AUTO` before any search succeeded.
    pub protocol: Option<Protocol>,
}

/// `AT DPN` reply: `6`, `A6`, `A0`, `0`.
pub fn parse_dpn(line: &[u8]) -> Option<ProtocolReport> {
    let line = trim(line);
    let (auto, rest) = match line {
        [b'A' | b'a', rest @ ..] if !rest.is_empty() => (true, rest),
        _ => (false, line),
    };
    let [d] = rest else { return None };
    let n = crate::hex::digit_value(*d)?;
    if n == 0 {
        return Some(ProtocolReport {
            auto: true,
            protocol: None,
        });
    }
    Some(ProtocolReport {
        auto,
        protocol: Some(Protocol::from_number(n)?),
    })
}

/// `AT DP` reply: `AUTO, ISO 15765-4 (CAN 11/500)`, `ISO 9141-2`, `AUTO`.
pub fn parse_dp(line: &[u8]) -> Option<ProtocolReport> {
    let line = trim(line);
    let (auto, name) = match line.strip_prefix(b"AUTO") {
        Some(rest) => (true, trim(rest.strip_prefix(b",").unwrap_or(rest))),
        None => (false, line),
    };
    if name.is_empty() {
        return auto.then_some(ProtocolReport {
            auto,
            protocol: None,
        });
    }
    let protocol = ALL
        .iter()
        .copied()
        .find(|p| p.description().as_bytes() == name)?;
    Some(ProtocolReport {
        auto,
        protocol: Some(protocol),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identities() {
        let id = parse_identity(b"ELM327 v1.4b").unwrap();
        assert_eq!(
            (id.chip, id.version_number()),
            (&b"ELM327"[..], Some((1, 4)))
        );
        assert!(parse_identity(b"STN1110 v4.0.1").unwrap().is_stn());
        assert_eq!(parse_identity(b"41 00 BE"), None);
        assert_eq!(
            find_identity(b"\xFF\x00\r\rELM327 v1.5\r\r").map(|i| i.version),
            Some(&b"1.5"[..])
        );
    }

    #[test]
    fn voltages() {
        assert_eq!(parse_voltage(b"12.6V"), Some(12_600));
        assert_eq!(parse_voltage(b"14.23V"), Some(14_230));
        assert_eq!(parse_voltage(b"9V"), Some(9_000));
        assert_eq!(parse_voltage(b"V"), None);
        assert_eq!(parse_voltage(b"1.2.3V"), None);
    }

    #[test]
    fn protocol_numbers() {
        assert_eq!(
            parse_dpn(b"A6"),
            Some(ProtocolReport {
                auto: true,
                protocol: Some(Protocol::Can11_500)
            })
        );
        assert_eq!(parse_dpn(b"3").unwrap().protocol, Some(Protocol::Iso9141));
        assert_eq!(parse_dpn(b"A").unwrap().protocol, Some(Protocol::J1939));
        assert_eq!(parse_dpn(b"A0").unwrap().protocol, None);
        assert_eq!(parse_dpn(b"AX"), None);
        assert_eq!(parse_dpn(b"AA").unwrap().protocol, Some(Protocol::J1939));
        assert_eq!(parse_dpn(b"0").unwrap().protocol, None);
        assert_eq!(
            parse_dp(b"AUTO, ISO 15765-4 (CAN 11/500)")
                .unwrap()
                .protocol,
            Some(Protocol::Can11_500)
        );
    }
}
