//! One 10-ms control step of the thesis model with uniformly random controls in walking contact
//! (episodes start at frames of the imitation data and restart when the pelvis drops below 0.6 m).
//! `cargo bench -p musculo --bench sim_step`; `tfa bench` prints the same figure as one number.
//! Two configurations: the default (tfa joint-space dynamics, 5 × 2-ms substeps) and, for comparison,
//! the rapier backend at 10 × 1-ms substeps (its accuracy there is 1.4° / 15 %, see `musculo::sim`).

use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use musculo::Model;
use musculo::motion::Motion;
use musculo::sim::{DynamicsBackend, InitialState, Sim, SimConfig, StepStatus};

/// SplitMix64 (explicit, seeded; no RNG crate needed).
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn sim_step(c: &mut Criterion) {
    bench_config(c, "sim_step_10ms_random_controls", SimConfig::default());
    bench_config(
        c,
        "sim_step_10ms_random_controls_rapier_10_substeps",
        SimConfig {
            dynamics: DynamicsBackend::Rapier,
            substeps: 10,
            ..SimConfig::default()
        },
    );
}

fn bench_config(c: &mut Criterion, name: &str, config: SimConfig) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model =
        Arc::new(Model::load(root.join("models/tfa_amputee")).expect("committed model loads"));
    let motion =
        Motion::read(&root.join("data/175-FIX.csv"), &model).expect("imitation data reads");
    let ty = model.coordinate_index("pelvis_ty").expect("pelvis_ty");
    let ranges: Vec<(f64, f64)> = model.control_ranges();
    let mut sim = Sim::new(model.clone(), config).expect("simulator builds");
    let mut rng = SplitMix(1);
    let reset = |sim: &mut Sim, rng: &mut SplitMix| {
        let frame = (rng.next_f64() * motion.n_frames() as f64) as usize % motion.n_frames();
        let init = InitialState {
            coordinates: motion.frame(frame).to_vec(),
            speeds: motion.frame_speeds(frame).expect("speeds").to_vec(),
        };
        sim.reset(&init).expect("reset");
    };
    reset(&mut sim, &mut rng);
    let mut controls = vec![0.0; ranges.len()];
    c.bench_function(name, |b| {
        b.iter(|| {
            for (u, &(lo, hi)) in controls.iter_mut().zip(&ranges) {
                *u = lo + (hi - lo) * rng.next_f64();
            }
            let status = sim.step(&controls).expect("valid controls");
            if status == StepStatus::NonFinite || sim.data().q[ty] < 0.6 {
                reset(&mut sim, &mut rng);
            }
        })
    });
}

criterion_group!(benches, sim_step);
criterion_main!(benches);
