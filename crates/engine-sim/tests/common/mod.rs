//! What the simulator tests read out of a run.

use engine_sim::SimOutput;
use misfire::Channel;

/// The times (ns) of the run's events on channel `ch`.
pub fn times(out: &SimOutput, ch: Channel) -> Vec<u64> {
    out.events
        .iter()
        .filter(|e| e.channel == ch)
        .map(|e| e.time_ns)
        .collect()
}
