use super::*;

/// The hard cases at idle and low speed.
pub(super) fn run(ctx: &mut Ctx) -> Result<(), String> {
    let cycles = match (ctx.quick, ctx.model) {
        (true, _) => 1020,
        (false, Model::Thesis) => 2040,
        (false, Model::TorqueBalance) => 1520,
    };
    let speeds: &[(f64, f64)] = match ctx.model {
        Model::Thesis => &[(800.0, 1.0), (2000.0, 1.0)],
        Model::TorqueBalance => &[(800.0, 0.2), (2000.0, 1.0), (4000.0, 1.0), (6000.0, 0.2)],
    };
    let model = ctx.model;
    let engines: Vec<(f64, f64, EngineConfig)> = speeds
        .iter()
        .map(|&(rpm, load)| {
            (
                rpm,
                load,
                goal_engine_on(model, run::GOAL_WHEEL, rpm, load, 51),
            )
        })
        .collect();
    let profiles = crate::par::map(&engines, |(_, _, base)| learned(base))?;
    let mut jobs: Vec<(
        f64,
        f64,
        Profile<4>,
        &'static str,
        EngineConfig,
        EcuInputs,
        bool,
    )> = Vec::new();
    for ((rpm, load, base), &p) in engines.iter().zip(&profiles) {
        let (rpm, load) = (*rpm, *load);
        let mut random = base.clone();
        for c in 1..=4 {
            random = with_misfire(random, c, 0.02);
        }
        let paired = with_misfire(with_misfire(base.clone(), 1, 0.04), 4, 0.04);
        let mut weak = base.clone();
        weak.set_fault(
            4,
            CylinderFault {
                misfire_probability: 0.0,
                gain: 0.9,
            },
        );
        let mut rough = base.clone();
        rough.noise.rough_road = 0.5;
        let rough_misfire = with_misfire(rough.clone(), 3, 0.04);
        let none = EcuInputs::default();
        let ecu = EcuInputs { rough_road: true };
        let cases: [(&'static str, EngineConfig, EcuInputs, bool); 8] = [
            ("random misfire, 2 % in every cylinder", random, none, false),
            (
                "paired cylinders 1 and 4 (360 deg apart), 4 % each",
                paired,
                none,
                false,
            ),
            (
                "weak cylinder 4 (90 % power), no misfire",
                weak,
                none,
                false,
            ),
            (
                "rough road (random load torque, sd 50 % of the mean indicated torque), healthy, crank signal only",
                rough.clone(),
                none,
                false,
            ),
            (
                "rough road, 4 % misfire in cylinder 3, crank signal only",
                rough_misfire.clone(),
                none,
                false,
            ),
            (
                "rough road, healthy, reported by the ECU (`set_rough_road`)",
                rough,
                ecu,
                false,
            ),
            (
                "rough road, 4 % misfire in cylinder 3, reported by the ECU",
                rough_misfire,
                ecu,
                false,
            ),
            (
                "glitch (one spurious crank edge) with 4 % misfire in cylinder 3",
                with_misfire(base.clone(), 3, 0.04),
                none,
                true,
            ),
        ];
        for (name, cfg, e, glitch) in cases {
            jobs.push((rpm, load, p, name, cfg, e, glitch));
        }
    }
    let rows = crate::par::map(&jobs, |(rpm, load, p, name, cfg, ecu, glitch)| {
        let o = run::score_ecu(
            cfg,
            *p,
            LEARN,
            cycles,
            |sim| {
                if *glitch {
                    // Electrical glitch: a spurious crank edge three quarters into the run.
                    let k = sim.events.len() * 3 / 4;
                    let t = (sim.events[k].time_ns + sim.events[k + 1].time_ns) / 2;
                    sim.events.insert(k + 1, ToothEvent::crank(t));
                }
            },
            *ecu,
        )?;
        Ok(case_row(*rpm, *load, name, &o))
    })?;
    let d = &mut ctx.doc;
    writeln!(d, "### 4. Hard cases ({cycles} cycles each)\n").ok();
    writeln!(
        d,
        "`flagged` = the classifier's immediate flags of judged events; `counted` = the \
         misfires the regulation windows counted (after the detector's one-cycle hold, which a \
         rough-road suspension withdraws, and with a continuous-misfire decision counting that \
         cylinder's events that lost speed); false = healthy combustions flagged / counted as \
         misfires; codes = the 1000-revolution windows that exceeded the emissions rate.\n"
    )
    .ok();
    writeln!(
        d,
        "| operating point | case | true misfires per cylinder | flagged per cylinder | false flagged | counted misfires (true / false) | suspended | codes | sync losses |"
    )
    .ok();
    writeln!(d, "|---|---|---|---|---|---|---|---|---|").ok();
    for r in rows {
        writeln!(d, "{r}").ok();
    }
    writeln!(d).ok();
    Ok(())
}

fn case_row(rpm: f64, load: f64, name: &str, o: &Outcome) -> String {
    let mut truth = [0u32; 4];
    let mut flagged = [0u32; 4];
    let mut fp = 0;
    for e in o.events.iter().filter(|e| !e.suspended) {
        let c = usize::from(e.cylinder) - 1;
        truth[c] += u32::from(e.truth);
        flagged[c] += u32::from(e.flagged);
        fp += u32::from(e.flagged && !e.truth);
    }
    let (_, _, ctp, cfp) = o.counted_confusion();
    let codes: Vec<String> = o
        .emission_windows
        .iter()
        .filter(|(_, ex)| *ex)
        .map(|(s, _)| {
            let mut v = Vec::new();
            if s.multiple {
                v.push("P0300".to_string());
            }
            for c in 1..=4u8 {
                if s.contains(MisfireCode::Cylinder(c)) {
                    v.push(MisfireCode::Cylinder(c).as_str().to_string());
                }
            }
            v.join("+")
        })
        .collect();
    let windows = o.emission_windows.len();
    format!(
        "| {} | {name} | {truth:?} | {flagged:?} | {fp} | {ctp} / {cfp} | {} | {} | {} |",
        speeds_label(rpm, load),
        pct(o.suspended_share()),
        if codes.is_empty() {
            format!("none ({windows} windows)")
        } else {
            format!("{} of {windows} windows: {}", codes.len(), codes.join(", "))
        },
        o.sync_losses
    )
}
