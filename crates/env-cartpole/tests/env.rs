//! Public behaviour of the CartPole env: the contract, spaces, rewards, termination and truncation.

use env_cartpole::{
    CartPole, CartPoleConfig, KinematicsIntegrator, MAX_EPISODE_STEPS, THETA_THRESHOLD_RADIANS,
    X_THRESHOLD,
};
use rl_core::{Env, Space, check_env};

/// A bang-bang controller on a linear mix of the state: keeps the pole up and
/// the cart near the centre for thousands of steps.
fn balancing_action(obs: &[f32; 4]) -> usize {
    usize::from(0.1 * obs[0] + 0.3 * obs[1] + obs[2] + 0.5 * obs[3] > 0.0)
}

#[test]
fn passes_the_env_checker() {
    for integrator in [
        KinematicsIntegrator::Euler,
        KinematicsIntegrator::SemiImplicitEuler,
    ] {
        let config = CartPoleConfig {
            kinematics_integrator: integrator,
            ..CartPoleConfig::default()
        };
        let report = check_env(|| CartPole::new(config), 3, 5, 600).unwrap();
        assert!(report.steps > 5);
    }
}

#[test]
fn spaces_are_gymnasiums() {
    let env = CartPole::default();
    let space = env.observation_space();
    assert_eq!(
        space.high(),
        [4.8f32, f32::INFINITY, 0.41887903, f32::INFINITY]
    );
    assert_eq!(
        space.low(),
        [-4.8f32, f32::NEG_INFINITY, -0.41887903, f32::NEG_INFINITY]
    );
    assert_eq!(space.high()[2], (2.0 * THETA_THRESHOLD_RADIANS) as f32);
    assert_eq!(env.action_space().n, 2);
    assert!((THETA_THRESHOLD_RADIANS - 0.20943951023931953).abs() < 1e-17);
}

#[test]
fn reset_draws_each_component_from_minus_to_plus_0_05_reproducibly() {
    let mut env = CartPole::default();
    let first = env.reset(Some(17));
    assert_eq!(env.reset(Some(17)), first);
    let mut lo = [f64::MAX; 4];
    let mut hi = [f64::MIN; 4];
    for _ in 0..5000 {
        env.reset(None);
        let s = env.state().unwrap();
        for k in 0..4 {
            lo[k] = lo[k].min(s[k]);
            hi[k] = hi[k].max(s[k]);
        }
    }
    for k in 0..4 {
        assert!(lo[k] >= -0.05 && lo[k] < -0.049, "{lo:?}");
        assert!(hi[k] < 0.05 && hi[k] > 0.049, "{hi:?}");
    }
    assert_eq!(env.elapsed_steps(), 0);
    // The observation is the state rounded to float32.
    let obs = env.observation().unwrap();
    assert_eq!(obs, env.state().unwrap().map(|v| v as f32));
}

#[test]
fn reset_bounds_are_validated() {
    let mut env = CartPole::default();
    let obs = env.reset_with_bounds(Some(1), -0.1, 0.1).unwrap();
    assert!(obs.iter().all(|v| v.abs() <= 0.1));
    assert!(env.reset_with_bounds(None, 0.2, 0.1).is_err());
    let err = env.reset_with_bounds(None, f64::NAN, 0.1).unwrap_err();
    assert!(err.to_string().contains("invalid reset bounds"), "{err}");
}

#[test]
fn invalid_action_and_step_before_reset_are_errors() {
    let mut env = CartPole::default();
    assert_eq!(env.step(0), Err(rl_core::Error::NotReset));
    env.reset(Some(0));
    let before = env.state();
    let err = env.step(2).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid action 2: the action space is Discrete(2)"
    );
    assert_eq!(
        env.state(),
        before,
        "a rejected action leaves the state alone"
    );
    assert_eq!(env.elapsed_steps(), 0);
}

#[test]
fn truncates_at_500_steps_and_not_without_a_limit() {
    let mut env = CartPole::default();
    let mut obs = env.reset(Some(4));
    for i in 1..=MAX_EPISODE_STEPS {
        let step = env.step(balancing_action(&obs)).unwrap();
        assert!(!step.terminated, "fell at step {i}");
        assert_eq!(step.truncated, i == 500, "step {i}");
        assert_eq!(step.reward, 1.0);
        obs = step.obs;
    }
    let mut unlimited = CartPole::new(CartPoleConfig {
        max_episode_steps: None,
        ..CartPoleConfig::default()
    });
    let mut obs = unlimited.reset(Some(4));
    for _ in 0..2000 {
        let step = unlimited.step(balancing_action(&obs)).unwrap();
        assert!(!step.truncated && !step.terminated);
        obs = step.obs;
    }
    let mut short = CartPole::new(CartPoleConfig {
        max_episode_steps: Some(10),
        ..CartPoleConfig::default()
    });
    let mut obs = short.reset(Some(4));
    for i in 1..=10 {
        let step = short.step(balancing_action(&obs)).unwrap();
        assert_eq!(step.truncated, i == 10);
        obs = step.obs;
    }
}

/// Push right until the pole falls; returns the rewards of the fall and of two more steps.
fn fall(config: CartPoleConfig) -> (usize, [f64; 3], [bool; 3]) {
    let mut env = CartPole::new(config);
    env.reset(Some(2));
    let mut steps = 0;
    loop {
        steps += 1;
        let step = env.step(1).unwrap();
        if step.terminated {
            let after1 = env.step(1).unwrap();
            let after2 = env.step(1).unwrap();
            return (
                steps,
                [step.reward, after1.reward, after2.reward],
                [step.terminated, after1.terminated, after2.terminated],
            );
        }
        assert_eq!(
            step.reward,
            if config.sutton_barto_reward { 0.0 } else { 1.0 }
        );
    }
}

#[test]
fn the_terminating_step_earns_1_and_steps_after_it_earn_0() {
    let (steps, rewards, flags) = fall(CartPoleConfig::default());
    assert!(steps > 5 && steps < 60, "{steps}");
    assert_eq!(rewards, [1.0, 0.0, 0.0]);
    assert_eq!(flags, [true, true, true]);
}

#[test]
fn sutton_barto_reward_is_0_per_step_and_minus_1_from_termination_on() {
    let config = CartPoleConfig {
        sutton_barto_reward: true,
        ..CartPoleConfig::default()
    };
    let (steps, rewards, _) = fall(config);
    assert_eq!(steps, fall(CartPoleConfig::default()).0);
    assert_eq!(rewards, [-1.0, -1.0, -1.0]);
}

#[test]
fn terminates_past_the_angle_and_position_thresholds() {
    let mut env = CartPole::new(CartPoleConfig {
        max_episode_steps: None,
        ..CartPoleConfig::default()
    });
    env.reset(Some(0));
    env.set_state([X_THRESHOLD - 1e-3, 1.0, 0.0, 0.0]);
    assert!(env.step(1).unwrap().terminated);
    env.reset(Some(0));
    env.set_state([0.0, 0.0, -THETA_THRESHOLD_RADIANS, -0.1]);
    let step = env.step(0).unwrap();
    assert!(step.terminated);
    assert!(env.observation_space().contains(&step.obs));
    env.reset(Some(0));
    env.set_state([0.0, 0.0, 0.0, 0.0]);
    assert!(!env.step(0).unwrap().terminated);
}

#[test]
fn one_euler_step_matches_the_equations() {
    // From rest with the pole upright a right push accelerates the cart by
    // F / M_total * (1 + m l / M_total * ...) and tips the pole back.
    let mut env = CartPole::default();
    env.reset(Some(0));
    env.set_state([0.0, 0.0, 0.0, 0.0]);
    env.step(1).unwrap();
    let [x, x_dot, theta, theta_dot] = env.state().unwrap();
    let temp = 10.0 / 1.1;
    let thetaacc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1));
    let xacc = temp - 0.05 * thetaacc / 1.1;
    assert_eq!(
        (x, theta),
        (0.0, 0.0),
        "Euler moves positions with the old velocities"
    );
    assert!((x_dot - 0.02 * xacc).abs() < 1e-15);
    assert!((theta_dot - 0.02 * thetaacc).abs() < 1e-15);

    let mut semi = CartPole::new(CartPoleConfig {
        kinematics_integrator: KinematicsIntegrator::SemiImplicitEuler,
        ..CartPoleConfig::default()
    });
    semi.reset(Some(0));
    semi.set_state([0.0, 0.0, 0.0, 0.0]);
    semi.step(1).unwrap();
    let [x, x_dot, theta, theta_dot] = semi.state().unwrap();
    assert_eq!(
        x,
        0.02 * x_dot,
        "semi-implicit Euler moves positions with the new velocities"
    );
    assert_eq!(theta, 0.02 * theta_dot);
}

#[test]
fn integrator_names_parse_as_gymnasium_spells_them() {
    assert_eq!(
        "euler".parse::<KinematicsIntegrator>().unwrap(),
        KinematicsIntegrator::Euler
    );
    assert_eq!(
        "semi-implicit euler"
            .parse::<KinematicsIntegrator>()
            .unwrap(),
        KinematicsIntegrator::SemiImplicitEuler
    );
    assert!("rk4".parse::<KinematicsIntegrator>().is_err());
    assert_eq!(
        KinematicsIntegrator::SemiImplicitEuler.to_string(),
        "semi-implicit euler"
    );
}

#[test]
fn same_seed_same_trajectory_value_stability() {
    let mut env = CartPole::default();
    let first = env.reset(Some(123));
    let mut again = CartPole::default();
    assert_eq!(again.reset(Some(123)), first);
    for action in [0, 1, 1, 0, 1] {
        assert_eq!(env.step(action).unwrap(), again.step(action).unwrap());
    }
}

#[test]
fn semi_implicit_steps_match_values_printed_from_gymnasium() {
    // Gymnasium 1.4.0: CartPoleEnv(sutton_barto_reward=True) with
    // kinematics_integrator = "semi-implicit euler", state set to
    // [0.01, -0.02, 0.03, -0.04], then actions 1, 0, 1, 1, 0.
    let expected = [
        [
            0.013493583914951104,
            0.17467919574755525,
            0.023538625640799837,
            -0.3230687179600081,
        ],
        [
            0.013078186112242223,
            -0.020769890135444086,
            0.0230774938930494,
            -0.023056587387521865,
        ],
        [
            0.016558458840668446,
            0.1740136364213111,
            0.0169100959394188,
            -0.30836989768153006,
        ],
        [
            0.023936271040529655,
            0.3688906099930604,
            0.004996651264143247,
            -0.5956722337637776,
        ],
        [
            0.027410252779345057,
            0.17369908694077005,
            -0.0010317406310394774,
            -0.3014195947591362,
        ],
    ];
    let mut env = CartPole::new(CartPoleConfig {
        sutton_barto_reward: true,
        kinematics_integrator: KinematicsIntegrator::SemiImplicitEuler,
        ..CartPoleConfig::default()
    });
    env.reset(Some(0));
    env.set_state([0.01, -0.02, 0.03, -0.04]);
    for (action, want) in [1, 0, 1, 1, 0].into_iter().zip(expected) {
        let step = env.step(action).unwrap();
        assert_eq!(step.reward, 0.0);
        let got = env.state().unwrap();
        for k in 0..4 {
            assert!(
                (got[k] - want[k]).abs() <= 1e-15 * want[k].abs(),
                "{got:?} vs {want:?}"
            );
        }
    }
}
