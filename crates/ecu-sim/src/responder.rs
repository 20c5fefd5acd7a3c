//! When and what each ECU answers to one request: the J1979 server's messages placed on the
//! time line with the ECU's response time and the injected faults (busy-repeat, response
//! pending, extra delay, an ECU that stops answering).

use crate::car::Car;
use crate::fault::{FaultState, Faults};
use crate::rng::SimRng;
use crate::server::{self, Addressing, EcuKind};
use obd_service::Framing;
use obd_wire::{Duration, Instant};

/// Spacing of repeated `7F SID 78` messages: well inside P2*max = 5000 ms
/// (ISO 15765-4 Table 4, ISO 14230-4 P2*), as real ECUs re-send them.
pub const PENDING_GAP: Duration = Duration::from_millis(300);

/// One request as one ECU received it.
#[derive(Clone, Copy, Debug)]
pub struct Incoming<'a> {
    /// The ECU that answers.
    pub ecu: EcuKind,
    /// CAN or K-line message layout.
    pub framing: Framing,
    /// Functional or physical.
    pub addressing: Addressing,
    /// The J1979 request bytes.
    pub req: &'a [u8],
    /// When the ECU's answer is ready (end of request + its response time).
    pub ready: Instant,
}

/// The messages one ECU sends for one request, each with the time it becomes ready.
pub fn plan(
    car: &mut Car,
    inc: Incoming<'_>,
    faults: &Faults,
    state: &mut FaultState,
) -> Vec<(Instant, Vec<u8>)> {
    let Incoming {
        ecu,
        framing,
        addressing,
        req,
        ready,
    } = inc;
    let f = faults.applies(ecu).then_some(faults);
    if let Some(f) = f {
        if f.stop_after.is_some_and(|n| state.answered >= n) {
            return Vec::new();
        }
        if state.busy_sent < f.busy_repeat && !req.is_empty() {
            state.busy_sent += 1;
            return vec![(ready, vec![0x7F, req[0], 0x21])];
        }
    }
    let answers = match crate::uds::serve(car, ecu, framing, addressing, req) {
        Some(a) => a,
        None if ecu.is_obd() => server::serve(car, ecu, framing, addressing, req),
        // A module without SAE J1979: silent to functional requests, NRC 0x11 physically.
        None => match (addressing, req.first()) {
            (Addressing::Physical, Some(&sid)) => vec![vec![0x7F, sid, 0x11]],
            _ => Vec::new(),
        },
    };
    if answers.is_empty() {
        return Vec::new();
    }
    state.answered += 1;
    let mut out = Vec::new();
    let mut t = ready;
    if let Some(f) = f {
        for _ in 0..f.response_pending {
            out.push((t, vec![0x7F, req[0], 0x78]));
            t += PENDING_GAP;
        }
        t += f.extra_delay;
    }
    for a in answers {
        out.push((t, a));
    }
    out
}

/// A response time drawn for `ecu`: engine 5-15 ms, transmission 10-30 ms after the request
/// (inside P2CAN = 50 ms of ISO 15765-4 and P2 = 25-50 ms of ISO 9141-2 is handled by the
/// K-line side, which adds its own minimum).
pub fn response_time(rng: &mut SimRng, ecu: EcuKind) -> Duration {
    match ecu {
        EcuKind::Engine => Duration(rng.range_u64(5_000, 15_000)),
        EcuKind::Transmission => Duration(rng.range_u64(10_000, 30_000)),
        EcuKind::Abs | EcuKind::Airbag | EcuKind::Body => Duration(rng.range_u64(3_000, 20_000)),
    }
}
