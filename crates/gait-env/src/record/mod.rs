//! Recording episodes: MCAP for Foxglove ([`mcap_file`], [`scene`]), OpenSim `.mot` ([`MotRecorder`]),
//! OpenSim external loads (the feet's ground reactions, [`Recorder::with_ground_reactions`]) and the
//! per-step CSV ([`steps_csv`]); gait-analysis records of episodes and of the imitation data
//! ([`gait`]).
//!
//! [`Recorder`] takes the environment after every reset and step and writes, per instant, one
//! `foxglove.SceneUpdate` and one state message (see [`mcap_file`] for topics and schemas). Log
//! times run on across episodes: instant k of the whole recording is at k × control step, so
//! Foxglove's timeline plays the episodes one after another.

pub mod gait;
pub mod mcap_file;
pub mod scene;
pub mod steps_csv;

use std::path::Path;

use musculo::motion::Motion;
use musculo::motion::ground_reactions::{GroundReactionPlan, GroundReactionRecorder};
use musculo::motion::states::StatesRecorder;
use serde_json::{Map, Value, json};

use crate::env::{GaitEnv, StepOutcome};
use crate::error::EnvError;
pub use gait::{
    RecordBuilder, RecordPlan, contact_series, imitation_cycles, imitation_record, motion_record,
};
pub use mcap_file::{McapRecorder, RecordingCounts, SCENE_TOPIC, STATE_TOPIC};
pub use scene::{Scene, SceneFrame, scene_update};
pub use steps_csv::{RecordedEpisode, StepsCsv, read_steps_csv};

/// Collects coordinates (and speeds) per recorded instant and writes an OpenSim `.mot` file that
/// the OpenSim GUI loads onto the model (`inDegrees=no`, time + every coordinate + `<coordinate>_speed`).
#[derive(Debug, Clone, Default)]
pub struct MotRecorder {
    time: Vec<f64>,
    values: Vec<f64>,
    speeds: Vec<f64>,
}

impl MotRecorder {
    /// Appends one row.
    pub fn push(&mut self, time: f64, q: &[f64], qdot: &[f64]) {
        self.time.push(time);
        self.values.extend_from_slice(q);
        self.speeds.extend_from_slice(qdot);
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no row was pushed.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Writes the `.mot` (atomically) with `coordinates` as column names (model order).
    pub fn write(&self, path: &Path, name: &str, coordinates: &[String]) -> Result<(), EnvError> {
        Ok(self.motion(coordinates).write_mot(path, name)?)
    }

    /// The rows as a [`Motion`] with `coordinates` as column names (model order).
    pub fn motion(&self, coordinates: &[String]) -> Motion {
        Motion {
            time: self.time.clone(),
            coordinates: coordinates.to_vec(),
            values: self.values.clone(),
            speeds: Some(self.speeds.clone()),
            defaulted: Vec::new(),
            ignored_columns: Vec::new(),
        }
    }
}

/// Writes a recording of one environment's episodes.
pub struct Recorder {
    mcap: McapRecorder,
    /// One `.mot` per episode (a motion file is one continuous motion).
    mot: Option<Vec<MotRecorder>>,
    /// The feet's external forces and one external-loads `.mot` per episode
    /// ([`Recorder::with_ground_reactions`]).
    grf: Option<(GroundReactionPlan, Vec<GroundReactionRecorder>)>,
    /// One OpenSim states file per episode ([`Recorder::with_states`]).
    states: Option<(StatesRecorder, Vec<StatesRecorder>)>,
    scene: Scene,
    frame: SceneFrame,
    instant: u64,
    dt_ns: u64,
}

impl Recorder {
    /// Starts an MCAP recording at `path` (config stored as metadata); with `with_mot` also collects
    /// the rows of a `.mot` file.
    pub fn create(
        path: &Path,
        env: &GaitEnv,
        config_toml: &str,
        with_mot: bool,
    ) -> Result<Recorder, EnvError> {
        let spec = env.spec();
        Ok(Recorder {
            mcap: McapRecorder::create(path, config_toml)?,
            mot: with_mot.then(Vec::new),
            grf: None,
            states: None,
            scene: Scene::new(spec.model()),
            frame: SceneFrame::default(),
            instant: 0,
            dt_ns: (spec.config().sim.control_dt * 1e9).round() as u64,
        })
    }

    /// Also collects each foot's ground reaction (force, centre of pressure, free torque) per instant,
    /// written by [`Recorder::finish`] as OpenSim external loads
    /// ([`musculo::motion::ground_reactions`]).
    pub fn with_ground_reactions(mut self, env: &GaitEnv) -> Result<Recorder, EnvError> {
        let plan = GroundReactionPlan::new(env.spec().plan()).map_err(EnvError::Invalid)?;
        self.grf = Some((plan, Vec::new()));
        Ok(self)
    }

    /// Also collects every state variable per instant (coordinates and speeds, muscle activations and
    /// fibre lengths, actuator activations), written by [`Recorder::finish`] as OpenSim states files
    /// ([`musculo::motion::states`]).
    pub fn with_states(mut self, env: &GaitEnv) -> Result<Recorder, EnvError> {
        let empty = StatesRecorder::new(env.spec().model()).map_err(EnvError::Invalid)?;
        self.states = Some((empty, Vec::new()));
        Ok(self)
    }

    /// Records the environment's current state: after a reset (`outcome` `None`) or a step. Call it
    /// *before* resetting a finished episode so its last state is recorded.
    pub fn record(
        &mut self,
        env: &GaitEnv,
        episode: usize,
        outcome: Option<&StepOutcome>,
    ) -> Result<(), EnvError> {
        let spec = env.spec();
        let data = env.sim().data();
        let time_ns = self.instant * self.dt_ns;
        self.scene.frame(spec.plan(), data, &mut self.frame);
        let scene = scene_update(&self.frame, time_ns);
        let state = state_message(env, episode, outcome);
        self.mcap.write_step(time_ns, &scene, &state)?;
        // A diverged step's state is no pose: OpenSim would show (and spline) NaN.
        let finite = data.q.iter().chain(&data.qdot).all(|v| v.is_finite());
        let dt = spec.config().sim.control_dt;
        if let Some(mots) = &mut self.mot {
            if mots.len() <= episode {
                mots.resize_with(episode + 1, MotRecorder::default);
            }
            let mot = &mut mots[episode];
            if finite {
                mot.push(mot.len() as f64 * dt, &data.q, &data.qdot);
            }
        }
        if let Some((empty, episodes)) = &mut self.states {
            if episodes.len() <= episode {
                episodes.resize_with(episode + 1, || empty.clone());
            }
            let states = &mut episodes[episode];
            if finite {
                states.push(spec.model(), states.len() as f64 * dt, data);
            }
        }
        if let Some((plan, episodes)) = &mut self.grf {
            if episodes.len() <= episode {
                episodes.resize_with(episode + 1, GroundReactionRecorder::default);
            }
            let grf = &mut episodes[episode];
            if finite {
                // The initial instant, then each step's means at its middle and the last step's
                // end (ground_reactions).
                match (grf.is_empty(), outcome) {
                    (true, _) | (_, None) => grf.push(plan, 0.0, data),
                    (false, Some(_)) => grf.push_step(plan, grf.len() as f64 * dt, dt, data),
                }
            }
        }
        self.instant += 1;
        Ok(())
    }

    /// Finishes the MCAP file and writes the `.mot` files to `mot_path` if collected — one per
    /// episode, `mot_path` itself for one episode, else [`episode_mot_path`] — and likewise the
    /// external-loads `.mot` files to `grf_path` (if collected, [`Recorder::with_ground_reactions`]),
    /// each with its `ExternalLoads` XML beside it (the same name with `.xml`), and the states
    /// files to `states_path` (if collected, [`Recorder::with_states`]), together with `others` (the
    /// caller's further outputs): all or none ([`atomic_io::commit_all`]). Returns the message counts
    /// and the files written (coordinates, external loads and their XML, states).
    pub fn finish(
        self,
        env: &GaitEnv,
        outputs_to: RecordPaths<'_>,
        others: Vec<atomic_io::PendingFile>,
    ) -> Result<(RecordingCounts, Vec<std::path::PathBuf>), EnvError> {
        let RecordPaths {
            mot: mot_path,
            grf: grf_path,
            states: states_path,
        } = outputs_to;
        let (mcap, counts) = self.mcap.finish_pending()?;
        let mut outputs = vec![mcap];
        let mut written = Vec::new();
        if let (Some(mots), Some(path)) = (&self.mot, mot_path) {
            let names: Vec<String> = env
                .spec()
                .model()
                .coordinates
                .iter()
                .map(|c| c.name.clone())
                .collect();
            for (episode, mot) in mots.iter().enumerate() {
                let file = match mots.len() {
                    1 => path.to_path_buf(),
                    _ => episode_mot_path(path, episode),
                };
                let text = mot.motion(&names).mot_text(&env.spec().model().name);
                outputs.push(atomic_io::PendingFile::with_contents(
                    &file,
                    text.as_bytes(),
                )?);
                written.push(file);
            }
        }
        if let (Some((plan, episodes)), Some(path)) = (&self.grf, grf_path) {
            for (episode, grf) in episodes.iter().enumerate() {
                let file = match episodes.len() {
                    1 => path.to_path_buf(),
                    _ => episode_mot_path(path, episode),
                };
                let text = grf.mot_text(
                    plan,
                    &format!("{} ground reactions", env.spec().model().name),
                );
                outputs.push(atomic_io::PendingFile::with_contents(
                    &file,
                    text.as_bytes(),
                )?);
                // OpenSim finds the data file relative to the XML: the name alone.
                let datafile = file.file_name().map(|n| n.to_string_lossy().into_owned());
                let xml_file = file.with_extension("xml");
                let xml = plan.external_loads_xml(datafile.as_deref().unwrap_or_default());
                outputs.push(atomic_io::PendingFile::with_contents(
                    &xml_file,
                    xml.as_bytes(),
                )?);
                written.extend([file, xml_file]);
            }
        }
        if let (Some((_, episodes)), Some(path)) = (&self.states, states_path) {
            for (episode, states) in episodes.iter().enumerate() {
                let file = match episodes.len() {
                    1 => path.to_path_buf(),
                    _ => episode_mot_path(path, episode),
                };
                let text = states.sto_text(&format!("{} states", env.spec().model().name));
                outputs.push(atomic_io::PendingFile::with_contents(
                    &file,
                    text.as_bytes(),
                )?);
                written.push(file);
            }
        }
        outputs.extend(others);
        atomic_io::commit_all(outputs)?;
        Ok((counts, written))
    }
}

/// Where [`Recorder::finish`] writes what was collected (`None`: not written).
#[derive(Debug, Clone, Copy, Default)]
pub struct RecordPaths<'a> {
    /// Coordinates (`.mot`).
    pub mot: Option<&'a Path>,
    /// The feet's external loads (`.mot`, with its `.xml`).
    pub grf: Option<&'a Path>,
    /// Every state variable (`.sto`).
    pub states: Option<&'a Path>,
}

/// The `.mot` of episode `episode` of a recording of several episodes to `path`: `ep.mot` →
/// `ep.0.mot`, `ep.1.mot`, …
pub fn episode_mot_path(path: &Path, episode: usize) -> std::path::PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let ext = path
        .extension()
        .map_or_else(|| "mot".to_string(), |e| e.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}.{episode}.{ext}"))
}

fn numbers<'a>(names: impl Iterator<Item = &'a str>, values: impl Iterator<Item = f64>) -> Value {
    Value::Object(
        names
            .zip(values)
            .map(|(n, v)| (n.to_string(), json!(v)))
            .collect::<Map<_, _>>(),
    )
}

/// The imitation data's coordinates at `frame`, the pelvis moved by the episode's origin as the
/// model's was (`start_at_origin`), so both read in the same frame.
fn imitation_pose(env: &GaitEnv, frame: usize) -> Vec<f64> {
    let imitation = env.spec().imitation();
    let mut q = imitation.coordinates(frame).to_vec();
    let [tx, ty, tz] = imitation.pelvis_target(frame, env.origin());
    let [ix, iy, iz] = imitation.pelvis_indices();
    (q[ix], q[iy], q[iz]) = (tx, ty, tz);
    q
}

/// The state message of the environment's current state (see [`mcap_file::STATE_SCHEMA`]).
pub fn state_message(env: &GaitEnv, episode: usize, outcome: Option<&StepOutcome>) -> Value {
    let spec = env.spec();
    let model = spec.model();
    let data = env.sim().data();
    let coordinate_names = || model.coordinates.iter().map(|c| c.name.as_str());
    let muscle_names = || model.muscles.iter().map(|m| m.name.as_str());
    let frame = env.frame().min(spec.imitation().n_frames() - 1);
    let actuators: Map<String, Value> = model
        .actuators
        .iter()
        .zip(&data.actuators)
        .map(|(a, s)| {
            let v = json!({"control": s.control, "activation": s.activation, "torque": s.force, "speed": s.speed, "power": s.power});
            (a.name.clone(), v)
        })
        .collect();
    let grf: Map<String, Value> = spec
        .plan()
        .feet
        .iter()
        .zip(&data.feet)
        .map(|(name, f)| {
            (
                name.clone(),
                json!({"x": f.force[0], "y": f.force[1], "z": f.force[2]}),
            )
        })
        .collect();
    let (status, reward) = match outcome {
        Some(o) => (
            o.status.label(),
            serde_json::to_value(o.info.terms).unwrap_or(Value::Null),
        ),
        None => ("reset", Value::Null),
    };
    json!({
        "episode": episode,
        "step": outcome.map_or(0, |o| o.info.step),
        "time": data.time,
        "frame": frame,
        "status": status,
        "coordinates": numbers(coordinate_names(), data.q.iter().copied()),
        "speeds": numbers(coordinate_names(), data.qdot.iter().copied()),
        "imitation": numbers(coordinate_names(), imitation_pose(env, frame).into_iter()),
        "excitations": numbers(muscle_names(), data.excitations.iter().copied()),
        "activations": numbers(muscle_names(), data.activations.iter().copied()),
        "actuators": actuators,
        "grf": grf,
        "reward": reward,
    })
}
