//! `misfire-matrix [quick|full] [SHIFT_DEG]`: the verdict matrix ([`misfire_eval::matrix`])
//! as a markdown table on standard output, with a pass count on the last line.

use misfire_eval::matrix::{Case, Model, run_case, table};

fn cases(preset: &str) -> Vec<Case> {
    let mut v = Vec::new();
    let models = [
        Model::Thesis,
        Model::TorqueBalance,
        Model::CrankNose,
        Model::CrankFlywheel,
    ];
    let speeds: &[f64] = if preset == "full" {
        &[800.0, 2000.0, 3000.0, 4000.0, 5000.0, 6500.0]
    } else {
        &[800.0, 3000.0, 5000.0]
    };
    for &m in &models {
        for &rpm in speeds {
            let h = Case::new(m, rpm);
            v.push(h.clone());
            v.push(Case {
                faults: vec![(3, 1.0)],
                ..h.clone()
            });
            v.push(Case {
                faults: vec![(2, 0.1)],
                ..h.clone()
            });
            v.push(Case {
                faults: vec![(3, 0.04)],
                ..h.clone()
            });
        }
    }
    v
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("quick", String::as_str);
    let mut cases = cases(preset);
    if let Some(shift) = args.get(2).and_then(|s| s.parse::<f64>().ok()) {
        for c in &mut cases {
            c.window_shift_deg = Some(shift);
        }
    }
    let all = misfire_eval::par::map(&cases, |c| Ok(run_case(c))).unwrap_or_else(|e| {
        eprintln!("misfire-matrix: {e}");
        std::process::exit(1)
    });
    let mut out = Vec::new();
    for (c, r) in cases.iter().zip(all) {
        match r {
            Ok(o) => out.push(o),
            Err(e) => println!("not run: {} ({e})", c.describe()),
        }
    }
    print!("{}", table(&out));
    let pass = out.iter().filter(|o| o.pass).count();
    println!("\n{pass} passed, {} failed", out.len() - pass);
}
