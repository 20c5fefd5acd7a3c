//! How an ECU's reply to one request is laid out on the wire, as far as J1979 cares.

/// The J1979 message framing of the replies a transport delivers.
///
/// SAE J1979 (ISO 15031-5) defines two layouts for the same services: on ISO 15765-4 (CAN)
/// a multi-item response is one ISO-TP message, carrying a count byte where the service has
/// one (services 03/07/0A, 09 InfoType item counts); on ISO 9141-2 / ISO 14230-4 (K-line)
/// and SAE J1850 it is several 7-data-byte messages (DTCs in padded groups of three,
/// vehicle information with a message sequence number).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum Framing {
    /// ISO 15765-4: one reassembled ISO-TP message per ECU, count bytes present.
    Can,
    /// ISO 9141-2, ISO 14230-4 (and SAE J1850): several short messages per ECU, no count
    /// bytes, DTCs in groups of three padded with `00 00`, InfoType data with a sequence byte.
    KLine,
}
