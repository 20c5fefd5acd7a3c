//! A profile learned at one speed and used at another (the mechanic who learns at idle, then
//! drives): the verdict names no healthy cylinder and still names a misfiring one. Each
//! correction of a profile is known only to its own standard error
//! (`misfire::Profile::correction_error_bound_ppm`), and outside the speeds it was learned
//! near its corrections are an extrapolation (`misfire::Profile::covers_speed`); the chain
//! and the continuous decision allow for both, and the classifier carries the profile's
//! spread to the run's speed. `cargo run --release -p misfire-eval --bin misfire-matrix
//! transfer` runs the whole grid of docs/misfire-verdict-matrix.md.

use misfire_eval::matrix::{Case, Model, TransferCase, run_transfer_case};

fn at(model: Model, rpm: f64, faults: &[(u8, f64)]) -> Case {
    let mut c = Case::new(model, rpm);
    if rpm < 1000.0 {
        c.load = 0.3;
    }
    c.cycles = 1500;
    c.faults = faults.to_vec();
    c
}

fn case(model: Model, learn_rpm: f64, used_rpm: f64, faults: &[(u8, f64)]) -> TransferCase {
    TransferCase {
        learned_on: at(model, learn_rpm, &[]),
        used_on: at(model, used_rpm, faults),
    }
}

#[test]
fn a_profile_learned_at_another_speed_names_exactly_the_misfiring_cylinders() {
    let cases = [
        // Healthy engines each of which named a cylinder before (by the chain or the
        // continuous decision's thesis view, on the profile's own error or on the torsional
        // crank's speed-dependent twist).
        case(Model::Thesis, 800.0, 2000.0, &[]),
        case(Model::Thesis, 800.0, 3000.0, &[]),
        case(Model::TorqueBalance, 800.0, 4000.0, &[]),
        case(Model::CrankNose, 800.0, 4000.0, &[]),
        case(Model::CrankNose, 2000.0, 4000.0, &[]),
        // Misfires still named: at 800 rpm with a profile learned at 2000 rpm (nothing was
        // judged before: the 2000 rpm spread put every event past the rough-road rule), and a
        // dead cylinder at 3000 rpm with a profile learned at idle.
        case(Model::TorqueBalance, 2000.0, 800.0, &[(2, 0.1)]),
        case(Model::Thesis, 800.0, 3000.0, &[(3, 1.0)]),
        case(Model::CrankFlywheel, 800.0, 3000.0, &[(2, 0.1)]),
    ];
    let out = misfire_eval::par::map(&cases, run_transfer_case).expect("every case simulates");
    let wrong: Vec<String> = cases
        .iter()
        .zip(&out)
        .filter(|(_, o)| !o.verdict_right)
        .map(|(t, o)| {
            format!(
                "learned at {} rpm, {}: {}",
                t.learned_on.rpm,
                t.used_on.describe(),
                o.why
            )
        })
        .collect();
    assert!(wrong.is_empty(), "wrong verdicts:\n{}", wrong.join("\n"));
}
