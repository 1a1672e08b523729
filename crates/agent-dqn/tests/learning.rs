//! The learner on problems with known answers: a two-state chain, hand-computed targets and gradients, determinism (candle's autograd is in `candle_oracle.rs`).

use agent_dqn::{Dqn, DqnConfig, Exploration, Loss, Transition, loss_and_grad, q_targets};
use rl_core::rng_from_seed;

const S0: [f32; 2] = [1.0, 0.0];
const S1: [f32; 2] = [0.0, 1.0];
const GAMMA: f64 = 0.9;

/// A two-state chain: in s0, action 0 ends with reward 1 and action 1 moves
/// to s1 with reward 0; in s1, action 0 ends with reward 0 and action 1
/// ends with reward 2. With gamma 0.9: Q*(s1) = [0, 2], Q*(s0) = [1, 1.8].
fn chain_step(state: usize, action: usize) -> (usize, f32, bool) {
    match (state, action) {
        (0, 0) => (0, 1.0, true),
        (0, _) => (1, 0.0, false),
        (_, 0) => (1, 0.0, true),
        _ => (1, 2.0, true),
    }
}

fn chain_config() -> DqnConfig {
    DqnConfig {
        hidden_layers: vec![32],
        learning_rate: 5e-3,
        learning_starts: 64,
        batch_size: 32,
        buffer_size: 1000,
        gamma: GAMMA,
        target_update_interval: 50,
        failure_reward: None,
        // Uniformly random behaviour throughout, so both states are visited.
        exploration: Exploration::Multiplicative {
            start: 1.0,
            end: 1.0,
            decay: 1.0,
        },
        ..DqnConfig::study_cartpole()
    }
}

fn train_chain(agent: &mut Dqn, steps: usize, seed: u64) {
    let mut rng = rng_from_seed(seed);
    let mut state = 0;
    for _ in 0..steps {
        let obs = if state == 0 { S0 } else { S1 };
        let action = agent.act(&obs, &mut rng).unwrap();
        let (next, reward, terminated) = chain_step(state, action);
        let next_obs = if next == 0 { S0 } else { S1 };
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action,
                    reward,
                    next_obs: &next_obs,
                    terminated,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
        state = if terminated { 0 } else { next };
    }
}

fn assert_close(got: &[f32], want: &[f32], tol: f32, what: &str) {
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < tol, "{what}: got {got:?}, want {want:?}");
    }
}

#[test]
fn q_values_converge_on_a_two_state_chain() {
    for (dueling, double_q) in [(false, false), (true, true)] {
        let config = DqnConfig {
            dueling,
            double_q,
            ..chain_config()
        };
        let mut agent = Dqn::new(config, 2, 2).unwrap();
        train_chain(&mut agent, 3000, 5);
        let what = format!("dueling {dueling}, double {double_q}");
        assert_close(&agent.q_values(&S1).unwrap(), &[0.0, 2.0], 0.1, &what);
        assert_close(&agent.q_values(&S0).unwrap(), &[1.0, 1.8], 0.1, &what);
        assert_eq!(agent.greedy(&S0).unwrap(), 1);
        assert_eq!(agent.greedy(&S1).unwrap(), 1);
    }
}

#[test]
fn double_q_targets_by_hand() {
    // Two rows, three actions.
    let target_next = [1.0, 5.0, 3.0, /* row 2 */ 2.0, 0.0, 4.0];
    let online_next = [9.0, 0.0, 1.0, /* row 2 */ 0.0, 7.0, 1.0];
    let rewards = [1.0, -1.0];
    let dones = [0.0, 0.0];
    let mut out = Vec::new();
    // DQN: max of the target network: 5 and 4.
    q_targets(&target_next, None, &rewards, &dones, 0.5, 3, &mut out);
    assert_eq!(out, [1.0 + 0.5 * 5.0, -1.0 + 0.5 * 4.0]);
    // Double DQN: online argmax 0 and 1; the target network values them 1 and 0.
    q_targets(
        &target_next,
        Some(&online_next),
        &rewards,
        &dones,
        0.5,
        3,
        &mut out,
    );
    assert_eq!(out, [1.0 + 0.5 * 1.0, -1.0 + 0.5 * 0.0]);
    // A terminal row does not bootstrap.
    q_targets(
        &target_next,
        Some(&online_next),
        &rewards,
        &[1.0, 0.0],
        0.5,
        3,
        &mut out,
    );
    assert_eq!(out, [1.0, -1.0]);
}

#[test]
fn huber_and_mse_gradients_on_known_cases() {
    assert_eq!(loss_and_grad(Loss::Mse, 0.5), (0.25, 1.0));
    assert_eq!(loss_and_grad(Loss::Huber, 0.5), (0.125, 0.5));
    assert_eq!(loss_and_grad(Loss::Mse, -3.0), (9.0, -6.0));
    assert_eq!(loss_and_grad(Loss::Huber, -3.0), (2.5, -1.0));
    assert_eq!(loss_and_grad(Loss::Huber, 3.0), (2.5, 1.0));
}

/// One update on a single stored transition: the loss reported is the
/// chosen loss of the TD error, and Huber caps the gradient where MSE does not.
#[test]
fn one_update_reports_the_chosen_loss() {
    for loss in [Loss::Mse, Loss::Huber] {
        let config = DqnConfig {
            hidden_layers: vec![4],
            loss,
            batch_size: 1,
            learning_starts: 0,
            gamma: 0.0,
            failure_reward: None,
            ..DqnConfig::study_cartpole()
        };
        let mut agent = Dqn::new(config, 2, 2).unwrap();
        let mut rng = rng_from_seed(0);
        let q_before = agent.q_values(&S0).unwrap()[1];
        let stats = agent
            .observe(
                Transition {
                    obs: &S0,
                    action: 1,
                    reward: 10.0,
                    next_obs: &S1,
                    terminated: true,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap()
            .expect("an update runs once a batch can be sampled");
        let delta = q_before - 10.0;
        let expected = loss_and_grad(loss, delta).0;
        assert!(
            (stats.loss - expected).abs() < 1e-4,
            "{loss:?}: {} vs {expected}",
            stats.loss
        );
        assert!((stats.mean_q - q_before).abs() < 1e-6);
        assert_eq!(agent.batch_targets(), [10.0]);
    }
}

#[test]
fn same_seed_gives_the_same_network() {
    let run = |seed: u64| {
        let config = DqnConfig {
            seed,
            ..chain_config()
        };
        let mut agent = Dqn::new(config, 2, 2).unwrap();
        train_chain(&mut agent, 300, 1);
        (agent.network().params().to_vec(), agent.updates())
    };
    let (a, updates) = run(3);
    let (b, _) = run(3);
    let (c, _) = run(4);
    assert!(updates > 200);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn schedule_counts_steps_updates_and_target_copies() {
    let config = DqnConfig {
        hidden_layers: vec![4],
        learning_starts: 10,
        train_freq: 4,
        gradient_steps: 2,
        target_update_interval: 7,
        batch_size: 4,
        exploration: Exploration::Linear {
            start: 1.0,
            end: 0.1,
            fraction: 0.5,
        },
        total_timesteps: 40,
        ..DqnConfig::study_cartpole()
    };
    let mut agent = Dqn::new(config, 2, 2).unwrap();
    let mut rng = rng_from_seed(0);
    for step in 1..=40u64 {
        let stats = agent
            .observe(
                Transition {
                    obs: &S0,
                    action: 0,
                    reward: 1.0,
                    next_obs: &S1,
                    terminated: false,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
        assert_eq!(stats.is_some(), step > 10 && step % 4 == 0, "step {step}");
        // Linear: 1.0 -> 0.1 over the first 20 steps.
        let want = if step >= 20 {
            0.1
        } else {
            1.0 - 0.9 * step as f64 / 20.0
        };
        assert!(
            (agent.epsilon() - want).abs() < 1e-12,
            "step {step}: {}",
            agent.epsilon()
        );
    }
    assert_eq!(agent.steps(), 40);
    // Training rounds at steps 12, 16, ..., 40: 8 rounds of 2 gradient steps.
    assert_eq!(agent.updates(), 16);
    assert_eq!(agent.target_updates(), 40 / 7);
}

#[test]
fn multiplicative_epsilon_decays_per_update_to_its_floor() {
    let config = DqnConfig {
        hidden_layers: vec![4],
        learning_starts: 0,
        batch_size: 1,
        exploration: Exploration::Multiplicative {
            start: 1.0,
            end: 0.5,
            decay: 0.9,
        },
        ..DqnConfig::study_cartpole()
    };
    let mut agent = Dqn::new(config, 2, 2).unwrap();
    let mut rng = rng_from_seed(0);
    agent
        .observe(
            Transition {
                obs: &S0,
                action: 0,
                reward: 1.0,
                next_obs: &S1,
                terminated: false,
                truncated: false,
            },
            &mut rng,
        )
        .unwrap();
    assert!((agent.epsilon() - 0.9).abs() < 1e-12);
    for _ in 0..20 {
        agent
            .observe(
                Transition {
                    obs: &S0,
                    action: 0,
                    reward: 1.0,
                    next_obs: &S1,
                    terminated: false,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
    }
    assert_eq!(agent.epsilon(), 0.5);
}

#[test]
fn truncation_bootstraps_unless_configured_and_failures_are_rewritten() {
    for terminal_on_truncation in [false, true] {
        let config = DqnConfig {
            hidden_layers: vec![4],
            learning_starts: 100,
            terminal_on_truncation,
            ..DqnConfig::study_cartpole()
        };
        let mut agent = Dqn::new(config, 2, 2).unwrap();
        let mut rng = rng_from_seed(0);
        agent
            .observe(
                Transition {
                    obs: &S0,
                    action: 0,
                    reward: 1.0,
                    next_obs: &S1,
                    terminated: false,
                    truncated: true,
                },
                &mut rng,
            )
            .unwrap();
        agent
            .observe(
                Transition {
                    obs: &S0,
                    action: 1,
                    reward: 1.0,
                    next_obs: &S1,
                    terminated: true,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
        let agent_dqn::Replay::Uniform(buffer) = agent.replay() else {
            panic!("uniform replay expected");
        };
        let truncated = buffer.get(0).unwrap();
        assert_eq!(truncated.terminated, terminal_on_truncation);
        assert!(truncated.truncated);
        assert_eq!(truncated.reward, 1.0, "a truncation is not a failure");
        let failed = buffer.get(1).unwrap();
        assert!(failed.terminated);
        assert_eq!(failed.reward, -100.0);
    }
}

#[test]
fn bad_observations_and_actions_are_errors() {
    let mut agent = Dqn::new(chain_config(), 2, 2).unwrap();
    let mut rng = rng_from_seed(0);
    assert!(agent.act(&[0.0; 3], &mut rng).is_err());
    assert!(agent.q_values(&[0.0]).is_err());
    let err = agent
        .observe(
            Transition {
                obs: &S0,
                action: 2,
                reward: 0.0,
                next_obs: &S1,
                terminated: false,
                truncated: false,
            },
            &mut rng,
        )
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "action 2 is out of range: the agent has 2 actions"
    );
    assert!(agent.update(&mut rng).is_err(), "nothing to sample yet");
}

#[test]
fn prioritized_replay_trains_and_anneals_beta() {
    let config = DqnConfig {
        prioritized_replay: true,
        total_timesteps: 1000,
        ..chain_config()
    };
    let mut agent = Dqn::new(config, 2, 2).unwrap();
    assert!((agent.beta() - 0.4).abs() < 1e-12);
    train_chain(&mut agent, 500, 2);
    assert!((agent.beta() - 0.7).abs() < 1e-12);
    let agent_dqn::Replay::Prioritized(buffer) = agent.replay() else {
        panic!("prioritized replay expected");
    };
    assert!(buffer.max_priority() > 0.0);
    assert!(agent.updates() > 400);
}

#[test]
fn soft_target_update_moves_halfway() {
    let config = DqnConfig {
        hidden_layers: vec![4],
        tau: 0.5,
        learning_starts: 0,
        batch_size: 1,
        target_update_interval: 1_000,
        ..DqnConfig::study_cartpole()
    };
    let mut agent = Dqn::new(config, 2, 2).unwrap();
    let mut rng = rng_from_seed(0);
    agent
        .observe(
            Transition {
                obs: &S0,
                action: 0,
                reward: 1.0,
                next_obs: &S1,
                terminated: true,
                truncated: false,
            },
            &mut rng,
        )
        .unwrap();
    let online = agent.network().params().to_vec();
    let before = agent.target_network().params().to_vec();
    assert_ne!(online, before, "one update separates the networks");
    agent.update_target();
    for ((t, o), b) in agent
        .target_network()
        .params()
        .iter()
        .zip(&online)
        .zip(&before)
    {
        assert!((t - (0.5 * o + 0.5 * b)).abs() < 1e-6);
    }
    assert!(agent.set_total_timesteps(0).is_err());
    agent.set_total_timesteps(10).unwrap();
    assert_eq!(agent.config().total_timesteps, 10);
}
