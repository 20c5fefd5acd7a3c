//! K-line timing parameters: the W (initialisation) and P (message) times of
//! ISO 9141-2 §5.3 / ISO 14230-2 §5 and their ISO 14230-4 / SAE J1979 values.

use obd_wire::Duration;

/// Data rate after initialisation, ISO 9141-2 §5.2 and ISO 14230-4 §4.2: 10400 baud.
pub const BAUD: u32 = 10_400;

/// Time one byte occupies the line at [`BAUD`]: 10 bit times (start, 8 data, stop),
/// 961.5 µs rounded up to 962 µs. A byte sent at `t` is received (by everyone on the
/// line, the sender included: ISO 9141-2 §5.1 half-duplex echo) at `t + BYTE_TIME`.
pub const BYTE_TIME: Duration = Duration::from_micros(962);

/// One bit of the 5-baud address, ISO 9141-2 §5.2.2: 200 ms (5 baud).
pub const FIVE_BAUD_BIT: Duration = Duration::from_millis(200);

/// W1 min, ISO 9141-2 §5.3.1: end of address byte to start of sync pattern, 60 ms.
pub const W1_MIN: Duration = Duration::from_millis(60);
/// W1 max, ISO 9141-2 §5.3.1: 300 ms.
pub const W1_MAX: Duration = Duration::from_millis(300);
/// W2 min, ISO 9141-2 §5.3.1: end of sync pattern to start of key byte 1, 5 ms.
pub const W2_MIN: Duration = Duration::from_millis(5);
/// W2 max, ISO 9141-2 §5.3.1: 20 ms.
pub const W2_MAX: Duration = Duration::from_millis(20);
/// W3 min, ISO 9141-2 §5.3.1: between key byte 1 and key byte 2, 0 ms.
pub const W3_MIN: Duration = Duration::from_millis(0);
/// W3 max, ISO 9141-2 §5.3.1: 20 ms.
pub const W3_MAX: Duration = Duration::from_millis(20);
/// W4 min, ISO 9141-2 §5.3.1: key byte 2 to inverted key byte 2, and inverted key byte 2
/// to inverted address, 25 ms.
pub const W4_MIN: Duration = Duration::from_millis(25);
/// W4 max, ISO 9141-2 §5.3.1: 50 ms.
pub const W4_MAX: Duration = Duration::from_millis(50);
/// W5, ISO 9141-2 §5.3.1: bus idle before the tester starts an address byte, 300 ms.
pub const W5: Duration = Duration::from_millis(300);

/// T_iniL, ISO 14230-2 §5.2.4.2.3: fast-init low time, 25 ms (±1 ms).
pub const T_INIL: Duration = Duration::from_millis(25);
/// T_WuP, ISO 14230-2 §5.2.4.2.3: the whole wake-up pattern (low then high), 50 ms.
pub const T_WUP: Duration = Duration::from_millis(50);
/// Tolerance an ECU accepts on T_iniL, ISO 14230-2 §5.2.4.2.3: ±1 ms.
pub const T_INIL_TOLERANCE: Duration = Duration::from_millis(1);

/// P1 max, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: ECU inter-byte time, 20 ms. A gap
/// longer than this ends a frame.
pub const P1_MAX: Duration = Duration::from_millis(20);
/// P2 min, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: request end to response start (and
/// between two ECUs' responses), 25 ms.
pub const P2_MIN: Duration = Duration::from_millis(25);
/// P2 max, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3 (normal timing): 50 ms.
pub const P2_MAX: Duration = Duration::from_millis(50);
/// P2* max, ISO 14230-4 §6 / SAE J1979 §6.3: after a 0x78 response-pending negative
/// response the tester waits up to 5 s for the real answer.
pub const P2_STAR_MAX: Duration = Duration::from_secs(5);
/// P3 min, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: end of responses to next request, 55 ms.
pub const P3_MIN: Duration = Duration::from_millis(55);
/// P3 max, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: after 5 s without a request the ECUs
/// drop the session and a new initialisation is needed.
pub const P3_MAX: Duration = Duration::from_secs(5);
/// P4 min, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: tester inter-byte time, 5 ms.
pub const P4_MIN: Duration = Duration::from_millis(5);
/// P4 max, ISO 9141-2 §5.3.2 / ISO 14230-4 Table 3: 20 ms.
pub const P4_MAX: Duration = Duration::from_millis(20);

/// How long a sender waits for the echo of its own byte before declaring a bus error
/// (ISO 9141-2 §5.1: the line is half duplex, every byte comes back). One byte time plus
/// P4 max of slack for adapter latency.
pub const ECHO_TIMEOUT: Duration = Duration::from_micros(962 + 20_000);

/// The tester's choices inside the windows above (all configurable, defaults inside the
/// ISO 9141-2 §5.3 / ISO 14230-4 Table 3 ranges).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TesterTiming {
    /// W4 the tester waits after key byte 2 before sending it inverted (25-50 ms).
    pub w4: Duration,
    /// P3 the tester waits after the last response before a new request (>= 55 ms).
    pub p3: Duration,
    /// P4 gap between the end of one request byte and the start of the next (5-20 ms).
    pub p4: Duration,
    /// Idle time after the last response at which the tester sends the `01 00`
    /// keep-alive, ISO 14230-4 §6.3 / SAE J1979 §6.2 (must be below P3 max).
    pub keep_alive: Duration,
    /// How many times a request answered with `7F xx 21` (busy, repeat request) is
    /// repeated before the tester gives up, ISO 14230-4 §6.4 (bounded).
    pub busy_retries: u8,
}

impl Default for TesterTiming {
    fn default() -> Self {
        TesterTiming {
            w4: Duration::from_millis(30),
            p3: P3_MIN,
            p4: P4_MIN,
            keep_alive: Duration::from_secs(4),
            busy_retries: 3,
        }
    }
}

/// The ECU's choices inside the windows above (defaults inside ISO 9141-2 §5.3 /
/// ISO 14230-4 Table 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EcuTiming {
    /// W1: end of the address byte to the start of the sync byte (60-300 ms).
    pub w1: Duration,
    /// W2: end of sync to start of key byte 1 (5-20 ms).
    pub w2: Duration,
    /// W3: end of key byte 1 to start of key byte 2 (0-20 ms).
    pub w3: Duration,
    /// W4: end of inverted key byte 2 to start of the inverted address (25-50 ms).
    pub w4: Duration,
    /// P1: gap between response bytes (0-20 ms).
    pub p1: Duration,
    /// P2: bus idle (request end or another ECU's response end) before this ECU answers
    /// (25-50 ms).
    pub p2: Duration,
}

impl Default for EcuTiming {
    fn default() -> Self {
        EcuTiming {
            w1: Duration::from_millis(100),
            w2: Duration::from_millis(10),
            w3: Duration::from_millis(10),
            w4: Duration::from_millis(30),
            p1: Duration::from_millis(2),
            p2: Duration::from_millis(30),
        }
    }
}
