//! The thesis dynamics (the default) is bit for bit what it was before the torque-balance
//! dynamics was added: FNV-1a digests of the complete event and ground-truth streams of four
//! scenarios. The digests were recorded on the branch after checking, with a hash of the same
//! streams run on the code before the change (commit 858ba85), that the streams are equal.

use engine_sim::{CylinderFault, EngineConfig, FiringOrder, simulate};
use misfire::Wheel;

struct Fnv(u64);

impl Fnv {
    fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn digest(order: &str, rpm: f64, p: f64, rough: f64) -> (usize, u64) {
    let mut cfg = EngineConfig::new(FiringOrder::parse(order).unwrap(), Wheel::W36_1, rpm);
    cfg.set_fault(
        2,
        CylinderFault {
            misfire_probability: p,
            gain: 0.95,
        },
    );
    cfg.noise.rough_road = rough;
    cfg.ignition_advance_deg = Some(10.0);
    cfg.seed = 5;
    let out = simulate(&cfg, 40).unwrap();
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for e in &out.events {
        h.eat(&e.time_ns.to_le_bytes());
        h.eat(format!("{:?}", e.channel).as_bytes());
    }
    for c in &out.combustions {
        h.eat(&c.cycle.to_le_bytes());
        h.eat(&[c.cylinder, u8::from(c.misfire)]);
        h.eat(&c.tdc_time_ns.to_le_bytes());
        h.eat(&c.gain.to_bits().to_le_bytes());
    }
    (out.events.len(), h.0)
}

#[test]
fn thesis_dynamics_is_unchanged_bit_for_bit() {
    let got = [
        digest("1-3-4-2", 800.0, 0.0, 0.0),
        digest("1-3-4-2", 3000.0, 0.3, 0.2),
        digest("1-5-3-6-2-4", 2000.0, 1.0, 0.0),
        digest("1-2-3", 6000.0, 0.1, 0.1),
    ];
    let want: [(usize, u64); 4] = [
        (3004, 0x327c_39d1_770a_d080),
        (3004, 0xf299_c3bc_5696_80e6),
        (3089, 0xe0b0_58bd_fa55_88e2),
        (2969, 0x9d39_6d0a_8cda_de3b),
    ];
    assert_eq!(got, want);
}
