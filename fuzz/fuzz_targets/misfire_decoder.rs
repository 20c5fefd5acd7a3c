//! Fuzz the monitor core (tooth decoder, phase, windows, Markov counters) with arbitrary
//! event streams: the first bytes choose the wheel and engine, then every 9 bytes are one
//! event (8 bytes of time step or absolute time, 1 byte of channel).
#![no_main]

use libfuzzer_sys::fuzz_target;
use misfire::{Channel, Monitor, MonitorConfig, ToothEvent, Wheel};

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let wheel = match data[0] % 4 {
        0 => Wheel::W36_1,
        1 => Wheel::W60_2,
        2 => Wheel::THESIS_12_PLUS_1,
        _ => Wheel::MissingTooth {
            positions: 4 + u16::from(data[1] % 100),
            missing: 1,
        },
    };
    let cylinders = 1 + data[2] % 12;
    let order: Vec<u8> = (1..=cylinders).collect();
    let cfg = MonitorConfig::<12>::new(cylinders, wheel, u32::from(data[3]) * 2_000)
        .with_firing_order(&order);
    let Ok(mut m) = Monitor::new(cfg) else { return };
    let mut t = 0u64;
    for chunk in data[4..].chunks_exact(9) {
        let x = u64::from_le_bytes(chunk[..8].try_into().unwrap());
        t = if x >> 63 == 1 {
            x
        } else {
            t.saturating_add(x % 10_000_000)
        };
        let channel = match chunk[8] % 16 {
            0..=12 => Channel::Crank,
            13 => Channel::Cam,
            n => Channel::Ignition(n - 13),
        };
        let _ = m.handle(ToothEvent {
            time_ns: t,
            channel,
        });
        if let Some(at) = m.poll_at() {
            let _ = m.handle_timeout(at);
        }
    }
    let total: u32 = m.markov().state_counts().iter().sum();
    assert_eq!(total, m.markov().cycles());
});
