//! [`Predictor`]: the trained network with its input standardisation and column names, saved as an
//! nn [`Archive`](nn::Archive) and implementing gait-env's [`MusclePredictor`] for `--obs augmented`.
//!
//! Records of the predictor file (besides the network under `mlp.`):
//! `predictor.version` (u64, [`PREDICTOR_VERSION`]), `predictor.arch` (the [`Arch`] spec, UTF-8),
//! `predictor.input_names` / `predictor.output_names` (newline-separated UTF-8),
//! `predictor.input_mean` / `predictor.input_std` (f32, one per input).
//!
//! [`MusclePredictor::predict`] runs the folded single-row network of [`crate::infer`] and does not
//! allocate: each predictor keeps a few preallocated scratch buffers behind mutexes (one per
//! available core) and takes the first free one, so parallel environments sharing one predictor
//! rarely wait.

use std::path::Path;
use std::sync::{Arc, Mutex, TryLockError};

use gait_env::{MusclePredictor, MuscleUnits, N_MUSCLE_VALUES, N_REDUCED, muscle_names, obs_names};
use nn::{Archive, ArchiveWriter, Mlp};

use crate::arch::Arch;
use crate::error::PredictorError;
use crate::infer::{FoldedMlp, ScratchBuffer};
use crate::split::Standardizer;

/// Version of the predictor records (inside the nn archive, which has its own version).
pub const PREDICTOR_VERSION: u64 = 1;

/// Preallocated buffers of one inference.
#[derive(Debug)]
struct Scratch {
    a: ScratchBuffer,
    b: ScratchBuffer,
}

/// A trained muscle predictor.
#[derive(Debug)]
pub struct Predictor {
    arch: Arch,
    mlp: Mlp,
    standardizer: Standardizer,
    input_names: Vec<String>,
    output_names: Vec<String>,
    folded: FoldedMlp,
    scratch: Vec<Mutex<Scratch>>,
}

impl PartialEq for Predictor {
    fn eq(&self, other: &Predictor) -> bool {
        (
            &self.arch,
            &self.mlp,
            &self.standardizer,
            &self.input_names,
            &self.output_names,
        ) == (
            &other.arch,
            &other.mlp,
            &other.standardizer,
            &other.input_names,
            &other.output_names,
        )
    }
}

impl Predictor {
    /// Wraps a trained network; checks that widths, statistics and names agree.
    pub fn new(
        arch: Arch,
        mlp: Mlp,
        standardizer: Standardizer,
        input_names: Vec<String>,
        output_names: Vec<String>,
    ) -> Result<Predictor, PredictorError> {
        let (n_in, n_out) = (mlp.inputs(), mlp.outputs());
        if standardizer.mean.len() != n_in
            || standardizer.std.len() != n_in
            || input_names.len() != n_in
            || output_names.len() != n_out
        {
            return Err(PredictorError::Invalid(format!(
                "predictor: network {n_in} → {n_out}, but {} means, {} stds, {} input and {} output names",
                standardizer.mean.len(),
                standardizer.std.len(),
                input_names.len(),
                output_names.len()
            )));
        }
        let folded = FoldedMlp::new(&mlp, &standardizer)?;
        let slots = std::thread::available_parallelism().map_or(1, |n| n.get().min(64));
        let scratch = (0..slots)
            .map(|_| {
                Mutex::new(Scratch {
                    a: ScratchBuffer::new(folded.scratch_len()),
                    b: ScratchBuffer::new(folded.scratch_len()),
                })
            })
            .collect();
        Ok(Predictor {
            arch,
            mlp,
            standardizer,
            input_names,
            output_names,
            folded,
            scratch,
        })
    }

    /// The architecture.
    pub fn arch(&self) -> Arch {
        self.arch
    }

    /// The network (expects standardised inputs).
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// The input standardisation.
    pub fn standardizer(&self) -> &Standardizer {
        &self.standardizer
    }

    /// Input column names.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// Output column names.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// The served network's layers, input standardisation folded in ([`FoldedMlp::served_layers`]).
    pub fn served_layers(&self) -> Vec<crate::infer::ServedLayer> {
        self.folded.served_layers()
    }

    /// Predicts one sample: `input` (raw, unstandardised) → `out`. Panics if the lengths differ from
    /// the network's (a programming error; gait-env checks the shapes when it is built).
    pub fn predict_one(&self, input: &[f32], out: &mut [f32]) {
        let mut run = |s: &mut Scratch| {
            let (a, b) = (s.a.as_mut_slice(), s.b.as_mut_slice());
            self.folded.forward(input, out, a, b)
        };
        for slot in &self.scratch {
            match slot.try_lock() {
                Ok(mut s) => return run(&mut s),
                Err(TryLockError::Poisoned(p)) => return run(&mut p.into_inner()),
                Err(TryLockError::WouldBlock) => {}
            }
        }
        run(&mut self.scratch[0].lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Writes the predictor file (atomically).
    pub fn save(&self, path: &Path) -> Result<(), PredictorError> {
        let mut w = ArchiveWriter::new();
        w.put_u64s("predictor.version", &[PREDICTOR_VERSION]);
        w.put_bytes("predictor.arch", self.arch.to_string().as_bytes());
        w.put_bytes(
            "predictor.input_names",
            self.input_names.join("\n").as_bytes(),
        );
        w.put_bytes(
            "predictor.output_names",
            self.output_names.join("\n").as_bytes(),
        );
        w.put_f32s("predictor.input_mean", &self.standardizer.mean);
        w.put_f32s("predictor.input_std", &self.standardizer.std);
        self.mlp.save_into(&mut w, "mlp");
        Ok(w.save(path)?)
    }

    /// Reads a predictor file written by [`Predictor::save`].
    pub fn load(path: &Path) -> Result<Predictor, PredictorError> {
        let a = Archive::load(path)?;
        let fail = |p: String| PredictorError::file(path, p);
        if !a.contains("predictor.version") {
            let kind = if a.contains("ppo.config") {
                " (a PPO checkpoint?)"
            } else {
                ""
            };
            return Err(fail(format!(
                "not a muscle predictor{kind}: expected a file written by `tfa predict-muscles train` (record 'predictor.version')"
            )));
        }
        let version = a.u64("predictor.version")?;
        if version != PREDICTOR_VERSION {
            return Err(fail(format!(
                "predictor version {version} (expected {PREDICTOR_VERSION})"
            )));
        }
        let text = |name: &str| -> Result<String, PredictorError> {
            String::from_utf8(a.bytes(name)?.to_vec())
                .map_err(|_| fail(format!("record '{name}' is not UTF-8")))
        };
        let arch: Arch = text("predictor.arch")?
            .parse()
            .map_err(|e: String| fail(format!("record 'predictor.arch': {e}")))?;
        let names = |name: &str| -> Result<Vec<String>, PredictorError> {
            Ok(text(name)?.split('\n').map(str::to_owned).collect())
        };
        let mlp = Mlp::load_from(&a, "mlp")?;
        let n_in = mlp.inputs();
        let standardizer = Standardizer {
            mean: a.f32s("predictor.input_mean", n_in)?,
            std: a.f32s("predictor.input_std", n_in)?,
        };
        Predictor::new(
            arch,
            mlp,
            standardizer,
            names("predictor.input_names")?,
            names("predictor.output_names")?,
        )
        .map_err(|e| fail(e.to_string()))
    }

    /// Loads a predictor for gait-env's `augmented` observation: it must map the 46 reduced
    /// observation columns to the 45 normalised muscle columns, by name.
    pub fn load_for_env(path: &Path) -> Result<Arc<dyn MusclePredictor>, PredictorError> {
        let p = Predictor::load(path)?;
        let inputs: Vec<String> = obs_names()
            .into_iter()
            .take(N_REDUCED)
            .map(|(n, _)| n)
            .collect();
        let outputs: Vec<String> = muscle_names(MuscleUnits::Normalised)
            .into_iter()
            .map(|(n, _)| n)
            .collect();
        if p.input_names != inputs || p.output_names != outputs {
            return Err(PredictorError::file(
                path,
                format!(
                    "predictor maps {} columns to {} columns, not the {N_REDUCED} reduced observations to the {N_MUSCLE_VALUES} normalised muscle values of gait-env (retrain it on a dataset from `tfa predict-muscles collect`)",
                    p.input_names.len(),
                    p.output_names.len()
                ),
            ));
        }
        Ok(Arc::new(p))
    }
}

impl MusclePredictor for Predictor {
    fn input_len(&self) -> usize {
        self.mlp.inputs()
    }

    fn output_len(&self) -> usize {
        self.mlp.outputs()
    }

    fn predict(&self, reduced: &[f32], out: &mut [f32]) {
        self.predict_one(reduced, out);
    }
}

#[cfg(test)]
mod tests {
    use super::Predictor;

    /// A policy checkpoint given as the predictor is named for what it is, in one line.
    #[test]
    fn a_policy_checkpoint_is_not_a_predictor() {
        let path =
            std::env::temp_dir().join(format!("tfa-not-a-predictor-{}.bin", std::process::id()));
        let mut w = nn::ArchiveWriter::new();
        w.put_bytes("ppo.config", b"categories = 5");
        w.save(&path).expect("write");
        let error = Predictor::load(&path).expect_err("refused").to_string();
        std::fs::remove_file(&path).expect("clean up");
        assert!(
            error.contains("not-a-predictor")
                && error.contains("not a muscle predictor (a PPO checkpoint?): expected a file written by `tfa predict-muscles train`")
                && !error.contains('\n'),
            "{error}"
        );
    }
}
