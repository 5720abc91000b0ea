//! The policy: an MLP from normalised observations to the parameters of the action
//! distribution, and the distribution maths (sampling, log-probabilities, entropy and their
//! gradients with respect to the network output).
//!
//! - **Categorical** (thesis §3.2): the output holds `A × K` logits, one softmax per actuator;
//!   category `k` of actuator `j` is the action `low_j + k·(high_j − low_j)/(K − 1)` (K = 2 gives
//!   `{low, high}`). `log π(a) = Σ_j (z_{j,a_j} − logsumexp z_j)`; `∂log π/∂z_{j,k} = [k = a_j] − p_{j,k}`;
//!   `H = −Σ_j Σ_k p log p`, `∂H/∂z_{j,k} = −p_{j,k}·(log p_{j,k} + H_j)`.
//! - **Gaussian**: the output is the mean μ (A values) of a diagonal Gaussian on *normalised*
//!   actions, log σ is a separate state-independent parameter (CleanRL `ppo_continuous_action.py`).
//!   The sample `u` is stored; the environment gets `low + (clip(u, −1, 1) + 1)/2·(high − low)`.
//!   `log π = Σ −(u−μ)²/(2σ²) − log σ − ½ log 2π`; `∂/∂μ = (u−μ)/σ²`; `∂/∂log σ = (u−μ)²/σ² − 1`;
//!   `H = Σ ½ + ½ log 2π + log σ`.

use nn::{Init, Matrix, Mlp, MlpSpec};
use rand::{RngExt, rngs::StdRng};

use crate::{
    config::{PolicyKind, PpoConfig},
    env::ActionSpace,
};

/// Largest number of categories per actuator (thesis range 2..=21).
pub const MAX_CATEGORIES: usize = 21;

/// ½·log(2π).
const HALF_LOG_2PI: f64 = 0.918_938_533_204_672_7;

/// The distribution-specific part of the policy.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionHead {
    /// K categories per actuator.
    Categorical {
        /// K.
        categories: usize,
    },
    /// Diagonal Gaussian with a learned state-independent log σ, `(1, A)`.
    Gaussian {
        /// log σ per actuator.
        log_std: Matrix,
    },
}

/// Policy network plus action head.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    /// obs → hidden tanh layers → logits (categorical) or mean (Gaussian).
    pub net: Mlp,
    /// The action distribution.
    pub head: ActionHead,
    /// The environment's action ranges.
    pub action_space: ActionSpace,
}

/// The environment action of category `k` (0-based, as a number) of `categories` values spread
/// evenly over `[lo, hi]` (the thesis's discretisation: `lo + k·(hi − lo)/(K − 1)`).
pub fn category_value(lo: f64, hi: f64, categories: usize, k: f64) -> f64 {
    lo + k * (hi - lo) / (categories - 1) as f64
}

/// An MLP `inputs → hidden_layers × (hidden_width, tanh) → outputs` with CleanRL's orthogonal
/// initialisation: gain √2 on hidden layers, `output_gain` on the last.
pub fn mlp_spec(inputs: usize, config: &PpoConfig, outputs: usize, output_gain: f64) -> MlpSpec {
    let mut spec = MlpSpec::new(inputs);
    for _ in 0..config.hidden_layers {
        spec = spec.dense_init(
            config.hidden_width,
            nn::Activation::Tanh,
            Init::Orthogonal { gain: 2f64.sqrt() },
        );
    }
    spec.dense_init(
        outputs,
        nn::Activation::None,
        Init::Orthogonal { gain: output_gain },
    )
}

impl Policy {
    /// A freshly initialised policy (output gain 0.01, CleanRL's actor initialisation).
    pub fn new(
        config: &PpoConfig,
        obs_dim: usize,
        action_space: ActionSpace,
        seed: u64,
    ) -> Result<Self, nn::NnError> {
        let a = action_space.dim();
        let (outputs, head) = match config.policy {
            PolicyKind::Categorical => {
                if !(2..=MAX_CATEGORIES).contains(&config.categories) {
                    return Err(nn::NnError::Spec(format!(
                        "categories {} not in 2..={MAX_CATEGORIES}",
                        config.categories
                    )));
                }
                (
                    a * config.categories,
                    ActionHead::Categorical {
                        categories: config.categories,
                    },
                )
            }
            PolicyKind::Gaussian => (
                a,
                ActionHead::Gaussian {
                    log_std: Matrix::from_vec(1, a, vec![config.init_log_std as f32; a])?,
                },
            ),
        };
        let net = Mlp::new(&mlp_spec(obs_dim, config, outputs, 0.01), seed)?;
        Ok(Self {
            net,
            head,
            action_space,
        })
    }

    /// Number of actuators A (also the width of a stored action).
    pub fn action_dim(&self) -> usize {
        self.action_space.dim()
    }

    /// The environment action for stored action value `stored` of actuator `j`.
    pub fn env_action(&self, j: usize, stored: f32) -> f64 {
        let (lo, hi) = (self.action_space.low[j], self.action_space.high[j]);
        match &self.head {
            ActionHead::Categorical { categories } => {
                category_value(lo, hi, *categories, stored as f64)
            }
            ActionHead::Gaussian { .. } => {
                lo + ((stored as f64).clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
            }
        }
    }

    /// Samples one action per row of the network output `out`: writes the stored actions
    /// (category index or Gaussian sample, `rows × A`), the environment actions and `log π`.
    pub fn sample(
        &self,
        out: &Matrix,
        rng: &mut StdRng,
        stored: &mut [f32],
        env: &mut [f64],
        logp: &mut [f32],
    ) {
        let a = self.action_dim();
        for r in 0..out.rows() {
            let row = out.row(r);
            let mut total = 0.0f64;
            for j in 0..a {
                let value = match &self.head {
                    ActionHead::Categorical { categories: k } => {
                        // Inverse-CDF sampling from softmax(z), one exp per category.
                        let z = &row[j * k..(j + 1) * k];
                        let max = z.iter().fold(f32::NEG_INFINITY, |m, &x| m.max(x)) as f64;
                        let mut e = [0.0f64; MAX_CATEGORIES];
                        let mut sum = 0.0;
                        for (ec, &zc) in e.iter_mut().zip(z) {
                            *ec = (zc as f64 - max).exp();
                            sum += *ec;
                        }
                        let u: f64 = rng.random::<f64>() * sum;
                        let mut acc = 0.0;
                        let mut pick = k - 1;
                        for (c, &ec) in e[..*k].iter().enumerate() {
                            acc += ec;
                            if u < acc {
                                pick = c;
                                break;
                            }
                        }
                        total += z[pick] as f64 - max - sum.ln();
                        pick as f32
                    }
                    ActionHead::Gaussian { log_std } => {
                        let ls = log_std.as_slice()[j] as f64;
                        let eps = nn::init::standard_normal(rng);
                        total += -0.5 * eps * eps - ls - HALF_LOG_2PI;
                        (row[j] as f64 + ls.exp() * eps) as f32
                    }
                };
                stored[r * a + j] = value;
                env[r * a + j] = self.env_action(j, value);
            }
            logp[r] = total as f32;
        }
    }

    /// The most probable action per row (argmax category / Gaussian mean), for evaluation.
    pub fn deterministic(&self, out: &Matrix, env: &mut [f64]) {
        let a = self.action_dim();
        for r in 0..out.rows() {
            let row = out.row(r);
            for j in 0..a {
                let value = match &self.head {
                    ActionHead::Categorical { categories: k } => {
                        let z = &row[j * k..(j + 1) * k];
                        (0..*k).fold(0, |best, c| if z[c] > z[best] { c } else { best }) as f32
                    }
                    ActionHead::Gaussian { .. } => row[j],
                };
                env[r * a + j] = self.env_action(j, value);
            }
        }
    }

    /// `log π(stored | out)` and the entropy `H` per row; `dist` keeps the softmax for
    /// [`Policy::backward`] (categorical only).
    pub fn log_prob_entropy(
        &self,
        out: &Matrix,
        stored: &Matrix,
        logp: &mut [f32],
        entropy: &mut [f32],
        dist: &mut DistCache,
    ) {
        let a = self.action_dim();
        if let ActionHead::Categorical { .. } = self.head {
            dist.probs.resize(out.rows(), out.cols());
            dist.log_probs.resize(out.rows(), out.cols());
            dist.entropy.resize(out.rows(), a);
        }
        for r in 0..out.rows() {
            let (row, act) = (out.row(r), stored.row(r));
            let (mut lp, mut h) = (0.0f64, 0.0f64);
            for j in 0..a {
                match &self.head {
                    ActionHead::Categorical { categories: k } => {
                        let z = &row[j * k..(j + 1) * k];
                        let (p, lsm) = (&mut dist.probs.row_mut(r)[j * k..(j + 1) * k], j * k);
                        let max = z.iter().fold(f32::NEG_INFINITY, |m, &x| m.max(x));
                        let mut sum = 0.0f32;
                        for (pc, &zc) in p.iter_mut().zip(z) {
                            *pc = (zc - max).exp();
                            sum += *pc;
                        }
                        let lse = max + sum.ln();
                        let mut hj = 0.0f32;
                        let lrow = &mut dist.log_probs.row_mut(r)[lsm..lsm + k];
                        for ((pc, lc), &zc) in p.iter_mut().zip(lrow.iter_mut()).zip(z) {
                            *pc /= sum;
                            *lc = zc - lse;
                            hj -= *pc * *lc;
                        }
                        dist.entropy.set(r, j, hj);
                        lp += (z[act[j] as usize] - lse) as f64;
                        h += hj as f64;
                    }
                    ActionHead::Gaussian { log_std } => {
                        let ls = log_std.as_slice()[j] as f64;
                        let d = (act[j] - row[j]) as f64 / ls.exp();
                        lp += -0.5 * d * d - ls - HALF_LOG_2PI;
                        h += 0.5 + HALF_LOG_2PI + ls;
                    }
                }
            }
            logp[r] = lp as f32;
            entropy[r] = h as f32;
        }
    }

    /// Gradient of `L = Σ_r coef_logp[r]·log π_r + coef_entropy·Σ_r H_r` with respect to the
    /// network output (into `grad_out`) and, for the Gaussian, to log σ (into `grad_log_std`).
    /// `dist` must come from [`Policy::log_prob_entropy`] on the same `out`.
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        out: &Matrix,
        stored: &Matrix,
        coef_logp: &[f32],
        coef_entropy: f32,
        dist: &DistCache,
        grad_out: &mut Matrix,
        grad_log_std: &mut Matrix,
    ) {
        let a = self.action_dim();
        grad_out.resize(out.rows(), out.cols());
        if let ActionHead::Gaussian { .. } = self.head {
            grad_log_std.resize(1, a);
            grad_log_std.as_mut_slice().fill(0.0);
        }
        for (r, &cl) in coef_logp.iter().enumerate().take(out.rows()) {
            let (row, act) = (out.row(r), stored.row(r));
            let g = grad_out.row_mut(r);
            for j in 0..a {
                match &self.head {
                    ActionHead::Categorical { categories: k } => {
                        let hj = dist.entropy.get(r, j);
                        let p = &dist.probs.row(r)[j * k..(j + 1) * k];
                        let lp = &dist.log_probs.row(r)[j * k..(j + 1) * k];
                        let chosen = act[j] as usize;
                        for c in 0..*k {
                            let onehot = if c == chosen { 1.0 } else { 0.0 };
                            g[j * k + c] =
                                cl * (onehot - p[c]) - coef_entropy * p[c] * (lp[c] + hj);
                        }
                    }
                    ActionHead::Gaussian { log_std } => {
                        let ls = log_std.as_slice()[j] as f64;
                        let var = (2.0 * ls).exp();
                        let d = (act[j] - row[j]) as f64;
                        g[j] = (cl as f64 * d / var) as f32;
                        grad_log_std.as_mut_slice()[j] +=
                            (cl as f64 * (d * d / var - 1.0) + coef_entropy as f64) as f32;
                    }
                }
            }
        }
    }
}

/// Softmax of the last [`Policy::log_prob_entropy`] call, reused by [`Policy::backward`].
#[derive(Clone, Debug, Default)]
pub struct DistCache {
    probs: Matrix,
    log_probs: Matrix,
    entropy: Matrix,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn policy(kind: PolicyKind) -> Policy {
        let config = PpoConfig {
            policy: kind,
            categories: 3,
            hidden_width: 8,
            init_log_std: -0.3,
            ..PpoConfig::default()
        };
        let space = ActionSpace::new(&[(0.0, 1.0), (-1.0, 1.0)]).unwrap();
        Policy::new(&config, 4, space, 3).unwrap()
    }

    #[test]
    fn categories_are_equally_spaced_over_each_range() {
        let p = policy(PolicyKind::Categorical);
        assert_eq!([0.0, 1.0, 2.0].map(|k| p.env_action(0, k)), [0.0, 0.5, 1.0]);
        assert_eq!(
            [0.0, 1.0, 2.0].map(|k| p.env_action(1, k)),
            [-1.0, 0.0, 1.0]
        );
    }

    /// Finite-difference check of `backward` for both heads.
    #[test]
    fn distribution_gradients_match_finite_differences() {
        for kind in [PolicyKind::Categorical, PolicyKind::Gaussian] {
            let mut p = policy(kind);
            let mut rng = StdRng::seed_from_u64(5);
            let rows = 3;
            let w = p.net.outputs();
            let out = Matrix::from_vec(
                rows,
                w,
                (0..rows * w).map(|_| rng.random_range(-1.0..1.0)).collect(),
            )
            .unwrap();
            let mut stored = Matrix::zeros(rows, 2);
            let (mut env, mut lp) = (vec![0.0; rows * 2], vec![0.0; rows]);
            p.sample(&out, &mut rng, stored.as_mut_slice(), &mut env, &mut lp);
            let coef = [0.7f32, -1.3, 0.4];
            let ce = 0.05f32;
            let objective = |p: &Policy, out: &Matrix| {
                let (mut l, mut h) = (vec![0.0; rows], vec![0.0; rows]);
                p.log_prob_entropy(out, &stored, &mut l, &mut h, &mut DistCache::default());
                (0..rows)
                    .map(|r| coef[r] as f64 * l[r] as f64 + ce as f64 * h[r] as f64)
                    .sum::<f64>()
            };
            let (mut g, mut gls) = (Matrix::default(), Matrix::default());
            let mut dist = DistCache::default();
            p.log_prob_entropy(
                &out,
                &stored,
                &mut vec![0.0; rows],
                &mut vec![0.0; rows],
                &mut dist,
            );
            p.backward(&out, &stored, &coef, ce, &dist, &mut g, &mut gls);
            let h = 1e-3f32;
            for k in 0..rows * w {
                let (mut up, mut dn) = (out.clone(), out.clone());
                up.as_mut_slice()[k] += h;
                dn.as_mut_slice()[k] -= h;
                let num = (objective(&p, &up) - objective(&p, &dn)) / (2.0 * h as f64);
                assert!(
                    (num - g.as_slice()[k] as f64).abs() < 2e-3,
                    "{kind:?} out[{k}]: {num} vs {}",
                    g.as_slice()[k]
                );
            }
            if let ActionHead::Gaussian { .. } = p.head {
                for j in 0..2 {
                    let eval = |p: &mut Policy, d: f32| {
                        let ActionHead::Gaussian { log_std } = &mut p.head else {
                            unreachable!()
                        };
                        log_std.as_mut_slice()[j] += d;
                        let v = objective(p, &out);
                        let ActionHead::Gaussian { log_std } = &mut p.head else {
                            unreachable!()
                        };
                        log_std.as_mut_slice()[j] -= d;
                        v
                    };
                    let num = (eval(&mut p, h) - eval(&mut p, -h)) / (2.0 * h as f64);
                    assert!(
                        (num - gls.as_slice()[j] as f64).abs() < 2e-3,
                        "log_std[{j}]: {num} vs {}",
                        gls.as_slice()[j]
                    );
                }
            }
            // The sampled log-probabilities agree with log_prob_entropy.
            let (mut l, mut hh) = (vec![0.0; rows], vec![0.0; rows]);
            p.log_prob_entropy(&out, &stored, &mut l, &mut hh, &mut DistCache::default());
            for r in 0..rows {
                assert!((l[r] - lp[r]).abs() < 1e-4, "{kind:?}");
            }
        }
    }
}
