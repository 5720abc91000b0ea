//! Shared helpers of the simulator tests: the thesis model, the OpenSim fixtures and CSV reading.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use musculo::Model;
use musculo::sim::{InitialState, SimConfig, StepScheme};

/// The simulator settings the fidelity tests run at: [`SimConfig::default`], with the step scheme
/// taken from the environment variable `MUSCULO_STEP` (`dyadic` or `multirate`) where it is set, so
/// that the whole family can be run with either scheme without loosening anything:
/// `MUSCULO_STEP=multirate cargo test --release -p musculo --test sim_cases_opensim`.
pub fn default_config() -> SimConfig {
    let step = match std::env::var("MUSCULO_STEP").as_deref() {
        Err(_) | Ok("") => SimConfig::default().step,
        Ok("dyadic") => StepScheme::Dyadic,
        Ok("multirate") => StepScheme::Multirate,
        Ok(other) => panic!("MUSCULO_STEP = {other:?} (expected dyadic or multirate)"),
    };
    SimConfig {
        step,
        ..SimConfig::default()
    }
}

/// Repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The thesis model, imported from the committed `.osim` file.
pub fn thesis_model() -> Model {
    Model::from_osim_file(&repo().join("models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim"))
        .expect("the thesis model imports")
}

/// A CSV table with a header, all values numeric.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Reads `path` (relative to the repository root).
    pub fn read(path: &str) -> Table {
        let mut reader = csv::Reader::from_path(repo().join(path)).expect("fixture exists");
        let header = reader
            .headers()
            .expect("header")
            .iter()
            .map(str::to_string)
            .collect();
        let rows = reader
            .records()
            .map(|r| {
                r.expect("row")
                    .iter()
                    .map(|v| {
                        if v.is_empty() {
                            f64::NAN
                        } else {
                            v.parse().expect("number")
                        }
                    })
                    .collect()
            })
            .collect();
        Table { header, rows }
    }

    /// Column index of `name`.
    pub fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("column {name} missing"))
    }

    /// Value at row `r`, column `name`.
    pub fn get(&self, r: usize, name: &str) -> f64 {
        self.rows[r][self.column(name)]
    }
}

/// Initial state of the forward fixtures: imitation frame 0 (from the first row of a forward fixture).
pub fn initial_state_from(table: &Table, model: &Model) -> InitialState {
    InitialState {
        coordinates: model
            .coordinates
            .iter()
            .map(|c| table.get(0, &c.name))
            .collect(),
        speeds: model
            .coordinates
            .iter()
            .map(|c| table.get(0, &format!("{}_speed", c.name)))
            .collect(),
    }
}

/// Controls of `tests/fixtures/forward/controls.csv` row `k`, in `control_names` order.
pub fn controls_row(controls: &Table, k: usize, names: &[String]) -> Vec<f64> {
    names.iter().map(|n| controls.get(k, n)).collect()
}

/// Shares a model.
pub fn shared(model: Model) -> Arc<Model> {
    Arc::new(model)
}

/// The thesis model with features the reference files do not exercise: rotated parent and child
/// frames of `hip_r`, a non-zero `Constant` translation (a fixed URDF stage), a `MultiplierFunction`
/// on a knee translation and a `Constant` knee rotation. `import.rs` round-trips it through the
/// model files; `urdf_read.rs` pins its digest.
pub fn rotated_thesis_model() -> Model {
    use musculo::model::{Function, OffsetFrame};
    let mut m = thesis_model();
    let hip = m.joint_index("hip_r").expect("hip_r");
    m.joints[hip].parent_frame.orientation = [0.3, -0.2, 0.1];
    m.joints[hip].child_frame = OffsetFrame {
        translation: [0.01, 0.02, 0.03],
        orientation: [0.1, 0.2, -0.3],
    };
    m.joints[hip].transform.translations[0].function = Function::Constant(0.01);
    let knee = m.joint_index("knee_r").expect("knee_r");
    let spline = m.joints[knee].transform.translations[0].function.clone();
    m.joints[knee].transform.translations[0].function = Function::Multiplier {
        scale: 2.0,
        inner: Box::new(spline),
    };
    m.joints[knee].transform.rotations[1].function = Function::Constant(0.05);
    m
}
