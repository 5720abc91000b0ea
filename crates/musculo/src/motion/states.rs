//! OpenSim 4 states files (`.sto`): every state variable of the model by its OpenSim path —
//! `/jointset/<joint>/<coordinate>/value` and `/speed`, `/forceset/<muscle>/activation` and
//! `/fiber_length`, `/forceset/<actuator>/activation` (an `ActivationCoordinateActuator`'s state) —
//! in OpenSim's own order, so that `StatesTrajectory::createFromStatesTable`, the GUI ("Load Motion"
//! with muscle activations shown) and the Analyze tool read a simulated episode as they read one of
//! OpenSim's forward simulations. Units: rad, m, rad/s, m/s, activations 0–1, fibre lengths m
//! (`inDegrees=no`).

use std::fmt::Write as _;

use crate::model::Model;
use crate::sim::SimData;

/// The state-variable columns of a model and the rows of one continuous motion.
#[derive(Debug, Clone)]
pub struct StatesRecorder {
    labels: Vec<String>,
    time: Vec<f64>,
    values: Vec<f64>,
}

impl StatesRecorder {
    /// The columns of `model`'s state variables (its coordinates in model order, then its muscles,
    /// then its actuators with activation dynamics). Fails on a coordinate that no joint owns.
    pub fn new(model: &Model) -> Result<StatesRecorder, String> {
        let mut labels = Vec::new();
        for (c, coordinate) in model.coordinates.iter().enumerate() {
            let joint = model
                .joints
                .iter()
                .find(|j| j.coordinates.contains(&c))
                .ok_or_else(|| {
                    format!(
                        "model `{}`: coordinate `{}` belongs to no joint (no OpenSim state path)",
                        model.name, coordinate.name
                    )
                })?;
            for variable in ["value", "speed"] {
                labels.push(format!(
                    "/jointset/{}/{}/{variable}",
                    joint.name, coordinate.name
                ));
            }
        }
        for muscle in &model.muscles {
            for variable in ["activation", "fiber_length"] {
                labels.push(format!("/forceset/{}/{variable}", muscle.name));
            }
        }
        for actuator in model
            .actuators
            .iter()
            .filter(|a| a.params.activation.is_some())
        {
            labels.push(format!("/forceset/{}/activation", actuator.name));
        }
        Ok(StatesRecorder {
            labels,
            time: Vec::new(),
            values: Vec::new(),
        })
    }

    /// The column labels after `time`.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Appends the simulator's state at `time` (`model` the one the recorder was made for).
    pub fn push(&mut self, model: &Model, time: f64, data: &SimData) {
        self.time.push(time);
        for (q, qdot) in data.q.iter().zip(&data.qdot) {
            self.values.extend([*q, *qdot]);
        }
        for (a, l) in data.activations.iter().zip(&data.fibre_lengths) {
            self.values.extend([*a, *l]);
        }
        for (actuator, state) in model.actuators.iter().zip(&data.actuators) {
            if actuator.params.activation.is_some() {
                self.values.push(state.activation);
            }
        }
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no row was pushed.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The `.sto` text (header `name`).
    pub fn sto_text(&self, name: &str) -> String {
        let mut text = String::new();
        // Writing into a String cannot fail.
        let _ = writeln!(
            text,
            "{name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=no\nendheader",
            self.time.len(),
            self.labels.len() + 1
        );
        text.push_str("time");
        for label in &self.labels {
            text.push('\t');
            text.push_str(label);
        }
        text.push('\n');
        for (row, t) in self.values.chunks(self.labels.len().max(1)).zip(&self.time) {
            let _ = write!(text, "{t}");
            for v in row {
                let _ = write!(text, "\t{v}");
            }
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    use crate::sim::{InitialState, Sim, SimConfig};

    /// The thesis model's 66 state variables in OpenSim 4.6's own order and names (its
    /// `Model::getStateVariableNames()`, listed here as OpenSim printed them).
    #[test]
    fn the_thesis_model_has_opensims_state_variables() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let model = Model::load(root.join("models/tfa_amputee")).expect("thesis model");
        let mut recorder = StatesRecorder::new(&model).unwrap();
        let labels = recorder.labels();
        assert_eq!(labels.len(), 66);
        assert_eq!(labels[0], "/jointset/ground_pelvis/pelvis_tilt/value");
        assert_eq!(labels[17], "/jointset/hip_r/hip_rotation_r/speed");
        assert_eq!(labels[33], "/jointset/back/lumbar_extension/speed");
        assert_eq!(labels[34], "/forceset/abd_r/activation");
        assert_eq!(labels[63], "/forceset/iliopsoas_l/fiber_length");
        assert_eq!(labels[64], "/forceset/knee_actuator/activation");
        assert_eq!(labels[65], "/forceset/ankle_actuator/activation");
        let mut sim = Sim::new(Arc::new(model.clone()), SimConfig::default()).unwrap();
        sim.reset(&InitialState::default_for(&model)).unwrap();
        recorder.push(&model, 0.0, sim.data());
        let text = recorder.sto_text("ep");
        let row: Vec<f64> = text
            .lines()
            .nth(7)
            .unwrap()
            .split('\t')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(row.len(), 67);
        let ty = model.coordinate_index("pelvis_ty").unwrap();
        assert_eq!(row[1 + 2 * ty], sim.data().q[ty]);
        assert_eq!(row[35], sim.data().activations[0]);
        assert_eq!(row[36], sim.data().fibre_lengths[0]);
    }
}
