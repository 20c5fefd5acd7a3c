//! The verdict matrix's quick cases (`misfire_eval::matrix::cases(false)`): on all three
//! engine models (thesis, torque balance, torsional crank with the wheel on the nose or on
//! the flywheel), healthy and misfiring, six cylinders, a speed swing at 1000 rpm/s and load
//! steps, two dead cylinders, the torsional crank at 6500 rpm, the one verdict names exactly the
//! misfiring cylinders and the exit code follows it.
//! `cargo run --release -p misfire-eval --bin misfire-matrix full` runs the whole matrix of
//! docs/misfire-performance.md.

use misfire_eval::matrix::{cases, run_case, table};

#[test]
fn the_verdict_names_exactly_the_misfiring_cylinders_on_every_model() {
    let cases = cases(false);
    let out = misfire_eval::par::map(&cases, run_case).expect("every quick case simulates");
    println!("{}", table(&out));
    let wrong: Vec<String> = out
        .iter()
        .filter(|o| !o.verdict_right)
        .map(|o| format!("{}: {}", o.case.describe(), o.why))
        .collect();
    assert!(wrong.is_empty(), "wrong verdicts:\n{}", wrong.join("\n"));
    // Healthy engines, steady or not: every chain share within the tolerance. The speed swing
    // and the load steps of the torsional crank (nose wheel) move its per-cylinder response;
    // their profile is learned on a healthy log that swings (steps) too, and its speed and
    // load bands follow them.
    let share_misses: Vec<String> = out
        .iter()
        .filter(|o| o.case.faults.is_empty() && !o.pass)
        .map(|o| format!("{}: {}", o.case.describe(), o.why))
        .collect();
    assert!(
        share_misses.is_empty(),
        "healthy shares out of bounds:\n{}",
        share_misses.join("\n")
    );
}
