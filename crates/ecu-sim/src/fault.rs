//! Fault injection for the simulated ECUs: what goes wrong on real cars and cheap adapters.

use crate::server::EcuKind;
use obd_wire::Duration;

/// Faults applied by the simulated vehicle. The default injects nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Faults {
    /// Only this ECU misbehaves (`None`: the engine and the transmission).
    pub target: Option<EcuKind>,
    /// Probability that a frame (CAN) or response message (K-line) the ECU sends is lost.
    pub drop_rate: f64,
    /// Probability that a frame/message is corrupted (a data byte flipped on CAN, a wrong
    /// checksum on K-line).
    pub corrupt_rate: f64,
    /// Extra delay added before every response, on top of the normal response time.
    pub extra_delay: Duration,
    /// Consecutive frames of multi-frame responses carry a skipped sequence number.
    pub wrong_sequence: bool,
    /// Number of `7F SID 78` (response pending) messages sent before each answer.
    pub response_pending: u8,
    /// The first `busy_repeat` requests are answered `7F SID 21` (busy, repeat request).
    pub busy_repeat: u8,
    /// After answering this many requests the ECU stops answering altogether.
    pub stop_after: Option<u32>,
}

impl Faults {
    /// True if the faults apply to `ecu`: the targeted one, or (no target) the two
    /// emission ECUs, so that the J1979 fault tests keep their meaning.
    pub fn applies(&self, ecu: EcuKind) -> bool {
        self.target.map_or(ecu.is_obd(), |t| t == ecu)
    }
}

/// Per-ECU bookkeeping of the faults already injected.
#[derive(Clone, Debug, Default)]
pub struct FaultState {
    /// Requests answered so far.
    pub answered: u32,
    /// Busy-repeat answers sent so far.
    pub busy_sent: u8,
}
