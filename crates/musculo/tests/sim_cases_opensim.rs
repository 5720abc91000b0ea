//! The simulator against OpenSim 4.6 over the seeded fixture family of `tools/opensim_forward.py cases`
//! (`tests/fixtures/forward/cases/`): 300-ms runs from imitation frames of every gait phase and from states
//! of trained-policy episodes, random excitations per control step. Tolerances of issue 14: every
//! rotational coordinate ≤ 1° RMS, pelvis translations ≤ 5 mm RMS, per-foot horizontal and vertical GRF
//! impulse within 5 % of m·g·T.
//!
//! OpenSim 4.6 runs Simbody's contact loop, which drops the remaining spheres of a foot when one
//! penetrating sphere separates fast ([`ContactModel::Simbody`]). So `simbody` must match every case;
//! the default `per-sphere` law must match every case in which that drop never changes a force (the
//! simulator reports it in `SimData::simbody_contact_differs`).
//!
//! `cargo test --release -p musculo --test sim_cases_opensim -- --ignored --nocapture` prints the
//! per-case table of `docs/simulator_fidelity.md` (default, 10 and 40 substeps).

mod common;

use common::{Table, shared, thesis_model};
use musculo::sim::{ContactModel, InitialState, Sim, SimConfig, StepStatus};

const DIR: &str = "tests/fixtures/forward/cases";
const DEG: f64 = std::f64::consts::PI / 180.0;
const STEPS: usize = 30;
const DT: f64 = 0.01;

/// One case's errors against OpenSim.
#[derive(Debug, Clone)]
struct CaseErrors {
    /// Worst rotational RMS (rad) and its coordinate.
    rotation: (f64, String),
    /// Worst pelvis translation RMS (m).
    translation: f64,
    /// Worst per-foot, per-axis GRF impulse difference over m·g·T.
    impulse: f64,
    /// Force evaluations (substeps included) in which the two contact models differ.
    differs: u64,
}

fn case_names() -> Vec<String> {
    let mut reader = csv::Reader::from_path(common::repo().join(DIR).join("cases.csv"))
        .expect("tests/fixtures/forward/cases/cases.csv (tools/opensim_forward.py cases)");
    let header = reader.headers().expect("header").clone();
    let column = header
        .iter()
        .position(|h| h == "case")
        .expect("`case` column");
    reader
        .records()
        .map(|r| r.expect("row")[column].to_string())
        .collect()
}

fn run_case(case: &str, config: SimConfig) -> CaseErrors {
    let fixture = Table::read(&format!("{DIR}/{case}.csv"));
    let controls = Table::read(&format!("{DIR}/{case}_controls.csv"));
    let model = shared(thesis_model());
    let mut sim = Sim::new(model.clone(), config).expect("simulator builds");
    let init = InitialState {
        coordinates: model
            .coordinates
            .iter()
            .map(|c| fixture.get(0, &c.name))
            .collect(),
        speeds: model
            .coordinates
            .iter()
            .map(|c| fixture.get(0, &format!("{}_speed", c.name)))
            .collect(),
    };
    sim.reset(&init).expect("reset");
    let names = sim.plan().control_names().to_vec();
    let feet = sim.plan().feet.clone();
    let foot = |name: &str| feet.iter().position(|f| f == name).expect("foot");
    let sides = [(foot("foot_r"), "r"), (foot("foot_l"), "l")];
    // Trapezoidal impulses per foot and axis (x, z horizontal; y vertical), ours and OpenSim's.
    let mut ours = [[0.0; 3]; 2];
    let mut theirs = [[0.0; 3]; 2];
    let mut accumulate = |sim: &Sim, k: usize, weight: f64| {
        for (s, &(f, side)) in sides.iter().enumerate() {
            let force = sim.data().feet[f].force;
            for (j, axis) in ["x", "y", "z"].into_iter().enumerate() {
                ours[s][j] += weight * force[j];
                theirs[s][j] += weight * fixture.get(k, &format!("grf_{side}_{axis}"));
            }
        }
    };
    accumulate(&sim, 0, 0.5 * DT);
    let mut squared = vec![0.0; model.coordinates.len()];
    let evaluations_before = sim.data().simbody_contact_differences;
    for k in 0..STEPS {
        let u: Vec<f64> = names.iter().map(|n| controls.get(k, n)).collect();
        let status = sim.step(&u).expect("step");
        assert_eq!(
            status,
            StepStatus::Ok,
            "{case}: non-finite state at step {k}"
        );
        for (c, coordinate) in model.coordinates.iter().enumerate() {
            squared[c] += (sim.data().q[c] - fixture.get(k + 1, &coordinate.name)).powi(2);
        }
        accumulate(&sim, k + 1, if k + 1 == STEPS { 0.5 * DT } else { DT });
    }
    let mut rotation = (0.0, String::new());
    let mut translation: f64 = 0.0;
    for (c, coordinate) in model.coordinates.iter().enumerate() {
        let rms = (squared[c] / STEPS as f64).sqrt();
        if coordinate.name.starts_with("pelvis_t") {
            translation = translation.max(rms);
        } else if rms > rotation.0 {
            rotation = (rms, coordinate.name.clone());
        }
    }
    let differs = sim.data().simbody_contact_differences - evaluations_before;
    let mg_t = model.total_mass() * 9.80665 * STEPS as f64 * DT;
    let impulse = (0..2)
        .flat_map(|s| (0..3).map(move |j| (s, j)))
        .map(|(s, j)| (ours[s][j] - theirs[s][j]).abs() / mg_t)
        .fold(0.0, f64::max);
    CaseErrors {
        rotation,
        translation,
        impulse,
        differs,
    }
}

fn within_tolerance(e: &CaseErrors) -> bool {
    e.rotation.0 <= 1.0 * DEG && e.translation <= 5e-3 && e.impulse <= 0.05
}

fn describe(case: &str, e: &CaseErrors) -> String {
    format!(
        "{case}: rotation {:.3}° ({}), translation {:.2} mm, impulse {:.2} % of m·g·T, contact models differ in {} evaluations",
        e.rotation.0 / DEG,
        e.rotation.1,
        e.translation * 1e3,
        e.impulse * 100.0,
        e.differs
    )
}

/// Simbody's contact loop at the default step matches OpenSim in every case.
#[test]
fn simbody_contact_matches_opensim_in_every_case() {
    let cases = case_names();
    assert!(cases.len() >= 20, "the family has {} cases", cases.len());
    let config = SimConfig {
        contact: ContactModel::Simbody,
        ..common::default_config()
    };
    let mut failures = Vec::new();
    for case in &cases {
        let e = run_case(case, config);
        println!("simbody {}", describe(case, &e));
        if !within_tolerance(&e) {
            failures.push(describe(case, &e));
        }
    }
    assert!(
        failures.is_empty(),
        "outside tolerance:\n{}",
        failures.join("\n")
    );
}

/// The default per-sphere contact at the default step matches OpenSim wherever the two contact models
/// never differ along OpenSim's trajectory (the `simbody` run, which matches it).
#[test]
fn per_sphere_contact_matches_opensim_where_no_sphere_separates_fast() {
    let cases = case_names();
    let mut compared = 0;
    let mut failures = Vec::new();
    let simbody = SimConfig {
        contact: ContactModel::Simbody,
        ..common::default_config()
    };
    for case in &cases {
        let e = run_case(case, common::default_config());
        let along_opensim = run_case(case, simbody);
        println!("per-sphere {}", describe(case, &e));
        if along_opensim.differs == 0 {
            compared += 1;
            if !within_tolerance(&e) {
                failures.push(describe(case, &e));
            }
        }
    }
    // Simbody's drop fires along OpenSim's own trajectory in most cases (17 of the 26); the rest
    // still cover both feet's touchdowns, swing, stance and the prosthesis limits.
    println!("{compared} of {} cases comparable", cases.len());
    assert!(
        compared >= 5,
        "only {compared} of {} cases comparable",
        cases.len()
    );
    assert!(
        failures.is_empty(),
        "outside tolerance:\n{}",
        failures.join("\n")
    );
}

/// The per-case table of `docs/simulator_fidelity.md`.
#[test]
#[ignore = "prints the documentation table (slow)"]
fn per_case_table() {
    println!(
        "| case | contact | substeps | worst rotation RMS (°) | coordinate | pelvis translation RMS (mm) | GRF impulse (% m·g·T) | steps where the contact models differ |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for case in case_names() {
        for contact in [ContactModel::Simbody, ContactModel::PerSphere] {
            for substeps in [5, 10, 40] {
                let e = run_case(
                    &case,
                    SimConfig {
                        substeps,
                        contact,
                        ..common::default_config()
                    },
                );
                println!(
                    "| {case} | {contact:?} | {substeps} | {:.3} | {} | {:.2} | {:.2} | {} |",
                    e.rotation.0 / DEG,
                    e.rotation.1,
                    e.translation * 1e3,
                    e.impulse * 100.0,
                    e.differs
                );
            }
        }
    }
}
