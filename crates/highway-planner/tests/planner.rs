//! The planner's public behaviour: it avoids crashes a fixed policy makes, keeps to its
//! budget, repeats itself on the same scene, stops valuing at the episode's end and
//! refuses bad settings.

use env_highway::{HighwayConfig, HighwayEnv, MetaAction};
use highway_planner::{Error, Planner, PlannerConfig, steps_left};
use rl_core::Env;

const FASTER: usize = 3;
/// A scene where always FASTER crashes.
const SEED: u64 = 0;

/// Plays one highway-v0 episode from `seed`, each action from `choose`; returns the
/// actions taken and whether the episode ended in a crash.
fn episode(seed: u64, mut choose: impl FnMut(&HighwayEnv) -> usize) -> (Vec<usize>, bool) {
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(seed));
    let mut actions = Vec::new();
    loop {
        let a = choose(&env);
        actions.push(a);
        let s = env.step(a).unwrap();
        if s.terminated || s.truncated {
            return (actions, env.info().crashed);
        }
    }
}

#[test]
fn the_planner_avoids_the_crash_of_always_faster() {
    let (faster, crashed) = episode(SEED, |_| FASTER);
    assert!(crashed, "always FASTER crashes on seed {SEED}");
    assert!(faster.len() < 40);
    let mut planner = Planner::new(PlannerConfig::with_budget(50)).unwrap();
    let (actions, crashed) = episode(SEED, |env| planner.act(env));
    assert!(!crashed, "the planner crashed on seed {SEED}: {actions:?}");
    assert_eq!(actions.len(), 40, "it drives to the time limit");
    assert_eq!(planner.stats().decisions, 40);
}

#[test]
fn the_budget_is_never_exceeded_and_mostly_used() {
    for budget in [5, 7, 23, 60] {
        let config = PlannerConfig {
            check_steps: 2,
            ..PlannerConfig::with_budget(budget)
        };
        let planner = Planner::new(config).unwrap();
        let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
        env.reset(Some(3));
        for t in 0..10 {
            let plan = planner.plan(&env);
            assert!(plan.env_steps <= budget, "budget {budget}: {plan:?}");
            // An expansion costs at most 5 x (1 + 2) steps: what is left unused is less.
            assert!(plan.env_steps + 15 > budget, "budget {budget}: {plan:?}");
            if t == 0 {
                assert_eq!(plan.values.len(), env.get_available_actions().len());
            }
            if env.step(plan.action).unwrap().done() {
                break;
            }
        }
    }
    let mut planner = Planner::new(PlannerConfig::with_budget(37)).unwrap();
    episode(4, |env| planner.act(env));
    let stats = planner.stats();
    assert!(
        stats.max_env_steps <= 37 && stats.over_budget == 0,
        "{stats:?}"
    );
    assert!(stats.env_steps <= 37 * stats.decisions);
}

#[test]
fn the_same_scene_gives_the_same_actions_and_the_env_is_untouched() {
    let run = || {
        let mut planner = Planner::new(PlannerConfig::with_budget(40)).unwrap();
        episode(7, |env| planner.act(env)).0
    };
    let first = run();
    assert_eq!(first, run());
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(7));
    let before = (env.ego().position, env.time(), env.ego().speed);
    let planner = Planner::new(PlannerConfig::with_budget(40)).unwrap();
    assert_eq!(planner.plan(&env).action, first[0]);
    assert_eq!(before, (env.ego().position, env.time(), env.ego().speed));
}

#[test]
fn nothing_is_valued_beyond_the_time_limit() {
    let mut env = HighwayEnv::new(HighwayConfig::highway_v0()).unwrap();
    env.reset(Some(2));
    assert_eq!(steps_left(&env), 40);
    let slower = env.action_index(MetaAction::Slower).unwrap();
    for _ in 0..38 {
        env.step(slower).unwrap();
    }
    assert_eq!(steps_left(&env), 2);
    let planner = Planner::new(PlannerConfig::with_budget(200)).unwrap();
    let plan = planner.plan(&env);
    assert!(plan.depth <= 2, "{plan:?}");
    // Two steps of reward at most 1 each, the second discounted.
    for &(_, value) in &plan.values {
        assert!(value <= 1.0 + 0.8 + 1e-9, "{plan:?}");
    }
}

#[test]
fn bad_settings_are_refused_with_the_field_named() {
    let err = Planner::new(PlannerConfig {
        discount: 1.5,
        ..PlannerConfig::default()
    })
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::Config {
                field: "discount",
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("strictly between 0 and 1"),
        "{err}"
    );
}

/// The scenario envs: their own time limits (or none), a goal that ends an episode
/// without a crash, and the step cap of an evaluation.
mod scenarios {
    use env_highway::scenarios::any::AnyScenarioEnv;
    use highway_planner::{Plannable, Planner, PlannerConfig, UNLIMITED_STEPS};
    use rl_core::{Env, TimeLimit};

    fn env(id: &str, seed: u64) -> AnyScenarioEnv {
        AnyScenarioEnv::new(id, &serde_json::json!({}), seed).unwrap()
    }

    #[test]
    fn each_scenario_s_time_left_is_its_own_limit_or_the_cap() {
        // two-way: the registry's 15 steps; roundabout and u-turn: their durations at one
        // decision a second; merge: none.
        for (id, left) in [
            ("two-way-v0", 15),
            ("roundabout-v0", 11),
            ("u-turn-v1", 10),
            ("merge-v0", UNLIMITED_STEPS),
        ] {
            let mut e = env(id, 1);
            assert_eq!(Plannable::steps_left(&e), left, "{id}");
            e.step(1).unwrap();
            let after = if left == UNLIMITED_STEPS {
                left
            } else {
                left - 1
            };
            assert_eq!(Plannable::steps_left(&e), after, "{id}");
            let mut capped = TimeLimit::new(env(id, 1), 4);
            assert_eq!(capped.steps_left(), 4.min(left), "{id}");
            capped.step(1).unwrap();
            assert_eq!(capped.steps_left(), 3.min(left - 1), "{id}");
        }
    }

    #[test]
    fn a_copy_of_a_scenario_env_draws_what_the_env_draws() {
        // roundabout's traffic draws its route at the end of each lane from the env's
        // generator: a copy (what the planner searches on) sees the same future.
        let mut env = env("roundabout-v0", 9);
        for _ in 0..3 {
            env.step(1).unwrap();
        }
        let mut copy = env.clone();
        for t in 0..12 {
            let action = [1, 3, 4, 1][t % 4];
            let (a, b) = (env.step(action).unwrap(), copy.step(action).unwrap());
            let bits = |o: &[f32]| o.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.obs), bits(&b.obs), "step {t}");
            assert_eq!(a.reward.to_bits(), b.reward.to_bits());
            if a.terminated || a.truncated {
                break;
            }
        }
        let routes = |e: &AnyScenarioEnv| {
            e.world()
                .vehicles
                .iter()
                .map(|v| v.route.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(routes(&env), routes(&copy));
    }

    #[test]
    fn the_planner_merges_where_always_idle_crashes() {
        // merge-v0 from these seeds: IDLE runs into the merging traffic or the ramp's end.
        let planner = Planner::new(PlannerConfig::with_budget(60)).unwrap();
        for seed in [0, 1, 2] {
            let mut idle = env("merge-v0", seed);
            let idle_crashed = loop {
                let s = idle.step(1).unwrap();
                if s.terminated || s.truncated {
                    break idle.info().crashed;
                }
            };
            assert!(idle_crashed, "seed {seed}: IDLE did not crash");
            let mut planned = TimeLimit::new(env("merge-v0", seed), 100);
            let mut steps = 0;
            let crashed = loop {
                let plan = planner.plan(&planned);
                assert!(planned.available_actions().contains(&plan.action));
                assert!(plan.env_steps <= 60, "{plan:?}");
                let s = planned.step(plan.action).unwrap();
                steps += 1;
                if s.terminated || s.truncated {
                    break planned.inner().info().crashed;
                }
            };
            assert!(
                !crashed,
                "seed {seed}: the planner crashed after {steps} steps"
            );
            // Passing the end of the road ends merge-v0 before the cap.
            assert!(steps < 100, "seed {seed}");
        }
    }
}
