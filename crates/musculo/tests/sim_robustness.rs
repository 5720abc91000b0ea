//! Simulator robustness, determinism, quiet standing and bad-input handling.

mod common;

use std::sync::Arc;

use common::{Table, shared, thesis_model};
use musculo::sim::{
    DynamicsBackend, InitialState, Sim, SimConfig, SimError, StepScheme, StepStatus,
};

/// Steps of the shipped imitation data's episodes (1050 × 10 ms).
const EPISODE_STEPS: usize = 1050;

/// SplitMix64: a tiny explicit seeded generator, so the test needs no RNG crate.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The imitation start pose (frame 0 of `data/175-FIX.csv`, as the OpenSim fixtures use it).
fn imitation_start(model: &musculo::Model) -> InitialState {
    common::initial_state_from(&Table::read("tests/fixtures/forward/contact.csv"), model)
}

/// Uniform random controls over each actuator's range.
fn random_controls(model: &musculo::Model, rng: &mut SplitMix, out: &mut [f64]) {
    let n_muscles = model.muscles.len();
    for (k, u) in out.iter_mut().enumerate() {
        let (lo, hi) = if k < n_muscles {
            (model.muscles[k].min_control, model.muscles[k].max_control)
        } else {
            let p = &model.actuators[k - n_muscles].params;
            (p.min_control, p.max_control)
        };
        *u = lo + (hi - lo) * rng.next_f64();
    }
}

/// Runs `episodes` full episodes of random controls; returns the number of non-finite steps.
fn run_episodes(model: Arc<musculo::Model>, first_seed: u64, episodes: usize) -> usize {
    let mut sim = Sim::new(model.clone(), common::default_config()).expect("builds");
    let init = imitation_start(&model);
    let mut controls = vec![0.0; sim.plan().n_controls()];
    let mut failures = 0;
    for episode in 0..episodes {
        let mut rng = SplitMix(first_seed + episode as u64);
        sim.reset(&init).expect("reset");
        for _ in 0..EPISODE_STEPS {
            random_controls(&model, &mut rng, &mut controls);
            match sim.step(&controls).expect("valid controls") {
                StepStatus::Ok => {}
                StepStatus::NonFinite => {
                    failures += 1;
                    break;
                }
            }
            assert!(sim.data().is_finite());
        }
    }
    failures
}

/// ≥ 1000 episodes × 1050 steps of seeded uniformly random controls from the imitation start pose:
/// no panic, no NaN/Inf (two threads share the episodes).
#[test]
fn thousand_random_episodes_stay_finite() {
    let model = shared(thesis_model());
    let episodes_per_thread = 500;
    let failures: usize = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2u64)
            .map(|t| {
                let model = model.clone();
                scope.spawn(move || run_episodes(model, 1_000 * t, episodes_per_thread))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("no panic"))
            .sum()
    });
    assert_eq!(failures, 0, "{failures} episodes diverged");
}

/// Same seed → bit-identical states; a different seed → a different trajectory.
#[test]
fn same_seed_gives_bit_identical_states() {
    let model = shared(thesis_model());
    let trajectory = |seed: u64| {
        let mut sim = Sim::new(model.clone(), common::default_config()).expect("builds");
        sim.reset(&imitation_start(&model)).expect("reset");
        let mut rng = SplitMix(seed);
        let mut controls = vec![0.0; sim.plan().n_controls()];
        let mut states = Vec::new();
        for _ in 0..200 {
            random_controls(&model, &mut rng, &mut controls);
            sim.step(&controls).expect("step");
            let d = sim.data();
            states.extend(
                d.q.iter()
                    .chain(&d.qdot)
                    .chain(&d.fibre_lengths)
                    .chain(&d.activations)
                    .map(|v| v.to_bits()),
            );
            states.extend(d.feet.iter().flat_map(|f| f.force.map(f64::to_bits)));
        }
        states
    };
    let a = trajectory(7);
    assert_eq!(a, trajectory(7));
    assert_ne!(a, trajectory(8));
}

/// Wrong dimensions and non-finite controls are errors; out-of-range controls are clamped.
#[test]
fn bad_controls_are_errors_and_out_of_range_controls_are_clamped() {
    let model = shared(thesis_model());
    let mut sim = Sim::new(model.clone(), common::default_config()).expect("builds");
    let n = sim.plan().n_controls();
    assert_eq!(n, 17);
    match sim.step(&vec![0.1; n - 1]) {
        Err(SimError::Dimension {
            expected: 17,
            actual: 16,
            ..
        }) => {}
        other => panic!("expected a dimension error, got {other:?}"),
    }
    let mut controls = vec![0.1; n];
    controls[3] = f64::NAN;
    let error = sim.step(&controls).expect_err("NaN control");
    assert_eq!(
        error.to_string(),
        "control of `bifemsh_r` is not finite (expected a number)"
    );
    let controls = vec![7.0; n];
    assert_eq!(sim.step(&controls).expect("clamped"), StepStatus::Ok);
    assert!(sim.data().excitations.iter().all(|&u| u == 1.0));
    assert!(sim.data().actuators.iter().all(|a| a.control == 1.0));
    let bad = InitialState {
        coordinates: vec![0.0; 3],
        speeds: vec![0.0; 3],
    };
    assert!(matches!(sim.reset(&bad), Err(SimError::Dimension { .. })));
}

/// A simulator restored from a snapshot continues bit-identically (PPO's resume relies on it).
#[test]
fn restored_snapshot_continues_bit_identically() {
    snapshot_round_trip(common::default_config());
}

/// The same with the multirate step (whatever `MUSCULO_STEP` says), which must have sub-cycled the
/// prosthesis on the way.
#[test]
fn restored_multirate_snapshot_continues_bit_identically() {
    let fast = snapshot_round_trip(SimConfig {
        step: StepScheme::Multirate,
        ..common::default_config()
    });
    assert!(fast > 0, "no prosthesis sub-piece was evaluated");
}

/// The multirate step's fast coordinates in the thesis model are the prosthetic knee and ankle, found
/// from the model (actuated, crossed by no muscle).
#[test]
fn multirate_fast_coordinates_are_the_prosthesis() {
    let model = shared(thesis_model());
    let sim = Sim::new(model.clone(), common::default_config()).expect("builds");
    let names: Vec<&str> = sim
        .plan()
        .multirate
        .fast_coordinates
        .iter()
        .map(|&c| model.coordinates[c].name.as_str())
        .collect();
    assert_eq!(names, ["knee_angle_l", "ankle_angle_l"]);
}

/// The same with the rapier backend.
#[test]
fn restored_rapier_snapshot_continues_bit_identically() {
    snapshot_round_trip(SimConfig {
        dynamics: DynamicsBackend::Rapier,
        ..common::default_config()
    });
}

/// A snapshot of one backend is refused by a simulator of the other.
#[test]
fn snapshot_of_another_backend_is_an_error() {
    let model = shared(thesis_model());
    let tfa = Sim::new(model.clone(), common::default_config()).expect("builds");
    let mut rapier = Sim::new(
        model,
        SimConfig {
            dynamics: DynamicsBackend::Rapier,
            ..common::default_config()
        },
    )
    .expect("builds");
    let error = rapier.restore(&tfa.snapshot()).expect_err("refused");
    assert!(
        error.to_string().contains("another dynamics backend"),
        "{error}"
    );
}

/// Returns the prosthesis sub-pieces the original evaluated (multirate step).
fn snapshot_round_trip(config: SimConfig) -> u64 {
    let model = shared(thesis_model());
    let mut original = Sim::new(model.clone(), config).expect("builds");
    original.reset(&imitation_start(&model)).expect("reset");
    let mut rng = SplitMix(3);
    let mut controls = vec![0.0; original.plan().n_controls()];
    for _ in 0..40 {
        random_controls(&model, &mut rng, &mut controls);
        original.step(&controls).expect("step");
    }
    let snapshot = original.snapshot();
    let text = serde_json::to_string(&snapshot).expect("serialises");
    let mut restored = Sim::new(model.clone(), config).expect("builds");
    restored
        .reset(&InitialState::default_for(&model))
        .expect("reset");
    restored
        .restore(&serde_json::from_str(&text).expect("parses"))
        .expect("restores");
    for _ in 0..60 {
        random_controls(&model, &mut rng, &mut controls);
        original.step(&controls).expect("step");
        restored.step(&controls).expect("step");
        let (a, b) = (original.data(), restored.data());
        assert_eq!(a.q, b.q);
        assert_eq!(a.qdot, b.qdot);
        assert_eq!(a.fibre_lengths, b.fibre_lengths);
        assert_eq!(a.feet, b.feet);
    }
    original.data().fast_pieces_evaluated
}

/// Every frame of the imitation data is a valid reset state (muscle equilibrium included: where
/// OpenSim's velocity-aware equilibrium fails, the static one is used).
#[test]
fn every_imitation_frame_resets() {
    let model = shared(thesis_model());
    let motion = musculo::motion::Motion::read(&common::repo().join("data/175-FIX.csv"), &model)
        .expect("reads");
    let mut sim = Sim::new(model.clone(), common::default_config()).expect("builds");
    for frame in 0..motion.n_frames() {
        let init = InitialState {
            coordinates: motion.frame(frame).to_vec(),
            speeds: motion.frame_speeds(frame).expect("speeds").to_vec(),
        };
        sim.reset(&init)
            .unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        assert!(sim.data().is_finite(), "frame {frame}");
    }
}

/// A reset does not depend on what the simulator did before (a fresh simulator and a used one reset to
/// the same state step bit-identically).
#[test]
fn reset_is_independent_of_history() {
    let model = shared(thesis_model());
    let mut rng = SplitMix(11);
    let mut controls = vec![0.0; 17];
    let mut used = Sim::new(model.clone(), common::default_config()).expect("builds");
    used.reset(&imitation_start(&model)).expect("reset");
    for _ in 0..30 {
        random_controls(&model, &mut rng, &mut controls);
        used.step(&controls).expect("step");
    }
    used.reset(&imitation_start(&model)).expect("reset");
    let mut fresh = Sim::new(model.clone(), common::default_config()).expect("builds");
    fresh.reset(&imitation_start(&model)).expect("reset");
    for _ in 0..30 {
        random_controls(&model, &mut rng, &mut controls);
        used.step(&controls).expect("step");
        fresh.step(&controls).expect("step");
        assert_eq!(used.data().q, fresh.data().q);
        assert_eq!(used.data().fibre_lengths, fresh.data().fibre_lengths);
    }
}

#[test]
fn out_of_range_settings_are_named_errors() {
    let model = shared(thesis_model());
    let cases = [
        (
            SimConfig {
                substeps: 100_000_000,
                ..common::default_config()
            },
            "substeps = 100000000 (expected 1 to 1000)",
        ),
        (
            SimConfig {
                substeps: 0,
                ..common::default_config()
            },
            "substeps = 0",
        ),
        (
            SimConfig {
                control_dt: f64::NAN,
                ..common::default_config()
            },
            "control_dt = NaN",
        ),
        (
            SimConfig {
                step_tolerance: -1.0,
                ..common::default_config()
            },
            "step_tolerance = -1",
        ),
    ];
    for (config, expected) in cases {
        match Sim::new(model.clone(), config) {
            Err(SimError::Settings(problem)) => {
                assert!(problem.contains(expected), "{problem}")
            }
            Err(other) => panic!("{expected}: wrong error {other}"),
            Ok(_) => panic!("{expected}: accepted"),
        }
    }
    let off = SimConfig {
        step_tolerance: f64::INFINITY,
        ..common::default_config()
    };
    assert!(Sim::new(model, off).is_ok(), "inf turns the halving off");
}
