//! Running whole episodes with a [`Policy`], and statistics of what happened (for `tfa env-check`
//! and `tfa record`).

use crate::env::{EpisodeSummary, GaitEnv, StepOutcome};
use crate::error::EnvError;
use crate::policy::Policy;
use crate::reward::RewardTerms;

/// Count, mean, standard deviation, min and max of a stream of numbers (Welford's algorithm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningStats {
    /// Number of values.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    m2: f64,
    /// Minimum (+∞ when empty).
    pub min: f64,
    /// Maximum (−∞ when empty).
    pub max: f64,
}

impl Default for RunningStats {
    fn default() -> Self {
        RunningStats {
            count: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl RunningStats {
    /// Adds a value.
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        let delta = x - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Population standard deviation (0 for fewer than two values).
    pub fn std(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            (self.m2 / self.count as f64).sqrt()
        }
    }
}

/// Per-step statistics of every reward term.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTermStats {
    /// r_goal.
    pub goal: RunningStats,
    /// r_position.
    pub position: RunningStats,
    /// r_velocity.
    pub velocity: RunningStats,
    /// r_feet (foot placement).
    pub end_effector: RunningStats,
    /// r_imitation.
    pub imitation: RunningStats,
    /// Effort penalty p_t.
    pub effort: RunningStats,
    /// Foot-slip penalty p_slip.
    pub slip: RunningStats,
    /// Contact-timing penalty p_contact.
    pub contact: RunningStats,
    /// r_t.
    pub total: RunningStats,
}

impl RewardTermStats {
    /// Adds one step's terms.
    pub fn push(&mut self, t: &RewardTerms) {
        self.goal.push(t.goal);
        self.position.push(t.position);
        self.velocity.push(t.velocity);
        self.end_effector.push(t.end_effector);
        self.imitation.push(t.imitation);
        self.effort.push(t.effort);
        self.slip.push(t.slip);
        self.contact.push(t.contact);
        self.total.push(t.total);
    }

    /// `(name, stats)` of each term, for printing.
    pub fn named(&self) -> [(&'static str, &RunningStats); 9] {
        [
            ("goal", &self.goal),
            ("position", &self.position),
            ("velocity", &self.velocity),
            ("feet", &self.end_effector),
            ("imitation", &self.imitation),
            ("effort", &self.effort),
            ("slip", &self.slip),
            ("contact", &self.contact),
            ("total", &self.total),
        ]
    }
}

/// What a rollout produced.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RolloutStats {
    /// One summary per episode, in order.
    pub episodes: Vec<EpisodeSummary>,
    /// Steps over all episodes.
    pub steps: usize,
    /// Per-step reward terms.
    pub terms: RewardTermStats,
}

impl RolloutStats {
    /// Episode returns.
    pub fn returns(&self) -> RunningStats {
        let mut s = RunningStats::default();
        self.episodes.iter().for_each(|e| s.push(e.episode_return));
        s
    }

    /// Episode lengths.
    pub fn lengths(&self) -> RunningStats {
        let mut s = RunningStats::default();
        self.episodes.iter().for_each(|e| s.push(e.length as f64));
        s
    }
}

/// Runs `episodes` episodes of `env` under `policy`. `observe` sees the environment after every reset
/// (`None`) and every step (with its outcome), before a finished episode is reset.
pub fn run_episodes(
    env: &mut GaitEnv,
    policy: &mut dyn Policy,
    episodes: usize,
    mut observe: impl FnMut(&GaitEnv, usize, Option<&StepOutcome>) -> Result<(), EnvError>,
) -> Result<RolloutStats, EnvError> {
    let mut stats = RolloutStats::default();
    let mut obs = vec![0.0f32; env.spec().obs_len()];
    let mut action = vec![0.0f32; env.spec().action_len()];
    for episode in 0..episodes {
        obs.copy_from_slice(env.reset()?);
        observe(env, episode, None)?;
        loop {
            policy.act(&obs, &mut action);
            let outcome = env.step(&action)?;
            obs.copy_from_slice(env.observation());
            stats.steps += 1;
            stats.terms.push(&outcome.info.terms);
            observe(env, episode, Some(&outcome))?;
            if let Some(summary) = outcome.info.episode {
                stats.episodes.push(summary);
                break;
            }
        }
    }
    Ok(stats)
}
