//! The J1979 client (std): drives any [`Transport`] through services 01-0A, groups
//! replies per ECU and decodes them.
//!
//! Every method sends functional requests only. Nothing here writes to the vehicle except
//! [`Client::clear_dtcs`], which needs a [`ClearConfirmation`]; service 08 is not sent by
//! the client at all (see [`crate::request::control`]).

use std::collections::BTreeMap;
use std::string::String;
use std::vec::Vec;

use crate::bitmap::SupportedSet;
use crate::clear::check_clear_response;
use crate::dtc::Dtc;
use crate::dtc_list::{DtcKind, dtcs};
use crate::error::DecodeError;
use crate::framing::Framing;
use crate::mode06::{self, KLineMode06, KLineTestResult, MisfireResult, Mode06Item, TestResult};
use crate::monitor::MonitorStatus;
use crate::nrc::{Nrc, negative_response};
use crate::o2::{O2Item, O2TestResult, o2_result};
use crate::pid::{self, PidData, PidItem};
use crate::request::{self, MAX_PIDS_PER_REQUEST, RequestError};
use crate::sid;
use crate::transport::{EcuId, EcuReply, Transport, TransportError};
use crate::vehinfo::{self, InUsePerformance, Vin};

/// Why a client call failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ClientError {
    /// The transport failed (including "no ECU answered").
    Transport(TransportError),
    /// The request could not be built.
    Request(RequestError),
    /// Every ECU that answered refused the request or sent something undecodable.
    Rejected(Vec<EcuFailure>),
}

/// One ECU's refusal or malformed answer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EcuFailure {
    /// The ECU.
    pub ecu: EcuId,
    /// What was wrong (a negative response is [`DecodeError::Negative`]).
    pub error: DecodeError,
}

impl core::fmt::Display for ClientError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ClientError::Transport(e) => write!(f, "{e}"),
            ClientError::Request(e) => write!(f, "{e}"),
            ClientError::Rejected(fails) => {
                f.write_str("no usable answer:")?;
                for fl in fails {
                    write!(f, " [ECU {}: {}]", fl.ecu, fl.error)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for ClientError {}

impl From<TransportError> for ClientError {
    fn from(e: TransportError) -> Self {
        ClientError::Transport(e)
    }
}

impl From<RequestError> for ClientError {
    fn from(e: RequestError) -> Self {
        ClientError::Request(e)
    }
}

/// A decoded value from one ECU.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EcuValue<V> {
    /// The ECU.
    pub ecu: EcuId,
    /// Its answer.
    pub value: V,
}

/// One PID value from one ECU.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PidReading {
    /// The ECU.
    pub ecu: EcuId,
    /// The PID.
    pub pid: u8,
    /// The decoded data.
    pub data: PidData,
}

/// One ECU's DTCs of one kind.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct EcuDtcs {
    /// The ECU.
    pub ecu: EcuId,
    /// Stored, pending or permanent.
    pub kind: DtcKind,
    /// The codes, in the order sent.
    pub dtcs: Vec<Dtc>,
}

/// One ECU's freeze frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FreezeFrame {
    /// The ECU.
    pub ecu: EcuId,
    /// The frame number.
    pub frame: u8,
    /// The DTC that stored it (PID 02).
    pub dtc: Dtc,
    /// Every supported PID of the frame.
    pub values: Vec<PidItem>,
}

/// The most freeze-frame numbers [`Client::freeze_frames`] asks for (0 up).
pub const MAX_FREEZE_FRAMES: u8 = 8;

/// One ECU's service 06 results.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EcuMode06 {
    /// The ECU.
    pub ecu: EcuId,
    /// CAN-form results (OBDMID / TID / unit and scaling).
    pub results: Vec<TestResult>,
    /// K-line-form results (TID / component, manufacturer scaling).
    pub kline_results: Vec<KLineTestResult>,
}

impl EcuMode06 {
    /// The misfire counts among the results (MIDs A1-AD).
    pub fn misfire(&self) -> Vec<MisfireResult> {
        self.results
            .iter()
            .filter_map(TestResult::misfire)
            .collect()
    }
}

/// Proof that the user was asked before clearing DTCs (service 04).
///
/// There is no public constructor that takes no input: code must show the user
/// [`ClearConfirmation::WARNING`] and pass what they typed, or pass the command line's
/// explicit `--clear` and `--yes` flags.
#[derive(Debug)]
pub struct ClearConfirmation {
    _private: (),
}

impl ClearConfirmation {
    /// What to show the user before asking.
    pub const WARNING: &'static str = "Clearing erases every stored and pending trouble code, \
        the freeze frames and the Mode 06 test results, and resets all readiness monitors: \
        the car will not pass an emissions inspection until it has been driven through its \
        monitors again. Switch the engine off (ignition on) before clearing. \
        Type CLEAR to confirm.";

    /// The word the user must type.
    pub const WORD: &'static str = "CLEAR";

    /// A confirmation from the user's typed answer to [`Self::WARNING`]: only the exact word
    /// `CLEAR` (surrounding whitespace ignored) confirms.
    pub fn from_typed_answer(answer: &str) -> Option<Self> {
        (answer.trim() == Self::WORD).then_some(ClearConfirmation { _private: () })
    }

    /// A confirmation from a command line where the user gave both `--clear` and `--yes`.
    pub fn from_command_line(clear: bool, yes: bool) -> Option<Self> {
        (clear && yes).then_some(ClearConfirmation { _private: () })
    }
}

/// How often the client repeats a request that every ECU answered with NRC 0x21.
pub const BUSY_REPEATS: usize = 3;

/// A J1979 client over a transport.
#[derive(Debug)]
pub struct Client<T: Transport> {
    transport: T,
}

/// Group replies by ECU, keeping each ECU's messages in arrival order.
fn by_ecu(replies: Vec<EcuReply>) -> BTreeMap<EcuId, Vec<Vec<u8>>> {
    let mut m: BTreeMap<EcuId, Vec<Vec<u8>>> = BTreeMap::new();
    for r in replies {
        m.entry(r.ecu).or_default().push(r.data);
    }
    m
}

fn finish<V>(ok: Vec<V>, failures: Vec<EcuFailure>) -> Result<Vec<V>, ClientError> {
    if ok.is_empty() && !failures.is_empty() {
        Err(ClientError::Rejected(failures))
    } else {
        Ok(ok)
    }
}

impl<T: Transport> Client<T> {
    /// A client over `transport`.
    pub fn new(transport: T) -> Self {
        Client { transport }
    }

    /// The transport.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Give the transport back.
    pub fn into_inner(self) -> T {
        self.transport
    }

    /// The framing of the transport's replies.
    pub fn framing(&self) -> Framing {
        self.transport.framing()
    }

    /// Send a request; an empty answer is [`TransportError::NoResponse`]. When every ECU
    /// answers "busy, repeat request" (NRC 0x21, ISO 14230-3 / ISO 14229-1) the request is
    /// repeated, at most [`BUSY_REPEATS`] times; the transport keeps the inter-request
    /// timing (P3min).
    fn exchange(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, ClientError> {
        let mut attempt = 0;
        loop {
            let replies = self.transport.request(req)?;
            if replies.is_empty() {
                return Err(ClientError::Transport(TransportError::NoResponse));
            }
            let all_busy = replies.iter().all(|r| {
                negative_response(&r.data).is_some_and(|n| n.nrc == Nrc::BusyRepeatRequest)
            });
            if !all_busy || attempt == BUSY_REPEATS {
                return Ok(replies);
            }
            attempt += 1;
        }
    }

    /// Decode each ECU's messages with `f`; ECUs whose answer fails go to the failure list.
    fn per_ecu<V>(
        &mut self,
        req: &[u8],
        mut f: impl FnMut(&[Vec<u8>]) -> Result<V, DecodeError>,
    ) -> Result<Vec<EcuValue<V>>, ClientError> {
        let replies = self.exchange(req)?;
        let mut ok = Vec::new();
        let mut failures = Vec::new();
        for (ecu, msgs) in by_ecu(replies) {
            match f(&msgs) {
                Ok(value) => ok.push(EcuValue { ecu, value }),
                Err(error) => failures.push(EcuFailure { ecu, error }),
            }
        }
        finish(ok, failures)
    }

    /// The supported parameters of service 01, 02 (frame 0), 05, 06 or 09, per ECU, walking
    /// the ranges 00, 20, 40, ... while any ECU announces the next one
    /// (ISO 15031-5 §6.x.2, "supported PIDs").
    pub fn supported(&mut self, service: u8) -> Result<BTreeMap<EcuId, SupportedSet>, ClientError> {
        let framing = self.framing();
        let mut sets: BTreeMap<EcuId, SupportedSet> = BTreeMap::new();
        let mut base: u8 = 0;
        loop {
            let req = request::supported(service, base);
            let result = self.per_ecu(&req, |msgs| {
                let mut found = None;
                for m in msgs {
                    let bitmap = decode_range(service, framing, base, m)?;
                    found = Some(bitmap);
                }
                found.ok_or(DecodeError::Empty)
            });
            let answers = match result {
                Ok(a) => a,
                // A later range nobody answers ends the walk; the first must succeed.
                Err(e) if base == 0 => return Err(e),
                Err(_) => break,
            };
            for a in answers {
                sets.entry(a.ecu).or_default().add_range(base, a.value);
            }
            let more = sets.values().any(|s| s.next_range_supported(base));
            let ranged = matches!(
                service,
                sid::CURRENT_DATA | sid::FREEZE_FRAME | sid::ON_BOARD_MONITORING
            );
            if !more || !ranged || base == 0xE0 {
                break;
            }
            base += 0x20;
        }
        Ok(sets)
    }

    /// The supported service 01 PIDs per ECU.
    pub fn supported_pids(&mut self) -> Result<BTreeMap<EcuId, SupportedSet>, ClientError> {
        self.supported(sid::CURRENT_DATA)
    }

    /// Read service 01 PIDs: up to six per request on CAN, one per request on K-line.
    /// Returns every value every ECU sent; PIDs no ECU supports are simply absent.
    pub fn read_pids(&mut self, pids: &[u8]) -> Result<Vec<PidReading>, ClientError> {
        if pids.is_empty() {
            return Err(RequestError::Empty.into());
        }
        let per_request = match self.framing() {
            Framing::Can => MAX_PIDS_PER_REQUEST,
            Framing::KLine => 1,
        };
        // PIDs without a table entry go alone, so that their unknown length cannot spoil
        // the split of a multi-PID answer.
        let (known, unknown): (Vec<u8>, Vec<u8>) =
            pids.iter().partition(|&&p| pid::pid_info(p).is_some());
        let chunks = known
            .chunks(per_request)
            .chain(unknown.chunks(1))
            .map(<[u8]>::to_vec)
            .collect::<Vec<_>>();
        let mut out = Vec::new();
        let mut failures = Vec::new();
        let mut last_transport_error = None;
        for chunk in &chunks {
            let req = request::current_data(chunk)?;
            let answers = self.per_ecu(&req, |msgs| {
                let mut items = Vec::new();
                for m in msgs {
                    for item in pid::current_data_for(m, chunk)? {
                        items.push(item?);
                    }
                }
                Ok(items)
            });
            match answers {
                Ok(answers) => {
                    for a in answers {
                        out.extend(a.value.into_iter().map(|i| PidReading {
                            ecu: a.ecu,
                            pid: i.pid,
                            data: i.data,
                        }));
                    }
                }
                Err(ClientError::Rejected(f)) => failures.extend(f),
                Err(ClientError::Transport(e)) => last_transport_error = Some(e),
                Err(e) => return Err(e),
            }
        }
        if out.is_empty() {
            if let Some(e) = last_transport_error.filter(|_| failures.is_empty()) {
                return Err(ClientError::Transport(e));
            }
        }
        finish(out, failures)
    }

    /// PID 01 of every engine-related ECU: MIL, DTC count and readiness monitors.
    pub fn readiness(&mut self) -> Result<Vec<EcuValue<MonitorStatus>>, ClientError> {
        let readings = self.read_pids(&[0x01])?;
        Ok(readings
            .into_iter()
            .filter_map(|r| match r.data {
                PidData::Monitors(m) => Some(EcuValue {
                    ecu: r.ecu,
                    value: m,
                }),
                _ => None,
            })
            .collect())
    }

    /// Stored (03), pending (07) or permanent (0A) DTCs of every ECU that answered, in
    /// both framings (count byte on CAN, padded groups over several messages on K-line).
    pub fn dtcs(&mut self, kind: DtcKind) -> Result<Vec<EcuDtcs>, ClientError> {
        let framing = self.framing();
        let answers = self.per_ecu(&request::dtcs(kind), |msgs| {
            let mut list = Vec::new();
            for m in msgs {
                list.extend(dtcs(kind, framing, m)?);
            }
            Ok(list)
        })?;
        Ok(answers
            .into_iter()
            .map(|a| EcuDtcs {
                ecu: a.ecu,
                kind,
                dtcs: a.value,
            })
            .collect())
    }

    /// Every stored freeze frame of every ECU: frame 0, then 1, 2, ... while any ECU reports
    /// one (SAE J1979 §6.2: PID 02 of frame N names the DTC that stored it, 0000 when the
    /// frame is empty; an ECU that keeps only frame 0 refuses or ignores the others), at
    /// most [`MAX_FREEZE_FRAMES`] frame numbers.
    pub fn freeze_frames(&mut self) -> Result<Vec<FreezeFrame>, ClientError> {
        let mut out = self.freeze_frame(0)?;
        if out.is_empty() {
            return Ok(out);
        }
        for n in 1..MAX_FREEZE_FRAMES {
            match self.freeze_frame(n) {
                Ok(f) if !f.is_empty() => out.extend(f),
                _ => break,
            }
        }
        Ok(out)
    }

    /// Freeze frame `frame` of every ECU that stored one: the DTC behind it (PID 02) and
    /// every PID the ECU reports as supported for that frame, one PID per request.
    pub fn freeze_frame(&mut self, frame: u8) -> Result<Vec<FreezeFrame>, ClientError> {
        let dtcs = self.per_ecu(&request::freeze_frame(0x02, frame), |msgs| {
            let mut dtc = None;
            for m in msgs {
                for item in pid::freeze_frame_data(m)? {
                    if let PidData::FreezeDtc(d) = item?.data {
                        dtc = d;
                    }
                }
            }
            Ok(dtc)
        })?;
        let mut frames: Vec<FreezeFrame> = dtcs
            .into_iter()
            .filter_map(|a| {
                a.value.map(|dtc| FreezeFrame {
                    ecu: a.ecu,
                    frame,
                    dtc,
                    values: Vec::new(),
                })
            })
            .collect();
        if frames.is_empty() {
            return Ok(frames);
        }
        // Supported PIDs of this frame: 02 00 FRAME, 02 20 FRAME, ...
        let mut supported: BTreeMap<EcuId, SupportedSet> = BTreeMap::new();
        let mut base = 0u8;
        loop {
            let Ok(answers) = self.per_ecu(&request::freeze_frame(base, frame), |msgs| {
                let mut found = None;
                for m in msgs {
                    found = Some(decode_range(sid::FREEZE_FRAME, Framing::Can, base, m)?);
                }
                found.ok_or(DecodeError::Empty)
            }) else {
                break;
            };
            for a in answers {
                supported.entry(a.ecu).or_default().add_range(base, a.value);
            }
            if base == 0xE0 || !supported.values().any(|s| s.next_range_supported(base)) {
                break;
            }
            base += 0x20;
        }
        let all = supported
            .values()
            .fold(SupportedSet::new(), |acc, s| acc.union(s));
        for p in all.iter(true).filter(|&p| p != 0x02) {
            let Ok(answers) = self.per_ecu(&request::freeze_frame(p, frame), |msgs| {
                let mut items = Vec::new();
                for m in msgs {
                    for item in pid::freeze_frame_data(m)? {
                        items.push(item?);
                    }
                }
                Ok(items)
            }) else {
                continue;
            };
            for a in answers {
                if let Some(ff) = frames.iter_mut().find(|f| f.ecu == a.ecu) {
                    ff.values
                        .extend(a.value.into_iter().filter(|i| i.frame == Some(frame)));
                }
            }
        }
        Ok(frames)
    }

    /// The VIN (InfoType 02) from the first ECU that sends a valid one.
    pub fn vin(&mut self) -> Result<Vin, ClientError> {
        let framing = self.framing();
        let answers = self.per_ecu(&request::vehicle_info(vehinfo::VIN), |msgs| {
            vehinfo::vin(framing, msgs.iter().map(Vec::as_slice))
        })?;
        answers
            .into_iter()
            .next()
            .map(|a| a.value)
            .ok_or(ClientError::Transport(TransportError::NoResponse))
    }

    /// Calibration IDs (InfoType 04) per ECU.
    pub fn calibration_ids(&mut self) -> Result<Vec<EcuValue<Vec<String>>>, ClientError> {
        let framing = self.framing();
        self.per_ecu(&request::vehicle_info(vehinfo::CALIBRATION_ID), |msgs| {
            let ids = vehinfo::calibration_ids(framing, msgs.iter().map(Vec::as_slice))?;
            Ok(ids.iter().map(|s| String::from(s.as_str())).collect())
        })
    }

    /// Calibration verification numbers (InfoType 06) per ECU.
    pub fn cvns(&mut self) -> Result<Vec<EcuValue<Vec<u32>>>, ClientError> {
        let framing = self.framing();
        self.per_ecu(&request::vehicle_info(vehinfo::CVN), |msgs| {
            Ok(vehinfo::cvns(framing, msgs.iter().map(Vec::as_slice))?.to_vec())
        })
    }

    /// ECU names (InfoType 0A) per ECU.
    pub fn ecu_names(&mut self) -> Result<Vec<EcuValue<String>>, ClientError> {
        let framing = self.framing();
        self.per_ecu(&request::vehicle_info(vehinfo::ECU_NAME), |msgs| {
            Ok(String::from(
                vehinfo::ecu_name(framing, msgs.iter().map(Vec::as_slice))?.as_str(),
            ))
        })
    }

    /// In-use performance tracking (InfoType 08 spark or 0B compression) per ECU.
    pub fn in_use_performance(
        &mut self,
        info_type: u8,
    ) -> Result<Vec<EcuValue<InUsePerformance>>, ClientError> {
        let framing = self.framing();
        self.per_ecu(&request::vehicle_info(info_type), |msgs| {
            vehinfo::in_use_performance(framing, info_type, msgs.iter().map(Vec::as_slice))
        })
    }

    /// Every service 06 result of every ECU: the supported MIDs (CAN) or TIDs (K-line)
    /// first, then one request per supported one.
    pub fn mode06(&mut self) -> Result<Vec<EcuMode06>, ClientError> {
        let framing = self.framing();
        let supported = self.supported(sid::ON_BOARD_MONITORING)?;
        let all = supported
            .values()
            .fold(SupportedSet::new(), |acc, s| acc.union(s));
        let mut out: BTreeMap<EcuId, EcuMode06> = supported
            .keys()
            .map(|&ecu| {
                (
                    ecu,
                    EcuMode06 {
                        ecu,
                        results: Vec::new(),
                        kline_results: Vec::new(),
                    },
                )
            })
            .collect();
        for id in all.iter(true) {
            let req = request::on_board_monitoring(id);
            let answers = self.per_ecu(&req, |msgs| {
                let mut can = Vec::new();
                let mut kline = Vec::new();
                for m in msgs {
                    match framing {
                        Framing::Can => {
                            for item in mode06::can_results(m)? {
                                if let Mode06Item::Result(r) = item? {
                                    can.push(r);
                                }
                            }
                        }
                        Framing::KLine => {
                            if let KLineMode06::Result(r) = mode06::kline_result(m)? {
                                kline.push(r);
                            }
                        }
                    }
                }
                Ok((can, kline))
            });
            let Ok(answers) = answers else { continue };
            for a in answers {
                let entry = out.entry(a.ecu).or_insert_with(|| EcuMode06 {
                    ecu: a.ecu,
                    results: Vec::new(),
                    kline_results: Vec::new(),
                });
                entry.results.extend(a.value.0);
                entry.kline_results.extend(a.value.1);
            }
        }
        Ok(out.into_values().collect())
    }

    /// Service 05 oxygen sensor test results of sensor `sensor` (K-line vehicles only; on
    /// CAN these tests are in service 06): the supported TIDs first (`05 00 00`), then one
    /// request per supported TID.
    pub fn o2_monitoring(
        &mut self,
        sensor: u8,
    ) -> Result<Vec<EcuValue<Vec<O2TestResult>>>, ClientError> {
        let supported = self.supported(sid::O2_MONITORING)?;
        let all = supported
            .values()
            .fold(SupportedSet::new(), |acc, s| acc.union(s));
        let mut out: BTreeMap<EcuId, Vec<O2TestResult>> =
            supported.keys().map(|&e| (e, Vec::new())).collect();
        for tid in all.iter(true) {
            let Ok(answers) = self.per_ecu(&request::o2_monitoring(tid, sensor), |msgs| {
                let mut v = Vec::new();
                for m in msgs {
                    if let O2Item::Result(r) = o2_result(m)? {
                        v.push(r);
                    }
                }
                Ok(v)
            }) else {
                continue;
            };
            for a in answers {
                out.entry(a.ecu).or_default().extend(a.value);
            }
        }
        Ok(out
            .into_iter()
            .map(|(ecu, value)| EcuValue { ecu, value })
            .collect())
    }

    /// Clear emission-related diagnostic information (service 04) in every ECU. Returns the
    /// ECUs that confirmed; fails if none did (e.g. all answered `7F 04 22` because the
    /// engine is running).
    pub fn clear_dtcs(&mut self, confirm: ClearConfirmation) -> Result<Vec<EcuId>, ClientError> {
        let ClearConfirmation { _private: () } = confirm;
        let answers = self.per_ecu(&request::clear_dtcs(), |msgs| {
            let mut last = Err(DecodeError::Empty);
            for m in msgs {
                last = check_clear_response(m);
                if last.is_ok() {
                    break;
                }
            }
            last
        })?;
        Ok(answers.into_iter().map(|a| a.ecu).collect())
    }
}

/// Decode a supported-range answer of `service` for range `base`.
fn decode_range(
    service: u8,
    framing: Framing,
    base: u8,
    msg: &[u8],
) -> Result<[u8; 4], DecodeError> {
    let wrong = |found| DecodeError::WrongParameter {
        expected: base,
        found,
    };
    match service {
        sid::CURRENT_DATA | sid::FREEZE_FRAME => {
            let iter = if service == sid::CURRENT_DATA {
                pid::current_data(msg)?
            } else {
                pid::freeze_frame_data(msg)?
            };
            for item in iter {
                if let PidData::Supported { base: b, bitmap } = item?.data {
                    if b == base {
                        return Ok(bitmap);
                    }
                }
            }
            Err(wrong(msg.get(1).copied().unwrap_or(0)))
        }
        sid::ON_BOARD_MONITORING => match framing {
            Framing::Can => {
                for item in mode06::can_results(msg)? {
                    if let Mode06Item::Supported { base: b, bitmap } = item? {
                        if b == base {
                            return Ok(bitmap);
                        }
                    }
                }
                Err(wrong(msg.get(1).copied().unwrap_or(0)))
            }
            Framing::KLine => match mode06::kline_result(msg)? {
                KLineMode06::Supported { base: b, bitmap } if b == base => Ok(bitmap),
                _ => Err(wrong(msg.get(1).copied().unwrap_or(0))),
            },
        },
        sid::VEHICLE_INFO => vehinfo::supported(framing, msg),
        sid::O2_MONITORING => match o2_result(msg)? {
            O2Item::Supported { bitmap } => Ok(bitmap),
            _ => Err(wrong(msg.get(1).copied().unwrap_or(0))),
        },
        other => Err(DecodeError::WrongService {
            expected: other,
            found: msg.first().copied().unwrap_or(0),
        }),
    }
}
