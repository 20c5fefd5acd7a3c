//! The J1979 server of each simulated ECU: request bytes in, response messages out
//! (SAE J1979 / ISO 15031-5 services 01-0A), with the CAN and K-line layouts of §5/§6.
//!
//! Negative responses follow ISO 15031-5 §6.2.4 / ISO 15765-4: only physically addressed
//! requests get `7F SID NRC` (0x11 service not supported, 0x12 sub-function not
//! supported / invalid format, 0x31 request out of range); a functionally addressed request
//! for something the ECU does not support gets no answer at all.

use crate::car::{Car, EcuIdentity, O2_SWITCH_LIMIT_MS};
use crate::dtc::Dtc;
use crate::vehicle::Snapshot;
use obd_service::Framing;

/// Which ECU of the car answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EcuKind {
    /// Engine control module: CAN 7E0/7E8 (29-bit address 0x10), K-line address 0x10.
    Engine,
    /// Transmission control module: CAN 7E1/7E9 (29-bit 0x18), K-line address 0x18.
    Transmission,
    /// ABS module (no SAE J1979 services): CAN 7E3/7EB (29-bit 0x28), K-line 0x28.
    Abs,
    /// Airbag module (no SAE J1979 services): CAN 7E4/7EC (29-bit 0x58), K-line 0x58.
    Airbag,
    /// Body control module (no SAE J1979 services): CAN 7E5/7ED (29-bit 0x40), K-line 0x40.
    Body,
}

impl EcuKind {
    /// The two emission-related ECUs (SAE J1979), engine first (it answers first on
    /// K-line).
    pub const ALL: [EcuKind; 2] = [EcuKind::Engine, EcuKind::Transmission];

    /// Every module of the car: the emission ECUs, then ABS, airbag and body (which answer
    /// only the ISO 14229-1 / ISO 14230-3 services of [`crate::uds`]).
    pub const MODULES: [EcuKind; 5] = [
        EcuKind::Engine,
        EcuKind::Transmission,
        EcuKind::Abs,
        EcuKind::Airbag,
        EcuKind::Body,
    ];

    /// True for the ECUs that answer SAE J1979 (engine, transmission).
    pub const fn is_obd(self) -> bool {
        matches!(self, EcuKind::Engine | EcuKind::Transmission)
    }

    /// The node address (29-bit CAN `18DAF1xx` source, K-line header source byte).
    pub const fn address(self) -> u8 {
        match self {
            EcuKind::Engine => 0x10,
            EcuKind::Transmission => 0x18,
            EcuKind::Abs => 0x28,
            EcuKind::Airbag => 0x58,
            EcuKind::Body => 0x40,
        }
    }

    /// 11-bit physical request ID (ISO 15765-4 Table 5: 7E0 + n).
    pub const fn can11_request(self) -> u16 {
        0x7E0 + self.can11_index() as u16
    }

    /// The 11-bit index n of 7E0 + n.
    pub const fn can11_index(self) -> u8 {
        match self {
            EcuKind::Engine => 0,
            EcuKind::Transmission => 1,
            EcuKind::Abs => 3,
            EcuKind::Airbag => 4,
            EcuKind::Body => 5,
        }
    }

    /// 11-bit response ID (request + 8).
    pub const fn can11_response(self) -> u16 {
        self.can11_request() + 8
    }
}

/// How the request reached the ECU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Addressing {
    /// To this ECU alone (7E0, 18DA10F1, KWP physical header): NRCs are sent.
    Physical,
    /// To all ECUs (7DF, 18DB33F1, 68 6A F1, C2 33 F1): unsupported requests are ignored.
    Functional,
}

/// Engine service 01 PIDs (besides the 00/20/40 range PIDs).
const ENGINE_PIDS: &[u8] = &[
    0x01, 0x03, 0x04, 0x05, 0x06, 0x07, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x10, 0x11, 0x13, 0x14, 0x15,
    0x1C, 0x1F, 0x21, 0x2F, 0x30, 0x31, 0x33, 0x3C, 0x41, 0x42, 0x43, 0x44, 0x46, 0x4D, 0x4E, 0x51,
    0x5C,
];
/// Transmission service 01 PIDs.
const TRANS_PIDS: &[u8] = &[0x01, 0x0D, 0x1C];
/// Service 02 PIDs held in the freeze frame.
const FREEZE_PIDS: &[u8] = &[
    0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F, 0x11,
];
/// Service 06 OBDMIDs of the engine (CAN layout).
const ENGINE_MIDS: &[u8] = &[0x01, 0x21, 0xA1, 0xA2, 0xA3, 0xA4, 0xA5];

/// The J1979 "supported" bitmap for the range starting at `base` (00, 20, 40, ...):
/// bit 7 of byte A is `base + 1`; bit 0 of byte D (`base + 0x20`) says whether a later range
/// has members (J1979 §6.1 PID 00).
pub fn bitmap(base: u8, members: &[u8]) -> Option<[u8; 4]> {
    let mut out = [0u8; 4];
    let mut any = false;
    for &p in members {
        if p > base && (p as u16) <= base as u16 + 0x20 {
            let i = (p - base - 1) as usize;
            out[i / 8] |= 0x80 >> (i % 8);
            any = true;
        }
        if (p as u16) > base as u16 + 0x20 {
            out[3] |= 0x01;
            any = true;
        }
    }
    (any || base == 0).then_some(out)
}

fn is_range_pid(p: u8) -> bool {
    p % 0x20 == 0
}

fn u16b(v: f64) -> [u8; 2] {
    (v.round().clamp(0.0, 65535.0) as u16).to_be_bytes()
}
fn u8b(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}
fn trim(pct: f64) -> u8 {
    u8b((pct + 100.0) * 128.0 / 100.0)
}

/// A simulated ECU's J1979 answers for one request; an empty list means silence.
pub fn serve(
    car: &mut Car,
    ecu: EcuKind,
    framing: Framing,
    addressing: Addressing,
    req: &[u8],
) -> Vec<Vec<u8>> {
    let nrc = |sid: u8, code: u8| match addressing {
        Addressing::Physical => vec![vec![0x7F, sid, code]],
        Addressing::Functional => Vec::new(),
    };
    let Some((&sid, args)) = req.split_first() else {
        return Vec::new();
    };
    match sid {
        0x01 => service01(car, ecu, framing, args).unwrap_or_else(|c| nrc(sid, c)),
        0x02 if ecu == EcuKind::Engine => {
            service02(car, framing, args).unwrap_or_else(|c| nrc(sid, c))
        }
        0x03 | 0x07 | 0x0A => {
            if !args.is_empty() {
                return nrc(sid, 0x12);
            }
            let list: Vec<Dtc> = match (ecu, sid) {
                (EcuKind::Transmission, _) => Vec::new(),
                (_, 0x03) => car.confirmed_dtcs(),
                (_, 0x07) => car.pending_dtcs(),
                _ => car.permanent_dtcs().to_vec(),
            };
            dtc_messages(sid + 0x40, &list, framing)
        }
        0x04 => {
            if !args.is_empty() {
                return nrc(sid, 0x12);
            }
            if ecu == EcuKind::Engine {
                car.clear_diagnostics();
            }
            vec![vec![0x44]]
        }
        0x05 if framing == Framing::KLine && ecu == EcuKind::Engine => {
            service05(car, args).unwrap_or_else(|c| nrc(sid, c))
        }
        0x06 if ecu == EcuKind::Engine => match framing {
            Framing::Can => service06_can(car, args),
            Framing::KLine => service06_kline(car, args),
        }
        .unwrap_or_else(|c| nrc(sid, c)),
        0x08 if ecu == EcuKind::Engine => match args {
            [0x00, ..] => vec![vec![0x48, 0x00, 0x40, 0x00, 0x00, 0x00]],
            // TID 01: evaporative system leak test; the simulated EVAP system accepts it.
            [0x01, ..] => vec![vec![0x48, 0x01]],
            _ => nrc(sid, 0x31),
        },
        0x09 => service09(car, ecu, framing, args).unwrap_or_else(|c| nrc(sid, c)),
        _ => nrc(sid, 0x11),
    }
}

fn pid_data(car: &Car, ecu: EcuKind, pid: u8, s: &Snapshot) -> Option<Vec<u8>> {
    let pids = match ecu {
        EcuKind::Engine => ENGINE_PIDS,
        EcuKind::Transmission => TRANS_PIDS,
        EcuKind::Abs | EcuKind::Airbag | EcuKind::Body => return None,
    };
    if is_range_pid(pid) {
        return bitmap(pid, pids).map(|b| b.to_vec());
    }
    if !pids.contains(&pid) {
        return None;
    }
    if ecu == EcuKind::Transmission {
        return Some(match pid {
            0x01 => vec![0x00, 0x00, 0x00, 0x00],
            0x0D => vec![u8b(s.speed_kmh)],
            _ => vec![0x03],
        });
    }
    Some(match pid {
        0x01 => {
            let n = car.confirmed_dtcs().len().min(0x7F) as u8;
            let a = if car.mil_on() { 0x80 | n } else { n };
            // Byte B: misfire, fuel and comprehensive monitors supported (bits 0-2),
            // complete (bits 4-6 clear) once warm; bit 3 clear = spark ignition.
            let warm = car.readiness.warm_s > 0.0;
            let b = if warm { 0x07 } else { 0x07 | 0x30 };
            let (c, d) = car.readiness.bytes_cd();
            vec![a, b, c, d]
        }
        0x03 => vec![if s.closed_loop { 0x02 } else { 0x01 }, 0x00],
        0x04 => vec![u8b(s.load_pct * 255.0 / 100.0)],
        0x05 => vec![u8b(s.coolant_c + 40.0)],
        0x06 => vec![trim(s.stft_pct)],
        0x07 => vec![trim(s.ltft_pct)],
        0x0B => vec![u8b(s.map_kpa)],
        0x0C => u16b(s.rpm * 4.0).to_vec(),
        0x0D => vec![u8b(s.speed_kmh)],
        0x0E => vec![u8b((s.timing_deg + 64.0) * 2.0)],
        0x0F => vec![u8b(s.iat_c + 40.0)],
        0x10 => u16b(s.maf_gs * 100.0).to_vec(),
        0x11 => vec![u8b(s.throttle_pct * 255.0 / 100.0)],
        0x13 => vec![0x03],
        0x14 => vec![u8b(s.o2_b1s1_v / 0.005), trim(s.stft_pct)],
        0x15 => vec![u8b(s.o2_b1s2_v / 0.005), 0xFF],
        0x1C => vec![0x03],
        0x1F => u16b(s.run_time_s.floor()).to_vec(),
        0x21 => u16b(car.mil_km().floor()).to_vec(),
        0x2F => vec![u8b(s.fuel_pct * 255.0 / 100.0)],
        0x30 => vec![car.warmups()],
        0x31 => u16b(car.since_clear_km().floor()).to_vec(),
        0x33 => vec![u8b(s.baro_kpa)],
        0x3C => u16b((s.cat_c + 40.0) * 10.0).to_vec(),
        0x41 => {
            // Monitor status this driving cycle: byte B enabled (0-2) / incomplete (4-6),
            // C enabled, D incomplete.
            let (c, d) = car.readiness.bytes_cd();
            vec![0x00, 0x07, c, d]
        }
        0x42 => u16b(s.module_v * 1000.0).to_vec(),
        0x43 => u16b(s.abs_load_pct * 255.0 / 100.0).to_vec(),
        0x44 => u16b(s.lambda_cmd * 32768.0).to_vec(),
        0x46 => vec![u8b(s.ambient_c + 40.0)],
        0x4D => u16b(car.mil_min().floor()).to_vec(),
        0x4E => u16b(car.since_clear_min().floor()).to_vec(),
        0x51 => vec![0x01],
        0x5C => vec![u8b(s.oil_c + 40.0)],
        _ => return None,
    })
}

fn service01(car: &Car, ecu: EcuKind, framing: Framing, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    // ISO 15765-4 allows up to six PIDs per request; K-line exactly one (J1979 §6.1.2).
    let max = if framing == Framing::Can { 6 } else { 1 };
    if args.is_empty() || args.len() > max {
        return Err(0x12);
    }
    // Range PIDs and data PIDs must not be mixed in one request.
    let ranges = args.iter().filter(|p| is_range_pid(**p)).count();
    if ranges != 0 && ranges != args.len() {
        return Err(0x12);
    }
    let s = car.snapshot();
    let mut out = vec![0x41];
    for &pid in args {
        if let Some(d) = pid_data(car, ecu, pid, &s) {
            out.push(pid);
            out.extend(d);
        }
    }
    if out.len() == 1 {
        return Err(0x31);
    }
    Ok(vec![out])
}

fn service02(car: &Car, framing: Framing, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    let max = if framing == Framing::Can { 3 } else { 1 };
    if args.is_empty() || args.len() % 2 != 0 || args.len() / 2 > max {
        return Err(0x12);
    }
    let mut out = vec![0x42];
    for pair in args.chunks(2) {
        let (pid, frame) = (pair[0], pair[1]);
        // Frame 0 always answers (PID 02 0000 when empty); a further frame only when stored.
        let stored = car.dtcs.frame(frame);
        if frame != 0 && stored.is_none() {
            continue;
        }
        let data = match (stored, pid) {
            (_, p) if is_range_pid(p) => bitmap(p, FREEZE_PIDS).map(|b| b.to_vec()),
            // PID 02 with no freeze frame stored reports 0000 (J1979 §6.2).
            (None, 0x02) => Some(vec![0, 0]),
            (None, _) => None,
            (Some(ff), 0x02) => Some(ff.dtc.to_bytes().to_vec()),
            (Some(ff), p) if FREEZE_PIDS.contains(&p) => {
                pid_data(car, EcuKind::Engine, p, &ff.values)
            }
            _ => None,
        };
        if let Some(d) = data {
            out.extend([pid, frame]);
            out.extend(d);
        }
    }
    if out.len() == 1 {
        return Err(0x31);
    }
    Ok(vec![out])
}

/// Service 03/07/0A response: on CAN one message `43 N DTC...`; on K-line groups of three
/// codes per message, padded with `00 00`, at least one message (J1979 §6.3).
pub fn dtc_messages(rsid: u8, list: &[Dtc], framing: Framing) -> Vec<Vec<u8>> {
    match framing {
        Framing::Can => {
            let mut m = vec![rsid, list.len().min(255) as u8];
            for d in list {
                m.extend(d.to_bytes());
            }
            vec![m]
        }
        Framing::KLine => {
            let mut out = Vec::new();
            for chunk in list.chunks(3) {
                let mut m = vec![rsid];
                for i in 0..3 {
                    m.extend(chunk.get(i).map_or([0, 0], |d| d.to_bytes()));
                }
                out.push(m);
            }
            if out.is_empty() {
                out.push(vec![rsid, 0, 0, 0, 0, 0, 0]);
            }
            out
        }
    }
}

fn service05(car: &Car, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    // Legacy O2 sensor monitoring (non-CAN only): 05 TID O2S, sensor 01 = bank 1 sensor 1.
    let [tid, sensor] = args else {
        return Err(0x12);
    };
    let value = match (*tid, *sensor) {
        (0x00, _) => return Ok(vec![vec![0x45, 0x00, *sensor, 0xCC, 0x00, 0x00, 0x00]]),
        (0x01 | 0x02, 0x01) => u8b(0.45 / 0.005),
        (0x05 | 0x06, 0x01) => u8b(car.o2_switch_ms() / 4.0),
        _ => return Err(0x31),
    };
    Ok(vec![vec![0x45, *tid, *sensor, value]])
}

/// One Mode 06 test result (CAN layout, J1979 §6.6 / Appendix E).
struct TestResult {
    tid: u8,
    uasid: u8,
    value: u16,
    min: u16,
    max: u16,
}

fn mid_results(car: &Car, mid: u8) -> Option<Vec<TestResult>> {
    Some(match mid {
        // O2 sensor monitor B1S1: TID 05 rich-to-lean switch time, UASID 0x10 (1 ms/bit).
        0x01 => {
            let (v, max) = if car.o2_tested() {
                (car.o2_switch_ms() as u16, O2_SWITCH_LIMIT_MS as u16)
            } else {
                (0, 0)
            };
            vec![TestResult {
                tid: 0x05,
                uasid: 0x10,
                value: v,
                min: 0,
                max,
            }]
        }
        // Catalyst monitor bank 1: manufacturer TID 0x80, oxygen-storage index (raw).
        0x21 => {
            let done = car.readiness.complete(crate::readiness::Monitor::Catalyst);
            let (v, max) = if done { (180, 750) } else { (0, 0) };
            vec![TestResult {
                tid: 0x80,
                uasid: 0x01,
                value: v,
                min: 0,
                max,
            }]
        }
        // Misfire: A1 all cylinders, A2.. cylinder 1..; TID 0B EWMA over ten driving cycles,
        // 0C this (or the last) driving cycle, from the regulation monitor.
        0xA1..=0xAD => car
            .regulation()
            .mode06(mid)?
            .into_iter()
            .map(|t| TestResult {
                tid: t.tid,
                uasid: t.unit_scaling,
                value: t.value,
                min: t.min,
                max: t.max,
            })
            .collect(),
        _ => return None,
    })
}

fn service06_can(car: &Car, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    if args.is_empty() || args.len() > 6 {
        return Err(0x12);
    }
    let mut out = vec![0x46];
    if args.iter().all(|m| is_range_pid(*m)) {
        for &r in args {
            if let Some(b) = bitmap(r, ENGINE_MIDS) {
                out.push(r);
                out.extend(b);
            }
        }
    } else if let [mid] = args {
        for r in mid_results(car, *mid).ok_or(0x31)? {
            out.extend([*mid, r.tid, r.uasid]);
            out.extend(r.value.to_be_bytes());
            out.extend(r.min.to_be_bytes());
            out.extend(r.max.to_be_bytes());
        }
    } else {
        return Err(0x12);
    }
    if out.len() == 1 {
        return Err(0x31);
    }
    Ok(vec![out])
}

fn service06_kline(car: &Car, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    // Legacy non-CAN layout: 46 TID CID value(2) limit(2); CID bit 7 set = minimum limit.
    let [tid] = args else {
        return Err(0x12);
    };
    match tid {
        0x00 => Ok(vec![vec![0x46, 0x00, 0x08, 0x00, 0x00, 0x00]]),
        0x05 => {
            let v = (car.o2_switch_ms() / 4.0) as u16;
            let lim = (O2_SWITCH_LIMIT_MS / 4.0) as u16;
            let mut m = vec![0x46, 0x05, 0x01];
            m.extend(v.to_be_bytes());
            m.extend(lim.to_be_bytes());
            Ok(vec![m])
        }
        _ => Err(0x31),
    }
}

fn fixed(s: &str, n: usize) -> Vec<u8> {
    let mut v: Vec<u8> = s.bytes().take(n).collect();
    v.resize(n, 0);
    v
}

fn ecu_name(id: &EcuIdentity) -> Vec<u8> {
    // 20 bytes: 4-character acronym, '-', 15-character name, zero padded (J1979 InfoType 0A).
    let mut v = fixed(&id.name.0, 4);
    v.push(b'-');
    v.extend(fixed(&id.name.1, 15));
    v
}

/// In-use performance tracking of a spark-ignition engine (InfoType 08, 16 counters):
/// OBDCOND, IGNCNTR, then completions/conditions for catalyst B1/B2, O2 sensor B1/B2, EGR,
/// secondary air, EVAP. A history of 20 qualifying driving cycles, plus the current one
/// for each monitor that has completed since the last clear.
pub fn in_use_performance(car: &Car) -> [u16; 16] {
    use crate::readiness::Monitor;
    let done = |m| u16::from(car.readiness.complete(m));
    let cond = 20 + u16::from(car.readiness.warm_s > 600.0);
    [
        cond,
        42,
        17 + done(Monitor::Catalyst),
        cond,
        0,
        0,
        18 + done(Monitor::O2Sensor),
        cond,
        0,
        0,
        16 + done(Monitor::Egr),
        cond,
        0,
        0,
        9 + done(Monitor::Evap),
        cond,
    ]
}

fn service09(car: &Car, ecu: EcuKind, framing: Framing, args: &[u8]) -> Result<Vec<Vec<u8>>, u8> {
    let id = match ecu {
        EcuKind::Engine => &car.engine_id,
        EcuKind::Transmission => &car.trans_id,
        EcuKind::Abs | EcuKind::Airbag | EcuKind::Body => return Err(0x11),
    };
    let has_vin = ecu == EcuKind::Engine;
    let [info] = args else {
        return Err(0x12);
    };
    let cal: Vec<u8> = id.cal_ids.iter().flat_map(|c| fixed(c, 16)).collect();
    let ipt: Vec<u8> = in_use_performance(car)
        .iter()
        .flat_map(|c| c.to_be_bytes())
        .collect();
    let cvn: Vec<u8> = id.cvns.iter().flat_map(|c| c.to_be_bytes()).collect();
    let vin = car.vin().to_vec();
    match framing {
        Framing::Can => {
            let supported: &[u8] = if has_vin {
                &[0x02, 0x04, 0x06, 0x08, 0x0A]
            } else {
                &[0x04, 0x06, 0x0A]
            };
            let body = match info {
                0x00 => {
                    return Ok(vec![
                        [
                            vec![0x49, 0x00],
                            bitmap(0, supported).unwrap_or_default().to_vec(),
                        ]
                        .concat(),
                    ]);
                }
                0x02 if has_vin => [vec![0x01], vin].concat(),
                0x04 => [vec![id.cal_ids.len() as u8], cal].concat(),
                0x06 => [vec![id.cvns.len() as u8], cvn].concat(),
                0x08 if has_vin => [vec![(ipt.len() / 2) as u8], ipt].concat(),
                0x0A => [vec![0x01], ecu_name(id)].concat(),
                _ => return Err(0x31),
            };
            Ok(vec![[vec![0x49, *info], body].concat()])
        }
        Framing::KLine => {
            // Non-CAN: odd InfoTypes give the message count of the next; data InfoTypes
            // come as 4-byte messages with a 1-based sequence number (J1979 §6.9).
            let supported: &[u8] = if has_vin {
                &[1, 2, 3, 4, 5, 6, 7, 8]
            } else {
                &[3, 4, 5, 6]
            };
            let mut vin_padded = vec![0, 0, 0];
            vin_padded.extend(vin);
            let data = match info {
                0x00 => {
                    return Ok(vec![
                        [
                            vec![0x49, 0x00, 0x01],
                            bitmap(0, supported).unwrap_or_default().to_vec(),
                        ]
                        .concat(),
                    ]);
                }
                0x01 if has_vin => return Ok(vec![vec![0x49, 0x01, 5]]),
                0x03 => return Ok(vec![vec![0x49, 0x03, (cal.len() / 4) as u8]]),
                0x05 => return Ok(vec![vec![0x49, 0x05, (cvn.len() / 4) as u8]]),
                0x07 if has_vin => return Ok(vec![vec![0x49, 0x07, (ipt.len() / 4) as u8]]),
                0x08 if has_vin => ipt,
                0x02 if has_vin => vin_padded,
                0x04 => cal,
                0x06 => cvn,
                _ => return Err(0x31),
            };
            Ok(data
                .chunks(4)
                .enumerate()
                .map(|(i, c)| [vec![0x49, *info, i as u8 + 1], c.to_vec()].concat())
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use Addressing::*;
    use EcuKind::*;

    fn car() -> Car {
        let mut c = Car::new(Scenario::Healthy, 5);
        c.advance_to(30.0);
        c
    }

    /// The engine ECU's answers to a functional CAN request.
    fn obd(c: &mut Car, req: &[u8]) -> Vec<Vec<u8>> {
        serve(c, Engine, Framing::Can, Functional, req)
    }

    #[test]
    fn bitmaps_match_j1979_layout() {
        assert_eq!(
            bitmap(0, &[0x01, 0x0C, 0x20]),
            Some([0x80, 0x10, 0x00, 0x01])
        );
        assert_eq!(bitmap(0, &[0x21]), Some([0, 0, 0, 1]));
        assert_eq!(bitmap(0x20, &[0x01]), None);
        let mut c = car();
        let r = obd(&mut c, &[0x01, 0x00]);
        assert_eq!(r[0][..2], [0x41, 0x00]);
        // Every PID announced in 01 00 / 20 / 40 answers; the range chain is consistent.
        for base in [0x00u8, 0x20, 0x40] {
            let r = obd(&mut c, &[0x01, base]);
            let bm = &r[0][2..6];
            for i in 0..32u8 {
                if bm[(i / 8) as usize] & (0x80 >> (i % 8)) != 0 {
                    let pid = base + i + 1;
                    let a = obd(&mut c, &[0x01, pid]);
                    assert_eq!(a.len(), 1, "pid {pid:02X}");
                    assert_eq!(a[0][1], pid);
                }
            }
        }
    }

    #[test]
    fn unsupported_is_silent_functionally_and_nrc_physically() {
        let mut c = car();
        assert!(obd(&mut c, &[0x01, 0x0A]).is_empty());
        assert_eq!(
            serve(&mut c, Engine, Framing::Can, Physical, &[0x01, 0x0A]),
            vec![vec![0x7F, 0x01, 0x31]]
        );
        assert_eq!(
            serve(&mut c, Engine, Framing::Can, Physical, &[0x01]),
            vec![vec![0x7F, 0x01, 0x12]]
        );
        assert_eq!(
            serve(&mut c, Engine, Framing::Can, Physical, &[0x22, 0xF1, 0x90]),
            vec![vec![0x7F, 0x22, 0x11]]
        );
        assert!(obd(&mut c, &[]).is_empty());
    }

    #[test]
    fn rpm_and_multi_pid_encode_per_formula() {
        let mut c = car();
        let s = c.snapshot();
        let r = obd(&mut c, &[0x01, 0x0C, 0x0D, 0x05]);
        let m = &r[0];
        assert_eq!(m[1], 0x0C);
        let rpm = u16::from_be_bytes([m[2], m[3]]) as f64 / 4.0;
        assert!((rpm - s.rpm).abs() <= 0.25);
        assert_eq!(m[4], 0x0D);
        assert_eq!(m[6], 0x05);
        assert_eq!(m[7] as f64 - 40.0, s.coolant_c.round());
        // K-line: one PID per request.
        assert!(
            serve(
                &mut c,
                Engine,
                Framing::KLine,
                Functional,
                &[0x01, 0x0C, 0x0D]
            )
            .is_empty()
        );
    }

    #[test]
    fn vin_on_can_and_kline() {
        let mut c = car();
        let vin = c.vin().to_vec();
        let r = obd(&mut c, &[0x09, 0x02]);
        assert_eq!(r, vec![[vec![0x49, 0x02, 0x01], vin.clone()].concat()]);
        let r = serve(&mut c, Engine, Framing::KLine, Functional, &[0x09, 0x02]);
        assert_eq!(r.len(), 5);
        assert_eq!(r[0], vec![0x49, 0x02, 0x01, 0, 0, 0, vin[0]]);
        let joined: Vec<u8> = r.iter().flat_map(|m| m[3..].to_vec()).collect();
        assert_eq!(&joined[3..], &vin[..]);
        assert!(
            serve(
                &mut c,
                Transmission,
                Framing::Can,
                Functional,
                &[0x09, 0x02]
            )
            .is_empty()
        );
        let n = serve(
            &mut c,
            Transmission,
            Framing::Can,
            Functional,
            &[0x09, 0x0A],
        );
        assert_eq!(&n[0][3..7], b"TCM\0");
        assert_eq!(n[0].len(), 23);
    }

    /// Services 03 / 07 / 0A, PID 01 01, the freeze frame and Mode 06 A1-A5 all serve the
    /// regulation monitor's state; service 04 clears its codes.
    #[test]
    fn dtcs_freeze_frame_mode06_and_clear_for_misfire3() {
        let mut c = Car::new(Scenario::Misfire3, 5);
        c.advance_to(700.0);
        let confirmed = c.confirmed_dtcs();
        assert!(confirmed.contains(&Dtc::p(0x0303)), "{confirmed:?}");
        let r = obd(&mut c, &[0x03]);
        assert_eq!(r, dtc_messages(0x43, &confirmed, Framing::Can));
        assert_eq!(r[0][1] as usize, confirmed.len());
        let k = serve(&mut c, Engine, Framing::KLine, Functional, &[0x03]);
        assert_eq!(k, dtc_messages(0x43, &confirmed, Framing::KLine));
        let mil = obd(&mut c, &[0x01, 0x01]);
        assert_eq!(mil[0][2], 0x80 | confirmed.len() as u8);
        // Confirmed codes are no longer pending.
        let p = obd(&mut c, &[0x07]);
        assert_eq!(p, dtc_messages(0x47, &c.pending_dtcs(), Framing::Can));
        assert!(!c.pending_dtcs().iter().any(|d| confirmed.contains(d)));
        let ff = obd(&mut c, &[0x02, 0x02, 0x00]);
        assert_eq!(ff, vec![vec![0x42, 0x02, 0x00, 0x03, 0x03]]);
        for mid in 0xA1..=0xA5u8 {
            let m6 = obd(&mut c, &[0x06, mid]);
            let [b, t] = c.regulation().mode06(mid).unwrap();
            let mut want = vec![0x46];
            for x in [b, t] {
                want.extend([mid, x.tid, x.unit_scaling]);
                want.extend(x.value.to_be_bytes());
                want.extend(x.min.to_be_bytes());
                want.extend(x.max.to_be_bytes());
            }
            assert_eq!(m6, vec![want], "MID {mid:02X}");
        }
        let m6 = obd(&mut c, &[0x06, 0xA4]);
        let m = &m6[0];
        assert_eq!(&m[..4], &[0x46, 0xA4, 0x0B, 0x24]);
        assert_eq!(&m[10..13], &[0xA4, 0x0C, 0x24]);
        let count3 = u16::from_be_bytes([m[13], m[14]]);
        let m6c2 = obd(&mut c, &[0x06, 0xA3]);
        let count2 = u16::from_be_bytes([m6c2[0][13], m6c2[0][14]]);
        assert!(count3 > 20 && count3 > 5 * count2, "{count3} {count2}");
        assert!(obd(&mut c, &[0x06, 0xA6]).is_empty());
        assert_eq!(obd(&mut c, &[0x04]), vec![vec![0x44]]);
        assert_eq!(obd(&mut c, &[0x03]), vec![vec![0x43, 0x00]]);
        assert_eq!(obd(&mut c, &[0x01, 0x01])[0][2], 0x00);
        let perm = obd(&mut c, &[0x0A]);
        assert!(
            perm[0].chunks(2).skip(1).any(|d| d == [0x03, 0x03]),
            "{perm:02X?}"
        );
        let ff = obd(&mut c, &[0x02, 0x02, 0x00]);
        assert_eq!(ff, vec![vec![0x42, 0x02, 0x00, 0x00, 0x00]]);
    }
}
