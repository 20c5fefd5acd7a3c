//! The built-in engine ECU's SAE J1979 answers (services 01, 03, 04, 07, 09; J1979 §6).
//! One stored DTC (P0303, cylinder 3 misfire, set by the scenario), MIL on.

use heapless::Vec;

/// Longest response this ECU sends (the VIN: 3 + 17 bytes).
pub const MAX_RESPONSE: usize = 24;

/// The car's state the answers are computed from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EngineState {
    /// Engine speed, rpm.
    pub rpm: u16,
    /// Coolant temperature, °C.
    pub coolant_c: i16,
    /// Vehicle speed, km/h.
    pub speed_kmh: u8,
    /// Stored DTCs as the two J1979 bytes each (P0303 = `03 03`).
    pub stored: Vec<[u8; 2], 4>,
    /// The VIN (17 characters).
    pub vin: [u8; 17],
}

impl Default for EngineState {
    fn default() -> Self {
        let mut stored = Vec::new();
        let _ = stored.push([0x03, 0x03]);
        EngineState {
            rpm: 800,
            coolant_c: 88,
            speed_kmh: 0,
            stored,
            vin: *b"1DKTS03P0RN000303",
        }
    }
}

/// The answer to `req`, or `None` where J1979 says an ECU stays silent (an unsupported PID
/// or service in a functional request, §5.1.3).
pub fn respond(state: &mut EngineState, req: &[u8]) -> Option<Vec<u8, MAX_RESPONSE>> {
    let mut out: Vec<u8, MAX_RESPONSE> = Vec::new();
    let (&sid, args) = req.split_first()?;
    let mut put = |bytes: &[u8]| out.extend_from_slice(bytes).ok();
    match (sid, args) {
        // Service 01 PID 00: supported PIDs 01, 04, 05, 0C, 0D (J1979 §6.1.2, bit 7 of byte A = PID 01).
        (0x01, [0x00]) => put(&[0x41, 0x00, 0x98, 0x18, 0x00, 0x00])?,
        // PID 01: MIL on, DTC count; spark ignition; misfire, fuel and component monitors supported and complete.
        (0x01, [0x01]) => {
            let count = state.stored.len() as u8 & 0x7F;
            put(&[0x41, 0x01, 0x80 | count, 0x07, 0x65, 0x00])?
        }
        (0x01, [0x04]) => put(&[0x41, 0x04, 0x33])?, // 20 % load
        (0x01, [0x05]) => put(&[0x41, 0x05, (state.coolant_c + 40).clamp(0, 255) as u8])?,
        (0x01, [0x0C]) => {
            let v = state.rpm.saturating_mul(4).to_be_bytes();
            put(&[0x41, 0x0C, v[0], v[1]])?
        }
        (0x01, [0x0D]) => put(&[0x41, 0x0D, state.speed_kmh])?,
        // Service 03 on CAN: count byte, then two bytes per DTC (ISO 15765-4 / J1979 §6.3).
        (0x03, []) => {
            put(&[0x43, state.stored.len() as u8])?;
            for d in state.stored.iter() {
                put(d)?;
            }
        }
        (0x07, []) => put(&[0x47, 0x00])?,
        // Service 04: clear; the host asked the user first (obdkit's typed confirmation).
        (0x04, []) => {
            state.stored.clear();
            put(&[0x44])?
        }
        (0x09, [0x00]) => put(&[0x49, 0x00, 0x40, 0x00, 0x00, 0x00])?, // InfoType 02 supported
        (0x09, [0x02]) => {
            put(&[0x49, 0x02, 0x01])?;
            put(&state.vin)?
        }
        _ => return None,
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_follow_j1979() {
        let mut s = EngineState::default();
        assert_eq!(
            respond(&mut s, &[0x01, 0x0C]).unwrap().as_slice(),
            &[0x41, 0x0C, 0x0C, 0x80]
        );
        assert_eq!(
            respond(&mut s, &[0x03]).unwrap().as_slice(),
            &[0x43, 0x01, 0x03, 0x03]
        );
        assert_eq!(respond(&mut s, &[0x09, 0x02]).unwrap().len(), 20);
        assert_eq!(respond(&mut s, &[0x01, 0x42]), None);
        assert_eq!(respond(&mut s, &[]), None);
        assert_eq!(respond(&mut s, &[0x04]).unwrap().as_slice(), &[0x44]);
        assert_eq!(respond(&mut s, &[0x03]).unwrap().as_slice(), &[0x43, 0x00]);
    }
}
