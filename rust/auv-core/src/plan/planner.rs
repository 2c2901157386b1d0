//! The sampling planner: a plan of agent-rate actions over a horizon, improved each
//! agent step by rolling out perturbed copies of it on clones of a model, then shifted
//! one step as the next step's warm start.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::config::{Method, PlannerConfig};
use super::rollout::Rollout;
use crate::error::{CoreError, CoreResult};
use crate::sim::simd::Kernel;

/// A receding-horizon planner for a model with `dim` actions.
/// Serializable, so that an env whose base is the MPC saves its warm start and stream.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Planner {
    cfg: PlannerConfig,
    dim: usize,
    /// The plan: `horizon` rows of `dim` actions, each in [-1, 1] and exact in float32.
    plan: Vec<f64>,
    rng: ChaCha8Rng,
    #[serde(skip, default = "Kernel::detect")]
    kernel: Kernel,
}

/// A plan and the return its rollout earned.
#[derive(Debug, Clone)]
struct Scored {
    value: f64,
    plan: Vec<f64>,
}

impl Planner {
    /// A planner whose first plan is all zeros (on a residual env: the base alone).
    pub fn new(cfg: PlannerConfig, dim: usize) -> CoreResult<Self> {
        cfg.validate()?;
        if dim == 0 {
            return Err(CoreError::config("planner", "the model has no actions to plan"));
        }
        Ok(Self {
            plan: vec![0.0; cfg.horizon * dim],
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            kernel: Kernel::detect(),
            dim,
            cfg,
        })
    }

    /// The MPC's planner for the episode of seed `episode_seed`: its stream is
    /// [`episode_planner_seed`], so an episode plans the same whatever ran before it.
    pub fn for_episode(cfg: &PlannerConfig, dim: usize, episode_seed: u64) -> CoreResult<Self> {
        let cfg = PlannerConfig {
            seed: episode_planner_seed(cfg.seed, episode_seed),
            ..cfg.clone()
        };
        Self::new(cfg, dim)
    }

    /// Checks a restored planner against the one [`Planner::for_episode`] builds from
    /// `cfg`, `dim` and `episode_seed`: the same settings and action length, a plan of
    /// `horizon` rows with every action finite and in [-1, 1]. The error names `field`.
    pub fn check_restored(&self, cfg: &PlannerConfig, dim: usize, episode_seed: u64, field: &str) -> CoreResult<()> {
        let fresh = Self::for_episode(cfg, dim, episode_seed)?;
        let bad = |name: &str, reason: String| CoreError::State {
            field: format!("{field}.{name}"),
            reason,
        };
        if self.cfg != fresh.cfg {
            return Err(bad(
                "cfg",
                "differs from the env's mpc settings (with the episode's planner seed)".into(),
            ));
        }
        if self.dim != dim {
            return Err(bad("dim", format!("is {}, but the env has {dim} actions", self.dim)));
        }
        if self.plan.len() != fresh.plan.len() {
            return Err(bad(
                "plan",
                format!(
                    "has {} values; horizon x actions is {}",
                    self.plan.len(),
                    fresh.plan.len()
                ),
            ));
        }
        if let Some(i) = self.plan.iter().position(|a| !(a.is_finite() && a.abs() <= 1.0)) {
            return Err(bad(
                &format!("plan[{i}]"),
                format!("is {}: an action lies in [-1, 1]", self.plan[i]),
            ));
        }
        Ok(())
    }

    /// The current plan (`horizon` rows of the action length).
    pub fn plan(&self) -> &[f64] {
        &self.plan
    }

    /// Improves the plan on clones of `model` (which must not have ended) and returns
    /// its first action; the plan then moves one step on (its last row repeated).
    pub fn act<M: Rollout>(&mut self, model: &M) -> CoreResult<Vec<f64>> {
        let (h, d) = (self.cfg.horizon, self.dim);
        let mut mean = self.plan.clone();
        let mut spread = vec![self.cfg.noise; h * d];
        let mut best: Option<Scored> = None;
        for _ in 0..self.cfg.iterations {
            // The mean itself is candidate 0: a round never loses the plan it starts from.
            let candidates: Vec<Vec<f64>> = (0..self.cfg.samples)
                .map(|k| {
                    if k == 0 {
                        mean.clone()
                    } else {
                        perturb(&mut self.rng, &mean, &spread, d, self.cfg.knot_spacing)
                    }
                })
                .collect();
            let values = evaluate(&self.kernel, model, &candidates, h, self.cfg.tail, d)?;
            let mut order: Vec<usize> = (0..candidates.len()).collect();
            // Highest return first; ties keep the lower index (deterministic).
            order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
            let top = order[0];
            if best.as_ref().is_none_or(|b| values[top] > b.value) {
                best = Some(Scored {
                    value: values[top],
                    plan: candidates[top].clone(),
                });
            }
            match self.cfg.method {
                Method::Sampling => mean = candidates[top].clone(),
                Method::Cem => {
                    let elites = &order[..self.cfg.elites];
                    for j in 0..h * d {
                        let m = elites.iter().map(|&e| candidates[e][j]).sum::<f64>() / elites.len() as f64;
                        let var =
                            elites.iter().map(|&e| (candidates[e][j] - m).powi(2)).sum::<f64>() / elites.len() as f64;
                        mean[j] = exact_f32(m.clamp(-1.0, 1.0));
                        // A floor keeps the search alive once the elites agree.
                        spread[j] = var.sqrt().max(0.05 * self.cfg.noise);
                    }
                }
            }
        }
        if let Some(b) = best {
            self.plan = b.plan;
        }
        let first = self.plan[..d].to_vec();
        self.plan.copy_within(d.., 0);
        let last = (h - 1) * d;
        if h > 1 {
            self.plan.copy_within(last - d..last, last);
        }
        Ok(first)
    }
}

/// The seed of the MPC's planner in the episode of seed `episode_seed`: the settings'
/// `seed` mixed with the episode's own planner stream.
pub fn episode_planner_seed(seed: u64, episode_seed: u64) -> u64 {
    use rand::Rng;
    crate::rng::stream(episode_seed, crate::rng::Stream::Mpc).next_u64() ^ seed
}

/// `mean` (`h` rows of `d`) plus a smooth perturbation: Gaussian knots every `spacing`
/// steps, linear in between, scaled per entry by `spread`; clipped to [-1, 1] and rounded
/// to float32, so that replaying the actions through the Python env gives the same run.
pub(super) fn perturb(rng: &mut ChaCha8Rng, mean: &[f64], spread: &[f64], d: usize, spacing: usize) -> Vec<f64> {
    let h = mean.len() / d;
    let knots = h.saturating_sub(1) / spacing + 2;
    let z: Vec<f64> = (0..knots * d).map(|_| StandardNormal.sample(rng)).collect();
    let mut out = vec![0.0; h * d];
    for i in 0..h {
        let (k, f) = (i / spacing, (i % spacing) as f64 / spacing as f64);
        for c in 0..d {
            let delta = (1.0 - f) * z[k * d + c] + f * z[(k + 1) * d + c];
            let j = i * d + c;
            out[j] = exact_f32((mean[j] + spread[j] * delta).clamp(-1.0, 1.0));
        }
    }
    out
}

/// The value of `x` rounded to float32 (what a float32 action array holds).
pub(super) fn exact_f32(x: f64) -> f64 {
    f64::from(x as f32)
}

/// The return of each candidate plan, rolled out from a clone of `model` for up to `h`
/// steps and then `tail` steps of zero actions (fewer where its episode ends first).
fn evaluate<M: Rollout>(
    kernel: &Kernel,
    model: &M,
    candidates: &[Vec<f64>],
    h: usize,
    tail: usize,
    d: usize,
) -> CoreResult<Vec<f64>> {
    let zero = vec![0.0; d];
    super::rollout::returns(kernel, model, candidates.len(), h + tail, |i, k| {
        candidates[i].get(k * d..(k + 1) * d).unwrap_or(&zero)
    })
}
