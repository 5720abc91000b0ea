//! PPO (Schulman et al. 2017, "Proximal Policy Optimization Algorithms", arXiv:1707.06347),
//! laid out like CleanRL's `ppo.py` (Huang et al. 2022, JMLR 23(274)): [`Trainer::new`] seeds
//! and builds everything, [`Trainer::iteration`] reads top to bottom — rollout, GAE, update
//! epochs, log — and [`train`] loops it.
//!
//! Differences from CleanRL `ppo.py`: from the thesis, separate policy and value networks with
//! separate optimisers (so the value loss has no coefficient and is not clipped, and each
//! network's gradient is clipped to its own norm), a categorical policy per actuator, and running
//! observation normalisation (one normaliser shared by the environments; the truncated final
//! observations it bootstraps from are normalised but not folded into it); the value
//! bootstrapped on truncation (`r_t += γ·V(final_obs)`) but not on termination; no learning-rate
//! annealing (CleanRL anneals by default). `norm_adv`, Adam's ε and `max_grad_norm` are CleanRL's
//! defaults, not the thesis's (it does not state them).
//!
//! Randomness: every stream is `StdRng::seed_from_u64(derive(seed, &[stream, iteration]))`, so
//! the RNG state of a run is `(seed, iteration)` and a checkpoint restores it exactly.
//! Policy and value are updated on two threads (`rayon::join`); each is sequential and both see
//! the same mini-batches, so results do not depend on scheduling.

use std::time::Instant;

use nn::{ForwardCache, Gradients, Matrix, Mlp, Mode};
use rand::{RngExt, SeedableRng, rngs::StdRng};

use crate::{
    PpoError,
    config::PpoConfig,
    env::{EpisodeStatus, StepBatch, VecEnvironment},
    gae::{GaeParams, compute_gae},
    metrics::IterationMetrics,
    normalizer::RunningMeanStd,
    optimizer::Optimizer,
    policy::{ActionHead, DistCache, Policy, mlp_spec},
};

/// Labels of the random streams derived from the seed.
pub(crate) mod stream {
    /// Policy initialisation.
    pub const POLICY_INIT: u64 = 1;
    /// Value initialisation.
    pub const VALUE_INIT: u64 = 2;
    /// Environment resets.
    pub const ENV: u64 = 3;
    /// Action sampling in iteration `i`.
    pub const ROLLOUT: u64 = 4;
    /// Mini-batch shuffles in iteration `i`.
    pub const UPDATE: u64 = 5;
}

/// One iteration's experience, `T × N` rows (row `t·N + i` is step `t` of environment `i`).
#[derive(Clone, Debug, Default)]
pub struct RolloutBuffer {
    /// Normalised observations, `(T·N, obs_dim)`.
    pub obs: Matrix,
    /// Stored actions (category indices or Gaussian samples), `(T·N, A)`.
    pub actions: Matrix,
    /// `log π_old(a | s)`.
    pub logprobs: Vec<f32>,
    /// Rewards (plus `γ·V(final_obs)` on truncation).
    pub rewards: Vec<f32>,
    /// Whether the episode ended at this step.
    pub ended: Vec<bool>,
    /// `V_old(s)`.
    pub values: Vec<f32>,
    /// GAE advantages.
    pub advantages: Vec<f32>,
    /// Value targets `Â + V`.
    pub returns: Vec<f32>,
}

impl RolloutBuffer {
    fn new(rows: usize, obs_dim: usize, action_dim: usize) -> Self {
        Self {
            obs: Matrix::zeros(rows, obs_dim),
            actions: Matrix::zeros(rows, action_dim),
            logprobs: vec![0.0; rows],
            rewards: vec![0.0; rows],
            ended: vec![false; rows],
            values: vec![0.0; rows],
            advantages: vec![0.0; rows],
            returns: vec![0.0; rows],
        }
    }
}

/// What a rollout measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RolloutStats {
    /// Wall time inside `VecEnvironment::step` (s).
    pub env_seconds: f64,
    /// Wall time of everything else in the rollout: normalisation, inference, sampling (s).
    pub inference_seconds: f64,
    /// Returns of the episodes that ended (raw rewards, without bootstrap).
    pub episode_returns: Vec<f64>,
    /// Lengths of those episodes (steps).
    pub episode_lengths: Vec<u64>,
}

/// Mean losses of one update (over all mini-batches of all epochs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Clipped surrogate loss.
    pub policy_loss: f64,
    /// ½·mean squared value error.
    pub value_loss: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// Approximate KL(old ‖ new).
    pub approx_kl: f64,
    /// Fraction of clipped ratios.
    pub clipfrac: f64,
}

/// Loss statistics summed over mini-batches.
#[derive(Clone, Copy, Debug, Default)]
struct PolicyStats {
    policy_loss: f64,
    entropy: f64,
    approx_kl: f64,
    clipfrac: f64,
    minibatches: f64,
}

/// The policy, its optimiser and its reusable buffers.
#[derive(Clone, Debug)]
pub(crate) struct PolicyLearner {
    pub(crate) policy: Policy,
    pub(crate) opt: Optimizer,
    cache: ForwardCache,
    grads: Gradients,
    grad_out: Matrix,
    grad_log_std: Matrix,
    mb_obs: Matrix,
    mb_actions: Matrix,
    newlogp: Vec<f32>,
    entropy: Vec<f32>,
    coef: Vec<f32>,
    dist: DistCache,
}

/// The value network, its optimiser and its reusable buffers.
#[derive(Clone, Debug)]
pub(crate) struct ValueLearner {
    pub(crate) net: Mlp,
    pub(crate) opt: Optimizer,
    cache: ForwardCache,
    grads: Gradients,
    grad_out: Matrix,
    mb_obs: Matrix,
}

/// Policy parameters for the optimiser: the MLP's tensors, then log σ for the Gaussian.
fn policy_params(policy: &mut Policy) -> Vec<&mut Matrix> {
    let Policy { net, head, .. } = policy;
    let mut params = net.params_mut();
    if let ActionHead::Gaussian { log_std } = head {
        params.push(log_std);
    }
    params
}

impl PolicyLearner {
    fn new(policy: Policy, config: &PpoConfig) -> Self {
        let mut p = policy.clone();
        let opt = Optimizer::new(
            &config.policy_optimizer,
            &policy_params(&mut p)
                .iter()
                .map(|m| &**m)
                .collect::<Vec<_>>(),
        );
        let grads = policy.net.zero_grads();
        Self {
            policy,
            opt,
            cache: ForwardCache::default(),
            grads,
            grad_out: Matrix::default(),
            grad_log_std: Matrix::default(),
            mb_obs: Matrix::default(),
            mb_actions: Matrix::default(),
            newlogp: Vec::new(),
            entropy: Vec::new(),
            coef: Vec::new(),
            dist: DistCache::default(),
        }
    }

    /// All epochs of clipped-surrogate updates over the mini-batches `perms`.
    fn update(
        &mut self,
        buf: &RolloutBuffer,
        perms: &[Vec<usize>],
        config: &PpoConfig,
    ) -> PolicyStats {
        let mut stats = PolicyStats::default();
        let clip = config.clip_coef as f32;
        for perm in perms {
            for mb in perm.chunks(config.minibatch_size) {
                let n = mb.len();
                self.mb_obs.gather_rows(&buf.obs, mb);
                self.mb_actions.gather_rows(&buf.actions, mb);
                let out = self
                    .policy
                    .net
                    .forward(&self.mb_obs, Mode::Train, &mut self.cache);
                self.newlogp.resize(n, 0.0);
                self.entropy.resize(n, 0.0);
                self.policy.log_prob_entropy(
                    out,
                    &self.mb_actions,
                    &mut self.newlogp,
                    &mut self.entropy,
                    &mut self.dist,
                );

                // Advantage normalisation per mini-batch (unbiased std, as torch.std).
                let adv: Vec<f64> = mb.iter().map(|&k| buf.advantages[k] as f64).collect();
                let (mean, std) = if config.norm_adv && n > 1 {
                    let mean = adv.iter().sum::<f64>() / n as f64;
                    let var = adv.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
                    (mean, var.sqrt())
                } else {
                    (0.0, 1.0)
                };

                // Clipped surrogate: L = mean max(−Â·r, −Â·clip(r, 1−ε, 1+ε)) − c_ent·mean H.
                self.coef.resize(n, 0.0);
                let mut pg_loss = 0.0f64;
                for (i, &k) in mb.iter().enumerate() {
                    let a = ((adv[i] - mean) / (std + 1e-8)) as f32;
                    let logratio = self.newlogp[i] - buf.logprobs[k];
                    let ratio = logratio.exp();
                    stats.approx_kl += ((ratio - 1.0) - logratio) as f64 / n as f64;
                    if (ratio - 1.0).abs() > clip {
                        stats.clipfrac += 1.0 / n as f64;
                    }
                    let pg1 = -a * ratio;
                    let pg2 = -a * ratio.clamp(1.0 - clip, 1.0 + clip);
                    pg_loss += pg1.max(pg2) as f64;
                    // ∂L/∂log π = −Â·r where the unclipped term is active, 0 where clipped.
                    self.coef[i] = if pg1 >= pg2 {
                        -a * ratio / n as f32
                    } else {
                        0.0
                    };
                }
                stats.policy_loss += pg_loss / n as f64;
                stats.entropy += self.entropy.iter().map(|&h| h as f64).sum::<f64>() / n as f64;
                stats.minibatches += 1.0;

                let coef_entropy = -(config.ent_coef as f32) / n as f32;
                self.policy.backward(
                    self.cache.output(),
                    &self.mb_actions,
                    &self.coef,
                    coef_entropy,
                    &self.dist,
                    &mut self.grad_out,
                    &mut self.grad_log_std,
                );
                self.policy
                    .net
                    .backward(&mut self.cache, &self.grad_out, &mut self.grads);
                let gaussian = matches!(self.policy.head, ActionHead::Gaussian { .. });
                if gaussian {
                    self.grads
                        .tensors
                        .push(std::mem::take(&mut self.grad_log_std));
                }
                self.opt.step(
                    &mut policy_params(&mut self.policy),
                    &mut self.grads.tensors,
                );
                if gaussian {
                    self.grad_log_std = self.grads.tensors.pop().expect("pushed above");
                }
            }
        }
        stats
    }
}

impl ValueLearner {
    fn new(net: Mlp, config: &PpoConfig) -> Self {
        let opt = Optimizer::new(&config.value_optimizer, &net.params());
        let grads = net.zero_grads();
        Self {
            net,
            opt,
            cache: ForwardCache::default(),
            grads,
            grad_out: Matrix::default(),
            mb_obs: Matrix::default(),
        }
    }

    /// All epochs of value regression `½·mean (V(s) − R)²`; returns the summed mini-batch losses
    /// and the mini-batch count.
    fn update(
        &mut self,
        buf: &RolloutBuffer,
        perms: &[Vec<usize>],
        config: &PpoConfig,
    ) -> (f64, f64) {
        let (mut loss, mut count) = (0.0, 0.0);
        for perm in perms {
            for mb in perm.chunks(config.minibatch_size) {
                let n = mb.len();
                self.mb_obs.gather_rows(&buf.obs, mb);
                let v = self.net.forward(&self.mb_obs, Mode::Train, &mut self.cache);
                self.grad_out.resize(n, 1);
                let mut sum = 0.0f64;
                for (i, &k) in mb.iter().enumerate() {
                    let d = v.get(i, 0) - buf.returns[k];
                    sum += 0.5 * (d as f64) * (d as f64);
                    self.grad_out.set(i, 0, d / n as f32);
                }
                loss += sum / n as f64;
                count += 1.0;
                self.net
                    .backward(&mut self.cache, &self.grad_out, &mut self.grads);
                self.opt
                    .step(&mut self.net.params_mut(), &mut self.grads.tensors);
            }
        }
        (loss, count)
    }
}

/// Everything a PPO run carries from one iteration to the next (and into a checkpoint).
#[derive(Debug)]
pub struct Trainer {
    /// The configuration.
    pub config: PpoConfig,
    /// Iterations completed.
    pub iteration: u64,
    /// Environment steps taken so far.
    pub global_step: u64,
    pub(crate) policy: PolicyLearner,
    pub(crate) value: ValueLearner,
    /// Running observation statistics.
    pub obs_norm: RunningMeanStd,
    /// Raw (unnormalised) current observation of every environment, `N × obs_dim`.
    pub(crate) next_obs: Vec<f64>,
    /// Return so far of each environment's current episode.
    pub(crate) episode_return: Vec<f64>,
    /// Length so far of each environment's current episode.
    pub(crate) episode_length: Vec<u64>,
    pub(crate) obs_dim: usize,
    pub(crate) num_envs: usize,
    /// Rollout worker index (0 for `tfa train`; see [`crate::distributed`]): selects the action
    /// sampling stream.
    pub(crate) worker: u64,
    pub(crate) buffer: RolloutBuffer,
    step_batch: StepBatch,
    infer_cache: ForwardCache,
    value_cache: ForwardCache,
}

/// `(mean, population std)` of `x` (the logged spread of episode returns), `None` when empty.
fn mean_std(x: &[f64]) -> Option<(f64, f64)> {
    if x.is_empty() {
        return None;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
    Some((mean, var.sqrt()))
}

impl Trainer {
    /// Seeds and builds the networks, optimisers and buffers, and resets `env`.
    pub fn new(config: PpoConfig, env: &mut dyn VecEnvironment) -> Result<Self, PpoError> {
        let mut trainer = Self::build(config, env)?;
        let seed = nn::seed::derive(trainer.config.seed, &[stream::ENV]);
        env.reset(seed, &mut trainer.next_obs)?;
        trainer.observe_reset();
        Ok(trainer)
    }

    /// Networks, optimisers and buffers without touching the environment.
    pub(crate) fn build(config: PpoConfig, env: &dyn VecEnvironment) -> Result<Self, PpoError> {
        if env.num_envs() != config.num_envs {
            return Err(PpoError::Config(crate::config::ConfigError {
                field: "num_envs",
                message: format!(
                    "{} but the environment has {}",
                    config.num_envs,
                    env.num_envs()
                ),
            }));
        }
        Self::build_for(config, env.obs_dim(), env.action_space().clone())
    }

    /// [`Trainer::build`] from the sizes alone (`config.num_envs` environments).
    pub(crate) fn build_for(
        config: PpoConfig,
        obs_dim: usize,
        space: crate::ActionSpace,
    ) -> Result<Self, PpoError> {
        config.validate()?;
        let n = config.num_envs;
        let a = space.dim();
        let policy = Policy::new(
            &config,
            obs_dim,
            space,
            nn::seed::derive(config.seed, &[stream::POLICY_INIT]),
        )?;
        let value = Mlp::new(
            &mlp_spec(obs_dim, &config, 1, 1.0),
            nn::seed::derive(config.seed, &[stream::VALUE_INIT]),
        )?;
        Ok(Self {
            iteration: 0,
            global_step: 0,
            policy: PolicyLearner::new(policy, &config),
            value: ValueLearner::new(value, &config),
            obs_norm: RunningMeanStd::new(obs_dim),
            next_obs: vec![0.0; n * obs_dim],
            episode_return: vec![0.0; n],
            episode_length: vec![0; n],
            obs_dim,
            num_envs: n,
            worker: 0,
            buffer: RolloutBuffer::new(config.batch_size(), obs_dim, a),
            step_batch: StepBatch::new(n, obs_dim),
            infer_cache: ForwardCache::default(),
            value_cache: ForwardCache::default(),
            config,
        })
    }

    /// Folds the first observations after a reset into the normaliser.
    pub(crate) fn observe_reset(&mut self) {
        if self.config.normalize_obs {
            self.obs_norm.update(&self.next_obs);
        }
    }

    /// The policy.
    pub fn policy(&self) -> &Policy {
        &self.policy.policy
    }

    /// The value network.
    pub fn value(&self) -> &Mlp {
        &self.value.net
    }

    /// The last rollout.
    pub fn buffer(&self) -> &RolloutBuffer {
        &self.buffer
    }

    /// Normalises raw observations (rows of `obs_dim`) into `out`.
    pub fn normalize(&self, raw: &[f64], out: &mut Matrix) {
        out.resize(raw.len() / self.obs_dim, self.obs_dim);
        if self.config.normalize_obs {
            self.obs_norm
                .normalize(raw, self.config.obs_clip, out.as_mut_slice());
        } else {
            out.as_mut_slice()
                .iter_mut()
                .zip(raw)
                .for_each(|(o, r)| *o = *r as f32);
        }
    }

    /// One PPO iteration: rollout of `num_steps` steps in every environment, GAE, update epochs.
    pub fn iteration(
        &mut self,
        env: &mut dyn VecEnvironment,
    ) -> Result<IterationMetrics, PpoError> {
        let start = Instant::now();

        // ---- 1. Rollout: one batched policy/value forward over all N environments per step. ----
        let rollout = self.rollout(env)?;

        // ---- 2. GAE on the value of the observation after the last step. ----
        let update_start = Instant::now();
        self.compute_advantages();

        // ---- 3. Update epochs: shuffled mini-batches, policy and value on two threads. ----
        let stats = self.update();
        let update_seconds = update_start.elapsed().as_secs_f64();

        // ---- 4. Log. ----
        self.iteration += 1;
        Ok(self.log(
            &rollout,
            &stats,
            start.elapsed().as_secs_f64(),
            update_seconds,
        ))
    }

    /// Section 4 of [`Trainer::iteration`]: the metrics of the iteration just completed, whose
    /// wall time was `total` s (`update_seconds` of it in GAE and the update).
    pub(crate) fn log(
        &self,
        rollout: &RolloutStats,
        stats: &UpdateStats,
        total: f64,
        update_seconds: f64,
    ) -> IterationMetrics {
        let cfg = &self.config;
        let finished_returns = &rollout.episode_returns;
        let finished_lengths: Vec<f64> =
            rollout.episode_lengths.iter().map(|&l| l as f64).collect();
        let returns: Vec<f64> = self.buffer.returns.iter().map(|&x| x as f64).collect();
        let resid: Vec<f64> = self
            .buffer
            .returns
            .iter()
            .zip(&self.buffer.values)
            .map(|(r, v)| (r - v) as f64)
            .collect();
        let var_y = mean_std(&returns).map_or(0.0, |(_, s)| s * s);
        let explained_variance = if var_y == 0.0 {
            0.0
        } else {
            1.0 - mean_std(&resid).map_or(0.0, |(_, s)| s * s) / var_y
        };
        let ret_stats = mean_std(finished_returns);
        IterationMetrics {
            iteration: self.iteration,
            global_step: self.global_step,
            episodes: finished_returns.len() as u64,
            episodic_return: ret_stats.map(|s| s.0),
            episodic_return_std: ret_stats.map(|s| s.1),
            episodic_length: mean_std(&finished_lengths).map(|s| s.0),
            sps: cfg.batch_size() as f64 / total,
            policy_loss: stats.policy_loss,
            value_loss: stats.value_loss,
            entropy: stats.entropy,
            approx_kl: stats.approx_kl,
            clipfrac: stats.clipfrac,
            explained_variance,
            env_seconds: rollout.env_seconds,
            inference_seconds: rollout.inference_seconds,
            update_seconds,
        }
    }

    /// Section 1 of [`Trainer::iteration`]: `num_steps` steps of every environment into the
    /// rollout buffer, sampling from the current policy (one batched forward for all N envs per
    /// step) and bootstrapping truncated episodes with `γ·V(final_obs)`.
    pub fn rollout(&mut self, env: &mut dyn VecEnvironment) -> Result<RolloutStats, PpoError> {
        let start = Instant::now();
        let cfg = self.config.clone();
        let (n, d, a) = (self.num_envs, self.obs_dim, self.policy.policy.action_dim());
        // Worker 0 (and `tfa train`) draws the plain stream, so one worker reproduces it exactly.
        let rollout_seed = match self.worker {
            0 => nn::seed::derive(cfg.seed, &[stream::ROLLOUT, self.iteration]),
            w => nn::seed::derive(cfg.seed, &[stream::ROLLOUT, self.iteration, w]),
        };
        let mut rng = StdRng::seed_from_u64(rollout_seed);
        let mut env_seconds = 0.0;
        let mut episode_returns = Vec::new();
        let mut episode_lengths = Vec::new();
        let mut obs_now = Matrix::zeros(n, d);
        let mut env_actions = vec![0.0f64; n * a];
        let mut final_obs = Matrix::default();
        let mut bootstrap = vec![0.0f32; n];
        let mut truncated = Vec::with_capacity(n);
        let mut raw_final = Vec::with_capacity(n * d);
        for t in 0..cfg.num_steps {
            let rows = t * n..(t + 1) * n;
            self.normalize(&self.next_obs, &mut obs_now);
            self.buffer.obs.as_mut_slice()[rows.start * d..rows.end * d]
                .copy_from_slice(obs_now.as_slice());
            // Policy and value forward passes in parallel (the environments are idle meanwhile).
            let (policy_net, value_net) = (&self.policy.policy.net, &self.value.net);
            let (cache_p, cache_v) = (&mut self.infer_cache, &mut self.value_cache);
            let (out, v) = rayon::join(
                || policy_net.infer(&obs_now, cache_p),
                || value_net.infer(&obs_now, cache_v),
            );
            self.policy.policy.sample(
                out,
                &mut rng,
                &mut self.buffer.actions.as_mut_slice()[rows.start * a..rows.end * a],
                &mut env_actions,
                &mut self.buffer.logprobs[rows.clone()],
            );
            for i in 0..n {
                self.buffer.values[rows.start + i] = v.get(i, 0);
            }

            let env_start = Instant::now();
            env.step(&env_actions, &mut self.step_batch)?;
            env_seconds += env_start.elapsed().as_secs_f64();

            // Bootstrap truncated episodes with V(final_obs) (normalised, statistics untouched).
            truncated.clear();
            truncated
                .extend((0..n).filter(|&i| self.step_batch.status[i] == EpisodeStatus::Truncated));
            bootstrap.fill(0.0);
            if !truncated.is_empty() {
                raw_final.clear();
                for &i in &truncated {
                    raw_final.extend_from_slice(&self.step_batch.final_obs[i * d..(i + 1) * d]);
                }
                self.normalize(&raw_final, &mut final_obs);
                let v = self.value.net.infer(&final_obs, &mut self.infer_cache);
                for (r, &i) in truncated.iter().enumerate() {
                    bootstrap[i] = cfg.gamma as f32 * v.get(r, 0);
                }
            }
            for (i, &boot) in bootstrap.iter().enumerate() {
                let (reward, status) = (self.step_batch.reward[i], self.step_batch.status[i]);
                self.buffer.rewards[rows.start + i] = reward as f32 + boot;
                self.buffer.ended[rows.start + i] = status.is_done();
                self.episode_return[i] += reward;
                self.episode_length[i] += 1;
                if status.is_done() {
                    episode_returns.push(self.episode_return[i]);
                    episode_lengths.push(self.episode_length[i]);
                    self.episode_return[i] = 0.0;
                    self.episode_length[i] = 0;
                }
            }
            self.next_obs.copy_from_slice(&self.step_batch.obs);
            if cfg.normalize_obs {
                self.obs_norm.update(&self.next_obs);
            }
        }
        self.global_step += cfg.batch_size() as u64;
        let total = start.elapsed().as_secs_f64();
        Ok(RolloutStats {
            env_seconds,
            inference_seconds: total - env_seconds,
            episode_returns,
            episode_lengths,
        })
    }

    /// Section 2 of [`Trainer::iteration`]: GAE advantages and value targets of the rollout
    /// buffer, bootstrapping from `V` of the observation after the last step.
    pub fn compute_advantages(&mut self) {
        let n = self.num_envs;
        let mut obs_now = Matrix::default();
        self.normalize(&self.next_obs, &mut obs_now);
        let v = self.value.net.infer(&obs_now, &mut self.infer_cache);
        let next_value: Vec<f32> = (0..n).map(|i| v.get(i, 0)).collect();
        let buf = &mut self.buffer;
        compute_gae(
            &buf.rewards,
            &buf.values,
            &buf.ended,
            &next_value,
            GaeParams {
                gamma: self.config.gamma,
                lambda: self.config.gae_lambda,
            },
            &mut buf.advantages,
            &mut buf.returns,
        );
    }

    /// The update epochs on the current rollout buffer (section 3 of [`Trainer::iteration`]):
    /// `update_epochs` shuffles of the batch into mini-batches, the policy and the value network
    /// updated on two threads over the same mini-batches. Returns the mean losses.
    pub fn update(&mut self) -> UpdateStats {
        let cfg = &self.config;
        let mut shuffle = StdRng::seed_from_u64(nn::seed::derive(
            cfg.seed,
            &[stream::UPDATE, self.iteration],
        ));
        let perms: Vec<Vec<usize>> = (0..cfg.update_epochs)
            .map(|_| {
                let mut p: Vec<usize> = (0..cfg.batch_size()).collect();
                for i in (1..p.len()).rev() {
                    p.swap(i, shuffle.random_range(0..=i));
                }
                p
            })
            .collect();
        let (policy, value, buffer) = (&mut self.policy, &mut self.value, &self.buffer);
        let (ps, (value_loss, value_batches)) = rayon::join(
            || policy.update(buffer, &perms, cfg),
            || value.update(buffer, &perms, cfg),
        );
        let mb = ps.minibatches.max(1.0);
        UpdateStats {
            policy_loss: ps.policy_loss / mb,
            value_loss: value_loss / value_batches.max(1.0),
            entropy: ps.entropy / mb,
            approx_kl: ps.approx_kl / mb,
            clipfrac: ps.clipfrac / mb,
        }
    }

    /// Runs iterations until `config.iterations`, calling `on_iteration` after each.
    pub fn run(
        &mut self,
        env: &mut dyn VecEnvironment,
        on_iteration: &mut dyn FnMut(&Trainer, &IterationMetrics) -> Result<(), PpoError>,
    ) -> Result<(), PpoError> {
        while self.iteration < self.config.iterations as u64 {
            let metrics = self.iteration(env)?;
            on_iteration(self, &metrics)?;
        }
        Ok(())
    }

    /// The deterministic (argmax / mean) environment actions for raw observations `raw`.
    pub fn act_deterministic(&self, raw: &[f64], env_actions: &mut [f64]) {
        let mut obs = Matrix::default();
        self.normalize(raw, &mut obs);
        let mut cache = ForwardCache::default();
        let out = self.policy.policy.net.infer(&obs, &mut cache);
        self.policy.policy.deterministic(out, env_actions);
    }
}

/// Trains a fresh PPO agent on `env` for `config.iterations` iterations.
///
/// ```
/// use ppo::{PpoConfig, envs::{CartPole, SerialVecEnv}};
/// let config = PpoConfig {
///     num_envs: 2, num_steps: 64, iterations: 2, hidden_width: 16, minibatch_size: 32,
///     categories: 2, ..PpoConfig::default()
/// };
/// let mut env = SerialVecEnv::<CartPole>::new(2, 500);
/// let trainer = ppo::train(&config, &mut env, &mut |_, _| Ok(())).unwrap();
/// assert_eq!(trainer.global_step, 256);
/// ```
pub fn train(
    config: &PpoConfig,
    env: &mut dyn VecEnvironment,
    on_iteration: &mut dyn FnMut(&Trainer, &IterationMetrics) -> Result<(), PpoError>,
) -> Result<Trainer, PpoError> {
    let mut trainer = Trainer::new(config.clone(), env)?;
    trainer.run(env, on_iteration)?;
    Ok(trainer)
}
