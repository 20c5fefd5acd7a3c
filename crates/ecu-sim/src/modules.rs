//! The simulated car's modules beyond the two emission ECUs, and what every module stores
//! for the ISO 14229-1 / ISO 14230-3 services of the all-modules scan: identification
//! strings and three-byte DTCs with their status bytes.
//!
//! Addresses (documented in docs/mechanics-guide.md): ABS on 7E3/7EB (29-bit and K-line
//! address 0x28), airbag on 7E4/7EC (0x58), body on 7E5/7ED (0x40), next to the engine
//! (7E0/7E8, 0x10) and the transmission (7E1/7E9, 0x18). They sit inside the ISO 15765-4
//! range 7E0-7E7 that the scan probes; many real cars put these modules elsewhere (e.g.
//! 760/768 for ABS), where this scan does not look.

/// One stored UDS DTC: its three bytes and ISO 14229-1 D.2 status byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModuleDtc {
    /// DTCHighByte, DTCMiddleByte, DTCLowByte (failure type).
    pub bytes: [u8; 3],
    /// The status byte.
    pub status: u8,
}

/// A non-emission module's diagnostic memory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModuleMemory {
    /// Stored DTCs.
    pub dtcs: Vec<ModuleDtc>,
    /// Cleared by ClearDiagnosticInformation (0x14) so far.
    pub cleared: u32,
}

/// The memories of ABS, airbag and body, in that order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Modules {
    /// ABS: C0035-1C confirmed and failing (left front wheel speed sensor), C0040-00
    /// stored earlier (history).
    pub abs: ModuleMemory,
    /// Airbag: B0001-13 confirmed with the warning lamp (driver frontal stage 1 circuit
    /// open).
    pub airbag: ModuleMemory,
    /// Body: no codes.
    pub body: ModuleMemory,
}

impl Default for Modules {
    fn default() -> Self {
        Modules {
            abs: ModuleMemory {
                dtcs: vec![
                    ModuleDtc {
                        bytes: [0x40, 0x35, 0x1C],
                        status: 0x2F,
                    },
                    ModuleDtc {
                        bytes: [0x40, 0x40, 0x00],
                        status: 0x28,
                    },
                ],
                cleared: 0,
            },
            airbag: ModuleMemory {
                dtcs: vec![ModuleDtc {
                    bytes: [0x80, 0x01, 0x13],
                    status: 0xAF,
                }],
                cleared: 0,
            },
            body: ModuleMemory {
                dtcs: Vec::new(),
                cleared: 0,
            },
        }
    }
}

/// A module's identification (ISO 14229-1 C.1 DIDs F187, F18A, F18C, F195, F197); `None`
/// where the module does not offer the DID (it answers NRC 0x31).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Identity {
    /// F187 spare part number.
    pub part_number: Option<&'static str>,
    /// F18A system supplier.
    pub supplier: Option<&'static str>,
    /// F18C serial number.
    pub serial: Option<&'static str>,
    /// F195 software version.
    pub software: Option<&'static str>,
    /// F197 system name.
    pub system_name: Option<&'static str>,
    /// Whether the module knows the VIN (F190).
    pub has_vin: bool,
    /// Whether it offers ReadDTCInformation 04 / 06 (snapshot, extended data).
    pub has_records: bool,
}

use crate::server::EcuKind;

/// The identification every module of the simulated car answers with.
pub const fn identity(kind: EcuKind) -> Identity {
    match kind {
        EcuKind::Engine => Identity {
            part_number: Some("OBDK-ECM-0301A"),
            supplier: Some("Obdkit Sim Motor"),
            serial: Some("ECM00012345"),
            software: Some("ECM SW 3.1.4"),
            system_name: Some("ECM 1.6 I4"),
            has_vin: true,
            has_records: true,
        },
        EcuKind::Transmission => Identity {
            part_number: Some("OBDK-TCM-07B2"),
            supplier: Some("Obdkit Sim Drive"),
            serial: None,
            software: Some("TCM SW 7.2"),
            system_name: Some("TCM 6AT"),
            has_vin: true,
            has_records: false,
        },
        EcuKind::Abs => Identity {
            part_number: Some("OBDK-ABS-2210"),
            supplier: Some("Obdkit Sim Brakes"),
            serial: Some("ABS0099817"),
            software: Some("ABS 9.0.2"),
            system_name: Some("ABS ESP"),
            has_vin: true,
            has_records: true,
        },
        EcuKind::Airbag => Identity {
            part_number: Some("OBDK-SRS-5502"),
            supplier: Some("Obdkit Sim Safety"),
            serial: Some("SRS7731020"),
            software: Some("SRS 4.4"),
            system_name: Some("SRS ACU"),
            has_vin: true,
            has_records: false,
        },
        EcuKind::Body => Identity {
            part_number: Some("OBDK-BCM-1180"),
            supplier: Some("Obdkit Sim Body"),
            serial: None,
            software: Some("BCM SW 2.0"),
            system_name: Some("BCM"),
            has_vin: false,
            has_records: false,
        },
    }
}
