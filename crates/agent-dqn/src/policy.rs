//! A greedy policy over a Q-network, for evaluation.

use crate::network::QNetwork;
use rl_core::{Policy, Rng};

/// Always the action of largest Q-value: the evaluation policy of a trained agent.
///
/// It owns a copy of the network, so it can outlive the agent or be loaded
/// from a model directory with [`crate::load_network`].
#[derive(Debug, Clone)]
pub struct GreedyPolicy {
    network: QNetwork,
}

impl GreedyPolicy {
    /// A greedy policy over `network`.
    pub fn new(network: QNetwork) -> Self {
        GreedyPolicy { network }
    }

    /// The network.
    pub fn network(&self) -> &QNetwork {
        &self.network
    }
}

/// Any observation that is a slice of floats (`[f32; 4]`, `Vec<f32>`, ...).
///
/// # Panics
/// If the observation's length is not the network's observation dimension:
/// an env and a network that disagree are a wiring error, caught on the
/// first step. Use [`QNetwork::greedy`] for a `Result`.
impl<O: AsRef<[f32]>> Policy<O, usize> for GreedyPolicy {
    fn act(&mut self, obs: &O, _rng: &mut Rng) -> usize {
        match self.network.greedy(obs.as_ref()) {
            Ok(action) => action,
            Err(e) => panic!("GreedyPolicy: {e}"),
        }
    }
}

impl crate::Dqn {
    /// A greedy policy over a copy of the online network.
    pub fn greedy_policy(&self) -> GreedyPolicy {
        GreedyPolicy::new(self.network().clone())
    }
}
