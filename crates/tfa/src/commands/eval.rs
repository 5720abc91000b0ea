//! `tfa eval`: run a trained policy for a number of seeded episodes and analyse its gait.
//!
//! Into `<run>/eval/` (or `--out`):
//! - `episodes.csv`: `episode, seed, start_frame, return, length, status` per episode;
//! - the gait-analysis report ([`gait_analysis::write_run_report`]): Tables 4.6/4.7
//!   (`symmetry_*.{md,csv}`) and Figs. 4.4–4.10, A.4 (`*.png`), when both feet have complete cycles;
//! - `gait_quality.{csv,md}`: the gait-quality measures ([`gait_analysis::quality`]: foot slip, steps
//!   and their alternation, cadence, stride length, stance share, joint range ratios, pelvis speed)
//!   of all episodes pooled, model / reference / ratio, one row per measure × side;
//!   `gait_quality_episodes.csv`: the same rows per episode (for ablation tables over runs);
//! - `summary.md`: mean ± sd of return and length, episode ends, cycle counts, both tables and the
//!   gait-quality tables (pooled and per episode);
//! - `build.txt`: the tfa build (version, git commit) that wrote the folder;
//! - `config.toml`: the resolved evaluation settings with the run's training and environment
//!   configurations (the environment as evaluated).
//!
//! The environment is the run's stored one under the common evaluation protocol
//! (`gait_env::EnvConfig::evaluation`: episodes from frame 0, ending by a fall or the time limit,
//! scored by the thesis reward; for a thesis run nothing changes), so runs trained with different
//! walking levers are compared on the same episodes; `--as-trained` evaluates in the training
//! environment exactly.
//!
//! Episode `k` uses the seed `nn::seed::derive(seed, [k])` for its environment and, unless
//! `--deterministic`, for the policy's sampling RNG, so every episode is reproducible on its own and
//! the output does not depend on how many threads run the episodes.
//!
//! Gait cycles: heel strikes from the vertical GRF of each foot (threshold with hysteresis,
//! [`gait_analysis::ContactThresholds`]); the imitation data has no forces, so its cycles come from
//! kinematic events (Zeni et al. 2008, [`gait_analysis::KinematicEvents`]) on landmark positions
//! computed from its coordinates with the model's kinematics. Table 4.7 (model vs imitation) takes
//! the model's cycles by the same kinematic events ([`gait_analysis::ReportConfig`]'s
//! `model_imitation_detection`), so that a GRF-vs-kinematic event offset does not enter it as a
//! phase error; Table 4.6 and the figures keep the GRF cycles.
//!
//! Gait quality: the model's steps come from the same GRF events, and so do the reference's, on the
//! vertical force its kinematic playback holds (below; kinematic events where there is none), so
//! that a stance under way at the first sample is treated alike: from frame 0 of `AB06-walk.csv`
//! (a right heel strike) both feet are loaded, and neither the reference's nor an episode's first
//! right stance is a counted step. Foot slip from the per-sphere normal force and material-point
//! slip the simulator reports (`SimData::sphere_contacts`), counted above the model's friction
//! transition velocity. The reference's slip comes from a kinematic playback of the imitation
//! motion on the model (`musculo::motion::playback`, as `tfa reference` reports it: Hertz force at
//! zero penetration rate, material-point slip by finite differences); where the playback fails its
//! cells read [`gait_analysis::quality::REFERENCE_SLIP_NOTE`].

use crate::io::write_atomic;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use gait_analysis::{
    CYCLE_POINTS, EpisodeRecord, EventDetection, GaitQuality, GaitSummary, KinematicEvents,
    QualitySettings, ReportConfig, RunCycles, RunReport, collect_cycles, gait_quality,
    left_right_markdown, model_imitation_markdown, plot_run_overlay, plot_stick_figure,
    quality_csv, quality_episodes_csv, quality_episodes_markdown, quality_markdown, quality_rows,
    write_run_report,
};
use gait_env::record::{RecordBuilder, RecordPlan, imitation_cycles, imitation_record};
use gait_env::rollout::run_episodes;
use gait_env::{EnvConfig, EnvSpec, EpisodeSummary, GaitEnv, MusclePredictor};
use rayon::prelude::*;
use serde::Serialize;

use super::train::TrainConfig;
use crate::policy::{CheckpointPolicy, TrainedRun, run_env_spec};

/// Flags of `tfa eval`.
#[derive(clap::Args, Debug, Clone)]
pub struct EvalArgs {
    /// Run folder (config.toml + checkpoint.bin) or a checkpoint file.
    #[arg(long)]
    pub run: PathBuf,
    /// Number of evaluation episodes, 1 to 10 000.
    #[arg(long, default_value_t = 50, value_parser = crate::io::count::<1, 10_000>)]
    pub episodes: usize,
    /// Act with the most probable action (argmax per actuator) instead of sampling.
    #[arg(long)]
    pub deterministic: bool,
    /// Base seed of the episodes (environment and sampling).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Complete gait cycles per foot to analyse (thesis 50), from as many episodes as needed; 1 to
    /// 10 000.
    #[arg(long, default_value_t = 50, value_parser = crate::io::count::<1, 10_000>)]
    pub cycles: usize,
    /// Output folder (default: <run>/eval).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Environment config overriding the one the run was trained with (its config.toml's
    /// [environment]); its obs is replaced by the run's.
    #[arg(long)]
    pub env_config: Option<PathBuf>,
    /// Muscle-predictor file (needed by runs with the augmented observation).
    #[arg(long)]
    pub predictor: Option<PathBuf>,
    /// Go on although the run's model or imitation file changed since training.
    #[arg(long)]
    pub allow_changed_inputs: bool,
    /// Evaluate in the training environment exactly (random starts, early termination, slip
    /// penalty as trained); default: the common protocol (frame-0 starts, episodes end by a fall or
    /// the time limit, thesis reward), which changes nothing for thesis runs.
    #[arg(long)]
    pub as_trained: bool,
}

/// The evaluation settings as written to `config.toml`.
#[derive(Debug, Clone, Serialize)]
struct ResolvedEvalSettings {
    run: PathBuf,
    checkpoint: PathBuf,
    checkpoint_iteration: u64,
    checkpoint_global_step: u64,
    episodes: usize,
    deterministic: bool,
    seed: u64,
    cycles: usize,
    predictor: Option<PathBuf>,
    /// In the training environment exactly (`--as-trained`), or under the common protocol.
    as_trained: bool,
    quality: QualityConfig,
}

/// The gait-quality settings as written to `config.toml` (`[eval.quality]`).
#[derive(Debug, Clone, Serialize)]
struct QualityConfig {
    /// A contact sphere is loaded above this normal force, N.
    sphere_load_n: f64,
    /// The model's friction transition velocity, m/s.
    transition_velocity_m_s: f64,
    /// Heel strikes of both feet closer than this are one landing, s.
    bilateral_window_s: f64,
}

/// Everything `config.toml` of an evaluation holds.
#[derive(Debug, Clone, Serialize)]
struct ResolvedEvalConfig<'a> {
    eval: ResolvedEvalSettings,
    train: &'a TrainConfig,
    env: &'a EnvConfig,
}

/// Mean, sample standard deviation (n − 1; 0 for one value), min and max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

impl Stats {
    /// Mean, sample sd (0 for one value), min and max of `values` (at least one).
    pub fn of(values: impl Iterator<Item = f64>) -> Stats {
        let values: Vec<f64> = values.collect();
        let (mean, sd) = gait_analysis::stats::mean_sd(&values);
        Stats {
            mean,
            sd,
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// One evaluation episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeResult {
    /// Episode number (0-based).
    pub episode: usize,
    /// Its seed.
    pub seed: u64,
    /// Return, length, start frame and how it ended.
    pub summary: EpisodeSummary,
}

/// What an evaluation computed (for `tfa experiment`'s combined table).
#[derive(Debug, Clone)]
pub struct EvalOutcome {
    /// The run's label (folder name).
    pub label: String,
    /// The output folder.
    pub out_dir: PathBuf,
    /// Per-episode results.
    pub episodes: Vec<EpisodeResult>,
    /// Episode returns.
    pub returns: Stats,
    /// Episode lengths (steps).
    pub lengths: Stats,
    /// Complete cycles found per foot `[right, left]`.
    pub cycles: [usize; 2],
    /// The gait-analysis report (None when a foot had no complete cycle).
    pub report: Option<RunReport>,
    /// The imitation data's cycles (None if they could not be computed; the reason is in
    /// `summary.md`).
    pub imitation: Option<GaitSummary>,
    /// The gait-quality measures (None when no episode has two samples; the reason is in
    /// `summary.md`).
    pub quality: Option<EvalQuality>,
}

/// The gait-quality measures of an evaluation.
#[derive(Debug, Clone)]
pub struct EvalQuality {
    /// All episodes pooled.
    pub model: GaitQuality,
    /// The imitation data (force events on its kinematic playback, else kinematic events; no slip
    /// without a playback).
    pub reference: Option<GaitQuality>,
    /// Per episode `(episode number, measures)`, for the episodes with at least two samples.
    pub episodes: Vec<(usize, GaitQuality)>,
}

/// The gait-quality measures of `records` (episode `k` = `records[k]`, events from the GRF) against
/// the imitation `reference` record: the same settings, its events from the vertical force of its
/// contact series ([`EpisodeRecord::grf_from_contacts`]) when the episodes' come from the GRF and it
/// has them, otherwise from its kinematics.
pub fn evaluate_quality(
    records: &[EpisodeRecord],
    reference: &EpisodeRecord,
    model_settings: &QualitySettings,
) -> anyhow::Result<EvalQuality> {
    let usable: Vec<(usize, &EpisodeRecord)> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.len() >= 2)
        .collect();
    if usable.is_empty() {
        bail!("no episode has two recorded samples, so no gait-quality measure is defined");
    }
    let episodes = usable
        .iter()
        .map(|&(k, r)| {
            gait_quality(std::slice::from_ref(r), model_settings)
                .map(|q| (k, q))
                .with_context(|| format!("gait quality of evaluation episode {k}"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let pooled: Vec<EpisodeRecord> = usable.iter().map(|&(_, r)| r.clone()).collect();
    let model = gait_quality(&pooled, model_settings).context("gait quality of the episodes")?;
    let mut reference = reference.clone();
    if reference.grf.is_none() {
        reference.grf = reference.grf_from_contacts();
    }
    let reference_settings = match (&model_settings.detection, &reference.grf) {
        (EventDetection::Grf(_), Some(_)) | (EventDetection::Kinematic(_), _) => *model_settings,
        (EventDetection::Grf(_), None) => QualitySettings {
            detection: EventDetection::Kinematic(KinematicEvents::default()),
            ..*model_settings
        },
    };
    let reference = match gait_quality(std::slice::from_ref(&reference), &reference_settings) {
        Ok(q) => Some(q),
        Err(e) => {
            eprintln!("tfa eval: warning: gait quality of the imitation data not computed: {e}");
            None
        }
    };
    Ok(EvalQuality {
        model,
        reference,
        episodes,
    })
}

/// `gait_quality.md`: the pooled table and the per-episode table.
fn quality_report_markdown(label: &str, q: &EvalQuality) -> String {
    let rows = quality_rows(&q.model, q.reference.as_ref());
    let mut s = quality_markdown(
        &format!(
            "Gait quality of `{label}`: {} episodes pooled ({:.1} s) against the imitation data",
            q.model.records, q.model.duration_s
        ),
        &rows,
    );
    s += "\nPer episode (range ratios against the imitation data):\n\n";
    let per: Vec<(usize, &GaitQuality)> = q.episodes.iter().map(|(k, e)| (*k, e)).collect();
    s += &quality_episodes_markdown(&per, q.reference.as_ref());
    s
}

/// The seed of episode `k` of an evaluation with base seed `seed`.
pub fn episode_seed(seed: u64, k: usize) -> u64 {
    nn::seed::derive(seed, &[k as u64])
}

/// Runs `tfa eval`.
pub fn run(args: EvalArgs) -> anyhow::Result<()> {
    let outcome = evaluate(&args)?;
    println!(
        "{}: {} episodes, return {:.3} ± {:.3}, length {:.1} ± {:.1} steps, cycles right {} / left {} → {}",
        outcome.label,
        outcome.episodes.len(),
        outcome.returns.mean,
        outcome.returns.sd,
        outcome.lengths.mean,
        outcome.lengths.sd,
        outcome.cycles[0],
        outcome.cycles[1],
        outcome.out_dir.join("summary.md").display()
    );
    if let Some(q) = &outcome.quality {
        let rows = quality_rows(&q.model, q.reference.as_ref());
        println!(
            "\n{}",
            quality_markdown(
                &format!(
                    "gait quality ({} episodes pooled; model / reference = imitation data) → {}",
                    q.model.records,
                    outcome.out_dir.join("gait_quality.csv").display()
                ),
                &rows
            )
        );
    }
    Ok(())
}

/// Loads the muscle predictor an `augmented` run needs.
fn load_predictor(
    run: &TrainedRun,
    path: Option<&Path>,
) -> anyhow::Result<Option<Arc<dyn MusclePredictor>>> {
    use super::train::ObsLayout;
    if run.config.obs != ObsLayout::Augmented {
        // The config's `predictor` is ignored (the thesis config names one for every layout); an
        // explicit --predictor is a mistake worth saying.
        if let Some(path) = path {
            bail!(
                "--predictor {}: the run's observation is {:?}, which takes no muscle predictor",
                path.display(),
                run.config.obs
            );
        }
        return Ok(None);
    }
    // Default: the predictor the run was trained with (its config.toml).
    match path.or(run.config.predictor.as_deref()) {
        None => bail!(
            "{}: obs = augmented needs the muscle predictor it was trained with (--predictor FILE)",
            run.dir.join("config.toml").display()
        ),
        Some(path) => Ok(Some(crate::io::load_predictor(path)?)),
    }
}

/// Evaluates a run (see the module documentation) and writes every output.
pub fn evaluate(args: &EvalArgs) -> anyhow::Result<EvalOutcome> {
    if args.episodes == 0 {
        bail!("--episodes 0: expected at least one episode");
    }
    if args.cycles == 0 {
        bail!("--cycles 0: expected at least one cycle per foot");
    }
    let run = TrainedRun::locate(&args.run)?;
    let last_stage = super::train::final_stage_dir(&run.config, &run.dir);
    if last_stage != run.dir && last_stage.join(ppo::run::CHECKPOINT_FILE).is_file() {
        // `tfa eval --run runs/walk` is the first stage's policy, not the walking one.
        eprintln!(
            "tfa: note: {} has fine-tuning stages; this evaluates its first stage (the last stage's policy: --run {})",
            run.dir.display(),
            last_stage.display()
        );
    }
    let predictor = load_predictor(&run, args.predictor.as_deref())?;
    let spec = run_env_spec(
        &run,
        args.env_config.as_deref(),
        predictor,
        args.allow_changed_inputs,
        args.as_trained,
    )?;
    let template = CheckpointPolicy::load(&run, &spec, args.deterministic, args.seed)?;
    let final_dir = args.out.clone().unwrap_or_else(|| run.dir.join("eval"));
    crate::io::refuse_run_folder(&final_dir, "--out")?;
    refuse_foreign_folder(&final_dir)?;
    // Everything is written into a staging folder that replaces the output folder at the end, so
    // an evaluation that fails or is stopped part-way leaves the previous one whole, and no file of
    // an earlier evaluation (e.g. tables of cycles this one does not have) stays beside this one.
    let out_dir = staging_dir(&final_dir);
    if out_dir.exists() {
        std::fs::remove_dir_all(&out_dir)
            .with_context(|| format!("removing the leftover {}", out_dir.display()))?;
    }
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;

    let plan = RecordPlan::new(spec.plan())?;
    let results: Vec<(EpisodeResult, EpisodeRecord)> = (0..args.episodes)
        .into_par_iter()
        .map(|k| run_episode(&spec, &plan, &template, episode_seed(args.seed, k), k))
        .collect::<anyhow::Result<_>>()?;
    let (episodes, records): (Vec<EpisodeResult>, Vec<EpisodeRecord>) = results.into_iter().unzip();
    write_atomic(&out_dir.join("episodes.csv"), &episodes_csv(&episodes))?;

    let label = run.label();
    let imitation = imitation_cycles(&spec, &plan, args.cycles);
    let detection = EventDetection::default();
    let quality_settings = QualitySettings::new(plan.transition_velocity, detection);
    let quality = evaluate_quality(&records, &imitation_record(&spec, &plan), &quality_settings);
    let mut files = Vec::new();
    if let Ok(q) = &quality {
        let rows = quality_rows(&q.model, q.reference.as_ref());
        let per_episode: Vec<(usize, Vec<gait_analysis::QualityRow>)> = q
            .episodes
            .iter()
            .map(|(k, e)| (*k, quality_rows(e, q.reference.as_ref())))
            .collect();
        for (name, text) in [
            ("gait_quality.csv", quality_csv(&rows)),
            (
                "gait_quality.md",
                format!("# {}\n", quality_report_markdown(&label, q)),
            ),
            (
                "gait_quality_episodes.csv",
                quality_episodes_csv(&per_episode),
            ),
        ] {
            write_atomic(&out_dir.join(name), &text)?;
            files.push(out_dir.join(name));
        }
    }
    let set = collect_cycles(&records, &detection, args.cycles, CYCLE_POINTS)
        .context("detecting gait cycles in the evaluation episodes")?;
    let cycles = [set.right.len(), set.left.len()];
    let report_config = ReportConfig {
        cycles_per_side: args.cycles,
        detection,
        ..ReportConfig::default()
    };
    let body_mass = spec.model().total_mass();
    // A report that cannot be computed from the cycles found (e.g. degenerate cycles of a stumbling
    // policy) is reported in the summary instead of failing the evaluation.
    let mut report_error = None;
    let report = if cycles.iter().all(|&n| n > 0) {
        match write_run_report(
            &label,
            &records,
            imitation.as_ref().ok(),
            body_mass,
            &report_config,
            &out_dir,
        ) {
            Ok(report) => Some(report),
            Err(e) => {
                eprintln!("tfa eval: warning: gait report of {label} not written: {e}");
                report_error = Some(e.to_string());
                None
            }
        }
    } else {
        None
    };
    files.extend(report.as_ref().map(|r| r.files.clone()).unwrap_or_default());
    if report.is_none() {
        // No cycle analysis; the stick figure of the first episode still shows what happened.
        if let Some(first) = records.first().filter(|r| r.len() >= 2) {
            let path = out_dir.join("stick_figure.png");
            plot_stick_figure(
                first,
                &report_config.stick,
                &format!("{label}: episode 1"),
                &path,
            )
            .with_context(|| format!("writing {}", path.display()))?;
            files.push(path);
        }
    }
    if let Ok(imit) = &imitation {
        // The reference of Figs. 4.4–4.6 on its own (also when the model has no cycles), drawn as
        // a one-curve overlay so that every legend entry names the imitation data.
        let path = out_dir.join("imitation_gait_cycles.png");
        let curve = RunCycles {
            label: "imitation data, mean",
            summary: imit,
        };
        plot_run_overlay(
            &[curve],
            Some(imit),
            &format!(
                "imitation data ({}): joint angles over the gait cycle",
                spec.config().imitation.display()
            ),
            &path,
        )
        .with_context(|| format!("writing {}", path.display()))?;
        files.push(path);
    }
    let outcome = EvalOutcome {
        label,
        out_dir: out_dir.clone(),
        returns: Stats::of(episodes.iter().map(|e| e.summary.episode_return)),
        lengths: Stats::of(episodes.iter().map(|e| e.summary.length as f64)),
        episodes,
        cycles,
        report,
        imitation: imitation.as_ref().ok().cloned(),
        quality: quality.as_ref().ok().cloned(),
    };
    let settings = ResolvedEvalSettings {
        run: run.dir.clone(),
        checkpoint: run.checkpoint.clone(),
        checkpoint_iteration: template.inner().iteration(),
        checkpoint_global_step: template.inner().global_step(),
        episodes: args.episodes,
        deterministic: args.deterministic,
        seed: args.seed,
        cycles: args.cycles,
        predictor: args.predictor.clone(),
        as_trained: args.as_trained,
        quality: QualityConfig {
            sphere_load_n: quality_settings.sphere_load_n,
            transition_velocity_m_s: quality_settings.transition_velocity_m_s,
            bilateral_window_s: quality_settings.bilateral_window_s,
        },
    };
    let summary = summary_markdown(
        &outcome,
        &settings,
        &spec,
        imitation.as_ref().err(),
        report_error.as_deref(),
        quality.as_ref().err().map(|e| format!("{e:#}")),
    );
    files.extend([out_dir.join("episodes.csv"), out_dir.join("summary.md")]);
    write_atomic(
        &out_dir.join("summary.md"),
        &(summary + &files_section(&files, &out_dir)),
    )?;
    let resolved = ResolvedEvalConfig {
        eval: settings,
        train: &run.config,
        env: spec.config(),
    };
    let text = toml::to_string(&resolved).context("serialising the evaluation configuration")?;
    write_atomic(&out_dir.join(EVAL_CONFIG), &text)?;
    crate::build::write(&out_dir, "evaluated")?;
    replace_folder(&out_dir, &final_dir)?;
    let moved = |p: &PathBuf| match p.strip_prefix(&out_dir) {
        Ok(rest) => final_dir.join(rest),
        Err(_) => p.clone(),
    };
    let mut outcome = outcome;
    outcome.out_dir = final_dir.clone();
    if let Some(r) = outcome.report.as_mut() {
        r.files = r.files.iter().map(moved).collect();
    }
    Ok(outcome)
}

/// The evaluation's own record in its folder (what marks a folder as an evaluation's).
const EVAL_CONFIG: &str = "config.toml";

/// A hidden sibling of `dir` for this process, `.<name>.<role>-<pid>`.
fn hidden_sibling(dir: &Path, role: &str) -> PathBuf {
    let name = dir
        .file_name()
        .map_or("eval".into(), |n| n.to_string_lossy().into_owned());
    dir.with_file_name(format!(".{name}.{role}-{}", std::process::id()))
}

/// The staging folder of an evaluation into `dir`.
fn staging_dir(dir: &Path) -> PathBuf {
    hidden_sibling(dir, "tmp")
}

/// Refuses an output folder that holds files but no evaluation (they would be replaced).
fn refuse_foreign_folder(dir: &Path) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    if entries.count() == 0 {
        return Ok(());
    }
    let is_eval = std::fs::read_to_string(dir.join(EVAL_CONFIG))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.get("eval").is_some_and(toml::Value::is_table));
    if is_eval {
        return Ok(());
    }
    anyhow::bail!(
        "--out {}: holds files but no evaluation ({EVAL_CONFIG} with an [eval] table); choose an empty or new folder",
        dir.display()
    )
}

/// Puts the finished `staging` folder in the place of `dir` (the previous evaluation removed).
fn replace_folder(staging: &Path, dir: &Path) -> anyhow::Result<()> {
    let old = hidden_sibling(dir, "old");
    if dir.exists() {
        std::fs::rename(dir, &old)
            .with_context(|| format!("moving the previous {} aside", dir.display()))?;
    }
    std::fs::rename(staging, dir)
        .with_context(|| format!("moving {} to {}", staging.display(), dir.display()))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).with_context(|| format!("removing {}", old.display()))?;
    }
    Ok(())
}

/// One episode under a copy of `template` seeded with `seed`, recorded for the analysis.
fn run_episode(
    spec: &Arc<EnvSpec>,
    plan: &RecordPlan,
    template: &CheckpointPolicy,
    seed: u64,
    episode: usize,
) -> anyhow::Result<(EpisodeResult, EpisodeRecord)> {
    let mut policy = template.fork(seed);
    let mut env = GaitEnv::new(spec.clone(), seed);
    let mut builder = RecordBuilder::new(plan, spec.config().sim.control_dt);
    let stats = run_episodes(&mut env, &mut policy, 1, |env, _, _| {
        builder.push(env.sim().plan(), env.sim().data());
        Ok(())
    })
    .with_context(|| format!("evaluation episode {episode} (seed {seed})"))?;
    let summary = stats.episodes[0];
    Ok((
        EpisodeResult {
            episode,
            seed,
            summary,
        },
        builder.finish(),
    ))
}

/// `episodes.csv`.
fn episodes_csv(episodes: &[EpisodeResult]) -> String {
    let mut s = String::from("episode,seed,start_frame,return,length,status\n");
    for e in episodes {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            e.episode,
            e.seed,
            e.summary.start_frame,
            e.summary.episode_return,
            e.summary.length,
            e.summary.status.label()
        ));
    }
    s
}

/// `summary.md` without its file list.
fn summary_markdown(
    o: &EvalOutcome,
    settings: &ResolvedEvalSettings,
    spec: &EnvSpec,
    imitation_error: Option<&String>,
    report_error: Option<&str>,
    quality_error: Option<String>,
) -> String {
    let mut s = format!("# Evaluation of `{}`\n\n", o.label);
    s += &format!(
        "- checkpoint: `{}` (iteration {}, {} environment steps)\n",
        settings.checkpoint.display(),
        settings.checkpoint_iteration,
        settings.checkpoint_global_step
    );
    s += &format!(
        "- policy: {} (base seed {}); observation `{}` ({} values); {} episodes of at most {} steps\n\n",
        if settings.deterministic {
            "deterministic (most probable action per actuator)"
        } else {
            "stochastic (sampled, seeded per episode)"
        },
        settings.seed,
        spec.config().obs,
        spec.obs_len(),
        o.episodes.len(),
        spec.config().episode.max_episode_steps
    );
    s += "| | mean | sd | min | max |\n|---|---|---|---|---|\n";
    for (name, st) in [("return", o.returns), ("length (steps)", o.lengths)] {
        // One episode has no sample sd (Stats::of gives 0 for it).
        let sd = if o.episodes.len() > 1 {
            format!("{:.3}", st.sd)
        } else {
            "-".to_string()
        };
        s += &format!(
            "| {name} | {:.3} | {sd} | {:.3} | {:.3} |\n",
            st.mean, st.min, st.max
        );
    }
    let mut ends: Vec<(&str, usize)> = Vec::new();
    for e in &o.episodes {
        let label = e.summary.status.label();
        match ends.iter_mut().find(|(l, _)| *l == label) {
            Some((_, n)) => *n += 1,
            None => ends.push((label, 1)),
        }
    }
    let ends: Vec<String> = ends.iter().map(|(l, n)| format!("{l} × {n}")).collect();
    s += &format!(
        "\nsd: sample standard deviation (`-` for one episode). Episode ends: {}.\n\n",
        ends.join(", ")
    );
    s += "## Gait cycles\n\n";
    s += &format!(
        "Model: {} complete right and {} complete left cycles (target {} per foot; heel strikes from the \
         vertical GRF with hysteresis).\n",
        o.cycles[0], o.cycles[1], settings.cycles
    );
    match (&o.imitation, imitation_error) {
        (Some(imit), _) => {
            s += &format!(
                "Imitation data: {} right and {} left cycles (kinematic events, Zeni et al. 2008).\n\n",
                imit.right.n_cycles(),
                imit.left.n_cycles()
            )
        }
        (None, Some(e)) => s += &format!("Imitation data: no cycles ({e}).\n\n"),
        (None, None) => s += "\n",
    }
    match &o.report {
        Some(r) => {
            s += &left_right_markdown(&[(o.label.as_str(), r.left_right.as_slice())]);
            s += "\n";
            if let Some(e) = &r.model_imitation_error {
                s += &format!("**Table 4.7 could not be computed**: {e}.\n\n");
            }
            if !r.model_imitation.is_empty() {
                s += &format!(
                    "Table 4.7 compares the model's cycles found by the imitation's own event detection \
                     (kinematic events, so that both start at the same kind of heel strike): {} right and \
                     {} left.\n\n",
                    r.model_imitation_cycles[0], r.model_imitation_cycles[1]
                );
                s += &model_imitation_markdown(&[(o.label.as_str(), r.model_imitation.as_slice())]);
                s += "\n";
            }
        }
        None if report_error.is_some() => {
            s += &format!(
                "**The gait report could not be computed** from {} right and {} left cycles: {}.\n\n",
                o.cycles[0],
                o.cycles[1],
                report_error.unwrap_or_default()
            );
        }
        None => {
            s += &format!(
                "**{} complete cycles on the right, {} on the left**: the episodes are too short for gait \
                 cycles (a cycle needs two heel strikes of the same foot with a toe-off between them). \
                 The symmetry tables (Tables 4.6, 4.7) and the gait-cycle figures need at least one complete \
                 cycle per foot and were not written.\n\n",
                o.cycles[0], o.cycles[1]
            );
        }
    }
    match (&o.quality, quality_error) {
        (Some(q), _) => s += &format!("## {}\n", quality_report_markdown(&o.label, q)),
        (None, e) => {
            s += &format!(
                "## Gait quality\n\nNot computed: {}.\n",
                e.unwrap_or_default()
            )
        }
    }
    s += "\n";
    s
}

fn files_section(files: &[PathBuf], dir: &Path) -> String {
    let mut s = String::from("## Files\n\n");
    for f in files {
        let name = f.strip_prefix(dir).unwrap_or(f);
        s += &format!("- `{}`\n", name.display());
    }
    s += "- `config.toml`\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_use_the_sample_sd() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0].into_iter());
        assert_eq!((s.mean, s.min, s.max), (2.5, 1.0, 4.0));
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(Stats::of([7.0].into_iter()).sd, 0.0);
    }

    /// The reference's steps are counted as an episode's: the imitation record evaluated as if it
    /// were an episode with the force of its own playback gives the reference's figures exactly. On
    /// `AB06-walk.csv` from frame 0 (both feet loaded: the right stance is under way) the steps
    /// alternate and the right foot has one strike fewer in the 10.5 s: the parity of the window.
    #[test]
    fn the_reference_steps_are_counted_like_an_episodes() {
        use gait_env::record::{RecordPlan, imitation_record};
        let spec = crate::test_support::thesis_spec_imitating(Path::new("data/AB06-walk.csv"));
        let plan = RecordPlan::new(spec.plan()).unwrap();
        let reference = imitation_record(&spec, &plan);
        assert!(reference.grf.is_none());
        let mut as_episode = reference.clone();
        as_episode.grf = reference.grf_from_contacts();
        let grf = as_episode.grf.as_ref().unwrap();
        assert!(
            grf.right[0] > 20.0 && grf.left[0] > 20.0,
            "both feet loaded at frame 0"
        );
        let settings = QualitySettings::new(plan.transition_velocity, EventDetection::default());
        let q = evaluate_quality(&[as_episode], &reference, &settings).unwrap();
        let r = q.reference.unwrap();
        assert_eq!(r, q.model);
        assert_eq!((r.right.steps, r.left.steps), (8, 9));
        assert_eq!(r.alternation, Some(1.0));
        assert_eq!(r.step_stats.imbalance_beyond_parity(), Some(0.0));
    }

    #[test]
    fn episode_seeds_differ_and_are_stable() {
        assert_eq!(episode_seed(0, 3), episode_seed(0, 3));
        assert_ne!(episode_seed(0, 3), episode_seed(0, 4));
        assert_ne!(episode_seed(0, 3), episode_seed(1, 3));
    }
}
