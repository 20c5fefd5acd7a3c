//! Connect time (open to the first decoded `01 00`) and live-data refresh rate (decoded
//! PIDs per second, 6 PIDs) through the virtual dongle with the serial byte time of 38400
//! baud, for CAN 11/500 and ISO 9141-2: with every ELM327 speed-up on, with each one off,
//! with all off, and next to the limit the bus timing allows.
//!
//! Everything runs on the simulated car's virtual clock (serial bytes, CAN frames, K-line
//! bytes and ECU response times pass exactly, at no wall-time cost), so the times
//! criterion reports are *virtual* seconds: what a mechanic would wait on a car behaving
//! like the simulated one. The "bus limit" is measured on the bare simulated bus: on CAN
//! the time from the request frame to the end of the last response frame (a tester that
//! knows how many ECUs answer, and sends flow control at once); on ISO 9141-2 the same
//! plus the P3min (55 ms) the next request must wait, after a 5-baud init for the connect
//! time. The table also has obdkit's own stacks on the same simulated buses without an
//! adapter (`devices::sim`: the ISO-TP tester with and without the early end of a request
//! once every expected ECU answered, the K-line tester). Run: `cargo bench -p backends
//! --bench adapters` (the table comes first; `-- summary` prints only the table).

use std::time::Duration as StdDuration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use devices::emulator::sim_ports::{SharedBuses, SimKLinePort};
use devices::emulator::virtual_serial::virtual_elm327;
use ecu_sim::can_bus::SimCan;
use ecu_sim::kline_bus::SimKLine;
use ecu_sim::{Clock, Protocol, Scenario, SimVehicle};
use elm327::host::Config;
use obd_service::{Client, EcuId, Transport};
use obd_wire::{CanFrame, CanId, Duration};

const BAUD: u32 = 38_400;
/// The serial rate of the fast row: 500 kbaud (`AT BRD 08`).
const FAST_BAUD: u32 = 500_000;
const PIDS: [u8; 6] = [0x0C, 0x0D, 0x05, 0x04, 0x11, 0x0F];
const SEED: u64 = 11;
const PROTOCOLS: [(Protocol, &str); 2] = [
    (Protocol::Can11_500, "can11-500"),
    (Protocol::Iso9141_2, "iso9141"),
];
/// ISO 9141-2 §5.3.2 P3min: bus idle after a response before the next request.
const P3_MIN: Duration = Duration::from_millis(55);
/// P4min, the tester's least inter-byte time (ISO 9141-2 §5.3.2).
const P4_MIN: Duration = Duration::from_millis(5);
/// One byte at 10400 baud, 8N1.
const BYTE_10400: Duration = Duration(962);

fn variants() -> Vec<(&'static str, Config)> {
    let all = Config::default();
    vec![
        ("all speed-ups", all),
        (
            "no count suffix",
            Config {
                count_suffix: false,
                tune_timeout: false,
                ..all
            },
        ),
        (
            "no tuned ST",
            Config {
                tune_timeout: false,
                ..all
            },
        ),
        (
            "no multi-PID",
            Config {
                multi_pid: false,
                ..all
            },
        ),
        (
            "no bare-CR repeat",
            Config {
                repeat: false,
                ..all
            },
        ),
        (
            "no adaptive timing",
            Config {
                adaptive: Some(0),
                ..all
            },
        ),
        ("all off", Config::plain()),
    ]
}

fn std(d: Duration) -> StdDuration {
    StdDuration::from_micros(d.as_micros())
}

/// Virtual time from a fresh adapter (`ATZ`) to the first decoded `01 00`.
fn elm_connect(p: Protocol, cfg: Config) -> Duration {
    let (mut elm, clock) = virtual_elm327(p, Scenario::Healthy, SEED, BAUD, cfg);
    let t0 = clock.now();
    let r = Transport::request(&mut elm, &[0x01, 0x00]).expect("01 00");
    assert!(
        r.iter()
            .any(|m| m.data.len() == 6 && m.data[..2] == [0x41, 0x00])
    );
    clock.now() - t0
}

/// Decoded engine values of one 6-PID refresh (a refresh that fails counts 0).
///
/// Two artefacts make values go missing, and are counted as missing: on ISO 9141-2 the
/// simulated engine and transmission sometimes answer PID 0D at the same instant and
/// collide on the line (`ecu-sim`); on CAN the `elm327` driver discards the
/// transmission's multi-PID answer (it starts with PID 0D, not the first PID asked for)
/// and so learns a response count of 1, after which a late transmission frame can be
/// taken as the whole answer to the next request.
fn engine_values(c: &mut Client<impl Transport>) -> usize {
    match c.read_pids(&PIDS) {
        Ok(r) => r
            .iter()
            .filter(|x| {
                matches!(
                    x.ecu,
                    EcuId::Can(CanId::Standard(0x7E8)) | EcuId::KLine(0x10)
                )
            })
            .count(),
        Err(_) => 0,
    }
}

/// Virtual time of `rounds` 6-PID refreshes on an initialised adapter, and the values
/// decoded.
fn elm_live(p: Protocol, cfg: Config, rounds: u64) -> (Duration, usize) {
    elm_live_at(p, cfg, rounds, BAUD)
}

/// [`elm_live`] with the serial link at `baud` (the rate `AT BRD` raises a USB adapter to).
fn elm_live_at(p: Protocol, cfg: Config, rounds: u64, baud: u32) -> (Duration, usize) {
    let (mut elm, clock) = virtual_elm327(p, Scenario::Healthy, SEED, baud, cfg);
    elm.init().expect("init");
    let mut client = Client::new(&mut elm);
    let t0 = clock.now();
    let n = (0..rounds).map(|_| engine_values(&mut client)).sum();
    (clock.now() - t0, n)
}

/// obdkit's own stack on the simulated bus (no adapter): virtual time of `rounds` 6-PID
/// refreshes after a first one (the connect: on K-line the initialisation; on CAN the
/// request whose answers teach the transport who answers), and the values decoded. `early`:
/// a CAN request ends once every expected ECU answered (else P2CAN after the last frame).
fn direct_live(p: Protocol, early: bool, rounds: u64) -> (Duration, usize) {
    let mut t = devices::sim::open_sim(p, Scenario::Healthy, SEED, false);
    if let devices::sim::SimTransport::Can(c) = &mut t {
        c.set_early_finish(early);
    }
    let clock = t.clock();
    let mut client = Client::new(&mut t);
    let _ = engine_values(&mut client);
    let t0 = clock.now();
    let n = (0..rounds).map(|_| engine_values(&mut client)).sum();
    (clock.now() - t0, n)
}

/// CAN: one request on the bare bus; time from the request to the end of the last
/// response frame (flow control sent as soon as a first frame ends).
fn can_exchange(can: &mut SimCan, req: &[u8]) -> Duration {
    let mut data = [0u8; 8];
    data[0] = req.len() as u8;
    data[1..=req.len()].copy_from_slice(req);
    let t0 = can.clock().now();
    can.send(CanFrame::new(CanId::Standard(0x7DF), &data).unwrap())
        .unwrap();
    let mut last = t0;
    while let Some(r) = can.recv(last + Duration::from_millis(60)) {
        last = r.at;
        if r.frame.data().first().is_some_and(|p| p >> 4 == 1) {
            let fc_id = CanId::Standard(r.frame.id().raw() as u16 - 8);
            can.send(CanFrame::new(fc_id, &[0x30, 0, 0, 0, 0, 0, 0, 0]).unwrap())
                .unwrap();
        }
    }
    last - t0
}

/// K-line: one request on the bare line, started P3min after the last ECU byte, its bytes
/// P4min apart (ISO 9141-2 §5.3.2: the tester's inter-byte time is 5-20 ms); time from the
/// request to the end of the last answer, plus the P3min before the next.
fn kline_exchange(k: &mut SimKLine, req: &[u8], last_end: &mut obd_wire::Instant) -> Duration {
    let clock = k.clock().clone();
    clock.wait_until(*last_end + P3_MIN);
    let mut m = vec![0x68, 0x6A, 0xF1];
    m.extend_from_slice(req);
    m.push(m.iter().fold(0u8, |a, b| a.wrapping_add(*b)));
    let t0 = clock.now();
    for (i, b) in m.iter().enumerate() {
        if i > 0 {
            clock.wait_until(clock.now() + BYTE_10400 + P4_MIN);
        }
        k.write(&[*b]);
    }
    let mut last = t0;
    while let Some(b) = k.read(clock.now().max(last) + Duration::from_millis(60)) {
        last = b.at;
    }
    *last_end = last;
    last - t0 + P3_MIN
}

fn bus(p: Protocol) -> (SimCan, SimKLine) {
    SimVehicle::new(p, Scenario::Healthy, SEED).into_buses()
}

/// The car's buses after the ISO 9141-2 5-baud init as the dongle performs it (its K-line
/// bus on the `obd_kline` tester core, through the simulated line), and when it started.
fn five_baud_init(p: Protocol) -> (SharedBuses, obd_wire::Instant) {
    let (buses, clock) = SharedBuses::new(SimVehicle::new(p, Scenario::Healthy, SEED));
    let t0 = clock.now();
    let mut kline = dongle::KLineObdBus::new(SimKLinePort::new(buses.clone(), clock));
    dongle::sim::kline_drive::run_init(&mut kline, elm327::Protocol::Iso9141).expect("5-baud init");
    (buses, t0)
}

/// Bus-limit connect time: CAN one `01 00` exchange; ISO 9141-2 5-baud init + one.
fn limit_connect(p: Protocol) -> Duration {
    if p.is_can() {
        let (mut can, _) = bus(p);
        can.set_tester_bitrate(500_000);
        return can_exchange(&mut can, &[0x01, 0x00]);
    }
    let (buses, t0) = five_baud_init(p);
    let k = &mut buses.lock().kline;
    let mut last = k.clock().now();
    let _ = kline_exchange(k, &[0x01, 0x00], &mut last);
    last - t0
}

/// Bus-limit time of `rounds` 6-PID refreshes (CAN: one request with 6 PIDs; K-line:
/// one request per PID, as SAE J1979 allows only one there).
fn limit_live(p: Protocol, rounds: u64) -> Duration {
    let mut total = Duration::ZERO;
    if p.is_can() {
        let (mut can, _) = bus(p);
        can.set_tester_bitrate(500_000);
        let mut req = vec![0x01];
        req.extend_from_slice(&PIDS);
        for _ in 0..rounds {
            total = total + can_exchange(&mut can, &req);
        }
    } else {
        let (buses, _) = five_baud_init(p);
        let k = &mut buses.lock().kline;
        let mut last = k.clock().now();
        for _ in 0..rounds {
            for pid in PIDS {
                total = total + kline_exchange(k, &[0x01, pid], &mut last);
            }
        }
    }
    total
}

fn configure(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(StdDuration::from_millis(1))
        .measurement_time(StdDuration::from_secs(1));
}

fn bench_connect(c: &mut Criterion) {
    for (p, name) in PROTOCOLS {
        let mut g = c.benchmark_group(format!("connect/{name}"));
        configure(&mut g);
        g.bench_function("bus limit", |b| {
            b.iter_custom(|n| (0..n).map(|_| std(limit_connect(p))).sum())
        });
        for (v, cfg) in variants() {
            g.bench_function(format!("elm327 {v}"), |b| {
                b.iter_custom(|n| (0..n).map(|_| std(elm_connect(p, cfg))).sum())
            });
        }
        g.finish();
    }
}

fn bench_live(c: &mut Criterion) {
    for (p, name) in PROTOCOLS {
        let mut g = c.benchmark_group(format!("live6/{name}"));
        configure(&mut g);
        g.throughput(Throughput::Elements(PIDS.len() as u64));
        g.bench_function("bus limit", |b| b.iter_custom(|n| std(limit_live(p, n))));
        for (v, cfg) in variants() {
            g.bench_function(format!("elm327 {v}"), |b| {
                b.iter_custom(|n| std(elm_live(p, cfg, n).0))
            });
        }
        g.finish();
    }
}

/// The same figures as one table, with the ratio of each variant to all speed-ups on.
fn summary(_c: &mut Criterion) {
    const ROUNDS: u64 = 40;
    let rate = |(d, n): (Duration, usize)| n as f64 / (d.as_micros() as f64 / 1e6);
    let ms = |d: Duration| d.as_micros() as f64 / 1e3;
    println!("\nvirtual dongle at {BAUD} baud, virtual time; ratios against all speed-ups on");
    for (p, _) in PROTOCOLS {
        println!("  {}:", p.description());
        let lc = limit_connect(p);
        let ll = rate((limit_live(p, ROUNDS), ROUNDS as usize * PIDS.len()));
        println!(
            "    {:<28} connect {:>8.1} ms           live {:>6.1} PIDs/s",
            "bus limit",
            ms(lc),
            ll
        );
        let base_c = ms(elm_connect(p, Config::default()));
        let base_l = rate(elm_live(p, Config::default(), ROUNDS));
        for (v, cfg) in variants() {
            let c = ms(elm_connect(p, cfg));
            let l = rate(elm_live(p, cfg, ROUNDS));
            println!(
                "    {:<28} connect {:>8.1} ms ({:>4.2}x)   live {:>6.1} PIDs/s ({:>4.2}x, {:>3.0}% of limit)",
                format!("elm327 {v}"),
                c,
                c / base_c,
                l,
                l / base_l,
                100.0 * l / ll
            );
        }
        // The serial link's share: the same driver and dongle with the link at 500 kbaud
        // (`AT BRD 08`, as `backends::serial::raise_baud` sets it for the misfire tap).
        let fast = rate(elm_live_at(p, Config::default(), ROUNDS, FAST_BAUD));
        println!(
            "    {:<28}                             live {:>6.1} PIDs/s ({:>4.2}x, {:>3.0}% of limit)",
            format!("elm327 all, {} kbaud", FAST_BAUD / 1000),
            fast,
            fast / base_l,
            100.0 * fast / ll
        );
        let stacks: &[(&str, bool)] = if p.is_can() {
            &[
                ("obdkit ISO-TP, early end", true),
                ("obdkit ISO-TP, full P2CAN", false),
            ]
        } else {
            &[("obdkit K-line tester", true)]
        };
        let base_d = rate(direct_live(p, true, ROUNDS));
        for (v, early) in stacks {
            let l = rate(direct_live(p, *early, ROUNDS));
            println!(
                "    {:<28}                             live {:>6.1} PIDs/s ({:>4.2}x, {:>3.0}% of limit)",
                v,
                l,
                l / base_d,
                100.0 * l / ll
            );
        }
    }
}

criterion_group! {
    name = benches;
    // Virtual times are deterministic: every sample is the same, which criterion's
    // density plots cannot draw.
    config = Criterion::default().without_plots();
    targets = summary, bench_connect, bench_live
}
criterion_main!(benches);
