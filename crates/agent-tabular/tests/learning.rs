//! Q-learning and value iteration on a small chain whose optimum is known in closed form.

use agent_tabular::{GreedyPolicy, QLearning, QLearningConfig, QTable, value_iteration};
use rl_core::{
    Discrete, DiscreteModel, Env, Error, Outcome, Policy, Result, Space, Step, rng_from_seed,
};

/// States 0..=4 on a line; action 1 moves right, action 0 moves left (floored at 0).
/// Reaching state 4 pays +10 and terminates; every other step pays -1.
#[derive(Debug)]
struct Chain {
    state: usize,
    obs_space: Discrete,
    act_space: Discrete,
    table: Vec<[Outcome; 1]>,
}

const GOAL: usize = 4;

impl Chain {
    fn new() -> Self {
        let mut table = Vec::new();
        for s in 0..=GOAL {
            for a in 0..2 {
                let next = if a == 1 {
                    (s + 1).min(GOAL)
                } else {
                    s.saturating_sub(1)
                };
                let terminated = next == GOAL;
                table.push([Outcome {
                    probability: 1.0,
                    next_state: next,
                    reward: if terminated { 10.0 } else { -1.0 },
                    terminated,
                }]);
            }
        }
        Chain {
            state: 0,
            obs_space: Discrete::new(GOAL + 1),
            act_space: Discrete::new(2),
            table,
        }
    }
}

impl DiscreteModel for Chain {
    fn num_states(&self) -> usize {
        GOAL + 1
    }
    fn num_actions(&self) -> usize {
        2
    }
    fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
        &self.table[state * 2 + action]
    }
}

impl Env for Chain {
    type Obs = usize;
    type Action = usize;
    type ObsSpace = Discrete;
    type ActSpace = Discrete;
    fn observation_space(&self) -> &Discrete {
        &self.obs_space
    }
    fn action_space(&self) -> &Discrete {
        &self.act_space
    }
    fn reset(&mut self, _seed: Option<u64>) -> usize {
        self.state = 0;
        0
    }
    fn step(&mut self, action: usize) -> Result<Step<usize>> {
        if !self.act_space.contains(&action) {
            return Err(Error::InvalidAction {
                action: action.to_string(),
                space: self.act_space.to_string(),
            });
        }
        let o = self.table[self.state * 2 + action][0];
        self.state = o.next_state;
        Ok(Step {
            obs: o.next_state,
            reward: o.reward,
            terminated: o.terminated,
            truncated: false,
        })
    }
}

/// Closed form: from state s, moving right reaches the goal in 4 - s steps.
fn optimal_value_right(s: usize, gamma: f64) -> f64 {
    let k = GOAL - s; // steps to the goal
    let mut v = 0.0;
    for i in 0..k - 1 {
        v -= gamma.powi(i as i32);
    }
    v + 10.0 * gamma.powi(k as i32 - 1)
}

#[test]
fn value_iteration_finds_the_closed_form_optimum() {
    let gamma = 0.9;
    let vi = value_iteration(&Chain::new(), gamma, 1e-12, 10_000, "Chain");
    for s in 0..GOAL {
        let expected = optimal_value_right(s, gamma);
        assert!(
            (vi.q.row(s)[1] - expected).abs() < 1e-9,
            "state {s}: {} vs {expected}",
            vi.q.row(s)[1]
        );
        assert_eq!(vi.q.greedy_action(s), 1);
    }
    assert!(vi.residual <= 1e-12);
}

#[test]
fn q_learning_converges_to_the_optimum() {
    let gamma = 0.9;
    let config = QLearningConfig {
        learning_rate: 0.5,
        gamma,
        epsilon_start: 1.0,
        epsilon_end: 0.3,
        epsilon_decay: 0.99,
        decay_after_episode: 10,
        episodes: 3000,
    };
    let mut learner = QLearning::new(config.clone(), QTable::zeros(5, 2, "Chain"));
    let mut env = Chain::new();
    let mut rng = rng_from_seed(11);
    for _ in 0..config.episodes {
        learner.train_episode(&mut env, None, &mut rng).unwrap();
    }
    let vi = value_iteration(&Chain::new(), gamma, 1e-12, 10_000, "Chain");
    for s in 0..GOAL {
        for a in 0..2 {
            let (got, want) = (learner.table().row(s)[a], vi.q.row(s)[a]);
            assert!(
                (got - want).abs() < 1e-3,
                "Q[{s},{a}] = {got}, optimum {want}"
            );
        }
    }
    let mut greedy = GreedyPolicy::new(learner.table());
    assert_eq!(greedy.act(&0, &mut rng), 1);
}

#[test]
fn epsilon_is_held_then_decays_to_its_floor() {
    let config = QLearningConfig {
        learning_rate: 0.1,
        gamma: 0.95,
        epsilon_start: 1.0,
        epsilon_end: 0.5,
        epsilon_decay: 0.9,
        decay_after_episode: 3,
        episodes: 20,
    };
    let mut learner = QLearning::new(config, QTable::zeros(5, 2, "Chain"));
    let mut env = Chain::new();
    let mut rng = rng_from_seed(0);
    let mut seen = Vec::new();
    for _ in 0..12 {
        seen.push(
            learner
                .train_episode(&mut env, None, &mut rng)
                .unwrap()
                .epsilon,
        );
    }
    assert_eq!(&seen[..4], &[1.0, 1.0, 1.0, 1.0]);
    assert!((seen[4] - 0.9).abs() < 1e-12 && (seen[5] - 0.81).abs() < 1e-12);
    assert_eq!(*seen.last().unwrap(), 0.5);
}

#[test]
fn same_seed_same_table() {
    let run = || {
        let mut learner =
            QLearning::new(QLearningConfig::study_taxi(), QTable::zeros(5, 2, "Chain"));
        let mut env = Chain::new();
        let mut rng = rng_from_seed(5);
        let lengths: Vec<usize> = (0..50)
            .map(|_| {
                learner
                    .train_episode(&mut env, None, &mut rng)
                    .unwrap()
                    .length
            })
            .collect();
        (lengths, learner.into_table())
    };
    assert_eq!(run(), run());
}
