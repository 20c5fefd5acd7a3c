//! cargo-fuzz target: a user DTC description file (TSV) of arbitrary content is loaded and
//! queried; loading must fail with a typed error or succeed, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = core::str::from_utf8(data) {
        let mut d = obd_service::DtcDescriptions::new();
        let _ = d.load_tsv(text);
        let _ = d.describe(obd_service::Dtc(0x0301));
        let _ = obd_service::describe::lookup_in(text, "P0420");
    }
});
