//! `tfa record`: run episodes under a policy and write an MCAP file for Foxglove (3-D scene + plot
//! channel), optionally an OpenSim `.mot` and a per-step CSV, and the resolved environment
//! config next to each (`<out>.config.toml`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use gait_env::record::{RecordPaths, Recorder, StepsCsv};
use gait_env::rollout::run_episodes;
use gait_env::{GaitEnv, ObsLayout};

use super::env_check::{DEFAULT_ENV_CONFIG, baseline_policy, load_spec};
use crate::policy::{CheckpointPolicy, TrainedRun, evaluation_environment, run_environment};

/// Flags of `tfa record`.
#[derive(clap::Args)]
pub struct RecordArgs {
    /// Policy: `zero`, `random`, or a trained run (its folder or its checkpoint file).
    #[arg(long, default_value = "zero")]
    pub policy: String,
    /// With a trained run: act with the most probable action instead of sampling (seeded by --seed).
    #[arg(long)]
    pub deterministic: bool,
    /// Number of episodes to record, 1 to 10 000.
    #[arg(long, default_value_t = 1, value_parser = crate::io::count::<1, 10_000>)]
    pub episodes: usize,
    /// Output MCAP file (`.mcap`).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the coordinates as an OpenSim motion file (`.mot`).
    #[arg(long)]
    pub mot: Option<PathBuf>,
    /// Also write each foot's ground reaction force, centre of pressure and free torque as OpenSim
    /// external loads (`.mot`, N and m, ground frame) with its `ExternalLoads` XML beside it (the
    /// same name with `.xml`): with `--mot`'s coordinates, what OpenSim's Inverse Dynamics reads.
    #[arg(long)]
    pub grf: Option<PathBuf>,
    /// Also write every state variable per instant as an OpenSim states file (`.sto`: coordinates and
    /// speeds, muscle activations and fibre lengths, actuator activations, by their OpenSim 4 paths).
    #[arg(long)]
    pub states: Option<PathBuf>,
    /// Also write one CSV row per instant: state, applied controls, reward terms, observation
    /// (columns: `gait_env::record::steps_csv`; `tools/opensim_rollout.py` writes the same).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Environment config (TOML, every field given). Default: for a trained run the one it was
    /// trained with (its config.toml), otherwise configs/env.toml.
    #[arg(long, alias = "env-config")]
    pub config: Option<PathBuf>,
    /// Override the config's observation layout (complete, reduced, augmented; default for a
    /// trained run: the run's).
    #[arg(long)]
    pub obs: Option<ObsLayout>,
    /// Seed of the environment (random start frames) and of the random policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Muscle-predictor file for augmented observations (default for a trained run: the run's).
    #[arg(long)]
    pub predictor: Option<PathBuf>,
    /// Go on although the trained run's model or imitation file changed since training.
    #[arg(long)]
    pub allow_changed_inputs: bool,
    /// With a trained run: record in its training environment exactly (random starts, early
    /// termination, slip penalty as trained); default: the common evaluation protocol, as `tfa eval`.
    #[arg(long)]
    pub as_trained: bool,
}

/// Records the episodes.
pub fn run(args: RecordArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.episodes > 0,
        "--episodes 0: expected at least one episode"
    );
    // Every output: its extension, not a run's own file, and no two the same file (checked
    // before any episode runs).
    let outputs = [
        ("--out", Some(&args.out), "mcap"),
        ("--mot", args.mot.as_ref(), "mot"),
        ("--grf", args.grf.as_ref(), "mot"),
        ("--states", args.states.as_ref(), "sto"),
        ("--csv", args.csv.as_ref(), "csv"),
    ];
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for (flag, path, extension) in outputs {
        let Some(path) = path else { continue };
        anyhow::ensure!(
            path.extension().is_some_and(|e| e == extension),
            "{flag} {}: expected a .{extension} file",
            path.display()
        );
        crate::io::refuse_run_file(path, flag)?;
        let absolute = std::path::absolute(path).unwrap_or_else(|_| path.clone());
        if let Some((other, _)) = seen.iter().find(|(_, p)| *p == absolute) {
            anyhow::bail!("{flag} {}: the same file as {other}", path.display());
        }
        seen.push((flag, absolute));
    }
    let run = match args.policy.as_str() {
        "zero" | "random" => None,
        path => {
            Some(TrainedRun::locate(Path::new(path)).with_context(|| format!("--policy {path}"))?)
        }
    };
    let obs = args.obs.or(run.as_ref().map(|r| r.config.obs));
    let predictor = args
        .predictor
        .clone()
        .or(run.as_ref().and_then(|r| r.config.predictor.clone()));
    let spec = match &run {
        None => {
            let config = args
                .config
                .clone()
                .unwrap_or_else(|| PathBuf::from(DEFAULT_ENV_CONFIG));
            load_spec(&config, obs, predictor.as_deref())
                .with_context(|| format!("record ({})", config.display()))?
        }
        Some(run) => {
            let mut config =
                run_environment(run, args.config.as_deref(), args.allow_changed_inputs)?;
            if !args.as_trained {
                config = evaluation_environment(config);
            }
            if let Some(obs) = obs {
                config.obs = obs;
            }
            crate::io::env_spec(config, predictor.as_deref()).context("record")?
        }
    };
    let mut policy: Box<dyn gait_env::Policy> = match &run {
        None => baseline_policy(&args.policy, &spec, args.seed)?,
        Some(run) => Box::new(CheckpointPolicy::load(
            run,
            &spec,
            args.deterministic,
            args.seed,
        )?),
    };
    let folder = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let config_toml = spec.config().to_toml();
    let mut env = GaitEnv::new(spec.clone(), args.seed);
    let mut recorder = Recorder::create(&args.out, &env, &config_toml, args.mot.is_some())?;
    if args.grf.is_some() {
        recorder = recorder.with_ground_reactions(&env)?;
    }
    if args.states.is_some() {
        recorder = recorder.with_states(&env)?;
    }
    let mut steps = args.csv.as_ref().map(|_| StepsCsv::new(&env));
    // How often OpenSim's contact loop would differ from the one simulated (docs/simulator_fidelity.md).
    let mut contact_differs = ContactDifferences::default();
    let stats = run_episodes(
        &mut env,
        policy.as_mut(),
        args.episodes,
        |env, episode, outcome| {
            contact_differs.observe(env.sim().data(), outcome.is_some());
            if let Some(steps) = &mut steps {
                steps.push(env, episode, outcome);
            }
            recorder.record(env, episode, outcome)
        },
    )?;
    // Every output of the recording as one set (all written, or none): the CSV and the resolved
    // config next to each output — never `config.toml` in its folder (which may be a run's own).
    let mut others = Vec::new();
    if let (Some(path), Some(steps)) = (&args.csv, &steps) {
        others.push(atomic_io::PendingFile::with_contents(
            path,
            steps.text().as_bytes(),
        )?);
    }
    for output in [
        Some(&args.out),
        args.mot.as_ref(),
        args.grf.as_ref(),
        args.states.as_ref(),
        args.csv.as_ref(),
    ]
    .into_iter()
    .flatten()
    {
        let path = crate::io::config_path_for(output);
        others.push(atomic_io::PendingFile::with_contents(
            &path,
            config_toml.as_bytes(),
        )?);
    }
    let paths = RecordPaths {
        mot: args.mot.as_deref(),
        grf: args.grf.as_deref(),
        states: args.states.as_deref(),
    };
    let (counts, mots) = recorder.finish(&env, paths, others)?;
    println!(
        "recorded {} episode(s), {} steps: {} ({} scene + {} state messages){}",
        stats.episodes.len(),
        stats.steps,
        args.out.display(),
        counts.scene,
        counts.state,
        mots.iter()
            .chain(&args.csv)
            .map(|p| format!(", {}", p.display()))
            .collect::<String>()
    );
    println!(
        "contact models (per-sphere vs simbody) differ at {} of {} control steps ({} force evaluations)",
        contact_differs.steps, contact_differs.of_steps, contact_differs.evaluations
    );
    for (k, e) in stats.episodes.iter().enumerate() {
        println!(
            "episode {k}: length {}, return {:.4}, {}",
            e.length,
            e.episode_return,
            e.status.label()
        );
    }
    Ok(())
}

/// Counts the control steps in which Simbody's contact early return would change a force
/// (`SimData::simbody_contact_differences`), whichever contact model runs.
#[derive(Debug, Default)]
struct ContactDifferences {
    last: u64,
    steps: u64,
    of_steps: u64,
    evaluations: u64,
}

impl ContactDifferences {
    fn observe(&mut self, data: &musculo::sim::SimData, stepped: bool) {
        let now = data.simbody_contact_differences;
        if stepped {
            let new = now.saturating_sub(self.last);
            self.of_steps += 1;
            self.steps += u64::from(new > 0);
            self.evaluations += new;
        }
        self.last = now;
    }
}
