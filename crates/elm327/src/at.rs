//! The AT command grammar (ELM327 data sheet, "AT command summary"): parsed by the dongle
//! interpreter, built by the host driver. One type, both directions.
//!
//! The ELM327 ignores spaces and case in commands, so parsing works on the line with spaces
//! removed and letters upper-cased; building writes the compact upper-case form (`ATSP6`).

use core::fmt::Write;

use heapless::{String, Vec};
use nom::{
    IResult, Parser,
    branch::alt,
    bytes::complete::{tag, take_while_m_n},
    combinator::{all_consuming, map, map_opt, opt, value},
    multi::fold_many_m_n,
    sequence::preceded,
};

use crate::hex::{digit_value, is_hex};
use crate::protocol::Protocol;

/// A header set with `AT SH` or `AT FC SH`: 3 hex digits (11-bit CAN), 6 (three J1850 /
/// K-line header bytes, or a 29-bit ID's low 24 bits) or 8 (a full 29-bit CAN ID).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct HeaderBytes {
    /// How many hex digits were given: 3, 6 or 8.
    pub digits: u8,
    /// Their value.
    pub value: u32,
}

/// An `AT CRA` receive filter; `X` digits are wildcards (ELM327 v1.3+).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AddressFilter {
    /// 3 (11-bit) or 8 (29-bit) digits.
    pub digits: u8,
    /// The address bits given.
    pub value: u32,
    /// Which bits must match (0 under an `X`).
    pub mask: u32,
}

impl AddressFilter {
    /// True when a received identifier passes the filter.
    pub const fn matches(&self, id: u32) -> bool {
        id & self.mask == self.value & self.mask
    }
}

/// One AT command (ELM327 data sheet, "AT command summary"), the subset obdkit implements.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AtCommand {
    /// `Z`: reset all.
    Reset,
    /// `WS`: warm start.
    WarmStart,
    /// `D`: set all to defaults.
    Defaults,
    /// `I`: print the version ID.
    Identify,
    /// `@1`: display the device description.
    Describe,
    /// `E0` / `E1`: echo off / on.
    Echo(bool),
    /// `L0` / `L1`: linefeeds off / on.
    Linefeeds(bool),
    /// `S0` / `S1`: printing of spaces off / on.
    Spaces(bool),
    /// `H0` / `H1`: headers off / on.
    Headers(bool),
    /// `D0` / `D1`: display of the DLC off / on.
    Dlc(bool),
    /// `M0` / `M1`: memory off / on.
    Memory(bool),
    /// `AL` (true) / `NL` (false): allow long (>7 byte) messages.
    AllowLong(bool),
    /// `R0` / `R1`: responses off / on.
    Responses(bool),
    /// `SP h` / `SP Ah`: set protocol (`None` = 0, automatic); `auto` = search if it fails.
    SetProtocol {
        /// `A` prefix (or protocol 0): search if this one fails.
        auto: bool,
        /// The protocol, `None` for 0.
        protocol: Option<Protocol>,
    },
    /// `TP h` / `TP Ah`: try protocol.
    TryProtocol {
        /// `A` prefix: search if it fails.
        auto: bool,
        /// The protocol.
        protocol: Protocol,
    },
    /// `DP`: describe the current protocol.
    DescribeProtocol,
    /// `DPN`: describe the protocol by number.
    DescribeProtocolNumber,
    /// `RV`: read the input voltage.
    ReadVoltage,
    /// `ST hh`: set the response timeout to hh × 4 ms (0 = default).
    SetTimeout(u8),
    /// `AT0` / `AT1` / `AT2`: adaptive timing off / auto1 / auto2.
    AdaptiveTiming(u8),
    /// `CAF0` / `CAF1`: CAN auto formatting off / on.
    CanAutoFormat(bool),
    /// `CFC0` / `CFC1`: CAN flow control off / on.
    CanFlowControl(bool),
    /// `SH ...`: set the request header.
    SetHeader(HeaderBytes),
    /// `CP hh`: the priority bits (28-24) of 29-bit CAN headers set with a 6-digit `SH`
    /// (ELM327 data sheet, "CP hh"; default 18, values 00-1F).
    CanPriority(u8),
    /// `CRA` (reset) / `CRA hhh` / `CRA hhhhhhhh`: CAN receive address.
    CanReceiveAddress(Option<AddressFilter>),
    /// `FC SH ...`: flow control header.
    FlowControlHeader(HeaderBytes),
    /// `FC SD [1-5 bytes]`: flow control data.
    FlowControlData(Vec<u8, 5>),
    /// `FC SM h`: flow control mode 0, 1 or 2.
    FlowControlMode(u8),
    /// `MA`: monitor all.
    MonitorAll,
    /// `PC`: protocol close.
    ProtocolClose,
    /// `LP`: go to low power mode.
    LowPower,
    /// `BRD hh`: try the host link at 4000 / hh kbaud (ELM327 data sheet, "Using Higher
    /// RS232 Baud Rates": `OK`, switch, the ID string at the new rate, a CR from the host
    /// within the `BRT` time keeps it). 00 is not accepted.
    BaudRateDivisor(u8),
    /// `BRT hh`: the `BRD` handshake's timeout, hh × 5 ms (default 0F, 75 ms).
    BaudRateTimeout(u8),
    /// `DM1`: monitor for SAE J1939 DM1 broadcasts (PGN 65226), following their multi-packet
    /// transport (ELM327 data sheet, "DM1 [monitor for DM1s]"; protocol A only).
    MonitorDm1,
    /// `MP hhhh [n]` / `MP hhhhhh [n]`: monitor for one J1939 PGN, stopping after `count`
    /// whole messages if given (ELM327 data sheet, "MP hhhh" and "Using J1939": four digits
    /// assume a 00 first byte, the count is one hex digit).
    MonitorPgn {
        /// The PGN (18 bits: the data page bits and PDU format / specific).
        pgn: u32,
        /// Messages to get before the prompt, `None` = until stopped.
        count: Option<u8>,
    },
    /// `JE` (true) / `JS` (false): J1939 ELM data format, in which a three-byte PGN request
    /// is typed most significant byte first and sent reversed, or SAE format, sent as typed
    /// (ELM327 data sheet, "JE" / "JS" and "Using J1939").
    J1939ElmFormat(bool),
}

/// Why a command line is not an AT command obdkit knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtError {
    /// The line does not start with `AT`.
    NotAt,
    /// An AT command this grammar does not know, or a malformed argument (ELM327: `?`).
    Unknown,
    /// The line is longer than any AT command.
    TooLong,
}

/// The longest AT command line accepted (spaces removed).
pub const MAX_AT_LINE: usize = 32;

type Res<'a, T> = IResult<&'a [u8], T>;

fn t(s: &'static str) -> impl Fn(&[u8]) -> Res<'_, &[u8]> {
    move |i| tag(s.as_bytes()).parse(i)
}

fn flag<'a>(
    name: &'static str,
    f: fn(bool) -> AtCommand,
) -> impl Parser<&'a [u8], Output = AtCommand, Error = nom::error::Error<&'a [u8]>> {
    preceded(
        tag(name.as_bytes()),
        alt((
            value(f(false), tag(&b"0"[..])),
            value(f(true), tag(&b"1"[..])),
        )),
    )
}

fn hex_digits(min: usize, max: usize) -> impl Fn(&[u8]) -> Res<'_, (u8, u32)> {
    move |i| {
        map(take_while_m_n(min, max, is_hex), |d: &[u8]| {
            let v = d
                .iter()
                .fold(0u32, |a, c| a << 4 | digit_value(*c).unwrap_or(0) as u32);
            (d.len() as u8, v)
        })
        .parse(i)
    }
}

fn header(i: &[u8]) -> Res<'_, HeaderBytes> {
    map_opt(hex_digits(3, 8), |(digits, value)| {
        matches!(digits, 3 | 6 | 8).then_some(HeaderBytes { digits, value })
    })
    .parse(i)
}

fn protocol_digit(i: &[u8]) -> Res<'_, u8> {
    map_opt(take_while_m_n(1, 1, is_hex), |d: &[u8]| {
        digit_value(d[0]).filter(|n| *n <= 12)
    })
    .parse(i)
}

/// `h` or `Ah`; a lone `A` is protocol A (J1939), as in `AT SP A`.
fn protocol_arg(i: &[u8]) -> Res<'_, (bool, u8)> {
    alt((
        map(preceded(tag(&b"A"[..]), protocol_digit), |n| (true, n)),
        map(protocol_digit, |n| (false, n)),
    ))
    .parse(i)
}

fn filter(i: &[u8]) -> Res<'_, AddressFilter> {
    map_opt(
        take_while_m_n(3, 8, |c: u8| is_hex(c) || c == b'X'),
        |d: &[u8]| {
            if !matches!(d.len(), 3 | 8) {
                return None;
            }
            let (mut value, mut mask) = (0u32, 0u32);
            for c in d {
                value <<= 4;
                mask <<= 4;
                if let Some(v) = digit_value(*c) {
                    value |= v as u32;
                    mask |= 0xF;
                }
            }
            Some(AddressFilter {
                digits: d.len() as u8,
                value,
                mask,
            })
        },
    )
    .parse(i)
}

fn byte(i: &[u8]) -> Res<'_, u8> {
    map(hex_digits(2, 2), |(_, v)| v as u8).parse(i)
}

fn flow_control(i: &[u8]) -> Res<'_, AtCommand> {
    preceded(
        t("FC"),
        alt((
            map(preceded(t("SH"), header), AtCommand::FlowControlHeader),
            map(
                preceded(
                    t("SD"),
                    fold_many_m_n(1, 5, byte, Vec::new, |mut v: Vec<u8, 5>, b| {
                        // At most 5 items are folded, so the push cannot fail.
                        let _ = v.push(b);
                        v
                    }),
                ),
                AtCommand::FlowControlData,
            ),
            map_opt(preceded(t("SM"), hex_digits(1, 1)), |(_, m)| {
                (m <= 2).then_some(AtCommand::FlowControlMode(m as u8))
            }),
        )),
    )
    .parse(i)
}

fn settings(i: &[u8]) -> Res<'_, AtCommand> {
    alt((
        flag("CAF", AtCommand::CanAutoFormat),
        flag("CFC", AtCommand::CanFlowControl),
        flag("E", AtCommand::Echo),
        flag("L", AtCommand::Linefeeds),
        flag("S", AtCommand::Spaces),
        flag("H", AtCommand::Headers),
        flag("D", AtCommand::Dlc),
        flag("M", AtCommand::Memory),
        flag("R", AtCommand::Responses),
        map_opt(preceded(t("AT"), hex_digits(1, 1)), |(_, m)| {
            (m <= 2).then_some(AtCommand::AdaptiveTiming(m as u8))
        }),
    ))
    .parse(i)
}

fn protocol_cmds(i: &[u8]) -> Res<'_, AtCommand> {
    alt((
        map_opt(preceded(t("SP"), protocol_arg), |(auto, n)| {
            Some(AtCommand::SetProtocol {
                auto: auto || n == 0,
                protocol: if n == 0 {
                    None
                } else {
                    Some(Protocol::from_number(n)?)
                },
            })
        }),
        map_opt(preceded(t("TP"), protocol_arg), |(auto, n)| {
            Some(AtCommand::TryProtocol {
                auto,
                protocol: Protocol::from_number(n)?,
            })
        }),
        value(AtCommand::DescribeProtocolNumber, t("DPN")),
        value(AtCommand::DescribeProtocol, t("DP")),
        map(preceded(t("SH"), header), AtCommand::SetHeader),
        map_opt(preceded(t("CP"), byte), |v| {
            (v <= 0x1F).then_some(AtCommand::CanPriority(v))
        }),
        map(preceded(t("ST"), byte), AtCommand::SetTimeout),
        alt((
            map_opt(preceded(t("BRD"), byte), |v| {
                (v != 0).then_some(AtCommand::BaudRateDivisor(v))
            }),
            map(preceded(t("BRT"), byte), AtCommand::BaudRateTimeout),
        )),
        map(
            preceded(t("CRA"), opt(filter)),
            AtCommand::CanReceiveAddress,
        ),
        flow_control,
    ))
    .parse(i)
}

/// `MP` with 4 or 6 PGN digits and an optional one-digit message count (the count
/// makes 5 or 7 digits in the compact, spaceless form).
fn monitor_pgn(i: &[u8]) -> Res<'_, AtCommand> {
    map_opt(preceded(t("MP"), hex_digits(4, 7)), |(digits, v)| {
        let (pgn, count) = match digits {
            4 | 6 => (v, None),
            5 | 7 => (v >> 4, Some((v & 0xF) as u8)),
            _ => return None,
        };
        (pgn <= 0x3_FFFF && count != Some(0)).then_some(AtCommand::MonitorPgn { pgn, count })
    })
    .parse(i)
}

fn j1939_cmds(i: &[u8]) -> Res<'_, AtCommand> {
    alt((
        value(AtCommand::MonitorDm1, t("DM1")),
        monitor_pgn,
        value(AtCommand::J1939ElmFormat(true), t("JE")),
        value(AtCommand::J1939ElmFormat(false), t("JS")),
    ))
    .parse(i)
}

fn plain(i: &[u8]) -> Res<'_, AtCommand> {
    alt((
        value(AtCommand::WarmStart, t("WS")),
        value(AtCommand::Describe, t("@1")),
        value(AtCommand::ReadVoltage, t("RV")),
        value(AtCommand::MonitorAll, t("MA")),
        value(AtCommand::ProtocolClose, t("PC")),
        value(AtCommand::LowPower, t("LP")),
        value(AtCommand::AllowLong(true), t("AL")),
        value(AtCommand::AllowLong(false), t("NL")),
        value(AtCommand::Reset, t("Z")),
        value(AtCommand::Identify, t("I")),
        value(AtCommand::Defaults, t("D")),
    ))
    .parse(i)
}

fn command(i: &[u8]) -> Res<'_, AtCommand> {
    all_consuming(alt((j1939_cmds, protocol_cmds, settings, plain))).parse(i)
}

/// The command line with spaces removed and letters upper-cased, as the ELM327 reads it.
pub fn normalize<const N: usize>(line: &[u8]) -> Option<Vec<u8, N>> {
    let mut out = Vec::new();
    for c in line
        .iter()
        .filter(|c| **c != b' ' && **c != b'\r' && **c != b'\n')
    {
        out.push(c.to_ascii_uppercase()).ok()?;
    }
    Some(out)
}

impl AtCommand {
    /// Parse one command line (without the CR), e.g. `at sp 6` or `ATSP6`.
    pub fn parse(line: &[u8]) -> Result<AtCommand, AtError> {
        let norm: Vec<u8, MAX_AT_LINE> = normalize(line).ok_or(AtError::TooLong)?;
        let body = norm.strip_prefix(b"AT").ok_or(AtError::NotAt)?;
        command(body).map(|(_, c)| c).map_err(|_| AtError::Unknown)
    }

    /// The compact command text the host sends (without the CR), e.g. `ATSP6`.
    pub fn encode(&self) -> String<MAX_AT_LINE> {
        let mut s = String::new();
        // Every command fits in MAX_AT_LINE characters, so the writes cannot fail.
        let _ = self.write_body(&mut s);
        s
    }

    fn write_body(&self, s: &mut String<MAX_AT_LINE>) -> core::fmt::Result {
        use AtCommand as C;
        let b = |v: bool| u8::from(v);
        s.write_str("AT")?;
        match self {
            C::Reset => s.write_str("Z"),
            C::WarmStart => s.write_str("WS"),
            C::Defaults => s.write_str("D"),
            C::Identify => s.write_str("I"),
            C::Describe => s.write_str("@1"),
            C::Echo(v) => write!(s, "E{}", b(*v)),
            C::Linefeeds(v) => write!(s, "L{}", b(*v)),
            C::Spaces(v) => write!(s, "S{}", b(*v)),
            C::Headers(v) => write!(s, "H{}", b(*v)),
            C::Dlc(v) => write!(s, "D{}", b(*v)),
            C::Memory(v) => write!(s, "M{}", b(*v)),
            C::Responses(v) => write!(s, "R{}", b(*v)),
            C::AllowLong(true) => s.write_str("AL"),
            C::AllowLong(false) => s.write_str("NL"),
            C::SetProtocol { auto, protocol } => match protocol {
                None => s.write_str("SP0"),
                Some(p) => write!(s, "SP{}{}", if *auto { "A" } else { "" }, p.digit() as char),
            },
            C::TryProtocol { auto, protocol } => write!(
                s,
                "TP{}{}",
                if *auto { "A" } else { "" },
                protocol.digit() as char
            ),
            C::DescribeProtocol => s.write_str("DP"),
            C::DescribeProtocolNumber => s.write_str("DPN"),
            C::ReadVoltage => s.write_str("RV"),
            C::SetTimeout(v) => write!(s, "ST{v:02X}"),
            C::AdaptiveTiming(m) => write!(s, "AT{m}"),
            C::CanAutoFormat(v) => write!(s, "CAF{}", b(*v)),
            C::CanFlowControl(v) => write!(s, "CFC{}", b(*v)),
            C::SetHeader(h) => {
                s.write_str("SH")?;
                write_header(s, h)
            }
            C::CanPriority(v) => write!(s, "CP{v:02X}"),
            C::CanReceiveAddress(None) => s.write_str("CRA"),
            C::CanReceiveAddress(Some(f)) => {
                s.write_str("CRA")?;
                for k in (0..f.digits).rev() {
                    let shift = 4 * k as u32;
                    if (f.mask >> shift) & 0xF == 0 {
                        s.write_char('X')?;
                    } else {
                        s.write_char(crate::hex::nibble((f.value >> shift) as u8) as char)?;
                    }
                }
                Ok(())
            }
            C::FlowControlHeader(h) => {
                s.write_str("FCSH")?;
                write_header(s, h)
            }
            C::FlowControlData(d) => {
                s.write_str("FCSD")?;
                d.iter().try_for_each(|x| write!(s, "{x:02X}"))
            }
            C::FlowControlMode(m) => write!(s, "FCSM{m}"),
            C::MonitorAll => s.write_str("MA"),
            C::ProtocolClose => s.write_str("PC"),
            C::LowPower => s.write_str("LP"),
            C::BaudRateDivisor(v) => write!(s, "BRD{v:02X}"),
            C::BaudRateTimeout(v) => write!(s, "BRT{v:02X}"),
            C::MonitorDm1 => s.write_str("DM1"),
            C::MonitorPgn { pgn, count } => {
                if pgn >> 16 == 0 {
                    write!(s, "MP{pgn:04X}")?;
                } else {
                    write!(s, "MP{pgn:06X}")?;
                }
                match count {
                    Some(n) => write!(s, "{n:X}"),
                    None => Ok(()),
                }
            }
            C::J1939ElmFormat(true) => s.write_str("JE"),
            C::J1939ElmFormat(false) => s.write_str("JS"),
        }
    }
}

fn write_header(s: &mut String<MAX_AT_LINE>, h: &HeaderBytes) -> core::fmt::Result {
    for k in (0..h.digits).rev() {
        s.write_char(crate::hex::nibble((h.value >> (4 * k as u32)) as u8) as char)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn baud_rate_divisor_and_timeout() {
        assert_eq!(
            AtCommand::parse(b"AT BRD 23"),
            Ok(AtCommand::BaudRateDivisor(0x23))
        );
        assert_eq!(
            AtCommand::parse(b"ATBRT0F"),
            Ok(AtCommand::BaudRateTimeout(0x0F))
        );
        // The data sheet: "The value 00 is not accepted by the BRD command."
        assert!(AtCommand::parse(b"ATBRD00").is_err());
        assert!(AtCommand::parse(b"ATBRD").is_err());
        for c in [AtCommand::BaudRateDivisor(8), AtCommand::BaudRateTimeout(0)] {
            assert_eq!(AtCommand::parse(c.encode().as_bytes()), Ok(c));
        }
    }

    #[test]
    fn parses_with_spaces_and_case() {
        assert_eq!(
            AtCommand::parse(b"at sp a6"),
            Ok(AtCommand::SetProtocol {
                auto: true,
                protocol: Some(Protocol::Can11_500)
            })
        );
        assert_eq!(
            AtCommand::parse(b"ATSP0"),
            Ok(AtCommand::SetProtocol {
                auto: true,
                protocol: None
            })
        );
        assert_eq!(
            AtCommand::parse(b"ATDPN"),
            Ok(AtCommand::DescribeProtocolNumber)
        );
        assert_eq!(AtCommand::parse(b"ATDP"), Ok(AtCommand::DescribeProtocol));
        assert_eq!(AtCommand::parse(b"ATD"), Ok(AtCommand::Defaults));
        assert_eq!(AtCommand::parse(b"ATD1"), Ok(AtCommand::Dlc(true)));
        assert_eq!(
            AtCommand::parse(b"AT AT2"),
            Ok(AtCommand::AdaptiveTiming(2))
        );
        assert_eq!(
            AtCommand::parse(b"ATST FF"),
            Ok(AtCommand::SetTimeout(0xFF))
        );
        assert_eq!(
            AtCommand::parse(b"AT SH 7E0"),
            Ok(AtCommand::SetHeader(HeaderBytes {
                digits: 3,
                value: 0x7E0
            }))
        );
        assert_eq!(
            AtCommand::parse(b"ATFCSD300000"),
            Ok(AtCommand::FlowControlData(
                Vec::from_slice(&[0x30, 0, 0]).unwrap()
            ))
        );
        assert_eq!(AtCommand::parse(b"ATI"), Ok(AtCommand::Identify));
        assert_eq!(AtCommand::parse(b"AT@1"), Ok(AtCommand::Describe));
    }

    #[test]
    fn rejects_malformed() {
        assert_eq!(AtCommand::parse(b"0100"), Err(AtError::NotAt));
        assert_eq!(AtCommand::parse(b"ATSPD"), Err(AtError::Unknown));
        assert_eq!(AtCommand::parse(b"ATSH7E"), Err(AtError::Unknown));
        assert_eq!(AtCommand::parse(b"ATE2"), Err(AtError::Unknown));
        assert_eq!(AtCommand::parse(b"ATAT3"), Err(AtError::Unknown));
        assert_eq!(AtCommand::parse(b"ATFCSM3"), Err(AtError::Unknown));
        assert_eq!(AtCommand::parse(&[b'A'; 40]), Err(AtError::TooLong));
    }

    #[test]
    fn j1939_commands() {
        assert_eq!(AtCommand::parse(b"AT DM1"), Ok(AtCommand::MonitorDm1));
        assert_eq!(
            AtCommand::parse(b"AT MP FECA"),
            Ok(AtCommand::MonitorPgn {
                pgn: 0xFECA,
                count: None
            })
        );
        assert_eq!(
            AtCommand::parse(b"AT MP 00FECA 2"),
            Ok(AtCommand::MonitorPgn {
                pgn: 0xFECA,
                count: Some(2)
            })
        );
        assert_eq!(
            AtCommand::parse(b"ATMPF0041"),
            Ok(AtCommand::MonitorPgn {
                pgn: 0xF004,
                count: Some(1)
            })
        );
        assert_eq!(
            AtCommand::parse(b"ATJS"),
            Ok(AtCommand::J1939ElmFormat(false))
        );
        assert!(AtCommand::parse(b"ATMPFEC").is_err());
        assert!(AtCommand::parse(b"ATMP0FECA0").is_err());
        for c in [
            AtCommand::MonitorDm1,
            AtCommand::MonitorPgn {
                pgn: 0x1FECA,
                count: Some(0xF),
            },
            AtCommand::MonitorPgn {
                pgn: 0xFEEE,
                count: None,
            },
            AtCommand::J1939ElmFormat(true),
        ] {
            assert_eq!(AtCommand::parse(c.encode().as_bytes()), Ok(c));
        }
    }

    #[test]
    fn cra_wildcards() {
        let Ok(AtCommand::CanReceiveAddress(Some(f))) = AtCommand::parse(b"ATCRA7EX") else {
            panic!()
        };
        assert!(f.matches(0x7E8) && f.matches(0x7EF) && !f.matches(0x7D8));
        assert_eq!(
            AtCommand::CanReceiveAddress(Some(f)).encode().as_str(),
            "ATCRA7EX"
        );
    }
}
