//! The single entry point the fuzz target (`fuzz/fuzz_targets/uds_decoders.rs`) and the
//! property tests drive: every decoder of this crate run on the same bytes. The contract
//! checked is "garbage gives a typed error, never a panic".

use crate::{UdsDtc, ident, kwp, policy, response};

/// Run every decoder on `data`; returns how many decoded without error.
pub fn all_decoders(data: &[u8]) -> usize {
    let mut n = 0usize;
    let ok = |r: bool| usize::from(r);
    n += ok(response::check_tester_present(data).is_ok());
    n += ok(response::check_default_session(data).is_ok());
    n += ok(response::check_clear(data).is_ok());
    for d in ident::IDENT_DIDS {
        if let Ok(v) = response::did_data(data, d.did) {
            n += ok(ident::is_text(v));
        }
    }
    if let Ok(l) = response::dtcs_by_status(data) {
        for (dtc, status) in l.iter() {
            n += ok(!dtc.failure_type_text().is_empty() && status.set_bits().count() < 9);
        }
    }
    let dtc = match data {
        [_, _, a, b, c, ..] => UdsDtc::from_bytes([*a, *b, *c]),
        _ => UdsDtc::from_bytes([0, 0, 0]),
    };
    if let Ok(r) = response::snapshot(data, dtc) {
        n += ok(r.first_snapshot().is_some());
    }
    n += ok(response::extended_data(data, dtc).is_ok());
    for o in kwp::IDENT_OPTIONS {
        n += ok(kwp::ecu_identification(data, o.option).is_ok());
    }
    if let Ok(l) = kwp::dtcs_by_status(data) {
        n += l.iter().count();
    }
    n += ok(policy::check(data, None).is_ok());
    n
}
