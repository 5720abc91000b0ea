//! `tfa export-policy`: a trained run as one JSON file that a reader outside tfa can act with —
//! the policy and value networks, the observation normaliser, the observation layout (thesis
//! Table A.1 order, names, units), the action mapping (categories per actuator, their values), the
//! model, imitation and checkpoint files with their SHA-256, the environment configuration, and a
//! format version. The format is documented in `docs/policy_export.md`; the networks part is
//! `ppo::export`.
//!
//! Why one JSON file and no binary: every language reads JSON with its standard library (the
//! OpenSim rollout tool needs only `json` and numpy), the f32 weights are written as their shortest
//! round-trip decimals so they read back bit for bit, and the thesis network (91 → 228 → 228 →
//! 85, value 91 → 228 → 228 → 1) is about 2 MB — small enough that a binary blob with its
//! endianness, offsets and a second file to keep in step would buy nothing.

use std::path::{Path, PathBuf};

use anyhow::Context;
use ppo::export::{ExportedAgent, ExportedHead};
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::policy::{TrainedRun, run_environment};

/// Name of the export format (the `format` field).
pub const FORMAT: &str = "tfa-policy";
/// Version of the export format (the `version` field); bumped on any incompatible change.
pub const FORMAT_VERSION: u32 = 1;
/// The OpenSim model the thesis tfa model was imported from (`models/README.md`).
const THESIS_OSIM: &str = "models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim";

/// Flags of `tfa export-policy`.
#[derive(clap::Args)]
pub struct ExportPolicyArgs {
    /// The trained run: its folder, or its checkpoint file.
    #[arg(long)]
    pub run: PathBuf,
    /// Output file (`.json`).
    #[arg(long)]
    pub out: PathBuf,
    /// Environment config overriding the one the run was trained with (default: the run's stored
    /// `[environment]`; configs/env.toml for a run from before environments were stored).
    #[arg(long, alias = "env-config")]
    pub config: Option<PathBuf>,
    /// Go on although the run's model or imitation file changed since training.
    #[arg(long)]
    pub allow_changed_inputs: bool,
    /// The OpenSim model the environment's model was imported from (recorded with its SHA-256 for
    /// `tools/opensim_rollout.py`).
    #[arg(long, default_value = THESIS_OSIM)]
    pub osim: PathBuf,
}

/// A file the policy depends on, with its SHA-256 (lower-case hex).
#[derive(Debug, Serialize)]
struct FileRef {
    path: String,
    sha256: String,
}

/// One observation entry.
#[derive(Debug, Serialize)]
struct ObsEntry {
    /// 0-based position in the observation vector.
    index: usize,
    /// Name (`gait_env::observation`).
    name: String,
    /// SI unit, or `1` for dimensionless.
    unit: &'static str,
}

/// One actuator of the action.
#[derive(Debug, Serialize)]
struct ActuatorEntry {
    /// OpenSim name (muscle or coordinate actuator).
    name: String,
    /// Lowest control (category 0).
    low: f64,
    /// Highest control (last category).
    high: f64,
    /// The control of each category (categorical policies).
    values: Vec<f64>,
}

/// The gait-specific header around the exported networks.
#[derive(Debug, Serialize)]
struct PolicyFile<'a> {
    format: &'static str,
    version: u32,
    created_by: String,
    run: RunInfo,
    environment: EnvironmentInfo,
    observation: ObservationInfo,
    action: ActionInfo,
    agent: &'a ExportedAgent,
    /// The muscle predictor of an augmented observation, as served.
    #[serde(skip_serializing_if = "Option::is_none")]
    predictor: Option<PredictorExport>,
}

/// The served muscle predictor (`muscle_predictor::Predictor::served_layers`): the augmented
/// observation is the 46 reduced values followed by `layers` applied to them.
#[derive(Debug, Serialize)]
struct PredictorExport {
    file: FileRef,
    /// The observation entries it reads (the reduced layout, in order).
    input_names: Vec<String>,
    /// What it predicts (fibre force / F₀, length / l₀ᴹ, velocity / (v_max·l₀ᴹ) per muscle).
    output_names: Vec<String>,
    /// y = act(W·x + b) per layer, from the raw reduced values (standardisation folded in);
    /// f32 arithmetic; tfa's tanh is `nn::fast_tanh` (within 1e-6 of tanh).
    layers: Vec<PredictorLayer>,
}

#[derive(Debug, Serialize)]
struct PredictorLayer {
    inputs: usize,
    outputs: usize,
    /// Rows of W (`outputs` rows of `inputs` values; bfloat16-exact f32).
    weight: Vec<Vec<f32>>,
    bias: Vec<f32>,
    /// `none`, `relu` or `tanh`.
    activation: &'static str,
}

/// The predictor of `path` as served, for the export.
fn predictor_export(path: &Path) -> anyhow::Result<PredictorExport> {
    let predictor = muscle_predictor::Predictor::load(path)
        .with_context(|| format!("loading the muscle predictor {}", path.display()))?;
    Ok(PredictorExport {
        file: file_ref(path)?,
        input_names: predictor.input_names().to_vec(),
        output_names: predictor.output_names().to_vec(),
        layers: predictor
            .served_layers()
            .into_iter()
            .map(|l| PredictorLayer {
                inputs: l.inputs,
                outputs: l.outputs,
                weight: l.weight.chunks(l.inputs).map(<[f32]>::to_vec).collect(),
                bias: l.bias,
                activation: l.activation,
            })
            .collect(),
    })
}

#[derive(Debug, Serialize)]
struct RunInfo {
    label: String,
    checkpoint: FileRef,
    iteration: u64,
    global_step: u64,
    /// The run's `config.toml` as written by `tfa train`.
    train_config_toml: String,
}

#[derive(Debug, Serialize)]
struct EnvironmentInfo {
    /// tfa model files (`<stem>.urdf` + `<stem>.toml`, or the `.osim`).
    model: Vec<FileRef>,
    /// The OpenSim model they were imported from.
    opensim_model: FileRef,
    imitation: FileRef,
    control_dt: f64,
    min_pelvis_height: f64,
    max_episode_steps: usize,
    /// The resolved environment configuration (reward weights, episode settings, simulator).
    config_toml: String,
    /// The muscle predictor of an augmented observation.
    predictor: Option<FileRef>,
}

#[derive(Debug, Serialize)]
struct ObservationInfo {
    layout: String,
    length: usize,
    entries: Vec<ObsEntry>,
    /// With `phase_input`: φ of every imitation frame (`gait_env::GaitPhase::at`); the last two
    /// entries are (sin 2πφ, cos 2πφ) of the state's frame, rounded to f32.
    #[serde(skip_serializing_if = "Option::is_none")]
    gait_phase: Option<Vec<f64>>,
}

#[derive(Debug, Serialize)]
struct ActionInfo {
    /// `categorical` or `gaussian`.
    kind: &'static str,
    categories: Option<usize>,
    /// `argmax`: the first most probable category of each actuator.
    deterministic: &'static str,
    /// How the policy outputs map to actuators.
    logits_layout: &'static str,
    actuators: Vec<ActuatorEntry>,
}

/// SHA-256 of a file, naming it when it cannot be read.
fn file_ref(path: &Path) -> anyhow::Result<FileRef> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let digest = Sha256::digest(&bytes);
    Ok(FileRef {
        path: path.display().to_string(),
        sha256: digest.iter().map(|b| format!("{b:02x}")).collect(),
    })
}

/// The files of a model path: the `.osim` itself, or `<stem>.urdf` and `<stem>.toml`.
fn model_files(path: &Path) -> anyhow::Result<Vec<FileRef>> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("osim"))
    {
        return Ok(vec![file_ref(path)?]);
    }
    ["urdf", "toml"]
        .iter()
        .map(|ext| file_ref(&PathBuf::from(format!("{}.{ext}", path.display()))))
        .collect()
}

/// Writes the export.
pub fn run(args: ExportPolicyArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.out.extension().is_some_and(|e| e == "json"),
        "--out {}: expected a .json file",
        args.out.display()
    );
    let run =
        TrainedRun::locate(&args.run).with_context(|| format!("--run {}", args.run.display()))?;
    crate::io::refuse_run_file(&args.out, "--out")?;
    let env_config = run_environment(&run, args.config.as_deref(), args.allow_changed_inputs)?;
    let spec = crate::io::env_spec(env_config, run.config.predictor.as_deref())
        .context("export-policy")?;
    let space = ppo::ActionSpace::new(spec.control_ranges()).context("gait control ranges")?;
    let (agent, stored) = ExportedAgent::from_checkpoint(&run.checkpoint, &space)?;
    run.check_checkpoint_config(&stored)?;
    anyhow::ensure!(
        agent.policy.inputs == spec.obs_len(),
        "{}: the policy takes {} observation values, the environment ({} observation) gives {}",
        run.checkpoint.display(),
        agent.policy.inputs,
        spec.config().obs,
        spec.obs_len()
    );
    let config = spec.config();
    let (kind, categories) = match agent.head {
        ExportedHead::Categorical { categories } => ("categorical", Some(categories)),
        ExportedHead::Gaussian { .. } => ("gaussian", None),
    };
    let actuators = spec
        .control_names()
        .iter()
        .zip(spec.control_ranges())
        .map(|(name, &(low, high))| ActuatorEntry {
            name: name.clone(),
            low,
            high,
            // The same expression as `ppo::policy::Policy::env_action`.
            values: categories.map_or_else(Vec::new, |k| {
                (0..k)
                    .map(|c| low + c as f64 * (high - low) / (k - 1) as f64)
                    .collect()
            }),
        })
        .collect();
    let file = PolicyFile {
        format: FORMAT,
        version: FORMAT_VERSION,
        created_by: format!("tfa {} export-policy", env!("CARGO_PKG_VERSION")),
        run: RunInfo {
            label: run.label(),
            checkpoint: file_ref(&run.checkpoint)?,
            iteration: agent.iteration,
            global_step: agent.global_step,
            train_config_toml: std::fs::read_to_string(run.dir.join(ppo::run::CONFIG_FILE))
                .with_context(|| {
                    format!("cannot read {}", run.dir.join("config.toml").display())
                })?,
        },
        environment: EnvironmentInfo {
            model: model_files(&config.model)?,
            opensim_model: file_ref(&args.osim).context("--osim")?,
            imitation: file_ref(&config.imitation)?,
            control_dt: config.sim.control_dt,
            min_pelvis_height: config.episode.min_pelvis_height,
            max_episode_steps: config.episode.max_episode_steps,
            config_toml: config.to_toml(),
            predictor: match config.obs {
                gait_env::ObsLayout::Augmented => {
                    run.config.predictor.as_deref().map(file_ref).transpose()?
                }
                _ => None,
            },
        },
        observation: ObservationInfo {
            layout: config.obs.to_string(),
            length: spec.obs_len(),
            // The environment's names: the layout's, then the gait phase with `phase_input`.
            entries: spec
                .obs_names()
                .into_iter()
                .enumerate()
                .map(|(index, (name, unit))| ObsEntry { index, name, unit })
                .collect(),
            gait_phase: spec
                .phase()
                .map(|p| (0..spec.imitation().n_frames()).map(|f| p.at(f)).collect()),
        },
        action: ActionInfo {
            kind,
            categories,
            deterministic: "argmax",
            logits_layout: "output j*K + k is the logit of category k of actuator j",
            actuators,
        },
        agent: &agent,
        predictor: match (config.obs, run.config.predictor.as_deref()) {
            (gait_env::ObsLayout::Augmented, Some(path)) => Some(predictor_export(path)?),
            _ => None,
        },
    };
    let json = serde_json::to_string(&file).context("serialising the export")?;
    if let Some(folder) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("cannot create {}", folder.display()))?;
    }
    crate::io::write_atomic(&args.out, &json)?;
    crate::io::write_atomic(&crate::io::config_path_for(&args.out), &config.to_toml())?;
    println!(
        "exported {} (iteration {}, {} observation, {} policy{}, {} parameters): {}",
        run.label(),
        agent.iteration,
        config.obs,
        kind,
        categories.map_or_else(String::new, |k| format!(" with {k} categories")),
        count_params(&agent),
        args.out.display()
    );
    Ok(())
}

/// Weights and biases of both networks.
fn count_params(agent: &ExportedAgent) -> usize {
    [&agent.policy, &agent.value]
        .iter()
        .flat_map(|n| &n.layers)
        .map(|l| match l {
            ppo::export::ExportedLayer::Linear { weight, bias } => {
                weight.iter().map(Vec::len).sum::<usize>() + bias.len()
            }
            _ => 0,
        })
        .sum()
}
