//! Per-iteration metrics (CleanRL names) and their CSV form.

/// What one PPO iteration measured. Loss statistics are means over every mini-batch of every
/// epoch; episode statistics cover the episodes that ended during the iteration's rollout.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IterationMetrics {
    /// Iteration number, 1-based.
    pub iteration: u64,
    /// Environment steps so far (all environments).
    pub global_step: u64,
    /// Episodes that ended in this iteration.
    pub episodes: u64,
    /// `charts/episodic_return`: mean return of those episodes (`None` if none ended).
    pub episodic_return: Option<f64>,
    /// Standard deviation of those returns.
    pub episodic_return_std: Option<f64>,
    /// `charts/episodic_length`: mean length in steps.
    pub episodic_length: Option<f64>,
    /// `charts/SPS`: environment steps per second of wall time in this iteration.
    pub sps: f64,
    /// `losses/policy_loss`: clipped surrogate loss.
    pub policy_loss: f64,
    /// `losses/value_loss`: ½·mean squared value error.
    pub value_loss: f64,
    /// `losses/entropy`: mean policy entropy (nats, summed over actuators).
    pub entropy: f64,
    /// `losses/approx_kl`: mean of `(r − 1) − log r` (Schulman's k3 estimator).
    pub approx_kl: f64,
    /// `losses/clipfrac`: fraction of samples with `|r − 1| > ε`.
    pub clipfrac: f64,
    /// `losses/explained_variance`: `1 − Var(R − V)/Var(R)` over the rollout (0 if `Var(R) = 0`).
    pub explained_variance: f64,
    /// Wall time in `VecEnvironment::step` (s).
    pub env_seconds: f64,
    /// Wall time in rollout-side PPO work: normalisation, policy/value inference, sampling (s).
    pub inference_seconds: f64,
    /// Wall time of GAE and the update epochs (s).
    pub update_seconds: f64,
}

/// The CSV header, in column order.
pub const CSV_HEADER: [&str; 17] = [
    "iteration",
    "global_step",
    "charts/episodes",
    "charts/episodic_return",
    "charts/episodic_return_std",
    "charts/episodic_length",
    "charts/SPS",
    "losses/policy_loss",
    "losses/value_loss",
    "losses/entropy",
    "losses/approx_kl",
    "losses/clipfrac",
    "losses/explained_variance",
    "time/env_s",
    "time/inference_s",
    "time/update_s",
    "time/iteration_s",
];

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| x.to_string())
}

impl IterationMetrics {
    /// Wall time of the whole iteration (s).
    pub fn iteration_seconds(&self) -> f64 {
        self.env_seconds + self.inference_seconds + self.update_seconds
    }

    /// One CSV row (no newline); floats in Rust's shortest round-trip form, empty when absent.
    pub fn csv_row(&self) -> String {
        [
            self.iteration.to_string(),
            self.global_step.to_string(),
            self.episodes.to_string(),
            opt(self.episodic_return),
            opt(self.episodic_return_std),
            opt(self.episodic_length),
            self.sps.to_string(),
            self.policy_loss.to_string(),
            self.value_loss.to_string(),
            self.entropy.to_string(),
            self.approx_kl.to_string(),
            self.clipfrac.to_string(),
            self.explained_variance.to_string(),
            self.env_seconds.to_string(),
            self.inference_seconds.to_string(),
            self.update_seconds.to_string(),
            self.iteration_seconds().to_string(),
        ]
        .join(",")
    }

    /// Parses a row written by [`IterationMetrics::csv_row`]; the error names the column.
    pub fn from_csv_row(row: &str) -> Result<Self, String> {
        let cells = formats::csv::split_row(row).map_err(|e| e.to_string())?;
        Self::from_csv_cells(&cells)
    }

    /// [`IterationMetrics::from_csv_row`] for a row already split into cells.
    pub fn from_csv_cells(cells: &[String]) -> Result<Self, String> {
        if cells.len() != CSV_HEADER.len() {
            return Err(format!(
                "expected {} columns, found {}",
                CSV_HEADER.len(),
                cells.len()
            ));
        }
        let f = |i: usize| -> Result<f64, String> {
            cells[i]
                .parse::<f64>()
                .map_err(|_| format!("column '{}': '{}' is not a number", CSV_HEADER[i], cells[i]))
        };
        let o = |i: usize| -> Result<Option<f64>, String> {
            if cells[i].is_empty() {
                Ok(None)
            } else {
                f(i).map(Some)
            }
        };
        let u = |i: usize| -> Result<u64, String> {
            cells[i].parse::<u64>().map_err(|_| {
                format!(
                    "column '{}': '{}' is not an integer",
                    CSV_HEADER[i], cells[i]
                )
            })
        };
        Ok(Self {
            iteration: u(0)?,
            global_step: u(1)?,
            episodes: u(2)?,
            episodic_return: o(3)?,
            episodic_return_std: o(4)?,
            episodic_length: o(5)?,
            sps: f(6)?,
            policy_loss: f(7)?,
            value_loss: f(8)?,
            entropy: f(9)?,
            approx_kl: f(10)?,
            clipfrac: f(11)?,
            explained_variance: f(12)?,
            env_seconds: f(13)?,
            inference_seconds: f(14)?,
            update_seconds: f(15)?,
        })
    }

    /// A copy with the wall-time fields zeroed: what must be bit-identical between runs.
    pub fn without_timing(&self) -> Self {
        Self {
            sps: 0.0,
            env_seconds: 0.0,
            inference_seconds: 0.0,
            update_seconds: 0.0,
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip() {
        let m = IterationMetrics {
            iteration: 3,
            global_step: 300,
            episodes: 2,
            episodic_return: Some(12.5),
            episodic_return_std: Some(0.1),
            episodic_length: None,
            sps: 1234.5,
            policy_loss: -0.01,
            value_loss: 3.0,
            entropy: 0.69,
            approx_kl: 1e-4,
            clipfrac: 0.1,
            explained_variance: 0.3,
            env_seconds: 0.1,
            inference_seconds: 0.2,
            update_seconds: 0.3,
        };
        assert_eq!(IterationMetrics::from_csv_row(&m.csv_row()).unwrap(), m);
        assert!(
            IterationMetrics::from_csv_row("1,2")
                .unwrap_err()
                .contains("expected 17 columns")
        );
    }
}
