//! Recording a session with `crates/session-log` (`--record FILE`, docs/session-recording.md):
//! the device's J1979 transport wrapped in `session_log::RecordingTransport` (every request
//! and reply), plus the decoded values and misfire snapshots the screens showed, and
//! `replay:FILE` opened as a `session_log::ReplayTransport`.

use std::path::Path;

use obd_service::{EcuReply, Framing, Transport, TransportError};
use session_log::{Recorder, RecordingTransport, SessionInfo};

use super::open::DeviceError;

/// A transport, recorded or not.
pub enum Link<T: Transport> {
    /// Not recorded.
    Plain(T),
    /// Every exchange appended to the recording.
    Recorded(RecordingTransport<T>),
}

impl<T: Transport> Link<T> {
    /// `transport`, recorded to `record` when given (a new session appended to the file, its
    /// header naming `device` and `protocol`). Returns the recorder for the decoded values.
    pub fn open(
        transport: T,
        record: Option<&Path>,
        device: &str,
        protocol: &str,
    ) -> Result<(Self, Option<Recorder>), DeviceError> {
        let Some(path) = record else {
            return Ok((Link::Plain(transport), None));
        };
        let info = SessionInfo {
            device: device.to_string(),
            protocol: Some(protocol.to_string()),
            framing: transport.framing(),
        };
        let rec = Recorder::append(path, &info)
            .map_err(|e| DeviceError::Open(format!("cannot record to {}: {e}", path.display())))?;
        Ok((
            Link::Recorded(RecordingTransport::new(transport, rec.clone())),
            Some(rec),
        ))
    }

    /// The transport underneath.
    pub fn inner_mut(&mut self) -> &mut T {
        match self {
            Link::Plain(t) => t,
            Link::Recorded(t) => t.inner_mut(),
        }
    }
}

impl<T: Transport> Transport for Link<T> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        match self {
            Link::Plain(t) => t.request(req),
            Link::Recorded(t) => t.request(req),
        }
    }

    fn framing(&self) -> Framing {
        match self {
            Link::Plain(t) => t.framing(),
            Link::Recorded(t) => t.framing(),
        }
    }

    fn request_physical(
        &mut self,
        target: obd_service::PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        match self {
            Link::Plain(t) => t.request_physical(target, req),
            Link::Recorded(t) => t.request_physical(target, req),
        }
    }

    fn end_physical(&mut self) -> Result<(), TransportError> {
        match self {
            Link::Plain(t) => t.end_physical(),
            Link::Recorded(t) => t.end_physical(),
        }
    }
}

/// A misfire view as the recording's snapshot event (docs/session-recording.md `misfire`).
pub fn snapshot(v: &crate::vehicle::MisfireView) -> session_log::MisfireSnapshot {
    session_log::MisfireSnapshot {
        probability: v.limiting_probability.clone(),
        misfires: v.misfire_counts.iter().map(|&c| u64::from(c)).collect(),
        cycles: v.cycles,
        threshold: Some(v.threshold),
        transitions: Some(
            v.transition_counts
                .iter()
                .map(|r| r.iter().map(|&c| u64::from(c)).collect())
                .collect(),
        ),
        source: Some(v.source.clone()),
        ecu_counts: v
            .ecu_counts
            .iter()
            .all(Option::is_some)
            .then(|| {
                v.ecu_counts
                    .iter()
                    .map(|c| u64::from(c.unwrap_or(0)))
                    .collect()
            })
            .filter(|c: &Vec<u64>| !c.is_empty()),
        regulation: v.regulation.as_deref().map(regulation_snapshot),
        verdict: v.verdict.as_ref().map(|d| session_log::VerdictSnapshot {
            suspects: d.suspects.clone(),
            decided_by: d.decided_by.clone(),
            words: d.words.clone(),
        }),
    }
}

fn recorded_code(c: crate::vehicle::CodeState) -> session_log::RecordedCode {
    use crate::vehicle::CodeState;
    match c {
        CodeState::Clear => session_log::RecordedCode::Clear,
        CodeState::Pending => session_log::RecordedCode::Pending,
        CodeState::Confirmed => session_log::RecordedCode::Confirmed,
    }
}

fn code_state(c: session_log::RecordedCode) -> crate::vehicle::CodeState {
    use crate::vehicle::CodeState;
    match c {
        session_log::RecordedCode::Clear => CodeState::Clear,
        session_log::RecordedCode::Pending => CodeState::Pending,
        session_log::RecordedCode::Confirmed => CodeState::Confirmed,
    }
}

/// The regulation view as the recording's `regulation` field (format version 2).
pub fn regulation_snapshot(r: &crate::vehicle::RegulationView) -> session_log::RegulationSnapshot {
    session_log::RegulationSnapshot {
        cylinders: r
            .cylinders
            .iter()
            .map(|c| session_log::RecordedCylinder {
                misfires_200: c.misfires_200,
                rate_200: c.rate_200,
                misfires_1000: c.misfires_1000,
                rate_1000: c.rate_1000,
                code: recorded_code(c.code),
                early_warning: c.early_warning,
            })
            .collect(),
        revs_200: r.revs_200,
        revs_1000: r.revs_1000,
        multiple: recorded_code(r.multiple),
        mil_on: r.mil_on,
        mil_blinking: r.mil_blinking,
        gate: r.gate.clone(),
        trip: r.trip,
        trip_note: r.trip_note.clone(),
    }
}

/// A recorded regulation view back as the screen's (`replay:FILE`).
pub fn regulation_view(r: &session_log::RegulationSnapshot) -> crate::vehicle::RegulationView {
    crate::vehicle::RegulationView {
        cylinders: r
            .cylinders
            .iter()
            .map(|c| crate::vehicle::CylinderRegulation {
                misfires_200: c.misfires_200,
                rate_200: c.rate_200,
                misfires_1000: c.misfires_1000,
                rate_1000: c.rate_1000,
                code: code_state(c.code),
                early_warning: c.early_warning,
            })
            .collect(),
        revs_200: r.revs_200,
        revs_1000: r.revs_1000,
        multiple: code_state(r.multiple),
        mil_on: r.mil_on,
        mil_blinking: r.mil_blinking,
        gate: r.gate.clone(),
        trip: r.trip,
        trip_note: r.trip_note.clone(),
    }
}

/// A recorded snapshot back as a view (`replay:FILE`'s Misfire screen).
pub fn view(s: &session_log::MisfireSnapshot) -> crate::vehicle::MisfireView {
    let n = s.probability.len();
    crate::vehicle::MisfireView {
        source: format!(
            "recording ({})",
            s.source.as_deref().unwrap_or("source not recorded")
        ),
        status: "replayed from the recording".into(),
        cycles: s.cycles,
        limiting_probability: s.probability.clone(),
        misfire_counts: s
            .misfires
            .iter()
            .map(|&c| c.min(u64::from(u32::MAX)) as u32)
            .collect(),
        transition_counts: s
            .transitions
            .clone()
            .unwrap_or_default()
            .into_iter()
            .map(|r| {
                r.into_iter()
                    .map(|c| c.min(u64::from(u32::MAX)) as u32)
                    .collect()
            })
            .collect(),
        threshold: s.threshold.unwrap_or(1.0 / n.max(1) as f64 + 0.1),
        ecu_counts: s
            .ecu_counts
            .clone()
            .map(|c| {
                c.into_iter()
                    .map(|x| Some(x.min(u64::from(u32::MAX)) as u32))
                    .collect()
            })
            .unwrap_or_default(),
        // Format version 2 records the regulation view; a version-1 recording has none.
        regulation: s.regulation.as_ref().map(|r| Box::new(regulation_view(r))),
        verdict: s.verdict.as_ref().map(|d| {
            Box::new(crate::vehicle::VerdictView {
                suspects: d.suspects.clone(),
                decided_by: d.decided_by.clone(),
                words: d.words.clone(),
            })
        }),
        ..Default::default()
    }
}
