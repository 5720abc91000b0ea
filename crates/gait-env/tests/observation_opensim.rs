//! Observation parity with OpenSim 4.6: at 28 states (14 imitation frames with seeded, out-of-
//! equilibrium muscle states, 2 of them with a fast prosthetic-ankle plantarflexion; 14 instants of a
//! trained policy's episode) the thesis observation tfa computes equals the one OpenSim computes from the same state, entry by entry, for all 91 entries
//! (Table A.1, muscle fibre force, length and velocity included).
//!
//! Fixture: `tests/fixtures/observation/states.csv`, written by `tools/opensim_observation.py`
//! (the state columns, then OpenSim's `obs_*` values; see the script's doc).
//!
//! Tolerance: |tfa − OpenSim| ≤ 1e-6·|OpenSim| + 1e-9 (the floor in the entry's SI unit, for values
//! at or near 0 such as an unloaded foot's force). tfa's observation is f32, so its rounding alone is
//! up to 6e-8 relative; measured worst: 5.8e-8 relative (see `docs/policy_export.md`).

mod common;

use std::path::Path;

use gait_env::observation::{N_COMPLETE, obs_names};
use musculo::sim::{ContactModel, Sim, SimSnapshot};

const RELATIVE: f64 = 1e-6;
const ABSOLUTE_FLOOR: f64 = 1e-9;

struct State {
    label: String,
    snapshot: SimSnapshot,
    opensim: Vec<f64>,
}

fn read_states(path: &Path) -> Vec<State> {
    let model = common::model();
    let text = std::fs::read_to_string(path).expect("fixture reads");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{}: no column {name}", path.display()))
    };
    let coords: Vec<(usize, usize)> = model
        .coordinates
        .iter()
        .map(|c| (column(&c.name), column(&format!("{}_speed", c.name))))
        .collect();
    let muscles: Vec<(usize, usize, usize)> = model
        .muscles
        .iter()
        .map(|m| {
            (
                column(&format!("{}_activation", m.name)),
                column(&format!("{}_fiber_length", m.name)),
                column(&format!("{}_control", m.name)),
            )
        })
        .collect();
    let actuators: Vec<(usize, usize)> = model
        .actuators
        .iter()
        .map(|a| {
            (
                column(&format!("{}_activation", a.name)),
                column(&format!("{}_control", a.name)),
            )
        })
        .collect();
    let obs: Vec<usize> = obs_names()
        .iter()
        .map(|(n, _)| column(&format!("obs_{n}")))
        .collect();
    lines
        .enumerate()
        .map(|(k, line)| {
            let f: Vec<&str> = line.split(',').collect();
            let x = |i: usize| -> f64 {
                f[i].parse()
                    .unwrap_or_else(|_| panic!("line {}: column {}", k + 2, header[i]))
            };
            let q: Vec<f64> = coords.iter().map(|c| x(c.0)).collect();
            let qdot: Vec<f64> = coords.iter().map(|c| x(c.1)).collect();
            State {
                label: format!("{} {}", f[0], f[1]),
                snapshot: SimSnapshot {
                    time: 0.0,
                    coordinates: q,
                    qdot_half: qdot.clone(),
                    qddot: vec![0.0; qdot.len()],
                    speeds: qdot,
                    rapier: None,
                    excitations: muscles.iter().map(|m| x(m.2)).collect(),
                    activations: muscles.iter().map(|m| x(m.0)).collect(),
                    fibre_lengths: muscles.iter().map(|m| x(m.1)).collect(),
                    actuator_controls: actuators.iter().map(|a| x(a.1)).collect(),
                    actuator_activations: actuators.iter().map(|a| x(a.0)).collect(),
                    diverged: false,
                    halving_hint: 0,
                },
                opensim: obs.iter().map(|&i| x(i)).collect(),
            }
        })
        .collect()
}

/// `(state label, entry name, tfa, OpenSim)` of every entry outside the tolerance, the worst
/// relative deviation, and the labels of the states at which Simbody's contact early return fires.
type Report = (Vec<(String, String, f64, f64)>, f64, Vec<String>);

fn compare(contact: ContactModel, states: &[State]) -> Report {
    let spec = common::spec_with(|c| c.sim.contact = contact);
    let mut sim = Sim::from_plan(spec.plan().clone());
    let names = obs_names();
    let (mut failures, mut worst, mut early_return) = (Vec::new(), 0.0f64, Vec::new());
    let mut obs = vec![0.0f32; N_COMPLETE];
    for s in states {
        sim.restore(&s.snapshot).expect("state restores");
        assert!(spec.obs_plan().write_complete(sim.data(), &mut obs));
        if sim.data().simbody_contact_differs {
            early_return.push(s.label.clone());
        }
        for ((&ours, &theirs), (name, _)) in obs.iter().zip(&s.opensim).zip(&names) {
            let ours = f64::from(ours);
            let deviation = (ours - theirs).abs();
            if deviation > RELATIVE * theirs.abs() + ABSOLUTE_FLOOR {
                failures.push((s.label.clone(), name.clone(), ours, theirs));
            } else if theirs.abs() > ABSOLUTE_FLOOR / RELATIVE {
                worst = worst.max(deviation / theirs.abs());
            }
        }
    }
    (failures, worst, early_return)
}

#[test]
fn observation_equals_opensims_at_imitation_and_policy_states() {
    let path = common::repo().join("tests/fixtures/observation/states.csv");
    let states = read_states(&path);
    assert!(states.len() >= 20, "{} states", states.len());
    let imitation = states
        .iter()
        .filter(|s| s.label.starts_with("imitation"))
        .count();
    assert!(imitation >= 10 && states.len() - imitation >= 10);
    // The states are not at muscle equilibrium: fibre velocities are far from 0.
    let names = obs_names();
    let fastest_fibre = states
        .iter()
        .flat_map(|s| {
            s.opensim
                .iter()
                .zip(&names)
                .filter(|(_, (n, _))| n.ends_with("_fiber_velocity"))
                .map(|(v, _)| v.abs())
        })
        .fold(0.0, f64::max);
    assert!(fastest_fibre > 0.1, "{fastest_fibre}");

    // OpenSim's own contact loop: every entry of every state.
    let (failures, worst, early_return) = compare(ContactModel::Simbody, &states);
    assert!(
        failures.is_empty(),
        "{} entries differ from OpenSim (state, entry, tfa, OpenSim): {:?}",
        failures.len(),
        &failures[..failures.len().min(10)]
    );
    assert!(worst < 2e-7, "worst relative deviation {worst:e}");
    eprintln!(
        "simbody contact: {} states x {N_COMPLETE} entries, worst relative deviation {worst:.2e}; \
         Simbody's early return fires at {} state(s) {early_return:?}",
        states.len(),
        early_return.len()
    );

    // The fast-plantarflexion states make Simbody's early return fire (the left heel, first sphere
    // of foot_l, separates fast while the toes press: OpenSim cuts the foot's force).
    assert_eq!(
        early_return
            .iter()
            .filter(|l| l.contains("ankle_angle_l_speed"))
            .count(),
        2,
        "{early_return:?}"
    );
    // The training default (per-sphere contact) differs only where Simbody's early return fires,
    // and then only in the ground reaction force.
    let (failures, worst, _) = compare(ContactModel::PerSphere, &states);
    eprintln!(
        "per-sphere contact: {} entries outside the tolerance {failures:?}, worst relative \
         deviation of the others {worst:.2e}",
        failures.len()
    );
    for (label, name, ours, theirs) in &failures {
        assert!(
            early_return.contains(label) && name.starts_with("grf_"),
            "{label}: {name} = {ours} (tfa, per-sphere) vs {theirs} (OpenSim)"
        );
    }
}
