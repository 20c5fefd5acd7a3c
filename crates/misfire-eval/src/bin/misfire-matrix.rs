//! `misfire-matrix [quick|full]`: the verdict matrix ([`misfire_eval::matrix`]) as a markdown
//! table on standard output, with a pass count on the last line. `MATRIX_FILTER=TEXT` keeps
//! the cases whose description contains TEXT.

use misfire_eval::matrix::{cases, run_case, table};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let full = args.get(1).is_some_and(|a| a == "full");
    let mut cases = cases(full);
    if let Ok(f) = std::env::var("MATRIX_FILTER") {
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
