//! The simulated truck's trouble codes per scenario: the active list its DM1 broadcasts and
//! the previously active list DM2 answers with (SAE J1939-73 §5.7.1, §5.7.2), with the lamp
//! bytes that go with them.

use crate::scenario::Scenario;
use obd_j1939::{Dtc, Fmi, Spn};

/// What is wrong with the simulated truck.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TruckScenario {
    /// A working truck with a few codes: two active (so DM1 already needs the transport
    /// protocol), three previously active.
    Normal,
    /// A truck with 40 active codes: DM1 is 162 bytes, 24 TP.DT packets of a BAM; the
    /// coolant runs hot (SPN 110 FMI 0 is among them).
    ManyCodes,
}

/// Active codes of [`TruckScenario::ManyCodes`].
pub const MANY_CODES: usize = 40;

impl TruckScenario {
    /// The truck for one of the car scenarios of `--sim`: `healthy` is the normal truck,
    /// every fault scenario (the default `misfire3`, `lean`, `o2`) the one with 40 codes.
    pub const fn of(s: Scenario) -> TruckScenario {
        match s {
            Scenario::Healthy => TruckScenario::Normal,
            _ => TruckScenario::ManyCodes,
        }
    }

    /// True when the coolant runs above its warning limit.
    pub const fn hot(self) -> bool {
        matches!(self, TruckScenario::ManyCodes)
    }

    /// The active codes (DM1), version 4 layout.
    pub fn active(self) -> Vec<[u8; 4]> {
        match self {
            TruckScenario::Normal => vec![dtc(3226, 2, 3), dtc(97, 0, 1)],
            TruckScenario::ManyCodes => many_codes(),
        }
    }

    /// The previously active codes (DM2), version 4 layout.
    pub fn previously_active(self) -> Vec<[u8; 4]> {
        vec![dtc(100, 1, 2), dtc(168, 4, 1), dtc(639, 9, 6)]
    }

    /// DM1/DM2 lamp status and flash bytes for `codes` active codes: amber warning when
    /// any code is active, MIL and red stop too with the 40-code truck; no flashing
    /// (SAE J1939-73 §5.7.1: two bits per lamp, 00 off / 01 on; flash 11 = do not flash).
    pub fn lamps(self, codes: usize) -> (u8, u8) {
        match (self, codes) {
            (_, 0) => (0x00, 0xFF),
            (TruckScenario::Normal, _) => (0b0000_0100, 0xFF),
            (TruckScenario::ManyCodes, _) => (0b0101_0100, 0xFF),
        }
    }
}

fn dtc(spn: u32, fmi: u8, occurrences: u8) -> [u8; 4] {
    match (Spn::new(spn), Fmi::new(fmi)) {
        (Some(s), Some(f)) => Dtc::to_bytes(s, f, Some(occurrences)),
        _ => [0xFF; 4],
    }
}

/// 40 distinct codes: named SPNs of the table with plausible FMIs first, then injector and
/// aftertreatment codes, then a few proprietary-range SPNs no table names.
fn many_codes() -> Vec<[u8; 4]> {
    const NAMED: [(u32, u8); 32] = [
        (110, 0),
        (100, 1),
        (111, 1),
        (98, 1),
        (94, 18),
        (97, 0),
        (102, 18),
        (105, 0),
        (108, 2),
        (157, 18),
        (158, 4),
        (167, 4),
        (168, 4),
        (171, 2),
        (174, 0),
        (175, 0),
        (190, 2),
        (636, 8),
        (637, 8),
        (639, 9),
        (651, 5),
        (652, 5),
        (653, 5),
        (654, 5),
        (655, 5),
        (656, 5),
        (1569, 31),
        (3226, 2),
        (3251, 0),
        (3364, 1),
        (4364, 18),
        (629, 12),
    ];
    let mut out: Vec<[u8; 4]> = NAMED
        .iter()
        .enumerate()
        .map(|(i, &(s, f))| dtc(s, f, 1 + (i as u8 % 9)))
        .collect();
    for (i, spn) in (520_192..520_200).enumerate() {
        out.push(dtc(spn, 31, 1 + i as u8));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_j1939::DiagnosticMessage;

    #[test]
    fn forty_distinct_codes_that_decode() {
        let codes = TruckScenario::ManyCodes.active();
        assert_eq!(codes.len(), MANY_CODES);
        let mut seen = std::collections::HashSet::new();
        for c in &codes {
            assert_ne!(*c, [0xFF; 4]);
            assert!(seen.insert((c[0], c[1], c[2])));
        }
        let mut buf = [0u8; 200];
        let (s, f) = TruckScenario::ManyCodes.lamps(codes.len());
        let n = obd_j1939::dm::encode(s, f, &codes, &mut buf).unwrap();
        assert_eq!(n, 162);
        let dm = DiagnosticMessage::parse(&buf[..n]).unwrap();
        assert_eq!(dm.dtcs().count(), 40);
        assert_eq!(dm.lamps.mil.status, obd_j1939::dm::LampStatus::On);
    }
}
