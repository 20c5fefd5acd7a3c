//! `misfire-matrix [quick|full]`: the verdict matrix ([`misfire_eval::matrix`]) as a markdown
//! table on standard output, with a pass count on the last line. `--filter TEXT` (or
//! `MATRIX_FILTER=TEXT`) keeps the cases whose description contains TEXT.

use clap::{Parser, ValueEnum};
use misfire_eval::matrix::{cases, run_case, table};

/// Which cases to run.
#[derive(Clone, Copy, Default, ValueEnum)]
enum Size {
    /// The short matrix (the test suite's).
    #[default]
    Quick,
    /// Every case (`docs/misfire-verdict-matrix.md`).
    Full,
    /// Profiles learned at one speed and used at another ([`misfire_eval::matrix::transfer_cases`]).
    Transfer,
}

/// The one verdict on every engine model over speed, load, wheels, timers, cylinder counts,
/// speed swings and load steps.
#[derive(Parser)]
#[command(name = "misfire-matrix")]
struct Args {
    /// Which cases to run.
    #[arg(value_enum, default_value_t = Size::Quick)]
    size: Size,
    /// Keep only the cases whose description contains this text (default: the
    /// `MATRIX_FILTER` environment variable).
    #[arg(long)]
    filter: Option<String>,
}

fn main() {
    let args = Args::parse();
    if matches!(args.size, Size::Transfer) {
        transfer();
        return;
    }
    let mut cases = cases(matches!(args.size, Size::Full));
    if let Some(f) = args.filter.or_else(|| std::env::var("MATRIX_FILTER").ok()) {
        cases.retain(|c| c.describe().contains(&f));
    }
    let all = misfire_eval::par::map(&cases, |c| Ok(run_case(c))).unwrap_or_else(|e| {
        eprintln!("misfire-matrix: {e}");
        std::process::exit(1)
    });
    let mut out = Vec::new();
    let mut not_run = Vec::new();
    for (c, r) in cases.iter().zip(all) {
        match r {
            Ok(o) => out.push(o),
            Err(e) => not_run.push(format!("- not run: {} ({e})", c.describe())),
        }
    }
    print!("{}", table(&out));
    for l in &not_run {
        println!("{l}");
    }
    let pass = out.iter().filter(|o| o.pass).count();
    println!("\n{pass} passed, {} failed", out.len() - pass);
}

/// The transfer grid: one row per case, the learning speed first.
fn transfer() {
    let cases = misfire_eval::matrix::transfer_cases();
    let all = misfire_eval::par::map(&cases, |c| Ok(misfire_eval::matrix::run_transfer_case(c)))
        .unwrap_or_else(|e| {
            eprintln!("misfire-matrix: {e}");
            std::process::exit(1)
        });
    println!(
        "| learned at | analysed | verdict | decided by | chain shares | result |\n|---|---|---|---|---|---|"
    );
    let (mut right, mut pass, mut n) = (0, 0, 0);
    for (t, r) in cases.iter().zip(all) {
        let Ok(o) = r else { continue };
        n += 1;
        right += usize::from(o.verdict_right);
        pass += usize::from(o.pass);
        let shares: Vec<String> = o.shares.iter().map(|s| format!("{s:.2}")).collect();
        println!(
            "| {} rpm | {} | {:?} | {} | {} | {} |",
            t.learned_on.rpm,
            t.used_on.describe(),
            o.suspects,
            o.decided_by.as_str(),
            shares.join(" "),
            if o.pass {
                "pass".to_string()
            } else {
                format!("FAIL: {}", o.why)
            }
        );
    }
    println!("\n{right} of {n} verdicts right; {pass} of {n} with the healthy shares in bound too");
}
