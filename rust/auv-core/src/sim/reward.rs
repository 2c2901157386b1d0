//! Named reward terms: `r = 1 - sum_k w_k c_k` with every cost c_k in [0, 1]. A task
//! returns the weighted costs w_k c_k in its declared order; the reward subtracts them
//! from 1 in that order (the same floating-point sequence as one written-out
//! expression), and the info reports each as `reward_<term> = -w_k c_k`.

/// Most reward terms a task may declare.
pub const MAX_TERMS: usize = 8;

/// The weighted costs of one step and the reward they give.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RewardTerms {
    /// w_k c_k in the task's declared order, zero past its term count.
    pub costs: [f64; MAX_TERMS],
    /// The reward of the step.
    pub total: f64,
}

impl RewardTerms {
    /// `1 - costs[0] - costs[1] - ...`, evaluated left to right.
    pub fn new(costs: &[f64]) -> Self {
        let mut out = Self::default();
        let mut total = 1.0;
        for (slot, &c) in out.costs.iter_mut().zip(costs) {
            *slot = c;
            total -= c;
        }
        out.total = total;
        out
    }

    /// Minus the costs (the tracking-v1 objective's increment): `0 - costs[0] - ...`.
    pub fn objective(costs: &[f64]) -> Self {
        let mut out = Self::new(costs);
        out.total = -costs.iter().sum::<f64>();
        out
    }

    /// Every cost at its maximum (a diverged step): the terms are the weights and the
    /// reward is `1 - total_weight` with the task's own weight sum.
    pub fn saturated(weights: &[f64], total_weight: f64) -> Self {
        let mut out = Self::new(weights);
        out.total = 1.0 - total_weight;
        out
    }

    /// The info value of term k: its signed contribution `-w_k c_k`.
    pub fn contribution(&self, k: usize) -> f64 {
        self.costs.get(k).map_or(0.0, |c| -c)
    }
}

/// Effort and rate costs of an action in [-1, 1]^n, shared by every task: the means
/// |a|^2 / n and |a - a_prev|^2 / 4n, each in [0, 1].
pub fn effort_and_rate(action: &[f64], prev_action: &[f64]) -> (f64, f64) {
    let n = action.len().max(1) as f64;
    let effort = action.iter().map(|a| a * a).sum::<f64>() / n;
    let rate = action
        .iter()
        .zip(prev_action)
        .map(|(a, p)| (a - p) * (a - p))
        .sum::<f64>()
        / (4.0 * n);
    (effort, rate)
}

/// `min(|x| / scale, 1)`: a cost that saturates at `scale`.
pub fn unit(x: f64, scale: f64) -> f64 {
    (x.abs() / scale).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_is_one_minus_the_costs_in_order() {
        let t = RewardTerms::new(&[0.1, 0.2, 0.3]);
        assert_eq!(t.total, 1.0 - 0.1 - 0.2 - 0.3);
        assert_eq!(t.contribution(1), -0.2);
        assert_eq!(t.contribution(5), 0.0);
        assert_eq!(RewardTerms::saturated(&[0.5, 0.5], 1.0).total, 0.0);
    }

    #[test]
    fn effort_and_rate_are_means() {
        let (e, r) = effort_and_rate(&[1.0, -1.0], &[-1.0, -1.0]);
        assert_eq!((e, r), (1.0, 0.5));
    }
}
