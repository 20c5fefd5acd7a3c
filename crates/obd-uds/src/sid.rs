//! Service identifiers of ISO 14229-1 (UDS, §9-§14 service overview table) and ISO 14230-3
//! (KWP2000) that the scan knows about: the ones it sends and the ones it must never send.

/// UDS DiagnosticSessionControl (ISO 14229-1 §9.2). Only the default session (0x01) is ever
/// requested by obdkit.
pub const DIAGNOSTIC_SESSION_CONTROL: u8 = 0x10;
/// UDS ECUReset (ISO 14229-1 §9.3): never sent.
pub const ECU_RESET: u8 = 0x11;
/// UDS / KWP ClearDiagnosticInformation (ISO 14229-1 §11.2, ISO 14230-3): only behind a
/// [`crate::ClearToken`].
pub const CLEAR_DIAGNOSTIC_INFORMATION: u8 = 0x14;
/// KWP2000 ReadDiagnosticTroubleCodesByStatus (ISO 14230-3).
pub const KWP_READ_DTC_BY_STATUS: u8 = 0x18;
/// UDS ReadDTCInformation (ISO 14229-1 §11.3).
pub const READ_DTC_INFORMATION: u8 = 0x19;
/// KWP2000 ReadEcuIdentification (ISO 14230-3).
pub const KWP_READ_ECU_IDENTIFICATION: u8 = 0x1A;
/// UDS ReadDataByIdentifier (ISO 14229-1 §10.2).
pub const READ_DATA_BY_IDENTIFIER: u8 = 0x22;
/// UDS SecurityAccess (ISO 14229-1 §9.4): never sent.
pub const SECURITY_ACCESS: u8 = 0x27;
/// UDS CommunicationControl (ISO 14229-1 §9.5): never sent.
pub const COMMUNICATION_CONTROL: u8 = 0x28;
/// UDS WriteDataByIdentifier (ISO 14229-1 §10.7): never sent.
pub const WRITE_DATA_BY_IDENTIFIER: u8 = 0x2E;
/// UDS InputOutputControlByIdentifier (ISO 14229-1 §12.2): never sent.
pub const IO_CONTROL: u8 = 0x2F;
/// UDS RoutineControl (ISO 14229-1 §13.2): never sent.
pub const ROUTINE_CONTROL: u8 = 0x31;
/// UDS RequestDownload (ISO 14229-1 §14.2): never sent.
pub const REQUEST_DOWNLOAD: u8 = 0x34;
/// UDS RequestUpload (ISO 14229-1 §14.3): never sent.
pub const REQUEST_UPLOAD: u8 = 0x35;
/// UDS TransferData (ISO 14229-1 §14.4): never sent.
pub const TRANSFER_DATA: u8 = 0x36;
/// UDS RequestTransferExit (ISO 14229-1 §14.5): never sent.
pub const REQUEST_TRANSFER_EXIT: u8 = 0x37;
/// UDS WriteMemoryByAddress (ISO 14229-1 §10.8): never sent.
pub const WRITE_MEMORY_BY_ADDRESS: u8 = 0x3D;
/// UDS / KWP TesterPresent (ISO 14229-1 §9.6).
pub const TESTER_PRESENT: u8 = 0x3E;
/// UDS ControlDTCSetting (ISO 14229-1 §9.9): never sent.
pub const CONTROL_DTC_SETTING: u8 = 0x85;
/// Negative response service identifier (ISO 14229-1 §8.3 / A.1).
pub const NEGATIVE_RESPONSE: u8 = 0x7F;
/// Positive response SID = request SID + 0x40 (ISO 14229-1 §8.2).
pub const POSITIVE_OFFSET: u8 = 0x40;

/// UDS DiagnosticSessionControl sub-function defaultSession (ISO 14229-1 §9.2, Table 25).
pub const DEFAULT_SESSION: u8 = 0x01;
/// Sub-function bit 7 suppressPosRspMsgIndicationBit (ISO 14229-1 §8.2.2).
pub const SUPPRESS_POSITIVE_RESPONSE: u8 = 0x80;
