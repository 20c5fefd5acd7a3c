//! Service identifiers of SAE J1979 / ISO 15031-5 §6 (requests; responses add 0x40).

/// Service 01: request current powertrain diagnostic data.
pub const CURRENT_DATA: u8 = 0x01;
/// Service 02: request powertrain freeze frame data.
pub const FREEZE_FRAME: u8 = 0x02;
/// Service 03: request emission-related stored DTCs.
pub const STORED_DTCS: u8 = 0x03;
/// Service 04: clear / reset emission-related diagnostic information.
pub const CLEAR_DTCS: u8 = 0x04;
/// Service 05: request oxygen sensor monitoring test results (not on CAN).
pub const O2_MONITORING: u8 = 0x05;
/// Service 06: request on-board monitoring test results.
pub const ON_BOARD_MONITORING: u8 = 0x06;
/// Service 07: request DTCs detected during the current or last driving cycle (pending).
pub const PENDING_DTCS: u8 = 0x07;
/// Service 08: request control of on-board system, test or component.
pub const CONTROL: u8 = 0x08;
/// Service 09: request vehicle information.
pub const VEHICLE_INFO: u8 = 0x09;
/// Service 0A: request emission-related permanent DTCs.
pub const PERMANENT_DTCS: u8 = 0x0A;
