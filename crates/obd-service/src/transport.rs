//! The transport every obdkit backend implements (std only).
//!
//! A transport carries one SAE J1979 request to the vehicle functionally (ISO 15765-4
//! functional address 7DF / 18DB33F1, ISO 9141-2 / ISO 14230-4 functional header 68 6A F1
//! / C2 33 F1) and collects every ECU's answer within P2. Network-layer details (ISO-TP
//! segmentation and flow control, K-line headers and checksums, echo removal, adapter
//! prompts) stay inside the transport; what it hands back is J1979 message bytes.

use std::string::String;
use std::vec::Vec;

use obd_wire::CanId;

use crate::framing::Framing;

/// Which ECU sent a reply.
///
/// Serialized (for `--json`) as its display form: `"7E8"`, `"18DAF110"`, `"10"`, `"?"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EcuId {
    /// ISO 15765-4: the response CAN identifier (7E8-7EF, or 18DAF1xx for 29-bit).
    Can(CanId),
    /// ISO 9141-2 / ISO 14230-4 / SAE J1850: the source address byte of the header
    /// (e.g. 0x10 for the engine ECU, 0x18 for the transmission on many vehicles).
    KLine(u8),
    /// The backend cannot tell (e.g. an adapter with headers switched off).
    Unknown,
}

impl core::fmt::Display for EcuId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EcuId::Can(CanId::Standard(id)) => write!(f, "{id:03X}"),
            EcuId::Can(CanId::Extended(id)) => write!(f, "{id:08X}"),
            EcuId::KLine(addr) => write!(f, "{addr:02X}"),
            EcuId::Unknown => f.write_str("?"),
        }
    }
}

impl serde::Serialize for EcuId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Why a string is not an [`EcuId`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseEcuIdError;

impl core::fmt::Display for ParseEcuIdError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("an ECU id is 2 (K-line), 3 (11-bit CAN) or 8 (29-bit CAN) hex digits, or ?")
    }
}

impl std::error::Error for ParseEcuIdError {}

impl core::str::FromStr for EcuId {
    type Err = ParseEcuIdError;

    /// The inverse of `Display`: `"10"` K-line, `"7E8"` 11-bit, `"18DAF110"` 29-bit, `"?"`.
    fn from_str(s: &str) -> Result<Self, ParseEcuIdError> {
        let s = s.trim();
        if s == "?" {
            return Ok(EcuId::Unknown);
        }
        if !s.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(ParseEcuIdError);
        }
        let v = u32::from_str_radix(s, 16).map_err(|_| ParseEcuIdError)?;
        match s.len() {
            2 => Ok(EcuId::KLine(v as u8)),
            3 => CanId::standard(v as u16)
                .map(EcuId::Can)
                .ok_or(ParseEcuIdError),
            8 => CanId::extended(v).map(EcuId::Can).ok_or(ParseEcuIdError),
            _ => Err(ParseEcuIdError),
        }
    }
}

impl<'de> serde::Deserialize<'de> for EcuId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// One J1979 message from one ECU. Serialize / Deserialize (for session recordings and
/// replay) as `{"ecu":"7E8","data":[65,12,26,248]}`.
///
/// `data` starts with the response service ID (request SID + 0x40, or 0x7F for a negative
/// response) and holds no network-layer bytes: no ISO-TP PCI, no K-line header or checksum.
/// On CAN each ECU sends one (reassembled) message per request. On K-line an ECU may send
/// several messages for one request (DTC groups, InfoType sequence numbers); the transport
/// returns each as its own `EcuReply`, in arrival order.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EcuReply {
    /// The ECU that sent the message.
    pub ecu: EcuId,
    /// The J1979 message bytes, response SID first.
    pub data: Vec<u8>,
}

/// Why a transport could not complete a request.
///
/// "No ECU answered" is an error (`NoResponse`), not an empty `Vec`. Negative responses
/// (`7F SID NRC`) are *not* transport errors: they are returned as replies and decoded by
/// the J1979 layer, except 0x78 (response pending), which the transport waits out (P2*),
/// and optionally 0x21 (busy, repeat request), which it may retry.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TransportError {
    /// No ECU answered within P2 (car off, ignition off, wrong protocol, cable unplugged).
    NoResponse,
    /// A reply started but did not complete in time (ISO 15765-2 N_Cr, K-line P1/P2 max),
    /// or response-pending went on past the transport's limit.
    Timeout,
    /// The request cannot be sent by this transport (empty, or too long for it).
    BadRequest(String),
    /// A lower layer reported malformed traffic it could not recover from
    /// (ISO-TP sequence error, K-line checksum, adapter "BUS ERROR", ...).
    Protocol(String),
    /// The adapter or link is gone (port closed, USB unplugged, socket reset).
    Disconnected(String),
    /// An operating-system I/O error, as text.
    Io(String),
}

impl core::fmt::Display for TransportError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TransportError::NoResponse => f.write_str("no ECU answered"),
            TransportError::Timeout => f.write_str("reply timed out"),
            TransportError::BadRequest(why) => write!(f, "request not sendable: {why}"),
            TransportError::Protocol(why) => write!(f, "protocol error: {why}"),
            TransportError::Disconnected(why) => write!(f, "adapter disconnected: {why}"),
            TransportError::Io(why) => write!(f, "I/O error: {why}"),
        }
    }
}

impl std::error::Error for TransportError {}

impl From<std::io::Error> for TransportError {
    fn from(e: std::io::Error) -> Self {
        use std::string::ToString;
        match e.kind() {
            std::io::ErrorKind::TimedOut => TransportError::Timeout,
            std::io::ErrorKind::BrokenPipe
            | std::io::ErrorKind::ConnectionReset
            | std::io::ErrorKind::ConnectionAborted
            | std::io::ErrorKind::NotConnected
            | std::io::ErrorKind::UnexpectedEof => TransportError::Disconnected(e.to_string()),
            _ => TransportError::Io(e.to_string()),
        }
    }
}

/// One ECU addressed physically, for the diagnostic services beyond SAE J1979 (the
/// all-modules scan): ISO 15765-4 §6.3.2 physical CAN identifiers, ISO 14230-2 physical
/// K-line headers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PhysicalTarget {
    /// 11-bit CAN: requests on 7E0 + index, answers on 7E8 + index (index 0-7).
    Can11(u8),
    /// 29-bit CAN normal fixed addressing: requests on 18DA<address>F1, answers on
    /// 18DAF1<address>.
    Can29(u8),
    /// K-line (ISO 14230-2): a physical header `8x <address> F1`.
    KLine(u8),
}

impl PhysicalTarget {
    /// The ECU id its answers carry (7E8 + index, 18DAF1xx, the K-line address).
    pub fn ecu_id(self) -> EcuId {
        match self {
            PhysicalTarget::Can11(i) => EcuId::Can(CanId::Standard(0x7E8 + (i & 7) as u16)),
            PhysicalTarget::Can29(a) => EcuId::Can(CanId::Extended(0x18DA_F100 | a as u32)),
            PhysicalTarget::KLine(a) => EcuId::KLine(a),
        }
    }

    /// The request address in the form workshops write it: `7E3`, `18DA28F1`, `28`.
    pub fn request_label(self) -> String {
        match self {
            PhysicalTarget::Can11(i) => std::format!("{:03X}", 0x7E0 + (i & 7) as u16),
            PhysicalTarget::Can29(a) => std::format!("18DA{a:02X}F1"),
            PhysicalTarget::KLine(a) => std::format!("{a:02X}"),
        }
    }
}

/// What a transport answers to [`Transport::request_physical`] when it cannot address one
/// ECU (replays, adapters without header control).
pub const PHYSICAL_UNSUPPORTED: &str = "this adapter cannot address one ECU physically";

/// A link to the vehicle that carries SAE J1979 requests: implemented by every backend
/// (ELM327, SocketCAN + ISO-TP, K-line adapter, the simulator, replay files).
pub trait Transport {
    /// Send one J1979 request (e.g. `[0x01, 0x0C]`) functionally and return every ECU's
    /// reply (within P2, incl. response-pending handling done by the transport).
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError>;

    /// Which framing the replies use (CAN count-byte forms vs K-line groups).
    fn framing(&self) -> Framing;

    /// Send one diagnostic request to one ECU physically and return its answers (the
    /// ECU's final answer; response-pending `7F xx 78` waited out within P2*). The
    /// transport restores its functional OBD set-up afterwards. `NoResponse` if nothing
    /// answered within P2. The default: [`TransportError::BadRequest`] with
    /// [`PHYSICAL_UNSUPPORTED`].
    fn request_physical(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        let _ = (target, req);
        Err(TransportError::BadRequest(PHYSICAL_UNSUPPORTED.into()))
    }

    /// Restore the functional OBD set-up after physical requests (an adapter whose headers
    /// were pointed at one ECU); a no-op for transports that keep no such state.
    fn end_physical(&mut self) -> Result<(), TransportError> {
        Ok(())
    }
}

impl<T: Transport + ?Sized> Transport for &mut T {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        (**self).request(req)
    }
    fn framing(&self) -> Framing {
        (**self).framing()
    }
    fn request_physical(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        (**self).request_physical(target, req)
    }
    fn end_physical(&mut self) -> Result<(), TransportError> {
        (**self).end_physical()
    }
}

impl<T: Transport + ?Sized> Transport for std::boxed::Box<T> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        (**self).request(req)
    }
    fn framing(&self) -> Framing {
        (**self).framing()
    }
    fn request_physical(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        (**self).request_physical(target, req)
    }
    fn end_physical(&mut self) -> Result<(), TransportError> {
        (**self).end_physical()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn ecu_ids_round_trip_as_text_and_json() {
        for id in [
            EcuId::Can(CanId::Standard(0x7E8)),
            EcuId::Can(CanId::Extended(0x18DA_F110)),
            EcuId::KLine(0x10),
            EcuId::Unknown,
        ] {
            assert_eq!(id.to_string().parse(), Ok(id));
        }
        assert!("7E".parse::<EcuId>().is_ok());
        assert!("800".parse::<EcuId>().is_err());
        assert!("2FFFFFFF".parse::<EcuId>().is_err());
        assert!("+10".parse::<EcuId>().is_err());
        assert!("12345".parse::<EcuId>().is_err());
        let r = EcuReply {
            ecu: EcuId::Can(CanId::Standard(0x7E8)),
            data: std::vec![0x41, 0x0C, 0x1A, 0xF8],
        };
        let json = serde_json::to_string(&r).unwrap();
        assert_eq!(json, r#"{"ecu":"7E8","data":[65,12,26,248]}"#);
        assert_eq!(serde_json::from_str::<EcuReply>(&json).unwrap(), r);
        assert!(serde_json::from_str::<EcuReply>(r#"{"ecu":"xyz","data":[]}"#).is_err());
    }

    #[test]
    fn io_errors_map_to_transport_errors() {
        let e: TransportError = std::io::Error::from(std::io::ErrorKind::TimedOut).into();
        assert_eq!(e, TransportError::Timeout);
        let e: TransportError = std::io::Error::from(std::io::ErrorKind::BrokenPipe).into();
        assert!(matches!(e, TransportError::Disconnected(_)));
        let e: TransportError = std::io::Error::other("x").into();
        assert!(matches!(e, TransportError::Io(_)));
        assert_eq!(TransportError::NoResponse.to_string(), "no ECU answered");
    }
}
