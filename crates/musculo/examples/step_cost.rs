//! Substep evaluations per 10-ms control step of the default step under three kinds of controls, from
//! imitation frames of `data/175-FIX.csv` (20 episodes of at most 100 steps, ended when the pelvis
//! drops below 0.6 m):
//!
//! - `iid`: every excitation and actuator control drawn afresh each control step (what `tfa bench`
//!   and an untrained categorical policy give);
//! - `categorical`: the same, rounded to the thesis's 5 categories;
//! - `smooth`: a random walk, each control moving by at most ±0.2 per step.
//!
//! Each mode is run with both step schemes: `dyadic` (every piece a full evaluation) and `multirate`
//! (body pieces, full evaluations, plus prosthesis sub-pieces, partial evaluations without muscles or
//! paths; see `sim/integrate_stage.rs`).
//!
//! `MODE=iid|categorical|smooth` and `STEP=dyadic|multirate` select one of the runs (for
//! `perf stat` / callgrind).
//!
//! ```text
//! cargo run --release -p musculo --example step_cost
//! ```

use std::path::Path;
use std::sync::Arc;

use musculo::Model;
use musculo::motion::Motion;
use musculo::sim::{InitialState, Sim, SimConfig, StepScheme, StepStatus};

/// Deterministic xorshift64 stream in [0, 1).
struct Stream(u64);
impl Stream {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = Arc::new(
        Model::from_osim_file(
            &root.join("models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim"),
        )
        .expect("thesis model"),
    );
    let motion = Motion::read(&root.join("data/175-FIX.csv"), &model).expect("motion");
    let n_muscles = model.muscles.len();
    let n_controls = n_muscles + model.actuators.len();
    let pelvis_ty = model.coordinate_index("pelvis_ty").expect("pelvis_ty");
    for (mode, step) in ["iid", "categorical", "smooth"]
        .into_iter()
        .flat_map(|m| [(m, StepScheme::Dyadic), (m, StepScheme::Multirate)])
        .filter(|(m, step)| {
            let wanted = |var: &str, value: &str| std::env::var(var).map_or(true, |v| v == value);
            wanted("MODE", m) && wanted("STEP", &format!("{step:?}").to_lowercase())
        })
    {
        let started = std::time::Instant::now();
        let config = SimConfig {
            step,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(model.clone(), config).expect("simulator");
        let (fast_before, fast_rejected_before) = (
            sim.data().fast_pieces_evaluated,
            sim.data().fast_pieces_rejected,
        );
        let mut rng = Stream(12345);
        let (mut steps, evaluated_before, rejected_before) = (
            0usize,
            sim.data().substeps_evaluated,
            sim.data().substeps_rejected,
        );
        for episode in 0..20 {
            let frame = (episode * 97) % motion.n_frames();
            sim.reset(&InitialState {
                coordinates: motion.frame(frame).to_vec(),
                speeds: motion.frame_speeds(frame).expect("speeds").to_vec(),
            })
            .expect("reset");
            let mut u = vec![0.0; n_controls];
            for _ in 0..100 {
                for (i, u) in u.iter_mut().enumerate() {
                    let low = if i < n_muscles { 0.0 } else { -1.0 };
                    let fresh = low + (1.0 - low) * rng.next();
                    *u = match mode {
                        "iid" => fresh,
                        "categorical" => {
                            low + (1.0 - low) * ((fresh - low) / (1.0 - low) * 4.0).round() / 4.0
                        }
                        _ => (*u + 0.4 * (rng.next() - 0.5)).clamp(low, 1.0),
                    };
                }
                steps += 1;
                let status = sim.step(&u).expect("step");
                if status != StepStatus::Ok || sim.data().q[pelvis_ty] < 0.6 {
                    break;
                }
            }
        }
        let evaluations = sim.data().substeps_evaluated - evaluated_before;
        let rejected = sim.data().substeps_rejected - rejected_before;
        let fast = sim.data().fast_pieces_evaluated - fast_before;
        let fast_rejected = sim.data().fast_pieces_rejected - fast_rejected_before;
        println!(
            "{mode:12} {step:9?} {steps:5} control steps, {:.1} full (body) piece evaluations per \
             control step ({:.0} % rejected tries), {:.1} prosthesis sub-pieces ({:.0} % rejected), \
             {:.0} µs per control step",
            evaluations as f64 / steps as f64,
            100.0 * rejected as f64 / evaluations as f64,
            fast as f64 / steps as f64,
            100.0 * fast_rejected as f64 / fast.max(1) as f64,
            started.elapsed().as_secs_f64() * 1e6 / steps as f64
        );
    }
}
