//! Supervised fitting of a Q-network: regression of every action's value to given targets
//! (a planner's or a teacher's values), or a teacher's action as a class (cross-entropy).
//!
//! The same network, forward and backward passes and Adam as [`crate::Dqn`]'s update, with
//! another loss; the fitted network plays greedily ([`crate::GreedyPolicy`]) and is saved
//! as a DQN agent's network.

use crate::network::{Activations, BackwardScratch, QNetwork, argmax};
use crate::{Adam, Error, Result};

/// What a batch is fitted to.
#[derive(Debug, Clone, Copy)]
pub enum Targets<'a> {
    /// Every action's value, `[rows, n_actions]`: mean squared error over all of them.
    Values(&'a [f32]),
    /// One action per row, the network's outputs read as logits: cross-entropy.
    Actions(&'a [usize]),
}

/// What one supervised step measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitStats {
    /// Mean loss of the batch, before the step.
    pub loss: f32,
    /// Rows whose greedy action (the first maximal output) is the target's: the target
    /// value's argmax for [`Targets::Values`], the class for [`Targets::Actions`].
    pub agree: usize,
    /// Global norm of the gradient before clipping.
    pub grad_norm: f32,
}

/// A Q-network fitted by supervised steps with Adam.
#[derive(Debug, Clone)]
pub struct Supervised {
    pub(crate) network: QNetwork,
    pub(crate) optimizer: Adam,
    pub(crate) max_grad_norm: Option<f32>,
    acts: Activations,
    dq: Vec<f32>,
    grads: Vec<f32>,
    scratch: BackwardScratch,
}

impl Supervised {
    /// Fits `network` with Adam at `learning_rate` (betas 0.9, 0.999, epsilon 1e-8, as
    /// PyTorch's defaults), the gradient clipped to `max_grad_norm` when given.
    pub fn new(network: QNetwork, learning_rate: f32, max_grad_norm: Option<f32>) -> Result<Self> {
        if !(learning_rate.is_finite() && learning_rate > 0.0) {
            return Err(Error::Config {
                field: "learning_rate",
                value: learning_rate.to_string(),
                allowed: "a finite number > 0".into(),
            });
        }
        if let Some(m) = max_grad_norm
            && !(m.is_finite() && m > 0.0)
        {
            return Err(Error::Config {
                field: "max_grad_norm",
                value: m.to_string(),
                allowed: "a finite number > 0, or none".into(),
            });
        }
        let n = network.num_params();
        Ok(Supervised {
            optimizer: Adam::new(n, learning_rate, 0.9, 0.999, 1e-8),
            grads: vec![0.0; n],
            network,
            max_grad_norm,
            acts: Activations::default(),
            dq: Vec::new(),
            scratch: BackwardScratch::default(),
        })
    }

    /// The network as fitted so far.
    pub fn network(&self) -> &QNetwork {
        &self.network
    }

    /// The fitted network.
    pub fn into_network(self) -> QNetwork {
        self.network
    }

    /// Gradient steps taken.
    pub fn steps(&self) -> u64 {
        self.optimizer.steps()
    }

    /// One gradient step on `rows` observations (`obs` is `[rows, obs_dim]`) and their targets.
    pub fn fit(&mut self, obs: &[f32], rows: usize, targets: Targets<'_>) -> Result<FitStats> {
        let shape = self.network.shape();
        let (dim, n) = (shape.obs_dim, shape.n_actions);
        if rows == 0 || obs.len() != rows * dim {
            return Err(Error::ObsLength {
                expected: rows.max(1) * dim,
                got: obs.len(),
            });
        }
        match targets {
            Targets::Values(v) if v.len() != rows * n => {
                return Err(Error::Config {
                    field: "targets",
                    value: format!("{} values", v.len()),
                    allowed: format!("rows x n_actions = {}", rows * n),
                });
            }
            Targets::Values(v) if v.iter().any(|x| !x.is_finite()) => {
                return Err(Error::Config {
                    field: "targets",
                    value: "a value that is not finite".into(),
                    allowed: "finite values".into(),
                });
            }
            Targets::Actions(a) if a.len() != rows => {
                return Err(Error::Config {
                    field: "targets",
                    value: format!("{} actions", a.len()),
                    allowed: format!("one per row ({rows})"),
                });
            }
            Targets::Actions(a) => {
                if let Some(&bad) = a.iter().find(|&&a| a >= n) {
                    return Err(Error::InvalidAction {
                        action: bad,
                        n_actions: n,
                    });
                }
            }
            Targets::Values(_) => {}
        }

        self.network.forward(obs, rows, &mut self.acts);
        let q = &self.acts.q;
        self.dq.clear();
        self.dq.resize(rows * n, 0.0);
        let scale = 1.0 / rows as f32;
        let (mut loss, mut agree) = (0.0f32, 0usize);
        for r in 0..rows {
            let out = &q[r * n..(r + 1) * n];
            let grad = &mut self.dq[r * n..(r + 1) * n];
            let target_action = match targets {
                Targets::Values(v) => {
                    let want = &v[r * n..(r + 1) * n];
                    for ((g, &o), &w) in grad.iter_mut().zip(out).zip(want) {
                        let d = o - w;
                        loss += d * d * scale / n as f32;
                        *g = 2.0 * d * scale / n as f32;
                    }
                    argmax(want)
                }
                Targets::Actions(a) => {
                    let max = out.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    let sum: f32 = out.iter().map(|&o| (o - max).exp()).sum();
                    for (k, (g, &o)) in grad.iter_mut().zip(out).enumerate() {
                        let p = (o - max).exp() / sum;
                        *g = (p - f32::from(u8::from(k == a[r]))) * scale;
                    }
                    loss += (sum.ln() + max - out[a[r]]) * scale;
                    a[r]
                }
            };
            agree += usize::from(argmax(out) == target_action);
        }

        self.network.backward(
            obs,
            rows,
            &self.acts,
            &self.dq,
            &mut self.grads,
            &mut self.scratch,
        );
        let grad_norm = self.grads.iter().map(|g| g * g).sum::<f32>().sqrt();
        if let Some(max) = self.max_grad_norm {
            let factor = max / (grad_norm + 1e-6);
            if factor < 1.0 {
                self.grads.iter_mut().for_each(|g| *g *= factor);
            }
        }
        self.optimizer.step(self.network.params_mut(), &self.grads);
        Ok(FitStats {
            loss,
            agree,
            grad_norm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Init, NetworkShape};

    fn net(seed: u64) -> QNetwork {
        let shape = NetworkShape {
            obs_dim: 3,
            n_actions: 4,
            hidden_layers: vec![16],
            dueling: true,
            encoder: Default::default(),
        };
        QNetwork::new(shape, Init::TorchDefault, &mut rl_core::rng_from_seed(seed)).unwrap()
    }

    fn data() -> (Vec<f32>, Vec<f32>, Vec<usize>) {
        // Four points; the value of action k at x is k-th coordinate pattern.
        let obs = vec![
            1.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, //
            0.0, 0.0, 1.0, //
            1.0, 1.0, 1.0,
        ];
        let values = vec![
            1.0, 0.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, 0.0, //
            0.0, 0.0, 0.0, 1.0,
        ];
        (obs, values, vec![0, 1, 2, 3])
    }

    #[test]
    fn value_regression_fits_the_targets() {
        let (obs, values, _) = data();
        let mut fit = Supervised::new(net(0), 1e-2, None).unwrap();
        let first = fit.fit(&obs, 4, Targets::Values(&values)).unwrap();
        let mut last = first;
        for _ in 0..500 {
            last = fit.fit(&obs, 4, Targets::Values(&values)).unwrap();
        }
        assert!(last.loss < first.loss * 0.01, "{first:?} -> {last:?}");
        assert_eq!(last.agree, 4);
        let q = fit.network().q_values(&obs[9..12]).unwrap();
        assert!((q[3] - 1.0).abs() < 0.1, "{q:?}");
        assert_eq!(fit.steps(), 501);
    }

    #[test]
    fn cross_entropy_learns_the_classes() {
        let (obs, _, actions) = data();
        let mut fit = Supervised::new(net(1), 1e-2, Some(10.0)).unwrap();
        let first = fit.fit(&obs, 4, Targets::Actions(&actions)).unwrap();
        assert!((first.loss - 4f32.ln()).abs() < 1.0, "{first:?}");
        let mut last = first;
        for _ in 0..300 {
            last = fit.fit(&obs, 4, Targets::Actions(&actions)).unwrap();
        }
        assert!(last.loss < 0.1, "{last:?}");
        let net = fit.into_network();
        for (r, &a) in actions.iter().enumerate() {
            assert_eq!(net.greedy(&obs[r * 3..r * 3 + 3]).unwrap(), a);
        }
        assert_eq!(net.greedy_batch(&obs, 4).unwrap(), actions);
        assert!(
            net.greedy_batch(&obs, 3).is_err(),
            "12 values are not 3 rows"
        );
    }

    #[test]
    fn bad_batches_are_refused_with_the_reason() {
        let (obs, values, _) = data();
        let mut fit = Supervised::new(net(0), 1e-3, None).unwrap();
        let err = fit
            .fit(&obs[..11], 4, Targets::Values(&values))
            .unwrap_err();
        assert!(matches!(err, Error::ObsLength { .. }), "{err}");
        let err = fit
            .fit(&obs, 4, Targets::Values(&values[..15]))
            .unwrap_err();
        assert!(err.to_string().contains("targets"), "{err}");
        let mut nan = values.clone();
        nan[2] = f32::NAN;
        let err = fit.fit(&obs, 4, Targets::Values(&nan)).unwrap_err();
        assert!(err.to_string().contains("finite"), "{err}");
        let err = fit
            .fit(&obs, 4, Targets::Actions(&[0, 1, 2, 4]))
            .unwrap_err();
        assert!(
            matches!(err, Error::InvalidAction { action: 4, .. }),
            "{err}"
        );
        assert_eq!(fit.steps(), 0, "a refused batch takes no step");
        assert!(Supervised::new(net(0), 0.0, None).is_err());
        assert!(Supervised::new(net(0), 1e-3, Some(f32::NAN)).is_err());
    }
}
