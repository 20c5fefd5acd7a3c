//! Fuzz the part-2 detector (monitor, classifier, regulation, CUSUM) with arbitrary event
//! streams: every 9 bytes are one event (8 bytes of time step, 1 byte of channel).
#![no_main]

use libfuzzer_sys::fuzz_target;
use misfire::{Channel, Detector, DetectorConfig, MonitorConfig, Profile, ToothEvent, Wheel};

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let cylinders = 1 + data[0] % 12;
    let order: Vec<u8> = (1..=cylinders).collect();
    let mc = MonitorConfig::<12>::new(cylinders, Wheel::W36_1, 90_000).with_firing_order(&order);
    let mut dc = DetectorConfig::new(mc);
    dc.learn_cycles = 2;
    let profile = (data[1] & 1 == 1).then(|| Profile::identity(cylinders, 500));
    let Ok(mut d) = Detector::new(dc, profile) else { return };
    let mut t = 0u64;
    for chunk in data[2..].chunks_exact(9) {
        let x = u64::from_le_bytes(chunk[..8].try_into().unwrap());
        t = t.saturating_add(x % 5_000_000);
        let channel = match chunk[8] % 16 {
            0..=12 => Channel::Crank,
            13 => Channel::Cam,
            n => Channel::Ignition(n - 13),
        };
        let _ = d.handle(ToothEvent { time_ns: t, channel });
        if let Some(at) = d.poll_at() {
            let _ = d.handle_timeout(at);
        }
    }
    let (judged, flagged) = d.counts();
    assert!(judged.iter().zip(flagged).all(|(j, f)| f <= j));
});
