//! Inverse dynamics of a motion: the generalized force every unlocked coordinate needs at each frame,
//! the ground reaction forces of the contact model on the prescribed kinematics, and the pelvis
//! residuals (OpenSim's residual forces and moments).
//!
//! # Method (our own, on musculo's OpenSim-exact kinematics — not rapier)
//!
//! Newton–Euler written in generalized coordinates (Kane's method / virtual power): for every body b
//! with mass m, centre of mass c and inertia I (about c, rotated to ground),
//!
//! ```text
//! τ = Σ_b [ J_v,bᵀ m (a_b − g) + J_ω,bᵀ (I α_b + ω_b × I ω_b) ] − Σ_spheres J_Pᵀ F_HC − τ_limit − τ_spring
//! ```
//!
//! with `J_v,b` the Jacobian of the COM velocity (columns `∂v_origin/∂q̇ + ∂ω/∂q̇ × c` from
//! [`crate::kinematics`], knee_r's spline translation included), `J_ω,b` that of the angular velocity,
//! and the body accelerations `(a_b, α_b) = d/dt (v_com, ω)` = J q̈ + J̇ q̇ evaluated as a central
//! difference along the trajectory: `[V(q + εq̇, q̇ + εq̈) − V(q − εq̇, q̇ − εq̈)] / 2ε`, ε = 1e-6 s
//! (exact to O(ε²); no J̇ recursion needed). `F_HC` is the Hunt–Crossley force of each contact sphere
//! evaluated on the prescribed (q, q̇) exactly as the simulator evaluates it
//! ([`crate::forces::contact`]) and applied at its contact point; `τ_limit` the
//! `CoordinateLimitForce`s and `τ_spring` the `SpringGeneralizedForce`s of the model. So τ is what
//! muscles, actuators and residual actuators must supply — the right-hand side OpenSim's
//! StaticOptimization constrains (it keeps every non-actuator force of the model in the force set and
//! evaluates it on the prescribed state). OpenSim's InverseDynamicsTool with muscles excluded reports
//! τ + (actuator forces, which are zero at zero control): the same numbers.
//!
//! Pelvis coordinates (the 6 of the joint to ground) have no muscle moment arm; their τ is the residual
//! force/moment needed to make the data dynamically consistent with the contact model.
//!
//! Speeds and accelerations come from the data by [`derivatives`] (natural quintic interpolating
//! splines, OpenSim's `GCVSplineSet(5, …)` with zero error variance; no low-pass filter).
//! Locked coordinates are held at their default value with zero speed and acceleration.
//!
//! Checked against OpenSim 4.6's InverseDynamicsTool (`tests/inverse_dynamics.rs`, fixture
//! `tests/fixtures/static_opt/inverse_dynamics.csv` from `tools/opensim_static_opt.py`) and against
//! a forward simulation (`tests/inverse_dynamics.rs`).

pub mod derivatives;
mod solve;

use std::sync::Arc;

pub use derivatives::{
    DerivativeError, quintic_speeds_and_accelerations, quintic_spline_derivatives,
};
pub use solve::{IdFrame, InverseDynamics};

use crate::model::Model;
use crate::motion::Motion;

/// Why inverse dynamics of a motion failed.
#[derive(Debug, thiserror::Error)]
pub enum InverseDynamicsError {
    /// The model cannot be evaluated.
    #[error("model: {0}")]
    Model(String),
    /// The motion's times or a coordinate column cannot be differentiated.
    #[error("motion coordinate '{coordinate}': {problem}")]
    Derivative {
        /// Coordinate name.
        coordinate: String,
        /// What went wrong.
        problem: DerivativeError,
    },
    /// The motion belongs to another model.
    #[error("motion has {actual} coordinates, the model {expected}")]
    Mismatch {
        /// Model coordinates.
        expected: usize,
        /// Motion coordinates.
        actual: usize,
    },
}

/// Where the accelerations come from (both use the quintic spline of the coordinates for speeds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelerationSource {
    /// d/dt of the quintic spline through the speeds — OpenSim's StaticOptimization (default).
    #[default]
    ResplinedSpeeds,
    /// Second derivative of the coordinates' quintic spline — OpenSim's InverseDynamicsTool.
    SecondDerivative,
}

/// Coordinates, speeds and accelerations of a motion (frame-major, model coordinate order, SI).
#[derive(Debug, Clone, PartialEq)]
pub struct MotionKinematics {
    /// Frame times (s).
    pub time: Vec<f64>,
    /// Number of coordinates per frame.
    pub n_coordinates: usize,
    /// q (rad, m).
    pub q: Vec<f64>,
    /// q̇ (rad/s, m/s).
    pub qdot: Vec<f64>,
    /// q̈ (rad/s², m/s²).
    pub qddot: Vec<f64>,
}

impl MotionKinematics {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.time.len()
    }

    /// (q, q̇, q̈) of `frame`.
    pub fn frame(&self, frame: usize) -> (&[f64], &[f64], &[f64]) {
        let n = self.n_coordinates;
        let r = frame * n..(frame + 1) * n;
        (&self.q[r.clone()], &self.qdot[r.clone()], &self.qddot[r])
    }

    /// Differentiates `motion` (the file's own speed columns are not used, as in OpenSim's tools):
    /// locked coordinates are held at their default with zero rates; the others are differentiated by
    /// [`quintic_speeds_and_accelerations`].
    pub fn from_motion(model: &Model, motion: &Motion) -> Result<Self, InverseDynamicsError> {
        Self::from_motion_with(model, motion, AccelerationSource::default())
    }

    /// [`MotionKinematics::from_motion`] with the accelerations taken from `source`.
    pub fn from_motion_with(
        model: &Model,
        motion: &Motion,
        source: AccelerationSource,
    ) -> Result<Self, InverseDynamicsError> {
        let n = model.coordinates.len();
        if motion.n_coordinates() != n {
            return Err(InverseDynamicsError::Mismatch {
                expected: n,
                actual: motion.n_coordinates(),
            });
        }
        let frames = motion.n_frames();
        let mut q = motion.values.clone();
        let mut qdot = vec![0.0; q.len()];
        let mut qddot = vec![0.0; q.len()];
        let mut column = vec![0.0; frames];
        for (c, coordinate) in model.coordinates.iter().enumerate() {
            if coordinate.locked {
                for f in 0..frames {
                    q[f * n + c] = coordinate.default_value;
                }
                continue;
            }
            for (f, v) in column.iter_mut().enumerate() {
                *v = q[f * n + c];
            }
            let named = |e| InverseDynamicsError::Derivative {
                coordinate: coordinate.name.clone(),
                problem: e,
            };
            let (v, a) = match source {
                AccelerationSource::ResplinedSpeeds => {
                    quintic_speeds_and_accelerations(&motion.time, &column).map_err(named)?
                }
                AccelerationSource::SecondDerivative => {
                    quintic_spline_derivatives(&motion.time, &column).map_err(named)?
                }
            };
            for f in 0..frames {
                qdot[f * n + c] = v[f];
                qddot[f * n + c] = a[f];
            }
        }
        Ok(Self {
            time: motion.time.clone(),
            n_coordinates: n,
            q,
            qdot,
            qddot,
        })
    }
}

/// Inverse dynamics of a whole motion.
#[derive(Debug, Clone, PartialEq)]
pub struct IdResult {
    /// Frame times (s).
    pub time: Vec<f64>,
    /// The evaluated kinematics.
    pub kinematics: MotionKinematics,
    /// One [`IdFrame`] per frame.
    pub frames: Vec<IdFrame>,
    /// Indices of the pelvis (root-joint) coordinates, whose τ are the residuals.
    pub pelvis_coordinates: Vec<usize>,
}

/// The coordinates of the joint whose parent is ground (the pelvis), model order.
pub fn root_coordinates(model: &Model) -> Vec<usize> {
    model
        .joints
        .iter()
        .filter(|j| j.parent == 0)
        .flat_map(|j| j.coordinates.iter().copied())
        .filter(|&c| !model.coordinates[c].locked)
        .collect()
}

/// Differentiates `motion` (OpenSim SO's way) and evaluates [`InverseDynamics`] at every frame.
pub fn inverse_dynamics(
    model: Arc<Model>,
    motion: &Motion,
) -> Result<IdResult, InverseDynamicsError> {
    let kinematics = MotionKinematics::from_motion(&model, motion)?;
    inverse_dynamics_of(model, kinematics)
}

/// Evaluates [`InverseDynamics`] at every frame of already differentiated kinematics.
pub fn inverse_dynamics_of(
    model: Arc<Model>,
    kinematics: MotionKinematics,
) -> Result<IdResult, InverseDynamicsError> {
    let mut id = InverseDynamics::new(model.clone())
        .map_err(|e| InverseDynamicsError::Model(e.to_string()))?;
    let mut frames = Vec::with_capacity(kinematics.n_frames());
    for f in 0..kinematics.n_frames() {
        let (q, qdot, qddot) = kinematics.frame(f);
        let mut frame = id.new_frame();
        id.evaluate(q, qdot, qddot, &mut frame);
        frames.push(frame);
    }
    Ok(IdResult {
        time: kinematics.time.clone(),
        pelvis_coordinates: root_coordinates(&model),
        kinematics,
        frames,
    })
}

impl IdResult {
    /// Writes `time`, `<coordinate>` (τ, N·m or N) for every unlocked coordinate, then
    /// `<foot>_grf_x/y/z` (N, ground) per foot, atomically ([`atomic_io::write_atomic`]). Pelvis
    /// columns are the residual forces and moments.
    pub fn write_csv(&self, model: &Model, path: &std::path::Path) -> std::io::Result<()> {
        Ok(atomic_io::write_atomic(path, self.csv_text(model))?)
    }

    /// The table of [`IdResult::write_csv`] as text.
    pub fn csv_text(&self, model: &Model) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let unlocked: Vec<usize> = model.unlocked_coordinates().map(|(c, _)| c).collect();
        let mut header = vec!["time".to_string()];
        header.extend(unlocked.iter().map(|&c| model.coordinates[c].name.clone()));
        for force in &model.contact_forces {
            for axis in ["x", "y", "z"] {
                header.push(format!("{}_grf_{axis}", force.name));
            }
        }
        // Writing into a String cannot fail.
        let _ = writeln!(out, "{}", header.join(","));
        for (f, frame) in self.frames.iter().enumerate() {
            let mut row = vec![format!("{}", self.time[f])];
            row.extend(unlocked.iter().map(|&c| format!("{}", frame.tau[c])));
            for grf in &frame.foot_forces {
                row.extend(grf.iter().map(|v| format!("{v}")));
            }
            let _ = writeln!(out, "{}", row.join(","));
        }
        out
    }
}
