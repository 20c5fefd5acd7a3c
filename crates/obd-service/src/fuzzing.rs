//! The single entry point the fuzz targets (`fuzz/fuzz_targets/service_*.rs`) and the
//! property tests drive: every J1979 decoder of this crate run on the same bytes.
//!
//! The decoders' contract ("every byte can be garbage: a typed error, never a panic or a
//! hang") is what is checked; results are discarded.

use crate::framing::Framing;
use crate::{clear, describe, dtc_list, mode06, nrc, o2, pid, vehinfo};

/// Run every decoder on `data` as one message, and on `data` split into 7-byte K-line
/// messages for the multi-message service 09 decoders. Returns the number of items decoded
/// without error (so the work cannot be optimised away).
pub fn all_decoders(data: &[u8]) -> usize {
    let mut n = 0usize;
    let count = |r: bool| usize::from(r);
    n += count(nrc::negative_response(data).is_some());
    for &framing in &[Framing::Can, Framing::KLine] {
        for kind in [
            dtc_list::DtcKind::Stored,
            dtc_list::DtcKind::Pending,
            dtc_list::DtcKind::Permanent,
        ] {
            if let Ok(it) = dtc_list::dtcs(kind, framing, data) {
                for d in it {
                    n += count(describe::describe(d).is_some());
                }
            }
        }
        n += count(vehinfo::vin(framing, [data]).is_ok());
        n += count(vehinfo::calibration_ids(framing, [data]).is_ok());
        n += count(vehinfo::cvns(framing, [data]).is_ok());
        n += count(vehinfo::ecu_name(framing, [data]).is_ok());
        n += count(vehinfo::in_use_performance(framing, vehinfo::IPT_SPARK, [data]).is_ok());
        n += count(vehinfo::supported(framing, data).is_ok());
        let chunks = data.chunks(7);
        n += count(vehinfo::vin(framing, chunks.clone()).is_ok());
        n += count(vehinfo::cvns(framing, chunks).is_ok());
    }
    if let Ok(it) = pid::current_data(data) {
        n += it.filter(Result::is_ok).count();
    }
    if let Ok(it) = pid::freeze_frame_data(data) {
        n += it.filter(Result::is_ok).count();
    }
    if let Some((&p, rest)) = data.split_first() {
        n += count(pid::decode_pid(p, rest).is_ok());
    }
    if let Ok(it) = mode06::can_results(data) {
        n += it.filter(Result::is_ok).count();
    }
    n += count(mode06::kline_result(data).is_ok());
    n += count(o2::o2_result(data).is_ok());
    n += count(clear::check_clear_response(data).is_ok());
    n += count(clear::check_control_response(data, 0x01).is_ok());
    if let Ok(text) = core::str::from_utf8(data) {
        n += count(text.parse::<crate::dtc::Dtc>().is_ok());
        n += count(text.parse::<crate::vehinfo::Vin>().is_ok());
        n += count(pid::parse_pid(text).is_some());
        n += count(describe::lookup_in(text, "P0300").is_some());
    }
    n
}
