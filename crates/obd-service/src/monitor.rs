//! Readiness: PID 01 "monitor status since DTCs cleared" and PID 41 "monitor status this
//! drive cycle" (ISO 15031-5 Annex B, PID 01 / 41 bit definitions).
//!
//! Byte A (PID 01 only): bit 7 = MIL commanded on, bits 0-6 = number of confirmed
//! emission-related DTCs. Byte B: bit 3 = compression ignition; bits 0-2 = misfire, fuel
//! system, comprehensive component monitors supported (PID 41: enabled); bits 4-6 = the same
//! monitors not complete. Bytes C/D: supported (enabled) / not complete for the engine-type
//! specific monitors, whose meaning differs between spark and compression ignition.

/// Engine type, which selects the meaning of bytes C and D.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum Ignition {
    /// Spark ignition (petrol, gas).
    Spark,
    /// Compression ignition (diesel).
    Compression,
}

/// An OBD readiness monitor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum Monitor {
    /// Misfire monitoring.
    Misfire,
    /// Fuel system monitoring.
    FuelSystem,
    /// Comprehensive component monitoring.
    Components,
    /// Catalyst (spark).
    Catalyst,
    /// Heated catalyst (spark).
    HeatedCatalyst,
    /// Evaporative system (spark).
    EvapSystem,
    /// Secondary air system (spark).
    SecondaryAir,
    /// A/C refrigerant (spark; reserved in newer editions).
    AcRefrigerant,
    /// Oxygen sensor (spark).
    O2Sensor,
    /// Oxygen sensor heater (spark).
    O2SensorHeater,
    /// EGR and/or VVT system (both engine types).
    EgrVvt,
    /// NMHC catalyst (compression).
    NmhcCatalyst,
    /// NOx after-treatment / SCR (compression).
    NoxAftertreatment,
    /// Boost pressure (compression).
    BoostPressure,
    /// Exhaust gas sensor (compression).
    ExhaustGasSensor,
    /// Particulate filter (compression).
    PmFilter,
}

impl Monitor {
    /// Every monitor, in PID 01 bit order (spark layout, then the compression-only ones).
    pub const ALL: [Monitor; 16] = [
        Monitor::Misfire,
        Monitor::FuelSystem,
        Monitor::Components,
        Monitor::Catalyst,
        Monitor::HeatedCatalyst,
        Monitor::EvapSystem,
        Monitor::SecondaryAir,
        Monitor::AcRefrigerant,
        Monitor::O2Sensor,
        Monitor::O2SensorHeater,
        Monitor::EgrVvt,
        Monitor::NmhcCatalyst,
        Monitor::NoxAftertreatment,
        Monitor::BoostPressure,
        Monitor::ExhaustGasSensor,
        Monitor::PmFilter,
    ];

    /// The monitor whose [`Monitor::name`] this is.
    pub fn from_name(name: &str) -> Option<Monitor> {
        Monitor::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(name))
    }

    /// True for the three monitors PID 01 byte B reports (misfire, fuel system,
    /// comprehensive components), which run continuously while the engine runs; the
    /// others run once per drive cycle when their enable conditions are met. Inspection rules
    /// (40 CFR 85.2222) allow a number of the latter not to be ready.
    pub const fn is_continuous(self) -> bool {
        matches!(
            self,
            Monitor::Misfire | Monitor::FuelSystem | Monitor::Components
        )
    }

    /// A short English name.
    pub const fn name(self) -> &'static str {
        match self {
            Monitor::Misfire => "misfire",
            Monitor::FuelSystem => "fuel system",
            Monitor::Components => "comprehensive components",
            Monitor::Catalyst => "catalyst",
            Monitor::HeatedCatalyst => "heated catalyst",
            Monitor::EvapSystem => "evaporative system",
            Monitor::SecondaryAir => "secondary air system",
            Monitor::AcRefrigerant => "A/C refrigerant",
            Monitor::O2Sensor => "oxygen sensor",
            Monitor::O2SensorHeater => "oxygen sensor heater",
            Monitor::EgrVvt => "EGR / VVT system",
            Monitor::NmhcCatalyst => "NMHC catalyst",
            Monitor::NoxAftertreatment => "NOx / SCR after-treatment",
            Monitor::BoostPressure => "boost pressure",
            Monitor::ExhaustGasSensor => "exhaust gas sensor",
            Monitor::PmFilter => "particulate filter",
        }
    }
}

/// The state of one monitor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum MonitorState {
    /// Not supported (PID 01) or disabled for this drive cycle (PID 41).
    NotAvailable,
    /// Test complete (ready).
    Complete,
    /// Test not complete (not ready).
    Incomplete,
}

/// One monitor and its state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct MonitorReport {
    /// Which monitor.
    pub monitor: Monitor,
    /// Its state.
    pub state: MonitorState,
}

/// Decoded PID 01 or PID 41.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct MonitorStatus {
    /// MIL commanded on (PID 01 only; `None` for PID 41).
    pub mil: Option<bool>,
    /// Number of confirmed emission-related DTCs (PID 01 only).
    pub dtc_count: Option<u8>,
    /// Engine type from byte B bit 3.
    pub ignition: Ignition,
    /// The 3 continuous and 8 engine-specific monitors, in bit order (spark: 3 reserved
    /// bits of the compression layout are omitted, so compression gives 9 entries).
    pub monitors: heapless::Vec<MonitorReport, 11>,
}

const SPARK: [Option<Monitor>; 8] = [
    Some(Monitor::Catalyst),
    Some(Monitor::HeatedCatalyst),
    Some(Monitor::EvapSystem),
    Some(Monitor::SecondaryAir),
    Some(Monitor::AcRefrigerant),
    Some(Monitor::O2Sensor),
    Some(Monitor::O2SensorHeater),
    Some(Monitor::EgrVvt),
];

const COMPRESSION: [Option<Monitor>; 8] = [
    Some(Monitor::NmhcCatalyst),
    Some(Monitor::NoxAftertreatment),
    None,
    Some(Monitor::BoostPressure),
    None,
    Some(Monitor::ExhaustGasSensor),
    Some(Monitor::PmFilter),
    Some(Monitor::EgrVvt),
];

fn state(available: bool, incomplete: bool) -> MonitorState {
    match (available, incomplete) {
        (false, _) => MonitorState::NotAvailable,
        (true, false) => MonitorState::Complete,
        (true, true) => MonitorState::Incomplete,
    }
}

impl MonitorStatus {
    /// Decode the four data bytes A-D of PID 01 (`since_clear == true`) or PID 41.
    pub fn from_bytes(d: [u8; 4], since_clear: bool) -> Self {
        let [a, b, c, dd] = d;
        let ignition = if b & 0x08 != 0 {
            Ignition::Compression
        } else {
            Ignition::Spark
        };
        let mut monitors = heapless::Vec::new();
        for (bit, m) in [Monitor::Misfire, Monitor::FuelSystem, Monitor::Components]
            .into_iter()
            .enumerate()
        {
            let _ = monitors.push(MonitorReport {
                monitor: m,
                state: state(b & (1 << bit) != 0, b & (0x10 << bit) != 0),
            });
        }
        let table = match ignition {
            Ignition::Spark => &SPARK,
            Ignition::Compression => &COMPRESSION,
        };
        for (bit, m) in table.iter().enumerate() {
            if let Some(m) = m {
                let _ = monitors.push(MonitorReport {
                    monitor: *m,
                    state: state(c & (1 << bit) != 0, dd & (1 << bit) != 0),
                });
            }
        }
        MonitorStatus {
            mil: since_clear.then_some(a & 0x80 != 0),
            dtc_count: since_clear.then_some(a & 0x7F),
            ignition,
            monitors,
        }
    }

    /// The state of one monitor, `None` if this engine type does not have it.
    pub fn get(&self, monitor: Monitor) -> Option<MonitorState> {
        self.monitors
            .iter()
            .find(|r| r.monitor == monitor)
            .map(|r| r.state)
    }

    /// True when every supported monitor has completed (what an inspection station checks).
    pub fn all_complete(&self) -> bool {
        self.monitors
            .iter()
            .all(|r| r.state != MonitorState::Incomplete)
    }

    /// The supported monitors that have not completed.
    pub fn incomplete(&self) -> impl Iterator<Item = Monitor> + '_ {
        self.monitors
            .iter()
            .filter(|r| r.state == MonitorState::Incomplete)
            .map(|r| r.monitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spark_engine_with_mil() {
        // 41 01 83 07 65 04: MIL on, 3 DTCs, spark; misfire/fuel/components supported and
        // complete; catalyst, evap, secondary air? (0x65 = bits 0,2,5,6) supported;
        // evap (bit 2) incomplete.
        let s = MonitorStatus::from_bytes([0x83, 0x07, 0x65, 0x04], true);
        assert_eq!(s.mil, Some(true));
        assert_eq!(s.dtc_count, Some(3));
        assert_eq!(s.ignition, Ignition::Spark);
        assert_eq!(s.monitors.len(), 11);
        assert_eq!(s.get(Monitor::Misfire), Some(MonitorState::Complete));
        assert_eq!(s.get(Monitor::Catalyst), Some(MonitorState::Complete));
        assert_eq!(s.get(Monitor::EvapSystem), Some(MonitorState::Incomplete));
        assert_eq!(s.get(Monitor::O2Sensor), Some(MonitorState::Complete));
        assert_eq!(s.get(Monitor::O2SensorHeater), Some(MonitorState::Complete));
        assert_eq!(s.get(Monitor::EgrVvt), Some(MonitorState::NotAvailable));
        assert_eq!(s.get(Monitor::PmFilter), None);
        assert!(!s.all_complete());
        assert_eq!(
            s.incomplete().collect::<heapless::Vec<_, 11>>().as_slice(),
            &[Monitor::EvapSystem]
        );
    }

    #[test]
    fn compression_engine() {
        // MIL off, 0 DTCs, diesel (B bit 3), misfire supported but incomplete (bit 4).
        let s = MonitorStatus::from_bytes([0x00, 0x1F, 0xC2, 0x40], true);
        assert_eq!(s.mil, Some(false));
        assert_eq!(s.ignition, Ignition::Compression);
        assert_eq!(s.monitors.len(), 9);
        assert_eq!(s.get(Monitor::Misfire), Some(MonitorState::Incomplete));
        assert_eq!(
            s.get(Monitor::NoxAftertreatment),
            Some(MonitorState::Complete)
        );
        assert_eq!(s.get(Monitor::PmFilter), Some(MonitorState::Incomplete));
        assert_eq!(s.get(Monitor::EgrVvt), Some(MonitorState::Complete));
        assert_eq!(s.get(Monitor::Catalyst), None);
    }

    #[test]
    fn drive_cycle_has_no_mil() {
        let s = MonitorStatus::from_bytes([0x00, 0x07, 0x00, 0x00], false);
        assert_eq!(s.mil, None);
        assert_eq!(s.dtc_count, None);
        assert!(s.all_complete());
    }
}
