//! The all-modules scan (std): find the ECUs that answer diagnostic requests and read their
//! identification and trouble codes with the read-only services of ISO 14229-1 (CAN) or
//! ISO 14230-3 (K-line), over any `obd_service::Transport` that can address one ECU
//! ([`Transport::request_physical`]).
//!
//! - 11-bit CAN: TesterPresent (ISO 14229-1 §9.6) to each physical request ID 7E0-7E7
//!   (ISO 15765-4 §6.3.2: answers on 7E8-7EF).
//! - 29-bit CAN: TesterPresent functionally (18DB33F1) and physically to a list of
//!   common node addresses (18DAxxF1); every node that answers on 18DAF1xx is read.
//! - K-line (KWP2000 sessions only; ISO 9141-2 has no physical header): ReadEcuIdentification
//!   to each address of [`KLINE_ADDRESSES`].
//!
//! Every request passes [`crate::policy::check`] first: the scan cannot send a service that
//! changes the car. A negative response (`7F SID NRC`) is a typed result shown next to the
//! item, never the end of the scan; response-pending (0x78) is waited out by the transport
//! (a final answer after 0x78 messages counts; only 0x78 and nothing else is "no answer").

use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use obd_service::nrc::NegativeResponse;
use obd_service::{EcuId, Framing, PhysicalTarget, Transport, TransportError};

use crate::policy::{self, ClearToken, Forbidden};
use crate::{UdsDtc, ident, kwp, nrc, request, response};

/// 29-bit node addresses probed physically besides those that answer the functional
/// TesterPresent: engine 10, transmission 18, and common chassis / body addresses.
pub const CAN29_ADDRESSES: [u8; 6] = [0x10, 0x18, 0x28, 0x40, 0x58, 0x60];
/// K-line addresses asked for their identification (KWP2000 physical headers).
pub const KLINE_ADDRESSES: [u8; 6] = [0x10, 0x18, 0x28, 0x40, 0x58, 0x60];

/// What one request brought back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Answer {
    /// A positive response (the message, response SID first).
    Positive(Vec<u8>),
    /// `7F SID NRC`.
    Negative(NegativeResponse),
    /// Nothing within P2 / P2* (or only response-pending).
    Silent,
    /// The transport failed (timeout mid-message, adapter error), as text.
    Failed(String),
}

/// One identification item of a module.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct IdentItem {
    /// The DID (UDS) or identificationOption (KWP).
    pub id: u16,
    /// A short label ("VIN", "part number").
    pub label: &'static str,
    /// The value as text (ASCII) or hex; `None` if not read.
    pub value: Option<String>,
    /// Why not: an NRC in words, "no answer", ...
    pub error: Option<String>,
}

/// One trouble code of a module.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ModuleDtc {
    /// The code as shown: `C0035-1C` (UDS) or `C0035` (KWP2000, two bytes).
    pub code: String,
    /// The SAE J2012 five-character code.
    pub dtc: String,
    /// The failure-type byte (UDS only).
    pub failure_type: Option<u8>,
    /// The failure type in words.
    pub failure_type_text: Option<&'static str>,
    /// The generic description of the code, where the table has one.
    pub description: Option<String>,
    /// The raw status byte.
    pub status: u8,
    /// One word: confirmed / pending / history / inactive (KWP: its storage state).
    pub summary: &'static str,
    /// The status bits set, in words (ISO 14229-1 D.2 / ISO 14230-3).
    pub status_bits: Vec<&'static str>,
    /// The snapshot records (19 04) as hex, or why not.
    pub snapshot: Option<String>,
    /// The extended data records (19 06) as hex, or why not.
    pub extended: Option<String>,
}

/// One module found.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ModuleReport {
    /// Where requests went (`7E3`, `18DA28F1`, `28`).
    pub request_address: String,
    /// Who answered (`7EB`, `18DAF128`, `28`).
    pub ecu: EcuId,
    /// `UDS` (ISO 14229-1) or `KWP2000` (ISO 14230-3).
    pub protocol: &'static str,
    /// Its system name (F197 / option 97), if it gave one.
    pub name: Option<String>,
    /// Identification items, in the order of [`ident::IDENT_DIDS`] / [`kwp::IDENT_OPTIONS`].
    pub identification: Vec<IdentItem>,
    /// Its trouble codes.
    pub dtcs: Vec<ModuleDtc>,
    /// Why the codes could not be read, if they could not.
    pub dtc_error: Option<String>,
}

impl ModuleReport {
    /// The module's label: its name, else its address.
    pub fn label(&self) -> String {
        match &self.name {
            Some(n) => format!("{n} ({})", self.request_address),
            None => format!("module at {}", self.request_address),
        }
    }

    /// The identification value of `label`, if read.
    pub fn ident(&self, label: &str) -> Option<&str> {
        self.identification
            .iter()
            .find(|i| i.label == label)
            .and_then(|i| i.value.as_deref())
    }
}

/// The whole scan.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ScanReport {
    /// Which addressing was scanned (`CAN 11-bit 7E0-7E7`, ...).
    pub scanned: String,
    /// Modules found, in address order.
    pub modules: Vec<ModuleReport>,
    /// Requests sent (all of them passed the read-only policy).
    pub requests: usize,
    /// Requests the policy refused (a bug if not empty).
    pub refused: Vec<String>,
    /// Why nothing could be scanned, if so (e.g. ISO 9141-2, an adapter without header
    /// control).
    pub unavailable: Option<String>,
}

impl ScanReport {
    /// The module found at `request_address` (as [`ModuleReport::request_address`] writes it).
    pub fn module(&self, request_address: &str) -> Option<&ModuleReport> {
        self.modules
            .iter()
            .find(|m| m.request_address == request_address)
    }
}

/// Hex bytes separated by spaces.
pub fn hex(data: &[u8]) -> String {
    data.iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn value_text(data: &[u8]) -> String {
    if ident::is_text(data) {
        String::from_utf8_lossy(ident::trim(data)).into_owned()
    } else {
        hex(data)
    }
}

fn why(a: &Answer) -> String {
    match a {
        Answer::Positive(_) => "answer could not be decoded".into(),
        Answer::Negative(n) => format!(
            "{} (NRC {:02X})",
            nrc::text(n.nrc.to_byte()),
            n.nrc.to_byte()
        ),
        Answer::Silent => "no answer".into(),
        Answer::Failed(e) => e.clone(),
    }
}

/// The scanner: one transport, every request checked against the policy and counted.
pub struct Scanner<'t, T: Transport + ?Sized> {
    transport: &'t mut T,
    requests: usize,
    refused: Vec<String>,
}

impl<'t, T: Transport + ?Sized> Scanner<'t, T> {
    /// A scanner on `transport`.
    pub fn new(transport: &'t mut T) -> Self {
        Scanner {
            transport,
            requests: 0,
            refused: Vec::new(),
        }
    }

    fn check(&mut self, req: &[u8], clear: Option<&ClearToken>) -> Result<(), Forbidden> {
        policy::check(req, clear).inspect_err(|e| self.refused.push(e.to_string()))
    }

    /// Send `req` to `target` (after the policy check) and keep the target's final answer.
    pub fn ask(&mut self, target: PhysicalTarget, req: &[u8]) -> Answer {
        self.ask_checked(target, req, None)
    }

    fn ask_checked(
        &mut self,
        target: PhysicalTarget,
        req: &[u8],
        clear: Option<&ClearToken>,
    ) -> Answer {
        if let Err(e) = self.check(req, clear) {
            return Answer::Failed(format!("not sent: {e}"));
        }
        self.requests += 1;
        match self.transport.request_physical(target, req) {
            Ok(replies) => final_answer(replies.into_iter().map(|r| r.data)),
            Err(TransportError::NoResponse) => Answer::Silent,
            Err(e) => Answer::Failed(e.to_string()),
        }
    }

    /// Functional TesterPresent (ISO 14229-1 §9.6 allows it functionally): the ECU ids
    /// that answered positively.
    fn functional_tester_present(&mut self) -> Vec<EcuId> {
        let req = request::tester_present();
        if self.check(&req, None).is_err() {
            return Vec::new();
        }
        self.requests += 1;
        match self.transport.request(&req) {
            Ok(replies) => replies
                .into_iter()
                .filter(|r| response::check_tester_present(&r.data).is_ok())
                .map(|r| r.ecu)
                .collect(),
            Err(_) => Vec::new(),
        }
    }

    /// Scan every module: discovery on the transport's bus, then each module read.
    pub fn scan(mut self) -> ScanReport {
        let mut report = ScanReport::default();
        match self.transport.framing() {
            Framing::Can => {
                let probe = self.ask(PhysicalTarget::Can11(0), &request::tester_present());
                let eleven = !matches!(&probe, Answer::Failed(e) if e.contains("not an address of this bus"));
                if let Answer::Failed(e) = &probe {
                    if e.contains(obd_service::PHYSICAL_UNSUPPORTED) {
                        report.unavailable = Some(e.clone());
                        return self.finish(report);
                    }
                }
                if eleven {
                    report.scanned = "CAN 11-bit, physical 7E0-7E7".into();
                    for i in 0..8u8 {
                        let t = PhysicalTarget::Can11(i);
                        let a = if i == 0 {
                            probe.clone()
                        } else {
                            self.ask(t, &request::tester_present())
                        };
                        if is_present(&a) {
                            let m = self.read_uds(t);
                            report.modules.push(m);
                        }
                    }
                } else {
                    report.scanned = "CAN 29-bit, 18DAxxF1".into();
                    let mut addrs: Vec<u8> = self
                        .functional_tester_present()
                        .into_iter()
                        .filter_map(|e| match e {
                            EcuId::Can(obd_wire::CanId::Extended(id))
                                if id & 0xFFFF_FF00 == 0x18DA_F100 =>
                            {
                                Some(id as u8)
                            }
                            _ => None,
                        })
                        .collect();
                    for a in CAN29_ADDRESSES {
                        if !addrs.contains(&a)
                            && is_present(
                                &self.ask(PhysicalTarget::Can29(a), &request::tester_present()),
                            )
                        {
                            addrs.push(a);
                        }
                    }
                    addrs.sort_unstable();
                    addrs.dedup();
                    for a in addrs {
                        let m = self.read_uds(PhysicalTarget::Can29(a));
                        report.modules.push(m);
                    }
                }
            }
            Framing::KLine => {
                report.scanned = "K-line, KWP2000 physical addresses".into();
                for a in KLINE_ADDRESSES {
                    let t = PhysicalTarget::KLine(a);
                    let first = kwp::IDENT_OPTIONS[0].option;
                    let probe = self.ask(t, &kwp::read_ecu_identification(first));
                    if let Answer::Failed(e) = &probe {
                        if e.contains("no physical addressing")
                            || e.contains(obd_service::PHYSICAL_UNSUPPORTED)
                        {
                            report.unavailable = Some(e.clone());
                            break;
                        }
                    }
                    if is_present(&probe) {
                        let m = self.read_kwp(t, probe);
                        report.modules.push(m);
                    }
                }
            }
        }
        self.finish(report)
    }

    fn finish(self, mut report: ScanReport) -> ScanReport {
        report.requests = self.requests;
        report.refused = self.refused;
        report
    }

    /// Read one UDS module: identification DIDs, DTCs by status mask, each DTC's snapshot
    /// and extended data where offered.
    pub fn read_uds(&mut self, target: PhysicalTarget) -> ModuleReport {
        let mut identification = Vec::new();
        for d in ident::IDENT_DIDS {
            let a = self.ask(target, &request::read_did(d.did));
            let decoded = match &a {
                Answer::Positive(m) => response::did_data(m, d.did).ok().map(value_text),
                _ => None,
            };
            identification.push(IdentItem {
                id: d.did,
                label: d.label,
                error: decoded.is_none().then(|| why(&a)),
                value: decoded,
            });
        }
        let name = identification
            .iter()
            .find(|i| i.id == 0xF197)
            .and_then(|i| i.value.clone());
        let mut dtcs = Vec::new();
        let mut dtc_error = None;
        let a = self.ask(target, &request::dtcs_by_status(0xFF));
        match &a {
            Answer::Positive(m) => match response::dtcs_by_status(m) {
                Ok(list) => {
                    let mut records_offered = (true, true);
                    for (d, s) in list.iter() {
                        let snapshot = self.records(target, d, 0x04, &mut records_offered.0);
                        let extended = self.records(target, d, 0x06, &mut records_offered.1);
                        dtcs.push(ModuleDtc {
                            code: d.to_string(),
                            dtc: d.code.to_string(),
                            failure_type: Some(d.failure_type),
                            failure_type_text: Some(d.failure_type_text()),
                            description: obd_service::describe(d.code).map(|x| x.to_string()),
                            status: s.0,
                            summary: s.summary(),
                            status_bits: s.set_bits().map(|b| b.1).collect(),
                            snapshot,
                            extended,
                        });
                    }
                }
                Err(e) => dtc_error = Some(e.to_string()),
            },
            other => dtc_error = Some(why(other)),
        }
        ModuleReport {
            request_address: target.request_label(),
            ecu: target.ecu_id(),
            protocol: "UDS",
            name,
            identification,
            dtcs,
            dtc_error,
        }
    }

    /// Snapshot (04) or extended data (06) of one DTC; `offered` turns false once the
    /// module says it does not support the sub-function (asked no more).
    fn records(
        &mut self,
        target: PhysicalTarget,
        d: UdsDtc,
        sub: u8,
        offered: &mut bool,
    ) -> Option<String> {
        if !*offered {
            return None;
        }
        let req = if sub == 0x04 {
            request::snapshot(d, 0xFF)
        } else {
            request::extended_data(d, 0xFF)
        };
        let a = self.ask(target, &req);
        match &a {
            Answer::Positive(m) => {
                let r = if sub == 0x04 {
                    response::snapshot(m, d)
                } else {
                    response::extended_data(m, d)
                };
                Some(match r {
                    Ok(r) if r.records.is_empty() => "none stored".into(),
                    Ok(r) => hex(r.records),
                    Err(e) => format!("not decoded: {e}"),
                })
            }
            Answer::Negative(n) if matches!(n.nrc.to_byte(), 0x11 | 0x12) => {
                *offered = false;
                Some(format!("not offered: {}", why(&a)))
            }
            other => Some(format!("not read: {}", why(other))),
        }
    }

    /// Read one KWP2000 module: the identification options and the stored DTCs.
    pub fn read_kwp(&mut self, target: PhysicalTarget, first: Answer) -> ModuleReport {
        let mut identification = Vec::new();
        for (i, o) in kwp::IDENT_OPTIONS.iter().enumerate() {
            let a = if i == 0 {
                first.clone()
            } else {
                self.ask(target, &kwp::read_ecu_identification(o.option))
            };
            let decoded = match &a {
                Answer::Positive(m) => kwp::ecu_identification(m, o.option).ok().map(value_text),
                _ => None,
            };
            identification.push(IdentItem {
                id: o.option as u16,
                label: o.label,
                error: decoded.is_none().then(|| why(&a)),
                value: decoded,
            });
        }
        let name = identification
            .iter()
            .find(|i| i.id == 0x97)
            .and_then(|i| i.value.clone());
        let mut dtcs = Vec::new();
        let mut dtc_error = None;
        let a = self.ask(target, &kwp::dtcs_by_status_request());
        match &a {
            Answer::Positive(m) => match kwp::dtcs_by_status(m) {
                Ok(list) => {
                    for (d, s) in list.iter() {
                        let mut bits = Vec::new();
                        if s.warning_lamp() {
                            bits.push("warning lamp on");
                        }
                        if s.test_not_complete() {
                            bits.push("test not complete");
                        }
                        dtcs.push(ModuleDtc {
                            code: d.to_string(),
                            dtc: d.to_string(),
                            failure_type: None,
                            failure_type_text: None,
                            description: obd_service::describe(d).map(|x| x.to_string()),
                            status: s.0,
                            summary: s.storage_state(),
                            status_bits: bits,
                            snapshot: None,
                            extended: None,
                        });
                    }
                }
                Err(e) => dtc_error = Some(e.to_string()),
            },
            other => dtc_error = Some(why(other)),
        }
        ModuleReport {
            request_address: target.request_label(),
            ecu: target.ecu_id(),
            protocol: "KWP2000",
            name,
            identification,
            dtcs,
            dtc_error,
        }
    }

    /// ClearDiagnosticInformation (UDS `14 FF FF FF`, KWP `14 FF 00`) to one module, only
    /// with the user's confirmation.
    pub fn clear(&mut self, target: PhysicalTarget, confirmed: &ClearToken) -> Answer {
        match target {
            PhysicalTarget::KLine(_) => {
                let req = [crate::sid::CLEAR_DIAGNOSTIC_INFORMATION, 0xFF, 0x00];
                self.ask_checked(target, &req, Some(confirmed))
            }
            _ => {
                let req = request::clear_all(confirmed);
                self.ask_checked(target, &req, Some(confirmed))
            }
        }
    }
}

fn is_present(a: &Answer) -> bool {
    matches!(a, Answer::Positive(_) | Answer::Negative(_))
}

/// The final answer among one ECU's messages: response-pending (`7F xx 78`) messages are
/// skipped; the last other message counts.
pub fn final_answer(msgs: impl IntoIterator<Item = Vec<u8>>) -> Answer {
    let mut last = Answer::Silent;
    for m in msgs {
        match nrc::negative(&m) {
            Some(n) if n.nrc.to_byte() == nrc::RESPONSE_PENDING => {}
            Some(n) => last = Answer::Negative(n),
            None if m.first() == Some(&crate::sid::NEGATIVE_RESPONSE) => {
                last = Answer::Failed(format!("truncated negative response {}", hex(&m)))
            }
            None => last = Answer::Positive(m),
        }
    }
    last
}

/// Scan every module on `transport` (see the module documentation).
pub fn scan<T: Transport + ?Sized>(transport: &mut T) -> ScanReport {
    Scanner::new(transport).scan()
}
