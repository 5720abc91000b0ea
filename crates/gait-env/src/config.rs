//! [`EnvConfig`]: every setting of the environment, read from `configs/env.toml`.
//!
//! One source of truth: the thesis defaults live only in `configs/env.toml`, which
//! [`EnvConfig::thesis`] embeds at compile time. A config file must give every field (so what ran is
//! always fully written down); only `[sim]` may be left out, taking `musculo::sim::SimConfig`'s
//! defaults, and the levers below, which are off when absent.
//!
//! # Walking levers (issue 13 part 3; off by default, so the thesis configuration is unchanged)
//!
//! From DeepMimic (Peng, Abbeel, Levine, van de Panne 2018, "DeepMimic: Example-guided deep
//! reinforcement learning of physics-based character skills", ACM TOG 37(4):143,
//! doi:10.1145/3197517.3201311), §5 and §6:
//! - **reference-state initialisation** — [`EpisodeConfig::random_start`]: the episode starts at a
//!   uniformly drawn reference frame, coordinates *and* speeds from that frame, and the imitation
//!   targets (and the phase) run on from it, so the policy meets every phase of the gait early in
//!   training instead of only the first steps after frame 0 — and
//!   [`EpisodeConfig::first_frame_share`], a share of episodes that start at frame 0 all the same
//!   (the evaluation protocol's start, otherwise met once in ~1 000 episodes);
//! - **early termination** — [`EpisodeConfig::max_pose_error`], [`EpisodeConfig::max_pelvis_height_error`],
//!   [`EpisodeConfig::max_pelvis_tilt_error`], [`EpisodeConfig::max_pelvis_position_error`] (and
//!   [`EpisodeConfig::terminate_on_repeated_step`]: a foot put down twice in one swing): the episode
//!   is *terminated* (no bootstrapping) once the
//!   pose strays from the reference, so the value of a state the policy cannot recover from is not
//!   learned from a long tail of low imitation reward (DeepMimic ends on a fall; a pose bound also ends
//!   the skating/hopping states that never fall);
//! - **phase input** — [`EnvConfig::phase_input`]: sin/cos of the reference's gait-cycle phase appended
//!   to the observation ([`crate::phase`]), so the policy knows which target comes next;
//!
//! - **foot placement** — [`RewardConfig::end_effector_weight`]: DeepMimic's end-effector term r_e
//!   on the contact spheres relative to the pelvis ([`crate::feet`]);
//!
//! a reward term against foot slip — [`RewardConfig::slip_weight`] (not in DeepMimic, whose
//! characters imitate contact-consistent motion capture; here the thesis data itself slides, see
//! `docs/walking.md`) — and a penalty on loading the feet out of the reference's contact schedule,
//! [`RewardConfig::contact_weight`] ([`crate::contact_schedule`], Siekmann et al. 2021).

use std::path::{Path, PathBuf};

use musculo::sim::SimConfig;
use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use crate::observation::ObsLayout;

/// The embedded `configs/env.toml`.
const THESIS_TOML: &str = include_str!("../../../configs/env.toml");

/// Environment settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// The model: an OpenSim `.osim` file, or the stem of `<stem>.urdf` + `<stem>.toml`.
    pub model: PathBuf,
    /// Imitation data file (`.csv` in the RUG format, or OpenSim `.mot` / `.sto`) with speeds.
    pub imitation: PathBuf,
    /// Observation layout.
    pub obs: ObsLayout,
    /// Append sin and cos of the reference's gait-cycle phase (2 values, after everything else;
    /// [`crate::phase`]). Absent = `false` (thesis).
    #[serde(default)]
    pub phase_input: bool,
    /// Episode start and end.
    pub episode: EpisodeConfig,
    /// Reward weights (thesis Eq. 3.4–3.8).
    pub reward: RewardConfig,
    /// Simulator settings (control step 0.01 s, substeps); `musculo`'s defaults when absent.
    #[serde(default)]
    pub sim: SimConfig,
}

/// How episodes start and end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Pelvis height (`pelvis_ty`, m) below which the episode is terminated. Thesis 0.6.
    pub min_pelvis_height: f64,
    /// Steps after which the episode is truncated (also truncated when the imitation data runs out).
    /// Thesis 1050.
    pub max_episode_steps: usize,
    /// Reset to a uniformly drawn imitation frame (seeded) instead of frame 0. Thesis `false`.
    pub random_start: bool,
    /// With `random_start`: the share of episodes (drawn per episode, seeded) that start at frame 0
    /// all the same. The evaluation protocol starts every episode at frame 0, a state drawn once per
    /// ~1 000 episodes under uniform starts; a policy trained that way can walk from mid-gait and
    /// still fall from the standing start. Absent = 0 (uniform starts only).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub first_frame_share: f64,
    /// Shift `pelvis_tx` / `pelvis_tz` at reset so the episode starts at x = z = 0. Default `false`.
    pub start_at_origin: bool,
    /// Standard deviation (rad) of seeded Gaussian noise added at reset to every unlocked rotational
    /// coordinate that is not a pelvis coordinate. 0 (thesis training) = the imitation frame exactly;
    /// the muscle-predictor collection perturbs its random start states with it.
    #[serde(default)]
    pub start_noise_angle: f64,
    /// Standard deviation (rad/s) of the noise added to those coordinates' speeds.
    #[serde(default)]
    pub start_noise_speed: f64,
    /// Early termination (DeepMimic §6): the episode is terminated when the RMS over the unlocked,
    /// rotational, non-pelvis coordinates of (model − reference frame of the step) exceeds this,
    /// rad. Absent = off (thesis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pose_error: Option<f64>,
    /// Early termination: |`pelvis_ty` − reference| above this, m. Absent = off (thesis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pelvis_height_error: Option<f64>,
    /// Early termination: |`pelvis_tilt` − reference| above this, rad. Absent = off (thesis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pelvis_tilt_error: Option<f64>,
    /// Early termination: horizontal distance of the pelvis (`pelvis_tx`, `pelvis_tz`) from the
    /// reference's, aligned to the episode start, above this, m. A pose-only bound cannot tell a
    /// policy that steps in place from one that walks; this one ends an episode that falls behind the
    /// reference's pace. Absent = off (thesis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_pelvis_position_error: Option<f64>,
    /// Early termination on a repeated step: the episode is terminated when one foot strikes the
    /// ground twice without a strike of the other foot between them (steps detected online as the
    /// GRF event detector does offline, [`crate::step_watch`]). Absent = off (thesis).
    #[serde(default, skip_serializing_if = "is_false")]
    pub terminate_on_repeated_step: bool,
}

fn is_false(value: &bool) -> bool {
    !*value
}

impl EpisodeConfig {
    /// Whether any early-termination bound is set.
    pub fn pose_termination(&self) -> bool {
        self.max_pose_error.is_some()
            || self.max_pelvis_height_error.is_some()
            || self.max_pelvis_tilt_error.is_some()
            || self.max_pelvis_position_error.is_some()
    }
}

/// Reward weights: r = goal_weight·r_goal + imitation_weight·(position_weight·r_position +
/// velocity_weight·r_velocity + end_effector_weight·r_feet) − effort_weight·Σu² − slip_weight·slip
/// − contact_weight·m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of r_goal. Thesis 0.1.
    pub goal_weight: f64,
    /// Weight of r_imitation. Thesis 0.9.
    pub imitation_weight: f64,
    /// Weight of r_position inside r_imitation. Thesis 0.9.
    pub position_weight: f64,
    /// Weight of r_velocity inside r_imitation. Thesis 0.1.
    pub velocity_weight: f64,
    /// Effort weight w of p_t = w·Σu² (dimensionless). 0.001 (see `configs/env.toml`).
    pub effort_weight: f64,
    /// Weight of the foot-slip penalty, per m/s: p_slip = slip_weight · mean over the loaded contact
    /// spheres of their material-point slip speed ([`crate::reward`]). Absent = 0 (thesis).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub slip_weight: f64,
    /// Weight of the foot-placement term r_feet inside r_imitation: r_imitation = position_weight·
    /// r_position + velocity_weight·r_velocity + end_effector_weight·r_feet, r_feet = exp(−k·e_feet)
    /// with e_feet the summed squared distance (m²) of the contact spheres from their reference places
    /// relative to the pelvis ([`crate::feet`]). Absent = 0 (thesis).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub end_effector_weight: f64,
    /// k of r_feet, per m². Absent = 20 (see [`DEFAULT_END_EFFECTOR_SCALE`]).
    #[serde(
        default = "default_end_effector_scale",
        skip_serializing_if = "is_default_end_effector_scale"
    )]
    pub end_effector_scale: f64,
    /// Weight of the contact-timing penalty: p_contact = contact_weight · the share of feet whose
    /// loaded state (vertical force above the 20-N heel-strike threshold) differs from the
    /// reference's at the same frame ([`crate::contact_schedule`]). Absent = 0 (thesis).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub contact_weight: f64,
}

/// Default k of r_feet (per m²): with the thesis model's 6 contact spheres, 5 cm off at every sphere
/// keeps r_feet = 0.74, 10 cm gives 0.30, a foot dragged 30 cm from its place (3 spheres) 0.005.
/// DeepMimic uses 40 over 4 end effectors (Peng et al. 2018, Eq. 8) — the same order per sphere.
pub const DEFAULT_END_EFFECTOR_SCALE: f64 = 20.0;

fn default_end_effector_scale() -> f64 {
    DEFAULT_END_EFFECTOR_SCALE
}

fn is_default_end_effector_scale(v: &f64) -> bool {
    *v == DEFAULT_END_EFFECTOR_SCALE
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl EnvConfig {
    /// The thesis configuration (`configs/env.toml`, embedded at compile time).
    pub fn thesis() -> EnvConfig {
        // The embedded file is tested to parse (`tests::embedded_config_parses`); failing here would be
        // a build defect, not bad input.
        parse(THESIS_TOML, Path::new("configs/env.toml"))
            .expect("configs/env.toml (embedded) is valid")
    }

    /// The evaluation protocol of this environment (the thesis's, common to every ablation row):
    /// every episode starts at imitation frame 0 without start noise, ends only by a fall, a
    /// non-finite state or the time limit, and is scored by the thesis reward (no slip penalty). The
    /// training devices — reference-state initialisation, early termination on the pose, the slip
    /// penalty, the foot-placement term, start noise — are off; what the policy observes (layout, phase input), the reference,
    /// the model and the simulator are kept. For the thesis configuration it is the configuration
    /// itself.
    pub fn evaluation(&self) -> EnvConfig {
        let mut c = self.clone();
        let e = &mut c.episode;
        e.random_start = false;
        e.first_frame_share = 0.0;
        (e.start_noise_angle, e.start_noise_speed) = (0.0, 0.0);
        e.max_pose_error = None;
        e.max_pelvis_height_error = None;
        e.max_pelvis_tilt_error = None;
        e.max_pelvis_position_error = None;
        e.terminate_on_repeated_step = false;
        c.reward.slip_weight = 0.0;
        c.reward.end_effector_weight = 0.0;
        c.reward.contact_weight = 0.0;
        c
    }

    /// Reads a config file (every field required except `[sim]`).
    pub fn from_file(path: &Path) -> Result<EnvConfig, EnvError> {
        let config: EnvConfig = formats::toml::read(path)?;
        config.validate(path)?;
        Ok(config)
    }

    /// The resolved config as TOML (written next to every output).
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, booleans, strings and paths cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks the values (positive weights, height, steps).
    pub fn validate(&self, file: &Path) -> Result<(), EnvError> {
        let bad = |problem: String| EnvError::Config {
            file: file.to_path_buf(),
            line: None,
            problem,
        };
        let r = &self.reward;
        for (name, v) in [
            ("reward.goal_weight", r.goal_weight),
            ("reward.imitation_weight", r.imitation_weight),
            ("reward.position_weight", r.position_weight),
            ("reward.velocity_weight", r.velocity_weight),
            ("reward.effort_weight", r.effort_weight),
            ("reward.slip_weight", r.slip_weight),
            ("reward.end_effector_weight", r.end_effector_weight),
            ("reward.contact_weight", r.contact_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(format!("{name} = {v} (expected a finite number ≥ 0)")));
            }
        }
        let k = r.end_effector_scale;
        if !(k.is_finite() && k > 0.0) {
            return Err(bad(format!(
                "reward.end_effector_scale = {k} (expected a finite number > 0, per m²)"
            )));
        }
        let h = self.episode.min_pelvis_height;
        if !h.is_finite() {
            return Err(bad(format!(
                "episode.min_pelvis_height = {h} (expected a finite height in m)"
            )));
        }
        if let Some(problem) = start_noise_problem(
            "episode",
            self.episode.start_noise_angle,
            self.episode.start_noise_speed,
        ) {
            return Err(bad(problem));
        }
        for (name, v) in [
            ("episode.max_pose_error", self.episode.max_pose_error),
            (
                "episode.max_pelvis_height_error",
                self.episode.max_pelvis_height_error,
            ),
            (
                "episode.max_pelvis_tilt_error",
                self.episode.max_pelvis_tilt_error,
            ),
            (
                "episode.max_pelvis_position_error",
                self.episode.max_pelvis_position_error,
            ),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(bad(format!(
                    "{name} = {v} (expected a finite bound > 0, or leave it out to switch it off)"
                )));
            }
        }
        let share = self.episode.first_frame_share;
        if !(0.0..=1.0).contains(&share) {
            return Err(bad(format!(
                "episode.first_frame_share = {share} (expected a share of episodes in [0, 1])"
            )));
        }
        if share > 0.0 && !self.episode.random_start {
            return Err(bad(format!(
                "episode.first_frame_share = {share} needs episode.random_start = true (without it every episode starts at frame 0)"
            )));
        }
        if self.episode.max_episode_steps == 0 {
            return Err(bad("episode.max_episode_steps = 0 (expected ≥ 1)".into()));
        }
        // Here, so the file is named (and before the imitation's check of its step against it).
        match self.sim.validate() {
            Ok(()) => Ok(()),
            Err(musculo::sim::SimError::Settings(problem)) => Err(bad(format!("sim.{problem}"))),
            Err(other) => Err(bad(format!("[sim]: {other}"))),
        }
    }
}

fn parse(text: &str, path: &Path) -> Result<EnvConfig, EnvError> {
    let config: EnvConfig = formats::toml::parse(text, path)?;
    config.validate(path)?;
    Ok(config)
}

/// What is wrong with the start noise `angle` (rad) and `speed` (rad/s) of the table `table`
/// (`episode` here, `collect` in the muscle predictor's configuration), `None` if both are valid
/// standard deviations: finite and ≥ 0.
pub fn start_noise_problem(table: &str, angle: f64, speed: f64) -> Option<String> {
    [("start_noise_angle", angle), ("start_noise_speed", speed)]
        .into_iter()
        .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
        .map(|(name, v)| format!("{table}.{name} = {v} (expected a standard deviation ≥ 0)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_config_parses_with_thesis_values() {
        let c = EnvConfig::thesis();
        assert_eq!(c.reward.goal_weight, 0.1);
        assert_eq!(c.reward.imitation_weight, 0.9);
        assert_eq!(c.reward.position_weight, 0.9);
        assert_eq!(c.reward.velocity_weight, 0.1);
        assert_eq!(c.episode.min_pelvis_height, 0.6);
        assert_eq!(c.episode.max_episode_steps, 1050);
        assert_eq!(c.sim, SimConfig::default());
        // Every walking lever is off in the thesis configuration.
        assert!(!c.phase_input);
        assert!(!c.episode.random_start);
        assert!(!c.episode.pose_termination());
        assert_eq!(c.reward.slip_weight, 0.0);
        assert_eq!(c.reward.end_effector_weight, 0.0);
    }

    /// A `[sim]` table sets only what it changes; the rest is `SimConfig::default()`.
    #[test]
    fn sim_table_may_give_one_field() {
        let text = format!("{THESIS_TOML}\n[sim]\ncontact = \"simbody\"\n");
        let c = parse(&text, Path::new("s.toml")).unwrap();
        let expected = SimConfig {
            contact: musculo::sim::ContactModel::Simbody,
            ..SimConfig::default()
        };
        assert_eq!(c.sim, expected);
    }

    #[test]
    fn levers_parse_round_trip_and_are_checked() {
        let text = THESIS_TOML
            .replace(
                "obs = \"complete\"",
                "obs = \"complete\"\nphase_input = true",
            )
            .replace(
                "start_noise_speed = 0.0",
                "start_noise_speed = 0.0\nmax_pose_error = 0.5\nmax_pelvis_height_error = 0.1",
            )
            .replace(
                "effort_weight = 0.001",
                "effort_weight = 0.001\nslip_weight = 0.2\nend_effector_weight = 0.5",
            );
        let c = parse(&text, Path::new("w.toml")).unwrap();
        assert!(c.phase_input);
        assert_eq!(c.episode.max_pose_error, Some(0.5));
        assert_eq!(c.episode.max_pelvis_height_error, Some(0.1));
        assert_eq!(c.episode.max_pelvis_tilt_error, None);
        assert!(c.episode.pose_termination());
        assert_eq!(c.reward.slip_weight, 0.2);
        assert_eq!(c.reward.end_effector_weight, 0.5);
        assert_eq!(c.reward.end_effector_scale, DEFAULT_END_EFFECTOR_SCALE);
        let back: EnvConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        let e = parse(
            &text.replace("max_pose_error = 0.5", "max_pose_error = 0.0"),
            Path::new("w.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("episode.max_pose_error = 0"), "{e}");
        let e = parse(
            &text.replace("slip_weight = 0.2", "slip_weight = -0.2"),
            Path::new("w.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("reward.slip_weight = -0.2"), "{e}");
        let e = parse(
            &text.replace(
                "end_effector_weight = 0.5",
                "end_effector_weight = 0.5\nend_effector_scale = 0",
            ),
            Path::new("w.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("reward.end_effector_scale = 0"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let c = EnvConfig::thesis();
        let back: EnvConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn evaluation_protocol_switches_the_training_devices_off() {
        let thesis = EnvConfig::thesis();
        assert_eq!(thesis.evaluation(), thesis);
        let mut walk = thesis.clone();
        walk.imitation = "data/AB06-walk.csv".into();
        walk.phase_input = true;
        walk.episode.random_start = true;
        walk.episode.start_noise_angle = 0.1;
        walk.episode.max_pose_error = Some(0.5);
        walk.episode.max_pelvis_tilt_error = Some(0.4);
        walk.episode.max_pelvis_position_error = Some(0.5);
        walk.reward.slip_weight = 0.2;
        walk.reward.end_effector_weight = 0.5;
        walk.reward.contact_weight = 0.3;
        let e = walk.evaluation();
        let mut expected = thesis.clone();
        expected.imitation = "data/AB06-walk.csv".into();
        expected.phase_input = true;
        assert_eq!(e, expected);
    }

    #[test]
    fn bad_field_names_line() {
        let text = THESIS_TOML.replace("goal_weight = 0.1", "goal_weight = \"high\"");
        let e = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
        let line = THESIS_TOML
            .lines()
            .position(|l| l.starts_with("goal_weight"))
            .unwrap()
            + 1;
        assert!(e.starts_with(&format!("x.toml:{line}: ")), "{e}");
        assert!(!e.contains('\n'), "{e}");
        let text = THESIS_TOML.replace("effort_weight = 0.001", "effort_weight = -1.0");
        let e = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
        assert!(e.contains("reward.effort_weight = -1"), "{e}");
        // The [sim] table is checked with the file, not later against the imitation data.
        for (setting, expected) in [
            (
                "control_dt = 0.0",
                "x.toml: sim.control_dt = 0 s (expected > 0",
            ),
            ("control_dt = nan", "x.toml: sim.control_dt = NaN s"),
            ("substeps = 0", "x.toml: sim.substeps = 0 (expected 1 to"),
        ] {
            let text = format!("{THESIS_TOML}\n[sim]\n{setting}\n");
            let e = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
            assert!(e.starts_with(expected), "{setting}: {e}");
        }
    }
}
