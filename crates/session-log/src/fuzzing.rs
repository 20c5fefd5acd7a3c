//! Entry points shared by the fuzz targets (`fuzz/fuzz_targets/session_log_*.rs`) and the
//! property tests that run the same code in `cargo test`.

use obd_service::Transport;

use crate::{Pacing, Recording, ReplayTransport, export};

/// Parse arbitrary bytes as a recording; when they parse, replay every recorded request
/// once and export the values, exercising every consumer of a parsed recording.
pub fn reader(data: &[u8]) {
    let Ok(rec) = Recording::from_bytes(data) else {
        return;
    };
    if let Ok(mut t) = ReplayTransport::new(&rec, Pacing::Instant) {
        let reqs: Vec<Vec<u8>> = t.requests().map(<[u8]>::to_vec).collect();
        for r in reqs {
            let _ = t.request(&r);
        }
    }
    let series = export::LiveSeries::from_recording(&rec);
    let _ = export::csv_long(&series);
    let _ = export::csv_wide(&series);
    let _ = export::svg_chart(&series, &export::ChartOptions::default());
}
