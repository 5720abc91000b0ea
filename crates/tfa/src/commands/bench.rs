//! `tfa bench`: single-thread throughput of the simulator's 10-ms control step with uniformly random
//! controls, in walking contact (episodes start at imitation frames and restart when the pelvis drops
//! below 0.6 m). Prints `control_steps_per_s=<median>` over the measurement rounds.
//!
//! With `--mujoco <model.xml>` the same run then times MuJoCo by the same method
//! (`tools/mujoco_bench.py`, see [`mujoco`]) and prints its figure and `ratio_to_mujoco=<tfa/MuJoCo>`,
//! a figure that carries across machines.

mod mujoco;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use musculo::sim::{InitialState, Sim, SimConfig, StepStatus};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::io::load_model;

/// Flags of `tfa bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Model stem or `.osim` file.
    #[arg(long, default_value = "models/tfa_amputee")]
    pub model: PathBuf,
    /// Imitation data giving the start states.
    #[arg(long, default_value = "data/175-FIX.csv")]
    pub motion: PathBuf,
    /// Measurement rounds, 1 to 100 (the median is printed).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub rounds: u64,
    /// Control steps per round, 1 to 100 000.
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub steps: u64,
    /// Substeps per 10-ms control step, 1 to 1000 (default: the simulator's, 5).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub substeps: Option<u64>,
    /// Skeleton integrator: `tfa` (joint-space trapezoidal rule with adaptive halving, the default) or `rapier`.
    #[arg(long, value_parser = crate::io::parse_dynamics)]
    pub dynamics: Option<musculo::sim::DynamicsBackend>,
    /// Contact spheres of a foot: `per-sphere` (each on its own, the default) or `simbody` (OpenSim
    /// 4.6's loop exactly: a sphere separating fast removes the force of the foot's later spheres).
    #[arg(long, value_parser = crate::io::parse_contact)]
    pub contact: Option<musculo::sim::ContactModel>,
    /// Seed of the controls and start frames.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also time this MuJoCo XML model (`tools/mujoco_bench.py`: python3 on PATH with `mujoco`,
    /// 10 × 1-ms steps per control step, the same rounds, steps and seed) and print `ratio_to_mujoco`.
    #[arg(long)]
    pub mujoco: Option<PathBuf>,
    /// Hold the unlocked coordinates the motion has no column for at the model default (each named in
    /// a warning) instead of refusing the motion.
    #[arg(long)]
    pub allow_missing_coordinates: bool,
}

/// Runs `tfa bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    // Fail before the measurement, not after it, when the MuJoCo side cannot run.
    if let Some(xml) = &args.mujoco {
        mujoco::check(xml)?;
    }
    let model = Arc::new(load_model(&args.model)?);
    let motion = crate::motion_input::read_motion(
        &args.motion,
        &model,
        args.allow_missing_coordinates,
        "bench",
    )
    .context("reading the start states")?;
    let mut config = SimConfig::default();
    if let Some(substeps) = args.substeps {
        config.substeps = usize::try_from(substeps).context("--substeps")?;
    }
    if let Some(dynamics) = args.dynamics {
        config.dynamics = dynamics;
    }
    if let Some(contact) = args.contact {
        config.contact = contact;
    }
    let mut sim = Sim::new(model.clone(), config).map_err(|e| anyhow::anyhow!("{e}"))?;
    let ty = model
        .coordinate_index("pelvis_ty")
        .context("the model has no pelvis_ty")?;
    let ranges: Vec<(f64, f64)> = model.control_ranges();
    let mut rng = StdRng::seed_from_u64(args.seed);
    let zero = vec![0.0; model.coordinates.len()];
    let reset = |sim: &mut Sim, rng: &mut StdRng| -> anyhow::Result<()> {
        let frame = rng.random_range(0..motion.n_frames());
        let init = InitialState {
            coordinates: motion.frame(frame).to_vec(),
            speeds: motion.frame_speeds(frame).unwrap_or(&zero).to_vec(),
        };
        sim.reset(&init).map_err(|e| anyhow::anyhow!("{e}"))
    };
    reset(&mut sim, &mut rng)?;
    let mut controls = vec![0.0; ranges.len()];
    let mut rates = Vec::new();
    for _ in 0..args.rounds {
        let start = Instant::now();
        for _ in 0..args.steps {
            for (u, &(lo, hi)) in controls.iter_mut().zip(&ranges) {
                *u = rng.random_range(lo..=hi);
            }
            let status = sim.step(&controls).map_err(|e| anyhow::anyhow!("{e}"))?;
            if status == StepStatus::NonFinite || sim.data().q[ty] < 0.6 {
                reset(&mut sim, &mut rng)?;
            }
        }
        rates.push(args.steps as f64 / start.elapsed().as_secs_f64());
    }
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    println!(
        "control_steps_per_s={median:.0} (dynamics={:?}, contact={:?}, substeps={}, rounds={}, steps/round={}, min={:.0}, max={:.0})",
        config.dynamics,
        config.contact,
        config.substeps,
        rates.len(),
        args.steps,
        rates[0],
        rates[rates.len() - 1]
    );
    if let Some(xml) = &args.mujoco {
        let reference = mujoco::measure(xml, args.rounds, args.steps, args.seed)?;
        println!("{}", reference.line);
        println!(
            "ratio_to_mujoco={:.2} (tfa {median:.0} / MuJoCo {:.0} control steps/s, same run)",
            median / reference.control_steps_per_s,
            reference.control_steps_per_s
        );
    }
    Ok(())
}
