//! The identification data identifiers of ISO 14229-1 Annex C.1 that the scan reads, and
//! how their values are shown (ASCII where they are text, else hex).

/// One identification DID: its number, ISO 14229-1 C.1 name and a mechanic's label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IdentDid {
    /// The data identifier.
    pub did: u16,
    /// The ISO 14229-1 Annex C.1 name.
    pub iso_name: &'static str,
    /// A short label.
    pub label: &'static str,
}

/// The DIDs the scan reads from every UDS module, in display order (ISO 14229-1 C.1).
pub const IDENT_DIDS: [IdentDid; 6] = [
    IdentDid {
        did: 0xF190,
        iso_name: "VINDataIdentifier",
        label: "VIN",
    },
    IdentDid {
        did: 0xF197,
        iso_name: "systemNameOrEngineTypeDataIdentifier",
        label: "system name",
    },
    IdentDid {
        did: 0xF187,
        iso_name: "vehicleManufacturerSparePartNumberDataIdentifier",
        label: "part number",
    },
    IdentDid {
        did: 0xF18C,
        iso_name: "ECUSerialNumberDataIdentifier",
        label: "serial number",
    },
    IdentDid {
        did: 0xF195,
        iso_name: "systemSupplierECUSoftwareVersionNumberDataIdentifier",
        label: "software version",
    },
    IdentDid {
        did: 0xF18A,
        iso_name: "systemSupplierIdentifierDataIdentifier",
        label: "supplier",
    },
];

/// The [`IdentDid`] of `did`, if it is one the scan reads.
pub fn ident_did(did: u16) -> Option<&'static IdentDid> {
    IDENT_DIDS.iter().find(|d| d.did == did)
}

/// True if `data` is printable ASCII once trailing spaces, NULs and 0xFF fill are dropped:
/// how identification strings are sent (ISO 14229-1 C.1 gives them as ASCII).
pub fn is_text(data: &[u8]) -> bool {
    let t = trim(data);
    !t.is_empty() && t.iter().all(|b| (0x20..0x7F).contains(b))
}

/// `data` without trailing fill (space, NUL, 0xFF) and leading NULs.
pub fn trim(data: &[u8]) -> &[u8] {
    let fill = |b: &u8| matches!(*b, 0x00 | 0x20 | 0xFF);
    let end = data.iter().rposition(|b| !fill(b)).map_or(0, |i| i + 1);
    let start = data[..end].iter().position(|b| *b != 0).unwrap_or(end);
    &data[start..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identification_values() {
        assert_eq!(ident_did(0xF190).unwrap().label, "VIN");
        assert!(ident_did(0x1234).is_none());
        assert!(is_text(b"SW 1.2.3  \0\0"));
        assert_eq!(trim(b"\0AB \xFF"), b"AB");
        assert!(!is_text(&[0x01, 0x02]));
        assert!(!is_text(b"   "));
        assert_eq!(trim(&[]), b"");
    }
}
