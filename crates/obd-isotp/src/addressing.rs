//! ISO 15765-4 OBD CAN identifiers: 11-bit normal addressing and 29-bit normal fixed
//! addressing (ISO 15765-4 §6.3.2.2 / §10.3-10.4; ISO 15765-2 §10.3.2).

use obd_wire::CanId;

/// Tester (external test equipment) address in 29-bit OBD identifiers.
pub const TESTER_ADDRESS: u8 = 0xF1;
/// 11-bit functional request ID (ISO 15765-4 Table 5).
pub const FUNCTIONAL_11: u16 = 0x7DF;
/// First 11-bit physical request ID, ECU #1 (ISO 15765-4 Table 5: 0x7E0-0x7E7).
pub const PHYSICAL_REQUEST_11: u16 = 0x7E0;
/// First 11-bit response ID, ECU #1 (ISO 15765-4 Table 5: 0x7E8-0x7EF).
pub const RESPONSE_11: u16 = 0x7E8;
/// 29-bit functional request ID, target 0x33 from the tester (ISO 15765-4 Table 6).
pub const FUNCTIONAL_29: u32 = 0x18DB_33F1;
/// 29-bit physical request prefix `18DA<ecu>F1` (ISO 15765-4 Table 6).
pub const PHYSICAL_29_BASE: u32 = 0x18DA_00F1;
/// 29-bit response prefix `18DAF1<ecu>` (ISO 15765-4 Table 6).
pub const RESPONSE_29_BASE: u32 = 0x18DA_F100;

/// Which of the two OBD identifier schemes a vehicle uses (ISO 15765-4 §6.3.2.2).
///
/// An "ECU address" is the index 0-7 for 11-bit (ECU #1 = 0 answers on 0x7E8), and the
/// node address byte for 29-bit (e.g. 0x10 answers on 0x18DAF110).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Addressing {
    /// 11-bit IDs: 0x7DF, 0x7E0-0x7E7, 0x7E8-0x7EF.
    Standard11,
    /// 29-bit normal fixed IDs: 0x18DB33F1, 0x18DAxxF1, 0x18DAF1xx.
    Extended29,
}

impl Addressing {
    /// The functional (broadcast) request ID.
    pub const fn functional_request_id(self) -> CanId {
        match self {
            Addressing::Standard11 => CanId::Standard(FUNCTIONAL_11),
            Addressing::Extended29 => CanId::Extended(FUNCTIONAL_29),
        }
    }

    /// The physical request ID of ECU `ecu`, or `None` for an 11-bit index above 7.
    pub const fn physical_request_id(self, ecu: u8) -> Option<CanId> {
        match self {
            Addressing::Standard11 if ecu < 8 => {
                Some(CanId::Standard(PHYSICAL_REQUEST_11 + ecu as u16))
            }
            Addressing::Standard11 => None,
            Addressing::Extended29 => Some(CanId::Extended(PHYSICAL_29_BASE | (ecu as u32) << 8)),
        }
    }

    /// The response ID of ECU `ecu`, or `None` for an 11-bit index above 7.
    pub const fn response_id(self, ecu: u8) -> Option<CanId> {
        match self {
            Addressing::Standard11 if ecu < 8 => Some(CanId::Standard(RESPONSE_11 + ecu as u16)),
            Addressing::Standard11 => None,
            Addressing::Extended29 => Some(CanId::Extended(RESPONSE_29_BASE | ecu as u32)),
        }
    }

    /// The ECU address of a response ID, or `None` if `id` is not an OBD response ID of
    /// this scheme.
    pub const fn ecu_of_response(self, id: CanId) -> Option<u8> {
        match (self, id) {
            (Addressing::Standard11, CanId::Standard(raw))
                if raw >= RESPONSE_11 && raw < RESPONSE_11 + 8 =>
            {
                Some((raw - RESPONSE_11) as u8)
            }
            (Addressing::Extended29, CanId::Extended(raw))
                if raw & 0xFFFF_FF00 == RESPONSE_29_BASE =>
            {
                Some(raw as u8)
            }
            _ => None,
        }
    }

    /// The ECU address of a physical request ID, or `None`.
    pub const fn ecu_of_physical_request(self, id: CanId) -> Option<u8> {
        match (self, id) {
            (Addressing::Standard11, CanId::Standard(raw))
                if raw >= PHYSICAL_REQUEST_11 && raw < PHYSICAL_REQUEST_11 + 8 =>
            {
                Some((raw - PHYSICAL_REQUEST_11) as u8)
            }
            (Addressing::Extended29, CanId::Extended(raw))
                if raw & 0xFFFF_00FF == PHYSICAL_29_BASE =>
            {
                Some((raw >> 8) as u8)
            }
            _ => None,
        }
    }

    /// The physical request ID that belongs to response ID `id`: where a tester sends flow
    /// control for a response to a functional request (ISO 15765-4 §6.3.2.2).
    pub const fn physical_request_for_response(self, id: CanId) -> Option<CanId> {
        match self.ecu_of_response(id) {
            Some(ecu) => self.physical_request_id(ecu),
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eleven_bit_ids() {
        let a = Addressing::Standard11;
        assert_eq!(a.functional_request_id(), CanId::Standard(0x7DF));
        assert_eq!(a.physical_request_id(0), Some(CanId::Standard(0x7E0)));
        assert_eq!(a.physical_request_id(7), Some(CanId::Standard(0x7E7)));
        assert_eq!(a.physical_request_id(8), None);
        assert_eq!(a.response_id(1), Some(CanId::Standard(0x7E9)));
        assert_eq!(a.ecu_of_response(CanId::Standard(0x7EF)), Some(7));
        assert_eq!(a.ecu_of_response(CanId::Standard(0x7F0)), None);
        assert_eq!(a.ecu_of_response(CanId::Standard(0x7E7)), None);
        assert_eq!(a.ecu_of_response(CanId::Extended(0x7E8)), None);
        assert_eq!(
            a.physical_request_for_response(CanId::Standard(0x7EA)),
            Some(CanId::Standard(0x7E2))
        );
        assert_eq!(a.ecu_of_physical_request(CanId::Standard(0x7E3)), Some(3));
    }

    #[test]
    fn twenty_nine_bit_ids() {
        let a = Addressing::Extended29;
        assert_eq!(a.functional_request_id(), CanId::Extended(0x18DB_33F1));
        assert_eq!(
            a.physical_request_id(0x10),
            Some(CanId::Extended(0x18DA_10F1))
        );
        assert_eq!(a.response_id(0x18), Some(CanId::Extended(0x18DA_F118)));
        assert_eq!(a.ecu_of_response(CanId::Extended(0x18DA_F110)), Some(0x10));
        assert_eq!(a.ecu_of_response(CanId::Extended(0x18DA_10F1)), None);
        assert_eq!(
            a.physical_request_for_response(CanId::Extended(0x18DA_F11A)),
            Some(CanId::Extended(0x18DA_1AF1))
        );
        assert_eq!(
            a.ecu_of_physical_request(CanId::Extended(0x18DA_10F1)),
            Some(0x10)
        );
        assert_eq!(a.ecu_of_response(CanId::Standard(0x7E8)), None);
    }
}
