use misfire_eval::{run, scenarios};
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (rpm, load, p) = (args[0], args[1], args[2]);
    let cycles = args.get(3).copied().unwrap_or(500.0) as u64;
    let base = scenarios::goal_engine(rpm, load, 3);
    let prof = run::learn(&base, 200).unwrap();
    println!("profile {prof:?}");
    let cfg = scenarios::with_misfire(base, 3, p);
    let o = run::score(&cfg, prof, 200, cycles).unwrap();
    let (j, pos, tp, fp) = o.confusion();
    println!(
        "judged {j} pos {pos} tp {tp} fp {fp} unmatched {} susp {:.3} limiting {:?} diag {:?} dtc {:?} cusum {:?} windows {:?}",
        o.unmatched,
        o.suspended_share(),
        o.limiting,
        o.largest_diagonal,
        o.dtc,
        o.cusum_alarm_cycle,
        o.emission_windows
    );
    lag_profile(&o);
    let mut mis: Vec<i32> = o
        .events
        .iter()
        .filter(|e| e.truth)
        .map(|e| e.deviation_ppm)
        .collect();
    let mut ok: Vec<i32> = o
        .events
        .iter()
        .filter(|e| !e.truth)
        .map(|e| e.deviation_ppm)
        .collect();
    mis.sort();
    ok.sort();
    let q = |v: &Vec<i32>, f: f64| {
        if v.is_empty() {
            0
        } else {
            v[((v.len() - 1) as f64 * f) as usize]
        }
    };
    println!(
        "misfire dev q: {} {} {} {}",
        q(&mis, 0.0),
        q(&mis, 0.1),
        q(&mis, 0.5),
        q(&mis, 1.0)
    );
    println!(
        "healthy dev q: {} {} {} {} {} thr last {:?}",
        q(&ok, 0.0),
        q(&ok, 0.001),
        q(&ok, 0.5),
        q(&ok, 0.999),
        q(&ok, 1.0),
        o.events.last().map(|e| e.threshold_ppm)
    );
}
#[allow(dead_code)]
fn lag_profile(o: &misfire_eval::run::Outcome) {
    let ev = &o.events;
    let mut sums = [0f64; 6];
    let mut n = [0f64; 6];
    for (i, e) in ev.iter().enumerate() {
        if e.truth {
            for k in 0..6 {
                if let Some(x) = ev.get(i + k) {
                    sums[k] += x.deviation_ppm as f64;
                    n[k] += 1.0;
                }
            }
        }
    }
    println!(
        "mean dev at lag 0..5 after a misfire: {:?}",
        (0..6)
            .map(|k| (sums[k] / n[k].max(1.0)) as i64)
            .collect::<Vec<_>>()
    );
}
