//! Value iteration on an exposed transition table, for the exact optimum of a finite MDP.

use ndarray::Array2;
use rl_core::DiscreteModel;

use crate::QTable;

/// The result of [`value_iteration`].
#[derive(Debug, Clone)]
pub struct ValueIteration {
    /// The optimal action values.
    pub q: QTable,
    /// Sweeps until the largest change fell below the tolerance.
    pub sweeps: usize,
    /// The largest change in the last sweep.
    pub residual: f64,
}

/// Computes `Q*` of `model` for discount `gamma` by repeated Bellman optimality
/// backups, `Q(s,a) = sum_o p_o (r_o + gamma (1 - terminal_o) max_a' Q(s'_o, a'))`,
/// until no value changes by more than `tolerance` (or `max_sweeps` sweeps).
pub fn value_iteration<M: DiscreteModel + ?Sized>(
    model: &M,
    gamma: f64,
    tolerance: f64,
    max_sweeps: usize,
    env_id: &str,
) -> ValueIteration {
    let (ns, na) = (model.num_states(), model.num_actions());
    let mut q = Array2::<f64>::zeros((ns, na));
    let mut v = vec![0.0; ns];
    let mut sweeps = 0;
    let mut residual = f64::INFINITY;
    while sweeps < max_sweeps && residual > tolerance {
        residual = 0.0;
        for s in 0..ns {
            for a in 0..na {
                let backup: f64 = model
                    .outcomes(s, a)
                    .iter()
                    .map(|o| {
                        let future = if o.terminated { 0.0 } else { v[o.next_state] };
                        o.probability * (o.reward + gamma * future)
                    })
                    .sum();
                residual = residual.max((backup - q[[s, a]]).abs());
                q[[s, a]] = backup;
            }
        }
        for (s, value) in v.iter_mut().enumerate() {
            *value = q.row(s).iter().copied().fold(f64::NEG_INFINITY, f64::max);
        }
        sweeps += 1;
    }
    ValueIteration {
        q: QTable::from_values(q, env_id),
        sweeps,
        residual,
    }
}
