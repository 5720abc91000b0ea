//! Integration error of the default step against a fine-step run of the same simulator: seeded 300-ms
//! cases from imitation frames with random excitations (i.i.d. per control step), both contact models.
//!
//! ```text
//! cargo run --release -p musculo --example step_error -- [substeps] [reference substeps] [cases]
//! ```
//! Prints per case the worst rotational RMS difference (°), pelvis translation RMS (mm) and the per-foot
//! horizontal / vertical GRF impulse difference as a share of m·g·T. `STEP=multirate` runs the
//! tested simulator with `StepScheme::Multirate` (the reference stays dyadic); the cost printed is
//! full (body) piece evaluations per control step.

use std::path::Path;
use std::sync::Arc;

use musculo::Model;
use musculo::motion::Motion;
use musculo::sim::{ContactModel, InitialState, Sim, SimConfig, StepScheme};

/// Deterministic xorshift64* stream in [0, 1).
struct Stream(u64);
impl Stream {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Trace {
    q: Vec<Vec<f64>>,
    grf: Vec<[f64; 4]>,
    drops: usize,
    cost: f64,
}

fn run(model: &Arc<Model>, config: SimConfig, init: &InitialState, controls: &[Vec<f64>]) -> Trace {
    let mut sim = Sim::new(model.clone(), config).expect("builds");
    sim.reset(init).expect("reset");
    let mut trace = Trace {
        q: vec![sim.data().q.clone()],
        grf: Vec::new(),
        drops: 0,
        cost: 0.0,
    };
    let grf = |sim: &Sim| {
        let f = &sim.data().feet;
        [
            f[0].force[0].hypot(f[0].force[2]),
            f[0].force[1],
            f[1].force[0].hypot(f[1].force[2]),
            f[1].force[1],
        ]
    };
    trace.grf.push(grf(&sim));
    let evaluated = sim.data().substeps_evaluated;
    for u in controls {
        sim.step(u).expect("step");
        trace.q.push(sim.data().q.clone());
        trace.grf.push(grf(&sim));
        trace.drops += usize::from(sim.data().simbody_contact_differs);
    }
    trace.cost = (sim.data().substeps_evaluated - evaluated) as f64 / controls.len() as f64;
    trace
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("integer arguments"))
        .collect();
    let substeps = args.first().copied().unwrap_or(5);
    let reference = args.get(1).copied().unwrap_or(80);
    let cases = args.get(2).copied().unwrap_or(16);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = Arc::new(
        Model::from_osim_file(
            &root.join("models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim"),
        )
        .expect("model"),
    );
    let motion = Motion::read(&root.join("data/175-FIX.csv"), &model).expect("motion");
    let tol: f64 = std::env::var("TOL").map_or(musculo::sim::DEFAULT_STEP_TOLERANCE, |r| {
        r.parse().expect("TOL")
    });
    // The step scheme under test (`STEP=multirate`); the reference is always dyadic.
    let step = match std::env::var("STEP").as_deref() {
        Ok("multirate") => StepScheme::Multirate,
        Ok("dyadic") | Err(_) => StepScheme::Dyadic,
        Ok(other) => panic!("STEP = {other:?} (expected dyadic or multirate)"),
    };
    let mode: u32 = std::env::var("MODE").map_or(0, |r| r.parse().expect("MODE"));
    let raise: f64 = std::env::var("RAISE").map_or(0.0, |r| r.parse().expect("RAISE in m"));
    let mg_t = model.total_mass() * 9.80665 * 0.3;
    let n_muscles = model.muscles.len();
    let n_controls = n_muscles + model.actuators.len();
    for contact in [ContactModel::Simbody, ContactModel::PerSphere] {
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        let mut cost = 0.0;
        for case in 0..cases {
            let frame = (case * 997 / cases.max(1)) % motion.n_frames();
            let mut rng = Stream(0x9E37_79B9_7F4A_7C15 ^ ((case as u64 + 1) * 0x1234_5678));
            let controls: Vec<Vec<f64>> = (0..30)
                .map(|_| {
                    (0..n_controls)
                        .map(|i| {
                            let r = rng.next();
                            if i < n_muscles {
                                if mode == 1 { 0.05 } else { 0.01 + 0.99 * r }
                            } else if mode == 2 {
                                0.0
                            } else {
                                2.0 * r - 1.0
                            }
                        })
                        .collect()
                })
                .collect();
            let mut coordinates = motion.frame(frame).to_vec();
            coordinates[model.coordinate_index("pelvis_ty").expect("pelvis_ty")] += raise;
            let init = InitialState {
                coordinates,
                speeds: motion.frame_speeds(frame).expect("speeds").to_vec(),
            };
            let config = |s, step_tolerance, step| SimConfig {
                substeps: s,
                contact,
                step_tolerance,
                step,
                ..SimConfig::default()
            };
            let a = run(&model, config(substeps, tol, step), &init, &controls);
            let b = run(
                &model,
                config(reference, 1e-6, StepScheme::Dyadic),
                &init,
                &controls,
            );
            let mut rot: f64 = 0.0;
            let mut worst_c = "";
            let mut trans: f64 = 0.0;
            for (c, coordinate) in model.coordinates.iter().enumerate() {
                let e =
                    (a.q.iter()
                        .zip(&b.q)
                        .map(|(x, y)| (x[c] - y[c]).powi(2))
                        .sum::<f64>()
                        / a.q.len() as f64)
                        .sqrt();
                if coordinate.name.starts_with("pelvis_t") {
                    trans = trans.max(e);
                } else if e > rot {
                    rot = e;
                    worst_c = &coordinate.name;
                }
            }
            let impulse = |t: &Trace, j: usize| {
                (1..t.grf.len())
                    .map(|k| 0.005 * (t.grf[k][j] + t.grf[k - 1][j]))
                    .sum::<f64>()
            };
            let imp: f64 = (0..4)
                .map(|j| (impulse(&a, j) - impulse(&b, j)).abs() / mg_t)
                .fold(0.0, f64::max);
            println!(
                "{contact:?} case {case:2} frame {frame:4}: rot {:.3}° ({worst_c}), trans {:.2} mm, impulse {:.2} %, drops {}/{}",
                rot.to_degrees(),
                trans * 1e3,
                imp * 100.0,
                a.drops,
                b.drops
            );
            cost += a.cost / cases as f64;
            worst = (worst.0.max(rot), worst.1.max(trans), worst.2.max(imp));
        }
        println!(
            "{contact:?} worst: rot {:.3}°, trans {:.2} mm, impulse {:.2} %, substeps per control step {cost:.1}",
            worst.0.to_degrees(),
            worst.1 * 1e3,
            worst.2 * 100.0
        );
    }
}
