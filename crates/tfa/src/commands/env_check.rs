//! `tfa env-check`: run episodes of the thesis environment under a baseline policy and print episode
//! lengths, returns, reward-term statistics and env steps/s.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use gait_env::rollout::run_episodes;
use gait_env::{EnvConfig, EnvSpec, GaitEnv, ObsLayout, Policy, RandomPolicy, ZeroPolicy};

/// Flags of `tfa env-check`.
#[derive(clap::Args)]
pub struct EnvCheckArgs {
    /// Number of episodes to run.
    #[arg(long, default_value_t = 3, value_parser = crate::io::count::<1, 1_000_000>)]
    pub episodes: usize,
    /// Baseline policy: `zero` (all controls 0) or `random` (uniform in each control's range).
    #[arg(long, default_value = "zero")]
    pub policy: String,
    /// Environment config (TOML, every field given).
    #[arg(long, default_value = DEFAULT_ENV_CONFIG)]
    pub config: PathBuf,
    /// Override the config's observation layout (complete, reduced, augmented).
    #[arg(long)]
    pub obs: Option<ObsLayout>,
    /// Seed of the environment (random start frames) and of the random policy.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Muscle-predictor file for --obs augmented (from `tfa predict-muscles train`).
    #[arg(long)]
    pub predictor: Option<PathBuf>,
    /// Print the resolved environment configuration (every value, the files it `extends` laid
    /// under it, `--obs` applied) as TOML and exit without running episodes.
    #[arg(long)]
    pub print_config: bool,
}

/// Builds the environment spec from a config file with an optional layout override.
pub fn load_spec(
    config: &std::path::Path,
    obs: Option<ObsLayout>,
    predictor: Option<&std::path::Path>,
) -> anyhow::Result<std::sync::Arc<EnvSpec>> {
    let mut config = EnvConfig::from_file(config)?;
    if let Some(obs) = obs {
        config.obs = obs;
    }
    crate::io::env_spec(config, predictor)
}

/// The default environment file of `tfa env-check` and `tfa record` (the thesis environment).
pub const DEFAULT_ENV_CONFIG: &str = "configs/env.toml";

/// The baseline policy named `name`.
pub fn baseline_policy(name: &str, spec: &EnvSpec, seed: u64) -> anyhow::Result<Box<dyn Policy>> {
    match name {
        "zero" => Ok(Box::new(ZeroPolicy)),
        "random" => Ok(Box::new(RandomPolicy::new(spec.control_ranges_f32(), seed))),
        other => anyhow::bail!("--policy {other}: expected zero or random"),
    }
}

/// Runs the check.
pub fn run(args: EnvCheckArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.episodes > 0,
        "--episodes 0: expected at least one episode"
    );
    if args.print_config {
        let mut config = EnvConfig::from_file(&args.config)?;
        if let Some(obs) = args.obs {
            config.obs = obs;
        }
        print!("{}", config.to_toml());
        return Ok(());
    }
    let spec = load_spec(&args.config, args.obs, args.predictor.as_deref())
        .with_context(|| format!("env-check ({})", args.config.display()))?;
    let mut policy = baseline_policy(&args.policy, &spec, args.seed)?;
    let mut env = GaitEnv::new(spec.clone(), args.seed);
    let started = Instant::now();
    let stats = run_episodes(&mut env, policy.as_mut(), args.episodes, |_, _, _| Ok(()))?;
    let seconds = started.elapsed().as_secs_f64();

    println!(
        "env-check: model `{}`, obs {} ({} values), {} controls, policy {}, {} imitation frames",
        spec.model().name,
        spec.config().obs,
        spec.obs_len(),
        spec.action_len(),
        args.policy,
        spec.imitation().n_frames()
    );
    for (k, e) in stats.episodes.iter().enumerate() {
        println!(
            "episode {k}: start frame {}, length {} steps ({:.2} s), return {:.4}, {}",
            e.start_frame,
            e.length,
            e.length as f64 * spec.config().sim.control_dt,
            e.episode_return,
            e.status.label()
        );
    }
    let (lengths, returns) = (stats.lengths(), stats.returns());
    println!(
        "length: mean {:.1}, min {}, max {}; return: mean {:.4}, std {:.4}, min {:.4}, max {:.4}",
        lengths.mean,
        lengths.min,
        lengths.max,
        returns.mean,
        returns.std(),
        returns.min,
        returns.max
    );
    println!("reward terms per step (mean / std / min / max):");
    for (name, s) in stats.terms.named() {
        println!(
            "  {name:<10} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e}",
            s.mean,
            s.std(),
            s.min,
            s.max
        );
    }
    println!(
        "{} steps in {:.3} s: {:.0} env steps/s (1 thread, sim + observation + reward + resets)",
        stats.steps,
        seconds,
        stats.steps as f64 / seconds.max(1e-9)
    );
    Ok(())
}
