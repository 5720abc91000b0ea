//! `tfa compare-rollouts`: two rollouts of one policy side by side — typically
//! `tfa record --deterministic --csv` against `tools/opensim_rollout.py run` (issue 18's closed-loop
//! comparison, `docs/opensim_validation.md`). Both per-step CSVs are read with
//! `gait_env::record::read_steps_csv`; each episode's coordinates are replayed kinematically on the
//! environment's model (`gait_env::record::motion_record`), so both get the same gait-quality
//! measures whatever simulated them (events from the kinematics, slip from the kinematic contact
//! playback), beside the imitation data's. Joint angles are compared over a window from the start
//! (`gait_analysis::quality::compare`).
//!
//! Writes into `--out`: `comparison.md` (episode, joint RMS and gait-quality tables), `joints.csv`
//! (RMS difference per coordinate), `gait_quality.csv` (measure, side, unit, a, b, relative
//! difference, within tolerance, reference) and `config.toml` (the resolved settings and the
//! environment).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use gait_analysis::quality::{ComparisonRow, compare_quality, rms_difference};
use gait_analysis::{EventDetection, KinematicEvents, QualitySettings, gait_quality};
use gait_env::EnvConfig;
use gait_env::record::{
    RecordPlan, RecordedEpisode, imitation_record, motion_record, read_steps_csv,
};
use musculo::model::MotionType;
use serde::Serialize;

use crate::io::{config_path_for, write_atomic};

/// Flags of `tfa compare-rollouts`.
#[derive(clap::Args, Debug)]
pub struct CompareRolloutsArgs {
    /// The first per-step CSV (`tfa record --csv`).
    pub a: PathBuf,
    /// The second per-step CSV (`tools/opensim_rollout.py run --csv`, or another `tfa record --csv`).
    pub b: PathBuf,
    /// Names of the two rollouts in the tables, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "tfa,OpenSim")]
    pub labels: Vec<String>,
    /// Environment config (model, imitation data, control step). Default: the one written next to
    /// the first CSV (`<a>.config.toml`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The episode of each file to compare.
    #[arg(long, default_value_t = 0)]
    pub episode: usize,
    /// Joint angles are compared over this many seconds from the start (issue 18: the first second).
    #[arg(long, default_value_t = 1.0)]
    pub window: f64,
    /// A gait measure agrees when |b − a| / |a| is at most this (issue 18: 20 %).
    #[arg(long, default_value_t = 0.2)]
    pub tolerance: f64,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// One rollout's episode figures.
#[derive(Debug, Clone, Serialize)]
pub struct RolloutSummary {
    /// Its label.
    pub label: String,
    /// Its per-step CSV.
    pub file: String,
    /// Steps taken.
    pub steps: usize,
    /// Status of the last row.
    pub status: String,
    /// Undiscounted return.
    pub total_reward: f64,
}

/// RMS difference of one coordinate over the window.
#[derive(Debug, Clone, Serialize)]
pub struct JointDifference {
    /// Model coordinate name.
    pub coordinate: String,
    /// `deg` (rotations) or `mm` (translations).
    pub unit: &'static str,
    /// The RMS difference in that unit.
    pub rms: f64,
}

/// What `tfa compare-rollouts` computed.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The two rollouts.
    pub rollouts: [RolloutSummary; 2],
    /// Samples compared (rows from the reset on, within the window and in both files).
    pub window_samples: usize,
    /// Per coordinate.
    pub joints: Vec<JointDifference>,
    /// RMS over every rotational coordinate and sample, degrees.
    pub rotation_rms_deg: f64,
    /// The gait-quality rows.
    pub quality: Vec<ComparisonRow>,
}

/// The resolved settings, written to `config.toml`.
#[derive(Serialize)]
struct ResolvedCompare<'a> {
    command: &'static str,
    a: String,
    b: String,
    labels: &'a [String],
    config: String,
    episode: usize,
    window_s: f64,
    tolerance: f64,
    out: String,
}

/// Runs `tfa compare-rollouts`.
pub fn run(args: CompareRolloutsArgs) -> anyhow::Result<()> {
    let comparison = compare(&args)?;
    let [a, b] = &comparison.rollouts;
    println!(
        "{}: {} steps ({}), return {:.2}; {}: {} steps ({}), return {:.2}",
        a.label, a.steps, a.status, a.total_reward, b.label, b.steps, b.status, b.total_reward
    );
    println!(
        "joint angles, first {:.2} s ({} samples): rotations RMS {:.2}°",
        args.window, comparison.window_samples, comparison.rotation_rms_deg
    );
    let judged: Vec<bool> = comparison
        .quality
        .iter()
        .filter_map(|r| r.within(args.tolerance))
        .collect();
    println!(
        "gait measures within {:.0} %: {} of {}; tables in {}",
        100.0 * args.tolerance,
        judged.iter().filter(|&&w| w).count(),
        judged.len(),
        args.out.join("comparison.md").display()
    );
    Ok(())
}

fn rollout<'e>(
    path: &Path,
    episodes: &'e [RecordedEpisode],
    episode: usize,
) -> anyhow::Result<&'e RecordedEpisode> {
    episodes
        .iter()
        .find(|e| e.episode == episode)
        .with_context(|| {
            format!(
                "{}: no episode {episode} (the file holds episodes {})",
                path.display(),
                episodes
                    .iter()
                    .map(|e| e.episode.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}

/// Why an episode's record stops before the episode ended, if it does: its last row is neither
/// `truncated` nor `terminated:…` (stopped by `--steps`, or a file cut short).
fn cut_short(e: &RecordedEpisode) -> Option<String> {
    if e.unrecorded_end.is_some() {
        return None;
    }
    let last = e.status.last()?;
    (last != "truncated" && !last.starts_with("terminated")).then(|| {
        format!(
            "episode {} ends on a `{last}` row at {:.2} s, not on a truncated or terminated one (stopped early by --steps, or the file is cut short); its length is what was recorded",
            e.episode,
            e.time.last().copied().unwrap_or(0.0)
        )
    })
}

/// Reads both files, compares them and writes the outputs.
pub fn compare(args: &CompareRolloutsArgs) -> anyhow::Result<Comparison> {
    if args.labels.len() != 2 || args.labels.iter().any(|l| l.is_empty()) {
        bail!(
            "--labels {}: expected two names separated by a comma (e.g. tfa,OpenSim)",
            args.labels.join(",")
        );
    }
    if !(args.window > 0.0 && args.window.is_finite()) {
        bail!(
            "--window {}: expected a positive number of seconds",
            args.window
        );
    }
    if !(args.tolerance >= 0.0 && args.tolerance.is_finite()) {
        bail!(
            "--tolerance {}: expected a fraction ≥ 0 (0.2 = 20 %)",
            args.tolerance
        );
    }
    let config_path = args
        .config
        .clone()
        .unwrap_or_else(|| config_path_for(&args.a));
    if !config_path.exists() {
        bail!(
            "{}: not found (the environment config written next to {}; pass --config)",
            config_path.display(),
            args.a.display()
        );
    }
    let mut config = EnvConfig::from_file(&config_path)?;
    // The replay needs the model and the imitation data only; no predictor, whatever layout was run.
    config.obs = gait_env::ObsLayout::Complete;
    let spec = gait_env::EnvSpec::load(config, None)?;
    let model = spec.model();
    let names: Vec<String> = model.coordinates.iter().map(|c| c.name.clone()).collect();

    let files_a = read_steps_csv(&args.a, model)?;
    let files_b = read_steps_csv(&args.b, model)?;
    let ea = rollout(&args.a, &files_a, args.episode)?;
    let eb = rollout(&args.b, &files_b, args.episode)?;
    for (path, e) in [(&args.a, ea), (&args.b, eb)] {
        if let Some(note) = cut_short(e) {
            eprintln!("tfa compare-rollouts: warning: {}: {note}", path.display());
        }
    }

    let dt = spec.config().sim.control_dt;
    let in_window = (args.window / dt).round() as usize + 1;
    let window_samples = in_window.min(ea.time.len()).min(eb.time.len());
    let column = |e: &RecordedEpisode, c: usize| -> Vec<f64> {
        e.coordinates.iter().map(|q| q[c]).collect()
    };
    let mut joints = Vec::new();
    let (mut squares, mut count) = (0.0, 0usize);
    for (c, coordinate) in model.coordinates.iter().enumerate() {
        if coordinate.locked {
            continue;
        }
        let rotation = coordinate.motion_type == MotionType::Rotational;
        let (x, y) = (column(ea, c), column(eb, c));
        let Some(rms) = rms_difference(&x, &y, window_samples) else {
            continue;
        };
        if rotation {
            squares += rms * rms * window_samples as f64;
            count += window_samples;
        }
        joints.push(JointDifference {
            coordinate: coordinate.name.clone(),
            unit: if rotation { "deg" } else { "mm" },
            rms: if rotation {
                rms.to_degrees()
            } else {
                1e3 * rms
            },
        });
    }
    let rotation_rms_deg = if count > 0 {
        (squares / count as f64).sqrt().to_degrees()
    } else {
        f64::NAN
    };

    let plan = RecordPlan::new(spec.plan())?;
    let settings = QualitySettings::new(
        plan.transition_velocity,
        EventDetection::Kinematic(KinematicEvents::default()),
    );
    let quality_of = |e: &RecordedEpisode, label: &str| {
        gait_quality(&[motion_record(&spec, &plan, &e.motion(&names))], &settings)
            .with_context(|| format!("gait quality of the {label} rollout"))
    };
    let qa = quality_of(ea, &args.labels[0])?;
    let qb = quality_of(eb, &args.labels[1])?;
    let reference = gait_quality(&[imitation_record(&spec, &plan)], &settings).ok();
    let quality = compare_quality(&qa, &qb, reference.as_ref());

    let summary = |label: &str, path: &Path, e: &RecordedEpisode| RolloutSummary {
        label: label.to_string(),
        file: path.display().to_string(),
        steps: e.steps(),
        status: e.final_status().to_string(),
        total_reward: e.total_reward(),
    };
    let comparison = Comparison {
        rollouts: [
            summary(&args.labels[0], &args.a, ea),
            summary(&args.labels[1], &args.b, eb),
        ],
        window_samples,
        joints,
        rotation_rms_deg,
        quality,
    };

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_atomic(
        &args.out.join("comparison.md"),
        &markdown(&comparison, args, dt),
    )?;
    write_atomic(&args.out.join("joints.csv"), &joints_csv(&comparison))?;
    write_atomic(
        &args.out.join("gait_quality.csv"),
        &quality_csv(&comparison, args.tolerance),
    )?;
    let resolved = ResolvedCompare {
        command: "tfa compare-rollouts",
        a: args.a.display().to_string(),
        b: args.b.display().to_string(),
        labels: &args.labels,
        config: config_path.display().to_string(),
        episode: args.episode,
        window_s: args.window,
        tolerance: args.tolerance,
        out: args.out.display().to_string(),
    };
    let text = format!(
        "{}\n[environment]\n{}",
        toml::to_string(&resolved)?,
        spec.config().to_toml()
    );
    write_atomic(&args.out.join("config.toml"), &text)?;
    Ok(comparison)
}

fn side_label(side: Option<gait_analysis::Side>) -> &'static str {
    side.map_or("both", gait_analysis::Side::label)
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.digits$}"))
}

fn markdown(c: &Comparison, args: &CompareRolloutsArgs, dt: f64) -> String {
    let [a, b] = &c.rollouts;
    let mut s = format!(
        "# {} against {}\n\n`tfa compare-rollouts {} {}` (episode {}; tables: `gait_analysis::quality::compare`)\n\n",
        b.label,
        a.label,
        args.a.display(),
        args.b.display(),
        args.episode
    );
    s += "| rollout | steps | end | return |\n|---|---|---|---|\n";
    for r in &c.rollouts {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} |",
            r.label, r.steps, r.status, r.total_reward
        );
    }
    let _ = writeln!(
        s,
        "\n{} length / {} length: {:.2}\n",
        b.label,
        a.label,
        b.steps as f64 / a.steps.max(1) as f64
    );
    let _ = writeln!(
        s,
        "## Joint angles, first {:.2} s ({} samples at {} s)\n\nRotations together: RMS {:.2}°\n\n| coordinate | RMS difference |\n|---|---|",
        args.window, c.window_samples, dt, c.rotation_rms_deg
    );
    for j in &c.joints {
        let _ = writeln!(s, "| {} | {:.2} {} |", j.coordinate, j.rms, j.unit);
    }
    let _ = writeln!(
        s,
        "\n## Gait quality (kinematic replay on the model: events from the kinematics, slip from the contact playback)\n\n\
         | measure | side | unit | {} | {} | difference | within {:.0} % | reference |\n|---|---|---|---|---|---|---|---|",
        a.label,
        b.label,
        100.0 * args.tolerance
    );
    for r in &c.quality {
        let digits = if r.measure == gait_analysis::QualityMeasure::Steps {
            0
        } else {
            3
        };
        let within = match r.within(args.tolerance) {
            Some(true) => "yes",
            Some(false) => "no",
            None => "–",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.measure.label(),
            side_label(r.side),
            r.measure.unit(),
            cell(r.a, digits),
            cell(r.b, digits),
            r.relative_difference
                .map_or("–".to_string(), |d| format!("{:+.0} %", 100.0 * d)),
            within,
            cell(r.reference, digits)
        );
    }
    s
}

fn joints_csv(c: &Comparison) -> String {
    let mut s = String::from("coordinate,unit,rms\n");
    for j in &c.joints {
        let _ = writeln!(s, "{},{},{}", j.coordinate, j.unit, j.rms);
    }
    s
}

fn quality_csv(c: &Comparison, tolerance: f64) -> String {
    let number = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let mut s =
        String::from("measure,side,unit,a,b,relative_difference,within_tolerance,reference\n");
    for r in &c.quality {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            r.measure.key(),
            side_label(r.side),
            r.measure.unit(),
            number(r.a),
            number(r.b),
            number(r.relative_difference),
            r.within(tolerance).map_or(String::new(), |w| w.to_string()),
            number(r.reference)
        );
    }
    s
}
