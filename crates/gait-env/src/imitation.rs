//! The imitation data as the environment uses it: reset states and per-step reward targets.
//!
//! Frame k of the data is the target of step k of an episode started at frame 0 (osim-rl
//! `RUGTFPEnv`: the imitation index advances one frame per 10-ms step; the data's frame spacing must
//! equal the control step). An episode started at frame s resets the model to frame s's coordinates
//! and speeds and targets frame s + k at step k.
//!
//! **Alignment to the start**: with `start_at_origin`, `pelvis_tx` and `pelvis_tz` of every frame are
//! shifted by frame s's values, so the model starts at x = z = 0 and the goal targets move with it;
//! otherwise the data's own pelvis positions are used (the shipped data starts at x ≈ 0). Either way the
//! target of step k is the data's displacement since frame s, added to where the model started.

use std::path::Path;

use musculo::Model;
use musculo::motion::Motion;
use musculo::sim::InitialState;

use crate::error::EnvError;
use crate::reward::IMITATION_COORDINATES;

/// Tolerance on the frame spacing against the control step: relative for steps of a second or more,
/// else this many seconds (plus 1 ns for round-off).
const DT_TOLERANCE: f64 = 1e-6;

/// Imitation data resolved against the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Imitation {
    motion: Motion,
    /// Model indices of `pelvis_tx`, `pelvis_ty`, `pelvis_tz`.
    pelvis: [usize; 3],
    /// Model indices of [`IMITATION_COORDINATES`].
    tracked: [usize; 8],
}

impl Imitation {
    /// Checks `motion` (read from `file`) for the environment: speeds present, pelvis and tracked
    /// coordinates present, at least two frames, uniform spacing equal to `control_dt` (s). Locked
    /// coordinates are held at the model's defaults (speed 0), as the simulator holds them, so the
    /// reference's foot positions and contacts are those of the pose the model can take.
    pub fn new(
        mut motion: Motion,
        model: &Model,
        file: &Path,
        control_dt: f64,
    ) -> Result<Imitation, EnvError> {
        let bad = |problem: String| EnvError::Imitation {
            file: file.to_path_buf(),
            problem,
        };
        if motion.speeds.is_none() {
            return Err(bad(
                "no speed columns (expected `<coordinate>_speed` for every coordinate)".into(),
            ));
        }
        if motion.n_frames() < 2 {
            return Err(bad(format!(
                "{} frame(s) (expected at least 2)",
                motion.n_frames()
            )));
        }
        for pair in motion.time.windows(2).enumerate() {
            let (k, w) = pair;
            let dt = w[1] - w[0];
            if (dt - control_dt).abs() > DT_TOLERANCE * control_dt.max(1.0) + 1e-9 {
                return Err(bad(format!(
                    "frames {k} and {} are {dt} s apart (expected the control step {control_dt} s)",
                    k + 1
                )));
            }
        }
        let index = |name: &str| -> Result<usize, EnvError> {
            let c = model
                .coordinate_index(name)
                .ok_or_else(|| EnvError::MissingModelPart {
                    model: model.name.clone(),
                    kind: "coordinate",
                    name: name.to_string(),
                })?;
            if motion.defaulted.iter().any(|d| d == name) {
                return Err(bad(format!("no column `{name}` (the reward needs it)")));
            }
            Ok(c)
        };
        let pelvis = [
            index("pelvis_tx")?,
            index("pelvis_ty")?,
            index("pelvis_tz")?,
        ];
        let mut tracked = [0; 8];
        for (k, name) in IMITATION_COORDINATES.iter().enumerate() {
            tracked[k] = index(name)?;
        }
        motion.hold_locked_coordinates(model);
        Ok(Imitation {
            motion,
            pelvis,
            tracked,
        })
    }

    /// Reads `path` (by extension) and checks it (see [`Imitation::new`]).
    pub fn read(path: &Path, model: &Model, control_dt: f64) -> Result<Imitation, EnvError> {
        let motion = Motion::read(path, model)?;
        Imitation::new(motion, model, path, control_dt)
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.motion.n_frames()
    }

    /// The underlying motion (model coordinate order).
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// Model indices of `pelvis_tx`, `pelvis_ty`, `pelvis_tz`.
    pub fn pelvis_indices(&self) -> [usize; 3] {
        self.pelvis
    }

    /// Model indices of [`IMITATION_COORDINATES`].
    pub fn tracked_indices(&self) -> [usize; 8] {
        self.tracked
    }

    /// Coordinate values of `frame` (model order).
    pub fn coordinates(&self, frame: usize) -> &[f64] {
        self.motion.frame(frame)
    }

    /// Coordinate speeds of `frame` (model order).
    pub fn speeds(&self, frame: usize) -> &[f64] {
        // Checked present in `new`.
        self.motion.frame_speeds(frame).unwrap_or(&[])
    }

    /// The horizontal offset subtracted from `pelvis_tx`, `pelvis_tz` for an episode starting at
    /// `start` (see the module docs): frame `start`'s values with `start_at_origin`, else zero.
    pub fn origin(&self, start: usize, start_at_origin: bool) -> [f64; 2] {
        if start_at_origin {
            let q = self.coordinates(start);
            [q[self.pelvis[0]], q[self.pelvis[2]]]
        } else {
            [0.0, 0.0]
        }
    }

    /// The reset state of an episode starting at `start` with horizontal `origin`.
    pub fn initial_state(&self, start: usize, origin: [f64; 2]) -> InitialState {
        let mut coordinates = self.coordinates(start).to_vec();
        coordinates[self.pelvis[0]] -= origin[0];
        coordinates[self.pelvis[2]] -= origin[1];
        InitialState {
            coordinates,
            speeds: self.speeds(start).to_vec(),
        }
    }

    /// The goal target (pelvis position, m) of `frame` with horizontal `origin`.
    pub fn pelvis_target(&self, frame: usize, origin: [f64; 2]) -> [f64; 3] {
        let q = self.coordinates(frame);
        [
            q[self.pelvis[0]] - origin[0],
            q[self.pelvis[1]],
            q[self.pelvis[2]] - origin[1],
        ]
    }

    /// Targets of r_position and r_velocity at `frame`: ([`IMITATION_COORDINATES`] values, speeds).
    pub fn tracked_targets(&self, frame: usize) -> ([f64; 8], [f64; 8]) {
        let (q, qdot) = (self.coordinates(frame), self.speeds(frame));
        (self.tracked.map(|c| q[c]), self.tracked.map(|c| qdot[c]))
    }
}
