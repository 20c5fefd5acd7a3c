//! Initialisation: the ISO 9141-2 5-baud address and W1-W4 times, the key bytes, and the
//! ISO 14230-2 fast init (TiniL, TWuP, StartCommunication).

use super::*;

/// ISO 9141-2 §5.2.2 / §5.3.1 W5 and the 5-baud address: after 300 ms of idle the tester
/// sends 0x33 as start bit, 8 data bits LSB first and stop bit, 200 ms each.
#[test]
fn iso9141_w5_and_5baud_address_0x33_bit_timing() {
    let mut sim = Sim::one(Protocol::Iso9141);
    sim.connect(InitMode::FiveBaud);
    let drives: Vec<(Instant, LineLevel, Duration)> = sim
        .actions()
        .filter_map(|(at, party, a)| match (party, a) {
            (Party::Tester, LineAction::Drive { level, duration }) => Some((at, level, duration)),
            _ => None,
        })
        .collect();
    // 0x33 = 0b0011_0011: start 0, data 1 1 0 0 1 1 0 0, stop 1.
    use LineLevel::{High, Low};
    assert_eq!(
        drives,
        vec![
            (at_ms(300), Low, ms(200)),
            (at_ms(500), High, ms(400)),
            (at_ms(900), Low, ms(400)),
            (at_ms(1300), High, ms(400)),
            (at_ms(1700), Low, ms(400)),
            (at_ms(2100), High, ms(200)),
        ]
    );
    assert!(sim.trace.iter().any(|t| matches!(
        t,
        Trace::Action { at, party: Party::Tester, action: LineAction::Release } if *at == at_ms(2300)
    )));
}

/// ISO 9141-2 §5.3.1 W1-W4: sync 0x55 at W1 after the address, key bytes at W2 / W3,
/// the tester's inverted KB2 at W4, the ECU's inverted address 0xCC at W4; key bytes
/// 08 08 select ISO 9141-2 (§5.2.4).
#[test]
fn iso9141_5baud_init_w1_w2_w3_w4_exact() {
    let mut sim = Sim::one(Protocol::Iso9141);
    let connected = sim.connect(InitMode::FiveBaud);
    let s = sim.sends();
    let addr_end = at_ms(2300);
    let et = EcuTiming::default();
    let tt = TesterTiming::default();
    assert_eq!(s[0], (addr_end + et.w1, Party::Ecu(0), 0x55), "W1");
    assert_eq!(s[1], (end(s[0].0) + et.w2, Party::Ecu(0), 0x08), "W2");
    assert_eq!(s[2], (end(s[1].0) + et.w3, Party::Ecu(0), 0x08), "W3");
    assert_eq!(
        s[3],
        (end(s[2].0) + tt.w4, Party::Tester, 0xF7),
        "W4 tester"
    );
    assert_eq!(s[4], (end(s[3].0) + et.w4, Party::Ecu(0), 0xCC), "W4 ECU");
    assert_eq!(connected, end(s[4].0));
    // Every W choice is inside the ISO 9141-2 §5.3.1 window.
    for (w, lo, hi) in [
        (s[0].0 - addr_end, W1_MIN, W1_MAX),
        (s[1].0 - end(s[0].0), W2_MIN, W2_MAX),
        (s[2].0 - end(s[1].0), W3_MIN, W3_MAX),
        (s[3].0 - end(s[2].0), W4_MIN, W4_MAX),
        (s[4].0 - end(s[3].0), W4_MIN, W4_MAX),
    ] {
        assert!(w >= lo && w <= hi, "{w:?} outside {lo:?}..={hi:?}");
    }
    assert_eq!(
        sim.tester_events()[0].1,
        Event::Connected {
            protocol: Protocol::Iso9141,
            key_bytes: [0x08, 0x08]
        }
    );
    assert!(sim.line.ecu(0).unwrap().in_session());
}

/// ISO 9141-2 §5.2.4: key bytes 94 94 also select ISO 9141-2.
#[test]
fn iso9141_key_bytes_94_94() {
    let mut cfg = EcuConfig::new(Protocol::Iso9141, ENGINE);
    cfg.key_bytes = [0x94, 0x94];
    let mut sim = Sim::new(Tester::default(), &[cfg]);
    sim.connect(InitMode::FiveBaud);
    assert_eq!(
        sim.tester_events()[0].1,
        Event::Connected {
            protocol: Protocol::Iso9141,
            key_bytes: [0x94, 0x94]
        }
    );
    assert!(
        sim.sends()
            .iter()
            .any(|&(_, p, b)| p == Party::Tester && b == 0x6B)
    );
}

/// ISO 14230-4 §5.1: 5-baud init answered with key bytes xx 8F selects ISO 14230-4
/// (E9 8F, 6B 8F, 6D 8F, EF 8F); the tester sends inverted KB2 0x70.
#[test]
fn kwp_5baud_key_bytes_8f() {
    for kb1 in [0xE9, 0x6B, 0x6D, 0xEF] {
        let mut cfg = EcuConfig::new(Protocol::Kwp5Baud, ENGINE);
        cfg.key_bytes = [kb1, 0x8F];
        let mut sim = Sim::new(Tester::default(), &[cfg]);
        sim.connect(InitMode::FiveBaud);
        assert_eq!(
            sim.tester_events()[0].1,
            Event::Connected {
                protocol: Protocol::Kwp5Baud,
                key_bytes: [kb1, 0x8F]
            }
        );
        assert_eq!(sim.sends()[3], (sim.sends()[3].0, Party::Tester, 0x70));
        // After a 5-baud init with xx 8F the messages use ISO 14230-4 headers.
        sim.clear();
        sim.request(&[0x01, 0x00]);
        sim.run_for(Duration::from_secs(1));
        let req: Vec<u8> = sim
            .sends()
            .iter()
            .filter(|x| x.1 == Party::Tester)
            .map(|x| x.2)
            .collect();
        assert_eq!(req, [0xC2, 0x33, 0xF1, 0x01, 0x00, 0xE7]);
        assert_eq!(sim.responses()[0].1, ENGINE);
        assert_eq!(sim.responses()[0].2, pid_0100(ENGINE));
    }
}

/// ISO 14230-2 §5.2.4.2: fast init is T_iniL 25 ms low, T_WuP 50 ms in all, then
/// StartCommunication `C1 33 F1 81 66` paced at P4, answered `83 F1 10 C1 E9 8F` after P2.
#[test]
fn kwp_fast_init_tinil_twup_and_start_communication() {
    let mut sim = Sim::one(Protocol::KwpFast);
    let connected = sim.connect(InitMode::Fast);
    use LineLevel::{High, Low};
    let drives: Vec<(Instant, LineAction)> = sim
        .actions()
        .filter(|&(_, party, a)| {
            party == Party::Tester && matches!(a, LineAction::Drive { .. } | LineAction::Release)
        })
        .map(|(at, _, a)| (at, a))
        .collect();
    assert_eq!(
        drives[1..],
        [
            (
                at_ms(300),
                LineAction::Drive {
                    level: Low,
                    duration: T_INIL
                }
            ),
            (
                at_ms(325),
                LineAction::Drive {
                    level: High,
                    duration: ms(25)
                }
            ),
            (at_ms(350), LineAction::Release),
        ]
    );
    let s = sim.sends();
    let tester: Vec<_> = s.iter().filter(|x| x.1 == Party::Tester).collect();
    assert_eq!(
        tester.iter().map(|x| x.2).collect::<Vec<_>>(),
        [0xC1, 0x33, 0xF1, 0x81, 0x66]
    );
    assert_eq!(tester[0].0, at_ms(300) + T_WUP, "first byte at T_WuP");
    for w in tester.windows(2) {
        assert_eq!(w[1].0, end(w[0].0) + TesterTiming::default().p4, "P4");
    }
    let ecu: Vec<_> = s.iter().filter(|x| x.1 == Party::Ecu(0)).collect();
    assert_eq!(
        ecu.iter().map(|x| x.2).collect::<Vec<_>>(),
        [0x83, 0xF1, 0x10, 0xC1, 0xE9, 0x8F, 0xBD]
    );
    assert_eq!(ecu[0].0, end(tester[4].0) + EcuTiming::default().p2, "P2");
    for w in ecu.windows(2) {
        assert_eq!(w[1].0, end(w[0].0) + EcuTiming::default().p1, "P1");
    }
    assert_eq!(connected, end(ecu[6].0));
    assert_eq!(
        sim.tester_events()[0].1,
        Event::Connected {
            protocol: Protocol::KwpFast,
            key_bytes: [0xE9, 0x8F]
        }
    );
}
