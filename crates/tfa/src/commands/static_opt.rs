//! `tfa static-opt`: OpenSim-style static optimization of a motion (inverse dynamics, then per frame
//! min Σ activation^p subject to the joint torques; `musculo::static_opt`). Writes the per-frame
//! activations, actuator controls, pelvis residual controls, torque residuals and solver status to
//! `--out`, optionally the inverse dynamics (torques, pelvis residuals, ground reaction forces) to
//! `--id-out`, and the resolved settings to `<out>.config.toml`.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use musculo::motion::Motion;
use musculo::static_opt::{StaticOptConfig, static_optimization};
use serde::Serialize;

use crate::io::{config_path_for, load_model, write_atomic};

/// Flags of `tfa static-opt`.
#[derive(clap::Args, Debug)]
pub struct StaticOptArgs {
    /// Model: a stem with `<stem>.urdf` + `<stem>.toml` (e.g. models/tfa_amputee), or an `.osim` file.
    #[arg(long, default_value = "models/tfa_amputee")]
    pub model: PathBuf,
    /// Motion: imitation-data `.csv` (radians) or OpenSim `.mot`/`.sto` (inDegrees honoured).
    #[arg(long)]
    pub motion: PathBuf,
    /// Output CSV (activations, controls, torque residuals, status per frame).
    #[arg(long)]
    pub out: PathBuf,
    /// Optional CSV of the inverse dynamics (torques per coordinate, ground reaction forces).
    #[arg(long)]
    pub id_out: Option<PathBuf>,
    /// Objective exponent p of Σ activation^p (OpenSim's activation_exponent).
    #[arg(long, default_value_t = musculo::static_opt::DEFAULT_EXPONENT)]
    pub exponent: f64,
    /// Optimal force of each pelvis residual actuator (N or N·m).
    #[arg(long, default_value_t = musculo::static_opt::DEFAULT_RESIDUAL_OPTIMAL_FORCE)]
    pub residual_optimal_force: f64,
    /// Optimal force of the reserve actuator on every other unlocked coordinate (N·m; 0 = none).
    #[arg(long, default_value_t = musculo::static_opt::DEFAULT_RESERVE_OPTIMAL_FORCE)]
    pub reserve_optimal_force: f64,
    /// clarabel feasibility and gap tolerance.
    #[arg(long, default_value_t = musculo::static_opt::DEFAULT_TOLERANCE)]
    pub tolerance: f64,
    /// Include the muscles' passive fibre force in the torque balance (OpenSim's SO does not).
    #[arg(long)]
    pub passive: bool,
}

/// The resolved inputs, written next to the output.
#[derive(Serialize)]
struct ResolvedConfig {
    command: &'static str,
    model: String,
    motion: String,
    out: String,
    id_out: Option<String>,
    frames: usize,
    static_opt: StaticOptConfig,
}

/// Runs `tfa static-opt`.
pub fn run(args: StaticOptArgs) -> anyhow::Result<()> {
    crate::io::refuse_run_file(&args.out, "--out")?;
    if let Some(id_out) = &args.id_out {
        crate::io::refuse_run_file(id_out, "--id-out")?;
    }
    let model = Arc::new(load_model(&args.model)?);
    let mut motion = Motion::read(&args.motion, &model).context("reading the motion")?;
    motion.hold_locked_coordinates(&model);
    let config = StaticOptConfig {
        exponent: args.exponent,
        residual_optimal_force: args.residual_optimal_force,
        reserve_optimal_force: args.reserve_optimal_force,
        passive_fibre_force: args.passive,
        tolerance: args.tolerance,
    };
    let start = Instant::now();
    let result = static_optimization(model.clone(), &motion, &config)
        .with_context(|| format!("static optimization of {}", args.motion.display()))?;
    let elapsed = start.elapsed().as_secs_f64();
    result
        .write_csv(&args.out)
        .context("writing the static-optimization table")?;
    if let Some(id_out) = &args.id_out {
        result
            .inverse_dynamics
            .write_csv(&model, id_out)
            .with_context(|| format!("writing {}", id_out.display()))?;
    }
    let resolved = ResolvedConfig {
        command: "static-opt",
        model: args.model.display().to_string(),
        motion: args.motion.display().to_string(),
        out: args.out.display().to_string(),
        id_out: args.id_out.as_ref().map(|p| p.display().to_string()),
        frames: result.n_frames(),
        static_opt: config,
    };
    let toml = toml::to_string(&resolved).context("serialising the resolved config")?;
    write_atomic(&config_path_for(&args.out), &toml)?;
    let solved = result.status.iter().filter(|s| s.is_solved()).count();
    let mut unsolved: Vec<String> = Vec::new();
    for (f, s) in result.status.iter().enumerate() {
        if !s.is_solved() {
            unsolved.push(format!("{} ({})", f, s.name()));
        }
    }
    println!(
        "frames={} solved={} max_torque_residual={:.3e} seconds={elapsed:.3}",
        result.n_frames(),
        solved,
        result.max_torque_residual()
    );
    if !unsolved.is_empty() {
        eprintln!("tfa static-opt: frames not solved: {}", unsolved.join(", "));
    }
    Ok(())
}

/// The (observation, control) pairs of the `tfa train --init static-opt` warm start
/// (docs/warm_start.md): static optimization (default settings) of the environment's imitation
/// motion gives each frame's muscle activations and prosthesis controls; the environment is put
/// in that frame's state (coordinates and speeds from the data, muscles in equilibrium, exactly an
/// episode start at that frame) and its observation is read. Frames the optimizer did not solve are
/// left out.
pub struct WarmStartData {
    /// Raw observations, one row per kept frame.
    pub observations: Vec<f64>,
    /// Controls in the environment's control order, one row per kept frame.
    pub controls: Vec<f64>,
    /// Frames kept (solved) and total.
    pub frames: (usize, usize),
}

/// Builds [`WarmStartData`] for the environment `env_config` (the run's: its model, imitation
/// motion and observation layout).
pub fn warm_start_dataset(env_config: gait_env::EnvConfig) -> anyhow::Result<WarmStartData> {
    let spec = gait_env::EnvSpec::load(env_config, None).context("loading the gait environment")?;
    let model = spec.plan().model.clone();
    let mut motion = spec.imitation().motion().clone();
    motion.hold_locked_coordinates(&model);
    let result = static_optimization(model.clone(), &motion, &StaticOptConfig::default())
        .context("static optimization of the imitation motion")?;
    // Environment control order → static-optimization column.
    let columns: Vec<(bool, usize)> = spec
        .control_names()
        .iter()
        .map(|name| {
            if let Some(m) = result.muscles.iter().position(|x| x == name) {
                Ok((true, m))
            } else if let Some(a) = result.actuators.iter().position(|x| x == name) {
                Ok((false, a))
            } else {
                Err(anyhow::anyhow!(
                    "control '{name}' is neither a muscle nor an actuator"
                ))
            }
        })
        .collect::<anyhow::Result<_>>()?;
    let mut env = gait_env::GaitEnv::new(spec.clone(), 0);
    let mut sim = musculo::sim::Sim::from_plan(spec.plan().clone());
    let imitation = spec.imitation();
    let frames = imitation.n_frames().min(result.n_frames());
    let mut data = WarmStartData {
        observations: Vec::new(),
        controls: Vec::new(),
        frames: (0, frames),
    };
    // The last frame starts no step.
    for f in 0..frames.saturating_sub(1) {
        if !result.status[f].is_solved() {
            continue;
        }
        let origin = imitation.origin(f, spec.config().episode.start_at_origin);
        sim.reset(&imitation.initial_state(f, origin))
            .with_context(|| format!("putting the simulator in imitation frame {f}"))?;
        env.restore(&gait_env::EnvSnapshot {
            sim: sim.snapshot(),
            seed: 0,
            episodes: 1,
            start: f,
            origin,
            steps: 0,
            limit: spec.episode_limit(f),
            episode_return: 0.0,
            needs_reset: false,
        })
        .with_context(|| format!("environment state at imitation frame {f}"))?;
        data.observations
            .extend(env.observation().iter().map(|&x| x as f64));
        let (activations, controls) = (result.frame_activations(f), result.frame_controls(f));
        data.controls.extend(
            columns
                .iter()
                .map(|&(muscle, i)| if muscle { activations[i] } else { controls[i] }),
        );
        data.frames.0 += 1;
    }
    Ok(data)
}
