//! The per-step CSV of a recording (`tfa record --csv`, and `tools/opensim_rollout.py`, which
//! writes the same columns from OpenSim): one row per recorded instant — after every reset and
//! every step.
//!
//! Columns, in order:
//!
//! | columns | meaning |
//! |---|---|
//! | `episode, step, time, frame, status` | episode index; steps taken in it (0 after reset); simulated time since reset (s); imitation frame compared with; `reset`, `running`, `truncated`, `terminated:…` ([`crate::EpisodeStatus::label`]) |
//! | `reward, r_goal, r_position, r_velocity, r_imitation, p_effort` | [`crate::RewardTerms`] of the step (`total`, `goal`, …, `effort`); empty after a reset |
//! | `<coordinate>, <coordinate>_speed` | every model coordinate (model order; rad, m, rad/s, m/s) |
//! | `<control>_control` | the 17 controls as applied (clamped): muscle excitations, then actuator controls |
//! | `<muscle>_activation, <muscle>_fiber_length` | every muscle's state (model order; 1, m) |
//! | `<actuator>_activation` | every coordinate actuator's activation |
//! | `obs_<name>` | the observation the policy saw at this instant ([`crate::ObsLayout::names`]) |
//!
//! Numbers are the shortest decimal that reads back to the same value (f64 for the state, f32 for
//! the observation, which is f32 in the environment).

use std::fmt::Write as _;

use crate::env::{GaitEnv, StepOutcome};

/// The rows of a per-step CSV, built in memory (the caller writes the text atomically).
#[derive(Debug, Clone, Default)]
pub struct StepsCsv {
    text: String,
    rows: usize,
}

/// Shortest round-trip decimal, in plain notation for ordinary magnitudes and exponent notation
/// for tiny or huge ones (Rust's `Display` would spell 1e-20 with twenty zeros).
fn number(out: &mut String, x: f64) {
    let a = x.abs();
    // Writing into a String cannot fail.
    let _ = if x == 0.0 || (1e-5..1e16).contains(&a) || !x.is_finite() {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// The same for an f32 (its own shortest decimal, not the f64 one's).
fn number32(out: &mut String, x: f32) {
    let a = x.abs();
    let _ = if x == 0.0 || (1e-5..1e16).contains(&a) || !x.is_finite() {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

impl StepsCsv {
    /// The header for `env`'s model, controls and observation layout.
    pub fn new(env: &GaitEnv) -> StepsCsv {
        let spec = env.spec();
        let model = spec.model();
        let mut columns: Vec<String> = [
            "episode",
            "step",
            "time",
            "frame",
            "status",
            "reward",
            "r_goal",
            "r_position",
            "r_velocity",
            "r_imitation",
            "p_effort",
        ]
        .iter()
        .map(|c| c.to_string())
        .collect();
        for c in &model.coordinates {
            columns.push(c.name.clone());
            columns.push(format!("{}_speed", c.name));
        }
        columns.extend(spec.control_names().iter().map(|n| format!("{n}_control")));
        for m in &model.muscles {
            columns.push(format!("{}_activation", m.name));
            columns.push(format!("{}_fiber_length", m.name));
        }
        columns.extend(
            model
                .actuators
                .iter()
                .map(|a| format!("{}_activation", a.name)),
        );
        // The environment's names: the layout's, then the gait phase with `phase_input`.
        columns.extend(
            spec.obs_names()
                .into_iter()
                .map(|(n, _)| format!("obs_{n}")),
        );
        let mut text = columns.join(",");
        text.push('\n');
        StepsCsv { text, rows: 0 }
    }

    /// Appends the environment's current state: after a reset (`outcome` `None`) or a step.
    pub fn push(&mut self, env: &GaitEnv, episode: usize, outcome: Option<&StepOutcome>) {
        let spec = env.spec();
        let data = env.sim().data();
        let t = &mut self.text;
        let frame = env.frame().min(spec.imitation().n_frames() - 1);
        let (step, status) = match outcome {
            Some(o) => (o.info.step, o.status.label()),
            None => (0, "reset"),
        };
        let _ = write!(t, "{episode},{step},");
        number(t, data.time);
        let _ = write!(t, ",{frame},{status}");
        match outcome {
            Some(o) => {
                let r = &o.info.terms;
                for v in [
                    r.total,
                    r.goal,
                    r.position,
                    r.velocity,
                    r.imitation,
                    r.effort,
                ] {
                    t.push(',');
                    number(t, v);
                }
            }
            None => t.push_str(",,,,,,"),
        }
        for (q, qdot) in data.q.iter().zip(&data.qdot) {
            t.push(',');
            number(t, *q);
            t.push(',');
            number(t, *qdot);
        }
        for u in data
            .excitations
            .iter()
            .chain(data.actuators.iter().map(|a| &a.control))
        {
            t.push(',');
            number(t, *u);
        }
        for (a, l) in data.activations.iter().zip(&data.fibre_lengths) {
            t.push(',');
            number(t, *a);
            t.push(',');
            number(t, *l);
        }
        for a in &data.actuators {
            t.push(',');
            number(t, a.activation);
        }
        for o in env.observation() {
            t.push(',');
            number32(t, *o);
        }
        t.push('\n');
        self.rows += 1;
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The CSV text (header and rows).
    pub fn text(&self) -> &str {
        &self.text
    }
}
