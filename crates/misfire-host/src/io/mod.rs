//! Readers and writers (`std`): the tooth-event CSV interchange format
//! ([`event_csv`]), raw sensor waveforms from WAV or `time_s,volts` CSV ([`waveform`]), and
//! the hysteresis comparator that turns a waveform into edges ([`edges`]), and the persisted
//! part-2 profile ([`profile_file`]); [`tooth_reader`] reads the tooth-event CSV as a stream
//! with bounded lines. Every error names
//! the line (1-based) or sample index (0-based) that is wrong.

pub mod edges;
pub mod event_csv;
pub mod profile_file;
pub mod tooth_reader;
pub mod waveform;
