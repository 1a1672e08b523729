//! The vector env: each lane bit for bit a single CartPole, next-step autoreset, seeding, bad input.

use env_cartpole::{
    CartPole, CartPoleConfig, CartPoleVec, Error, KinematicsIntegrator, MAX_EPISODE_STEPS, VecStep,
};
use rl_core::rand::RngExt;
use rl_core::{Env, rng_from_seed};

/// A bang-bang controller on a linear mix of the state that keeps the pole up.
fn balancing_action(obs: &[f32; 4]) -> usize {
    usize::from(0.1 * obs[0] + 0.3 * obs[1] + obs[2] + 0.5 * obs[3] > 0.0)
}

fn bits(obs: &[f32; 4]) -> [u32; 4] {
    obs.map(f32::to_bits)
}

/// Episode ends seen while checking: (terminations, truncations, autoresets).
type Ends = (usize, usize, usize);

/// Step a vector env and one single env per lane side by side for `steps`
/// steps and assert every number agrees bit for bit. Lane `i` balances the
/// pole except with probability `noise[i]`, when it acts at random.
fn check_lanes(config: CartPoleConfig, seed: u64, noise: &[f64], steps: usize) -> Ends {
    let n = noise.len();
    let mut vec_env = CartPoleVec::new(n, config).unwrap();
    let mut singles: Vec<CartPole> = (0..n).map(|_| CartPole::new(config)).collect();
    let first = vec_env.reset(Some(seed)).to_vec();
    let mut last_obs: Vec<[f32; 4]> = Vec::with_capacity(n);
    for (i, env) in singles.iter_mut().enumerate() {
        let obs = env.reset(Some(seed + i as u64));
        assert_eq!(bits(&first[i]), bits(&obs), "reset of lane {i}");
        last_obs.push(obs);
    }
    let mut pending = vec![false; n];
    let mut rng = rng_from_seed(seed ^ 0x5eed);
    let mut out = VecStep::new(n);
    let mut ends = (0, 0, 0);
    let mut actions = vec![0usize; n];
    for t in 0..steps {
        for i in 0..n {
            actions[i] = if rng.random::<f64>() < noise[i] {
                rng.random_range(0..2)
            } else {
                balancing_action(&last_obs[i])
            };
        }
        vec_env.step(&actions, &mut out).unwrap();
        assert_eq!(out.len(), n);
        for i in 0..n {
            let (obs, reward, terminated, truncated) = if pending[i] {
                ends.2 += 1;
                (singles[i].reset(None), 0.0, false, false)
            } else {
                let s = singles[i].step(actions[i]).unwrap();
                (s.obs, s.reward, s.terminated, s.truncated)
            };
            let at = format!("lane {i}, step {t}");
            assert_eq!(bits(&out.obs()[i]), bits(&obs), "obs at {at}");
            assert_eq!(
                out.rewards()[i].to_bits(),
                reward.to_bits(),
                "reward at {at}"
            );
            assert_eq!(out.terminated()[i], terminated, "terminated at {at}");
            assert_eq!(out.truncated()[i], truncated, "truncated at {at}");
            let state = vec_env.state(i).unwrap().map(f64::to_bits);
            let expected = singles[i].state().unwrap().map(f64::to_bits);
            assert_eq!(state, expected, "float64 state at {at}");
            assert_eq!(vec_env.elapsed_steps(i), singles[i].elapsed_steps(), "{at}");
            ends.0 += usize::from(terminated);
            ends.1 += usize::from(truncated);
            pending[i] = terminated | truncated;
            last_obs[i] = obs;
        }
        assert_eq!(out.obs_flat(), out.obs().as_flattened());
    }
    ends
}

#[test]
fn every_lane_is_bitwise_a_single_env_through_terminations_truncations_and_autoresets() {
    // Lanes from always random (episodes of about 22 steps) to nearly always
    // balancing (episodes truncated at 500 steps).
    let noise = [1.0, 0.5, 0.2, 0.05, 0.0, 0.01, 0.3];
    let (terminations, truncations, autoresets) =
        check_lanes(CartPoleConfig::default(), 42, &noise, 6000);
    assert!(terminations > 300, "{terminations} terminations");
    assert!(truncations >= 10, "{truncations} truncations");
    // Every episode end but those on the last step (at most one per lane) was autoreset.
    let ends = terminations + truncations;
    assert!(autoresets <= ends && autoresets + noise.len() >= ends);
}

#[test]
fn lanes_agree_under_every_configuration() {
    let noise = [1.0, 0.1, 0.0, 0.02];
    for config in [
        CartPoleConfig {
            sutton_barto_reward: true,
            ..CartPoleConfig::default()
        },
        CartPoleConfig {
            kinematics_integrator: KinematicsIntegrator::SemiImplicitEuler,
            ..CartPoleConfig::default()
        },
        CartPoleConfig {
            max_episode_steps: Some(37),
            ..CartPoleConfig::default()
        },
        CartPoleConfig {
            max_episode_steps: None,
            ..CartPoleConfig::default()
        },
    ] {
        let (terminations, truncations, _) = check_lanes(config, 7, &noise, 2500);
        assert!(terminations > 50, "{config:?}: {terminations} terminations");
        match config.max_episode_steps {
            None => assert_eq!(truncations, 0, "{config:?}"),
            Some(_) => assert!(truncations > 0, "{config:?}"),
        }
    }
}

#[test]
fn a_done_env_returns_the_reset_observation_with_reward_0_on_the_next_step() {
    let mut env = CartPoleVec::new(2, CartPoleConfig::default()).unwrap();
    env.reset(Some(3));
    let mut out = VecStep::default();
    // Always push right: lane 0 terminates within a few dozen steps.
    let mut steps = 0;
    loop {
        env.step(&[1, 0], &mut out).unwrap();
        steps += 1;
        if out.terminated()[0] {
            break;
        }
        assert!(steps < 200, "a constant push ends the episode");
    }
    assert_eq!(out.rewards()[0], 1.0, "the terminating step is rewarded");
    let mut expected = CartPole::default();
    expected.reset(Some(3));
    let mut rng_probe = expected.clone();
    for _ in 0..steps {
        rng_probe.step(1).unwrap();
    }
    let reset_obs = rng_probe.reset(None);
    // The action of a lane being reset is ignored (1 would be valid either way).
    env.step(&[1, 0], &mut out).unwrap();
    assert_eq!(bits(&out.obs()[0]), bits(&reset_obs));
    assert_eq!(out.rewards()[0], 0.0);
    assert!(!out.terminated()[0] && !out.truncated()[0]);
    assert_eq!(env.elapsed_steps(0), 0);
    env.step(&[1, 0], &mut out).unwrap();
    assert_eq!(env.elapsed_steps(0), 1);
    assert_eq!(out.rewards()[0], 1.0);
}

#[test]
fn truncation_comes_at_step_500_and_resets_next() {
    let mut env = CartPoleVec::new(1, CartPoleConfig::default()).unwrap();
    let mut obs = env.reset(Some(1))[0];
    let mut out = VecStep::new(1);
    for t in 1..=MAX_EPISODE_STEPS {
        env.step(&[balancing_action(&obs)], &mut out).unwrap();
        assert!(!out.terminated()[0], "balanced at step {t}");
        assert_eq!(out.truncated()[0], t == MAX_EPISODE_STEPS, "step {t}");
        obs = out.obs()[0];
    }
    env.step(&[0], &mut out).unwrap();
    assert_eq!(out.rewards()[0], 0.0);
    assert!(!out.truncated()[0]);
    assert!(out.obs()[0].iter().all(|v| v.abs() <= 0.05));
}

#[test]
fn bad_input_is_an_error_and_moves_no_env() {
    assert_eq!(
        CartPoleVec::new(0, CartPoleConfig::default()).unwrap_err(),
        Error::NoEnvs
    );
    let mut env = CartPoleVec::new(4, CartPoleConfig::default()).unwrap();
    let mut out = VecStep::new(4);
    assert_eq!(
        env.step(&[0, 1, 0, 1], &mut out).unwrap_err(),
        Error::Env(rl_core::Error::NotReset)
    );
    env.reset(Some(9));
    env.step(&[0, 1, 0, 1], &mut out).unwrap();
    let before = env.clone();
    let out_before = out.clone();
    for actions in [&[0, 1, 0][..], &[0, 1, 0, 1, 0][..], &[][..]] {
        let err = env.step(actions, &mut out).unwrap_err();
        assert_eq!(
            err,
            Error::ActionCount {
                expected: 4,
                got: actions.len()
            }
        );
        assert!(err.to_string().contains("expected one action per env (4)"));
    }
    let err = env.step(&[0, 1, 0, 2], &mut out).unwrap_err();
    assert_eq!(
        err,
        Error::InvalidVecAction {
            index: 3,
            action: 2,
            space: "Discrete(2)".to_string()
        }
    );
    assert!(err.to_string().contains("env 3"), "{err}");
    assert!(matches!(
        env.step(&[usize::MAX, 0, 0, 0], &mut out),
        Err(Error::InvalidVecAction { index: 0, .. })
    ));
    assert_eq!(out, out_before, "the output is untouched");
    for i in 0..4 {
        assert_eq!(env.state(i), before.state(i), "env {i} did not move");
        assert_eq!(env.elapsed_steps(i), before.elapsed_steps(i));
    }
    // And the next valid step is the one the untouched copy takes.
    let mut twin = before.clone();
    let mut twin_out = VecStep::new(4);
    env.step(&[1, 1, 0, 0], &mut out).unwrap();
    twin.step(&[1, 1, 0, 0], &mut twin_out).unwrap();
    assert_eq!(out, twin_out);
}

#[test]
fn seeding_is_deterministic_and_per_env() {
    let config = CartPoleConfig::default();
    let run = |seed: u64| {
        let mut env = CartPoleVec::new(3, config).unwrap();
        let mut trace = env.reset(Some(seed)).to_vec();
        let mut out = VecStep::new(3);
        let mut rng = rng_from_seed(11);
        for _ in 0..300 {
            let actions: Vec<usize> = (0..3).map(|_| rng.random_range(0..2)).collect();
            env.step(&actions, &mut out).unwrap();
            trace.extend_from_slice(out.obs());
        }
        trace
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
    // Env i is seeded from seed + i.
    let mut wide = CartPoleVec::new(3, config).unwrap();
    let obs = wide.reset(Some(20)).to_vec();
    for (i, o) in obs.iter().enumerate() {
        let mut single = CartPoleVec::new(1, config).unwrap();
        assert_eq!(single.reset(Some(20 + i as u64))[0], *o, "env {i}");
    }
    assert_ne!(obs[0], obs[1]);
    // Unseeded, env i starts as if seeded with i; reset(None) continues each generator.
    let mut fresh = CartPoleVec::new(3, config).unwrap();
    let mut seeded = CartPoleVec::new(3, config).unwrap();
    assert_eq!(fresh.reset(None), seeded.reset(Some(0)));
    let again = fresh.reset(None).to_vec();
    assert_eq!(again, seeded.reset(None));
    assert_ne!(again, seeded.reset(Some(0)));
}

#[test]
fn reset_cancels_a_pending_autoreset() {
    let mut env = CartPoleVec::new(1, CartPoleConfig::default()).unwrap();
    env.reset(Some(4));
    let mut out = VecStep::new(1);
    while !out.terminated().first().copied().unwrap_or(false) {
        env.step(&[0], &mut out).unwrap();
    }
    env.reset(Some(4));
    env.step(&[0], &mut out).unwrap();
    assert_eq!(out.rewards()[0], 1.0, "a real step, not an autoreset");
    assert_eq!(env.elapsed_steps(0), 1);
}

#[test]
fn a_step_resizes_an_output_of_the_wrong_size() {
    let mut env = CartPoleVec::new(3, CartPoleConfig::default()).unwrap();
    env.reset(Some(0));
    for mut out in [VecStep::default(), VecStep::new(1), VecStep::new(8)] {
        env.step(&[0, 1, 0], &mut out).unwrap();
        assert_eq!(out.len(), 3);
        assert_eq!(out.obs_flat().len(), 12);
        assert_eq!(out.rewards(), [1.0; 3]);
    }
}

#[test]
fn reset_finished_resets_the_ended_envs_within_the_step() {
    let mut env = CartPoleVec::new(2, CartPoleConfig::default()).unwrap();
    env.reset(Some(3));
    let mut single = CartPole::default();
    single.reset(Some(3));
    let mut out = VecStep::default();
    // Lane 0 always pushes right and ends its episode; lane 1 alternates.
    let mut t = 0;
    loop {
        env.step(&[1, t % 2], &mut out).unwrap();
        let s = single.step(1).unwrap();
        assert_eq!(bits(&out.obs()[0]), bits(&s.obs));
        t += 1;
        if out.terminated()[0] {
            break;
        }
        assert_eq!(
            env.reset_finished(&mut out).unwrap(),
            0,
            "nothing ended yet"
        );
    }
    let lane1 = out.obs()[1];
    assert_eq!(env.reset_finished(&mut out).unwrap(), 1);
    // The ended lane now shows its next episode's start, the other is untouched,
    // and the step's reward and flags stay.
    assert_eq!(bits(&out.obs()[0]), bits(&single.reset(None)));
    assert_eq!(bits(&out.obs()[1]), bits(&lane1));
    assert!(out.terminated()[0]);
    assert_eq!(out.rewards()[0], 1.0);
    assert_eq!(env.elapsed_steps(0), 0);
    // The next step steps lane 0 from that start instead of resetting it again.
    env.step(&[0, 0], &mut out).unwrap();
    assert_eq!(bits(&out.obs()[0]), bits(&single.step(0).unwrap().obs));
    assert_eq!(env.elapsed_steps(0), 1);
    let mut wrong = VecStep::new(3);
    assert_eq!(
        env.reset_finished(&mut wrong),
        Err(Error::BufferSize {
            expected: 2,
            got: 3
        })
    );
}

#[test]
fn a_vector_env_past_the_memory_budget_is_refused_before_allocating() {
    let e = CartPoleVec::new(1_000_000_000, CartPoleConfig::default()).unwrap_err();
    let message = e.to_string();
    assert!(
        message.starts_with("num_envs 1000000000 would need")
            && message.ends_with("the limit is 4.0 GiB in all"),
        "{message}"
    );
    assert!(CartPoleVec::new(1 << 16, CartPoleConfig::default()).is_ok());
}
