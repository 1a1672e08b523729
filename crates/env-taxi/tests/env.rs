//! Public behaviour of the Taxi env: the contract, the encoding, resets, rewards, weather and passengers.

use std::collections::BTreeMap;

use env_taxi::{
    DROPOFF, EAST, NORTH, NUM_STATES, PICKUP, SOUTH, Taxi, TaxiConfig, WEST, decode, encode, make,
    render_ansi,
};
use rl_core::{DiscreteModel, Env, TabularEnv, check_env};

const ALL_CONFIGS: [TaxiConfig; 4] = [
    TaxiConfig {
        is_rainy: false,
        fickle_passenger: false,
    },
    TaxiConfig {
        is_rainy: true,
        fickle_passenger: false,
    },
    TaxiConfig {
        is_rainy: false,
        fickle_passenger: true,
    },
    TaxiConfig {
        is_rainy: true,
        fickle_passenger: true,
    },
];

#[test]
fn passes_the_env_checker_in_every_configuration() {
    for config in ALL_CONFIGS {
        let report = check_env(|| Taxi::new(config), 11, 4, 300).unwrap();
        assert!(report.steps > 4, "{config:?}");
        check_env(|| make(config), 12, 3, 250).unwrap();
    }
}

#[test]
fn encode_and_decode_round_trip_over_all_states() {
    for state in 0..NUM_STATES {
        let (r, c, p, d) = decode(state).unwrap();
        assert!(r < 5 && c < 5 && p < 5 && d < 4);
        assert_eq!(encode(r, c, p, d).unwrap(), state);
    }
    assert_eq!(decode(328).unwrap(), (3, 1, 2, 0));
    assert_eq!(
        decode(500).unwrap_err().to_string(),
        "invalid state 500: Taxi states are 0..500"
    );
}

#[test]
fn resets_draw_exactly_the_300_initial_states_uniformly() {
    let mut env = Taxi::default();
    let mut counts = BTreeMap::new();
    env.reset(Some(3));
    let draws = 60_000;
    for _ in 0..draws {
        *counts.entry(env.reset(None)).or_insert(0usize) += 1;
    }
    let seen: Vec<usize> = counts.keys().copied().collect();
    assert_eq!(seen, env.initial_states());
    assert_eq!(seen.len(), 300);
    for (&state, &n) in &counts {
        let (_, _, pass_loc, dest) = decode(state).unwrap();
        assert!(pass_loc < 4 && pass_loc != dest);
        // Expected 200 each; five standard deviations is about 70.
        assert!((130..270).contains(&n), "state {state} drawn {n} times");
    }
}

#[test]
fn same_seed_same_start_and_reset_clears_the_last_action() {
    let mut a = Taxi::default();
    let mut b = Taxi::default();
    assert_eq!(a.reset(Some(99)), b.reset(Some(99)));
    a.step(NORTH).unwrap();
    assert_eq!(a.last_action(), Some(NORTH));
    a.reset(None);
    assert_eq!(a.last_action(), None);
    assert!(a.render().unwrap().ends_with("+---------+\n\n"));
}

#[test]
fn invalid_action_and_step_before_reset_are_errors() {
    let mut env = Taxi::default();
    assert_eq!(env.step(NORTH), Err(rl_core::Error::NotReset));
    env.reset(Some(0));
    let err = env.step(6).unwrap_err();
    assert_eq!(
        err,
        rl_core::Error::InvalidAction {
            action: "6".into(),
            space: "Discrete(6)".into()
        }
    );
    assert_eq!(
        err.to_string(),
        "invalid action 6: the action space is Discrete(6)"
    );
    assert!(env.step(usize::MAX).is_err());
}

#[test]
fn a_delivery_earns_20_and_terminates_and_illegal_actions_cost_10() {
    let mut env = Taxi::default();
    env.reset(Some(0));
    // Taxi at Y (4, 0), passenger at Y, destination R.
    env.set_state(encode(4, 0, 2, 0).unwrap()).unwrap();
    assert_eq!(env.step(DROPOFF).unwrap().reward, -10.0);
    let pick = env.step(PICKUP).unwrap();
    assert_eq!((pick.obs, pick.reward), (encode(4, 0, 4, 0).unwrap(), -1.0));
    assert_eq!(env.step(PICKUP).unwrap().reward, -10.0);
    // The wall east of Y; then north four squares to R.
    assert_eq!(env.step(EAST).unwrap().obs, encode(4, 0, 4, 0).unwrap());
    for _ in 0..4 {
        let step = env.step(NORTH).unwrap();
        assert!(!step.terminated);
    }
    let drop = env.step(DROPOFF).unwrap();
    assert_eq!(
        (drop.obs, drop.reward, drop.terminated),
        (encode(0, 0, 0, 0).unwrap(), 20.0, true)
    );
    assert_eq!(env.info().unwrap().prob, 1.0);
}

#[test]
fn make_truncates_at_200_steps_and_the_bare_env_never_does() {
    let mut env = make(TaxiConfig::default());
    env.reset(Some(1));
    // A pickup at an empty square never ends the episode.
    env.inner_mut()
        .set_state(encode(2, 2, 0, 1).unwrap())
        .unwrap();
    for i in 1..=200 {
        let step = env.step(PICKUP).unwrap();
        assert_eq!(step.truncated, i == 200, "step {i}");
        assert!(!step.terminated);
    }
    let mut bare = Taxi::default();
    bare.reset(Some(1));
    bare.set_state(encode(2, 2, 0, 1).unwrap()).unwrap();
    for _ in 0..1000 {
        assert!(!bare.step(PICKUP).unwrap().done());
    }
}

#[test]
fn value_iteration_on_the_table_gives_the_known_optimum_of_state_328() {
    // REFERENCE.md: the exact optimum of state 328 for gamma 0.95.
    let env = Taxi::default();
    let gamma = 0.95;
    let mut v = vec![0.0f64; NUM_STATES];
    let q = |v: &[f64], s: usize, a: usize| -> f64 {
        env.outcomes(s, a)
            .iter()
            .map(|o| {
                o.probability
                    * (o.reward
                        + if o.terminated {
                            0.0
                        } else {
                            gamma * v[o.next_state]
                        })
            })
            .sum()
    };
    for _ in 0..2000 {
        let next: Vec<f64> = (0..NUM_STATES)
            .map(|s| (0..6).map(|a| q(&v, s, a)).fold(f64::MIN, f64::max))
            .collect();
        v = next;
    }
    let q328: Vec<f64> = (0..6)
        .map(|a| (q(&v, 328, a) * 100.0).round() / 100.0)
        .collect();
    assert_eq!(q328, [2.75, 5.21, 2.75, 3.95, -5.05, -5.05]);
}

#[test]
fn rainy_table_probabilities_sum_to_one_and_dry_table_is_certain() {
    for config in ALL_CONFIGS {
        let env = Taxi::new(config);
        for s in 0..NUM_STATES {
            for a in 0..6 {
                let outcomes = env.outcomes(s, a);
                let total: f64 = outcomes.iter().map(|o| o.probability).sum();
                assert!((total - 1.0).abs() < 1e-12, "{config:?} {s} {a}");
                let expected_len = if config.is_rainy && a < 4 { 3 } else { 1 };
                assert_eq!(outcomes.len(), expected_len);
            }
        }
        assert!(env.outcomes(500, 0).is_empty());
        assert!(env.outcomes(0, 6).is_empty());
    }
}

#[test]
fn steps_follow_the_table_unless_the_passenger_may_be_fickle() {
    use rl_core::rand::RngExt;
    let mut actions = rl_core::rng_from_seed(3);
    for config in ALL_CONFIGS {
        let mut env = Taxi::new(config);
        assert_eq!(env.steps_follow_model(), !config.fickle_passenger);
        if config.fickle_passenger {
            continue;
        }
        let mut state = env.reset(Some(5));
        for _ in 0..20_000 {
            let action = actions.random_range(0..6);
            let step = env.step(action).unwrap();
            let outcomes = env.outcomes(state, action);
            assert!(!step.truncated);
            assert!(
                outcomes.iter().any(|o| o.next_state == step.obs
                    && o.reward == step.reward
                    && o.terminated == step.terminated),
                "{config:?}: state {state}, action {action}: {step:?} is not in {outcomes:?}"
            );
            state = if step.terminated {
                env.reset(None)
            } else {
                step.obs
            };
        }
    }
}

#[test]
fn rainy_values_match_those_printed_from_gymnasium() {
    // Gymnasium 1.4.0, Taxi-v4(is_rainy=True).P[328]: blocked west stays put in all three.
    let env = Taxi::new(TaxiConfig {
        is_rainy: true,
        fickle_passenger: false,
    });
    let next = |a| {
        env.outcomes(328, a)
            .iter()
            .map(|o| o.next_state)
            .collect::<Vec<_>>()
    };
    assert_eq!(next(SOUTH), [428, 348, 328]);
    assert_eq!(next(NORTH), [228, 328, 348]);
    assert_eq!(next(EAST), [348, 228, 428]);
    assert_eq!(next(WEST), [328, 328, 328]);
    assert_eq!(env.outcomes(328, PICKUP)[0].reward, -10.0);
}

#[test]
fn a_rainy_move_goes_ahead_or_slips_sideways_at_0_8_0_1_0_1() {
    let mut env = Taxi::new(TaxiConfig {
        is_rainy: true,
        fickle_passenger: false,
    });
    env.reset(Some(5));
    let start = encode(2, 2, 0, 1).unwrap();
    let ahead = encode(3, 2, 0, 1).unwrap();
    let left = encode(2, 3, 0, 1).unwrap(); // heading south, left is east
    let right = encode(2, 1, 0, 1).unwrap();
    let n = 100_000;
    let mut counts = BTreeMap::new();
    for _ in 0..n {
        env.set_state(start).unwrap();
        let step = env.step(SOUTH).unwrap();
        assert_eq!(step.reward, -1.0);
        *counts.entry(step.obs).or_insert(0usize) += 1;
    }
    assert_eq!(counts.len(), 3);
    let freq = |s| counts[&s] as f64 / n as f64;
    assert!((freq(ahead) - 0.8).abs() < 0.01, "{counts:?}");
    assert!((freq(left) - 0.1).abs() < 0.006, "{counts:?}");
    assert!((freq(right) - 0.1).abs() < 0.006, "{counts:?}");
    let info = env.info().unwrap();
    assert!(info.prob == 0.8 || info.prob == 0.09999999999999998);
}

#[test]
fn a_fickle_passenger_changes_destination_once_in_30_percent_of_episodes() {
    let mut env = Taxi::new(TaxiConfig {
        is_rainy: false,
        fickle_passenger: true,
    });
    env.reset(Some(8));
    let episodes = 30_000;
    let mut changed = BTreeMap::new();
    for _ in 0..episodes {
        env.reset(None);
        // Passenger aboard, bound for G; a blocked move first: nothing may change.
        env.set_state(encode(0, 1, 4, 1).unwrap()).unwrap();
        assert_eq!(env.step(EAST).unwrap().obs, encode(0, 1, 4, 1).unwrap());
        let (row, col, pass_loc, dest) = decode(env.step(SOUTH).unwrap().obs).unwrap();
        assert_eq!((row, col, pass_loc), (1, 1, 4));
        if dest != 1 {
            *changed.entry(dest).or_insert(0usize) += 1;
        }
        // Only once per episode.
        let (_, _, _, later) = decode(env.step(SOUTH).unwrap().obs).unwrap();
        assert_eq!(later, dest);
    }
    let total: usize = changed.values().sum();
    let rate = total as f64 / episodes as f64;
    assert!((rate - 0.3).abs() < 0.015, "rate {rate}");
    assert_eq!(changed.keys().copied().collect::<Vec<_>>(), [0, 2, 3]);
    for &n in changed.values() {
        assert!(
            (n as f64 / total as f64 - 1.0 / 3.0).abs() < 0.03,
            "{changed:?}"
        );
    }
}

#[test]
fn a_waiting_passenger_is_never_fickle() {
    let mut env = Taxi::new(TaxiConfig {
        is_rainy: false,
        fickle_passenger: true,
    });
    env.reset(Some(9));
    for _ in 0..2000 {
        env.reset(None);
        env.set_state(encode(2, 2, 0, 1).unwrap()).unwrap();
        let (_, _, _, dest) = decode(env.step(SOUTH).unwrap().obs).unwrap();
        assert_eq!(dest, 1);
    }
}

#[test]
fn renders_after_an_action_match_gymnasium() {
    // Printed from Gymnasium 1.4.0 (render_mode="ansi") with env.s and env.lastaction set.
    assert_eq!(
        render_ansi(16, Some(PICKUP)).unwrap(),
        "+---------+\n|\x1b[35m\x1b[42mR\x1b[0m\x1b[0m: | : :G|\n| : | : : |\n| : : : : |\n| | : | : |\n|Y| : |B: |\n+---------+\n  (Pickup)\n"
    );
    assert_eq!(
        render_ansi(250, Some(EAST)).unwrap(),
        "+---------+\n|R: | : :G|\n| : | : : |\n| : :\x1b[43m \x1b[0m: : |\n| | : | : |\n|\x1b[35m\x1b[34;1mY\x1b[0m\x1b[0m| : |B: |\n+---------+\n  (East)\n"
    );
    assert_eq!(
        render_ansi(499, Some(WEST)).unwrap(),
        "+---------+\n|R: | : :G|\n| : | : : |\n| : : : : |\n| | : | : |\n|Y| : |\x1b[35mB\x1b[0m:\x1b[42m_\x1b[0m|\n+---------+\n  (West)\n"
    );
    // Gymnasium's reset(seed=0) state, then North.
    let after_north = "+---------+\n|R: | : :G|\n| : | : : |\n|\x1b[43m \x1b[0m: : : : |\n| | : | : |\n|\x1b[35mY\x1b[0m| : |\x1b[34;1mB\x1b[0m: |\n+---------+\n  (North)\n";
    let mut env = Taxi::default();
    env.reset(Some(0));
    env.set_state(encode(3, 0, 3, 2).unwrap()).unwrap();
    env.step(NORTH).unwrap();
    assert_eq!(env.render().unwrap(), after_north);
    assert!(render_ansi(500, None).is_err());
    assert!(render_ansi(0, Some(6)).is_err());
}
