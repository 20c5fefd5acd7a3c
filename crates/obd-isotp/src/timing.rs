//! Timing parameters: ISO 15765-2 network layer timers and the ISO 15765-4 values for OBD.
//!
//! The ISO 15765-4 values are those of its network layer timing table (§6.3.2 in the 2005
//! edition, §10.2.1 in the 2021 edition) and the application timing P2CAN / P2*CAN that
//! SAE J1979 and ISO 15765-4 give for emissions-related ECUs.

use obd_wire::Duration;

/// ISO 15765-4 N_As: sender's transmit-confirmation timeout for any frame (25 ms).
pub const N_AS: Duration = Duration::from_millis(25);
/// ISO 15765-4 N_Ar: receiver's transmit-confirmation timeout for a flow control (25 ms).
pub const N_AR: Duration = Duration::from_millis(25);
/// ISO 15765-4 N_Bs: sender's wait for a flow control after FF or a block (75 ms).
pub const N_BS: Duration = Duration::from_millis(75);
/// ISO 15765-4 N_Cr: receiver's wait for the next consecutive frame (150 ms).
pub const N_CR: Duration = Duration::from_millis(150);
/// ISO 15765-4 / SAE J1979 P2CAN: an ECU answers within 50 ms of a request.
pub const P2_CAN: Duration = Duration::from_millis(50);
/// ISO 15765-4 / SAE J1979 P2*CAN: after a response-pending NRC 0x78 the ECU has 5 s.
pub const P2_STAR_CAN: Duration = Duration::from_millis(5_000);
/// ISO 15765-2 §9.7 default timeout for N_As, N_Ar, N_Bs and N_Cr outside OBD (1000 ms).
pub const ISO15765_2_DEFAULT_TIMEOUT: Duration = Duration::from_millis(1_000);

/// The four network layer timeouts a channel enforces (ISO 15765-2 §9.7, Table 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timeouts {
    /// N_As: sender frame transmit confirmation.
    pub n_as: Duration,
    /// N_Ar: receiver flow control transmit confirmation.
    pub n_ar: Duration,
    /// N_Bs: sender waiting for a flow control.
    pub n_bs: Duration,
    /// N_Cr: receiver waiting for a consecutive frame.
    pub n_cr: Duration,
}

impl Timeouts {
    /// The ISO 15765-4 values for OBD on CAN ([`N_AS`], [`N_AR`], [`N_BS`], [`N_CR`]).
    pub const OBD: Timeouts = Timeouts {
        n_as: N_AS,
        n_ar: N_AR,
        n_bs: N_BS,
        n_cr: N_CR,
    };

    /// The ISO 15765-2 §9.7 defaults (1000 ms each) for non-OBD use.
    pub const ISO15765_2: Timeouts = Timeouts {
        n_as: ISO15765_2_DEFAULT_TIMEOUT,
        n_ar: ISO15765_2_DEFAULT_TIMEOUT,
        n_bs: ISO15765_2_DEFAULT_TIMEOUT,
        n_cr: ISO15765_2_DEFAULT_TIMEOUT,
    };
}
