//! The shield's public behaviour: vetoes in constructed scenes, pass-through of safe
//! actions, statistics, determinism, and its effect on crash rates.

use env_highway::{CrashAndSpeed, HighwayConfig, HighwayEnv, MetaAction, RoadNetwork, Vehicle};
use rl_core::{
    Env, EnvPolicy, FnPolicy, Policy, RandomPolicy, Rng, Step, StepObserver, play_episode,
    rng_from_seed,
};
use safety_shield::{
    CONTINUATIONS, Error, SafetyShield, ShieldCheck, ShieldConfig, ShieldedPolicy,
};

/// Lane centres are 4 m apart (`StraightLane.DEFAULT_WIDTH`).
const LANE_WIDTH: f64 = 4.0;

/// A highway-fast-v0 scene: the ego `(lane, x, speed)` and IDM traffic that keeps its lane.
fn scene(ego: (usize, f64, f64), others: &[(usize, f64, f64)]) -> HighwayEnv {
    let config = HighwayConfig::highway_fast_v0();
    let net = RoadNetwork::highway(config.lanes_count);
    let y = |lane: usize| LANE_WIDTH * lane as f64;
    let mut vehicles = vec![Vehicle::new_mdp(
        &net,
        [ego.1, y(ego.0)],
        0.0,
        ego.2,
        &config.action.target_speeds,
    )];
    for &(lane, x, speed) in others {
        let mut v = Vehicle::new_idm(&net, [x, y(lane)], 0.0, speed);
        v.enable_lane_change = false;
        vehicles.push(v);
    }
    HighwayEnv::from_scene(config, vehicles).expect("a valid scene")
}

/// The ego at 25 m/s on the middle lane, a 20 m/s leader 20 m ahead (centre to
/// centre), and a car alongside on the left lane; the right lane is free.
fn crowded() -> HighwayEnv {
    scene((1, 100.0, 25.0), &[(1, 120.0, 20.0), (0, 102.0, 25.0)])
}

/// The same with the leader 40 m ahead: FASTER is safe.
fn roomy() -> HighwayEnv {
    scene((1, 100.0, 25.0), &[(1, 140.0, 20.0), (0, 102.0, 25.0)])
}

fn idx(env: &HighwayEnv, m: MetaAction) -> usize {
    env.action_index(m).expect("the default action space")
}

fn shield() -> SafetyShield {
    SafetyShield::new(ShieldConfig::default()).expect("the default config is valid")
}

/// Step a copy of `env` with `first`, then `then` for the rest of the horizon: crashed?
fn really_crashes(env: &HighwayEnv, first: usize, then: usize, horizon: usize) -> bool {
    let mut sim = env.clone();
    for k in 0..horizon {
        sim.step(if k == 0 { first } else { then }).unwrap();
        if sim.ego().crashed {
            return true;
        }
    }
    false
}

#[test]
fn faster_into_a_slow_leader_is_vetoed() {
    let env = crowded();
    let (faster, idle, slower) = (
        idx(&env, MetaAction::Faster),
        idx(&env, MetaAction::Idle),
        idx(&env, MetaAction::Slower),
    );
    let h = shield().config().horizon;
    // The premise: FASTER crashes within the horizon whatever follows it.
    assert!(really_crashes(&env, faster, idle, h));
    assert!(really_crashes(&env, faster, slower, h));
    let s = shield();
    let verdict = s.assess(&env, faster);
    assert!(!verdict.safe && verdict.margins.crashed, "{verdict:?}");
    let decision = s.decide(&env, faster);
    assert!(decision.intervened());
    // IDLE is safe (followed by SLOWER) and closest to the intent.
    assert_eq!(decision.chosen, idle, "{decision:?}");
    let chosen = decision
        .assessments
        .iter()
        .find(|a| a.action == idle)
        .unwrap();
    assert!(chosen.safe);
    assert!(!really_crashes(&env, idle, slower, h));
}

#[test]
fn lane_change_into_an_occupied_gap_is_vetoed() {
    let env = crowded();
    let left = idx(&env, MetaAction::LaneLeft);
    let idle = idx(&env, MetaAction::Idle);
    assert!(really_crashes(&env, left, idle, 3));
    let decision = shield().decide(&env, left);
    assert!(!decision.assessments[0].safe);
    assert_eq!(decision.assessments[0].action, left);
    assert_eq!(decision.chosen, idle);
}

#[test]
fn the_rule_is_existential_over_continuations() {
    // The env's own look-ahead (IDLE, then IDLE) crashes into the leader, yet IDLE is
    // safe because braking afterwards avoids the crash.
    let env = crowded();
    let idle = idx(&env, MetaAction::Idle);
    assert!(env.simulate_action(idle, 3).unwrap().crashed);
    let verdict = shield().assess(&env, idle);
    assert!(verdict.safe, "{verdict:?}");
    assert_eq!(verdict.continuation, Some(MetaAction::Slower));
    assert_eq!(verdict.rollouts, CONTINUATIONS.len());
    // With a horizon of one step nothing follows the action: the first continuation settles it.
    let one = SafetyShield::new(ShieldConfig {
        horizon: 1,
        ..ShieldConfig::default()
    })
    .unwrap();
    assert_eq!(one.assess(&env, idle).continuation, Some(MetaAction::Idle));
}

#[test]
fn the_safest_replacement_keeps_the_intent() {
    // LANE_RIGHT has the wider margin (an empty lane), but a vetoed FASTER becomes
    // IDLE: safe, and closer to the proposal.
    let env = crowded();
    let s = shield();
    let right = s.assess(&env, idx(&env, MetaAction::LaneRight));
    let idle = s.assess(&env, idx(&env, MetaAction::Idle));
    assert!(right.safe && idle.safe);
    assert!(right.margins.min_gap > idle.margins.min_gap);
    assert_eq!(
        s.decide(&env, idx(&env, MetaAction::Faster)).chosen,
        idx(&env, MetaAction::Idle)
    );
}

#[test]
fn safe_proposals_pass_unchanged() {
    let env = roomy();
    let mut s = shield();
    for m in [
        MetaAction::Faster,
        MetaAction::Idle,
        MetaAction::LaneRight,
        MetaAction::Slower,
    ] {
        let a = idx(&env, m);
        let d = s.decide(&env, a);
        assert!(!d.intervened() && d.assessments.len() == 1, "{m:?}: {d:?}");
        assert_eq!(s.act(&env, a), a);
    }
    assert_eq!(s.stats().decisions, 4);
    assert_eq!(s.stats().interventions, 0);
    assert_eq!(s.stats().intervention_rate(), 0.0);
}

#[test]
fn statistics_count_decisions_interventions_and_vetoes() {
    let (crowded, roomy) = (crowded(), roomy());
    let mut s = shield();
    let faster = idx(&crowded, MetaAction::Faster);
    let left = idx(&crowded, MetaAction::LaneLeft);
    let right = idx(&crowded, MetaAction::LaneRight);
    assert_ne!(s.act(&crowded, faster), faster);
    assert_ne!(s.act(&crowded, left), left);
    assert_ne!(s.act(&crowded, faster), faster);
    assert_eq!(s.act(&crowded, right), right);
    assert_eq!(s.act(&roomy, faster), faster);
    let st = s.stats();
    assert_eq!(st.decisions, 5);
    assert_eq!(st.interventions, 3);
    assert_eq!(st.unsafe_kept, 0);
    assert_eq!(st.vetoes_of(faster), 2);
    assert_eq!(st.vetoes_of(left), 1);
    assert_eq!(st.vetoes_of(right), 0);
    assert!((st.intervention_rate() - 0.6).abs() < 1e-12);
    assert!(st.rollouts >= 5);
    s.reset_stats();
    assert_eq!(s.stats().decisions, 0);
}

#[test]
fn an_action_outside_the_space_is_replaced_not_a_panic() {
    let env = roomy();
    let mut s = shield();
    let chosen = s.act(&env, 7);
    assert!(env.meta_action(chosen).is_some());
    assert_eq!(chosen, idx(&env, MetaAction::Idle));
    assert_eq!(s.stats().vetoes_of(7), 1);
}

#[test]
fn the_pre_check_skips_rollouts_only_on_an_empty_neighbourhood() {
    let config = ShieldConfig {
        check: ShieldCheck::PreCheckThenRollout,
        ..ShieldConfig::default()
    };
    let pre = SafetyShield::new(config).unwrap();
    let alone = scene((1, 100.0, 25.0), &[(1, 400.0, 20.0)]);
    let faster = idx(&alone, MetaAction::Faster);
    let v = pre.assess(&alone, faster);
    assert!(v.safe && v.rollouts == 0 && v.continuation.is_none());
    // 50 m behind a faster leader is out of reach; behind a much slower one it is not.
    let config = ShieldConfig {
        check: ShieldCheck::PreCheckThenRollout,
        ..ShieldConfig::default()
    };
    let away = scene((1, 100.0, 25.0), &[(1, 150.0, 30.0)]);
    let closing = scene((1, 100.0, 25.0), &[(1, 150.0, 10.0)]);
    assert!(safety_shield::clearly_safe(
        &away,
        MetaAction::Idle,
        &config
    ));
    assert!(!safety_shield::clearly_safe(
        &closing,
        MetaAction::Idle,
        &config
    ));
    assert!(
        pre.assess(&closing, idx(&closing, MetaAction::Idle))
            .rollouts
            > 0
    );
    // Near traffic the rollouts decide, with the same verdicts as without the pre-check.
    let env = crowded();
    let full = shield();
    for a in 0..5 {
        let (p, f) = (pre.assess(&env, a), full.assess(&env, a));
        assert!(p.rollouts > 0);
        assert_eq!(p, f);
    }
}

#[test]
fn a_bad_config_is_an_error_naming_the_field() {
    let err = SafetyShield::new(ShieldConfig {
        min_gap: -3.0,
        ..ShieldConfig::default()
    })
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::Config {
                field: "min_gap",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn shielded_policy_checks_the_inner_policy() {
    let env = crowded();
    let faster = idx(&env, MetaAction::Faster);
    let inner = FnPolicy(move |_: &Vec<f32>| faster);
    let mut policy = ShieldedPolicy::new(inner, shield());
    let mut rng = rng_from_seed(0);
    let mut obs_env = env.clone();
    let obs = obs_env.observe();
    assert_eq!(
        policy.act_in(&env, &obs, &mut rng),
        idx(&env, MetaAction::Idle)
    );
    assert_eq!(policy.shield.stats().interventions, 1);
}

fn short_fast_env(duration: f64) -> HighwayEnv {
    let config = HighwayConfig {
        duration,
        ..HighwayConfig::highway_fast_v0()
    };
    HighwayEnv::new(config).unwrap()
}

/// Every action taken, over all the episodes it hears.
#[derive(Debug, Default)]
struct Taken(Vec<usize>);

impl StepObserver<HighwayEnv> for Taken {
    type Record = ();
    fn start(&mut self, _env: &HighwayEnv) {}
    fn after_step(&mut self, _: &mut (), _: &HighwayEnv, action: &usize, _: &Step<Vec<f32>>) {
        self.0.push(*action);
    }
}

/// Whether each episode from seeds `0..episodes` crashed, `policy`'s generator seeded
/// `1000 + seed`; what `observer` heard.
fn crashes<P: EnvPolicy<HighwayEnv>>(
    env: &mut HighwayEnv,
    policy: &mut P,
    episodes: u64,
    mut observer: impl StepObserver<HighwayEnv>,
) -> usize {
    let mut crashed = 0;
    for seed in 0..episodes {
        let mut rng: Rng = rng_from_seed(1000 + seed);
        let obs = env.reset(Some(seed));
        let both = (CrashAndSpeed, &mut observer);
        let run = play_episode(env, policy, obs, &mut rng, usize::MAX, both).unwrap();
        crashed += run.record.0.crashed as usize;
    }
    crashed
}

/// Shielded random policy on seeds `0..episodes`: (crashes, chosen actions, shield).
fn shielded_random(episodes: u64, duration: f64) -> (usize, Vec<usize>, SafetyShield) {
    let mut env = short_fast_env(duration);
    let mut policy = ShieldedPolicy::new(RandomPolicy::new(*env.action_space()), shield());
    let mut taken = Taken::default();
    let crashed = crashes(&mut env, &mut policy, episodes, &mut taken);
    (crashed, taken.0, policy.shield)
}

#[test]
fn same_seed_same_interventions() {
    let (c1, a1, s1) = shielded_random(3, 10.0);
    let (c2, a2, s2) = shielded_random(3, 10.0);
    assert_eq!(c1, c2);
    assert_eq!(a1, a2);
    assert_eq!(s1.stats(), s2.stats());
    assert!(s1.stats().decisions as usize == a1.len());
}

#[test]
fn the_shield_lowers_the_random_policys_crash_rate() {
    const EPISODES: u64 = 20;
    const DURATION: f64 = 15.0; // [s]
    let mut env = short_fast_env(DURATION);
    let mut random = RandomPolicy::new(*env.action_space());
    let plain = crashes(&mut env, &mut random, EPISODES, ());
    let (shielded, _, s) = shielded_random(EPISODES, DURATION);
    println!(
        "random: {plain}/{EPISODES} crashes; shielded random: {shielded}/{EPISODES} \
         ({:.1}% of decisions changed)",
        100.0 * s.stats().intervention_rate()
    );
    assert!(s.stats().interventions > 0);
    assert!(shielded + 8 <= plain, "random {plain}, shielded {shielded}");
}

/// Every highway golden scene with the default action space, as an env.
fn golden_scenes() -> Vec<(String, HighwayEnv, Vec<usize>)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/golden");
    let mut out = Vec::new();
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for path in paths {
        let text = std::fs::read_to_string(&path).unwrap();
        let Ok(doc) = serde_json::from_str::<serde_json::Value>(&text) else {
            continue;
        };
        if !env_highway::golden::recognises(&doc) {
            continue;
        }
        let config = env_highway::golden::config_of(&doc).unwrap();
        if config.action != HighwayConfig::highway_v0().action {
            continue;
        }
        let net = RoadNetwork::highway(config.lanes_count);
        let vehicles = env_highway::scene::vehicles_from_json(&doc["vehicles"], &net).unwrap();
        let actions = doc["steps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["action"].as_u64().unwrap() as usize)
            .collect();
        let env = HighwayEnv::from_scene(config, vehicles).unwrap();
        out.push((path.display().to_string(), env, actions));
    }
    out
}

#[test]
fn verdicts_on_the_golden_scenes_match_what_really_happens() {
    // Along each recorded episode, an action judged safe with continuation `c` really
    // does not crash when stepped with `c` after it, and a vetoed proposal is replaced
    // by an action judged safe whenever one exists.
    let s = shield();
    let h = s.config().horizon;
    let mut checked = 0;
    for (name, mut env, actions) in golden_scenes() {
        for &recorded in &actions {
            for a in env.get_available_actions() {
                let v = s.assess(&env, a);
                if let (true, Some(c)) = (v.safe, v.continuation) {
                    let c = env.action_index(c).unwrap();
                    assert!(!really_crashes(&env, a, c, h), "{name}: action {a}");
                    checked += 1;
                }
            }
            let d = s.decide(&env, recorded);
            if d.assessments.iter().any(|a| a.safe) {
                assert!(d.assessments.iter().any(|a| a.safe && a.action == d.chosen));
            }
            let step = env.step(recorded).unwrap();
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    assert!(checked >= 20, "only {checked} verdicts checked");
}

#[test]
fn a_crash_under_the_shield_follows_a_decision_with_no_safe_action() {
    // The first step of a rollout is the real step, so an action judged safe never
    // crashes during its own step.
    let mut env = short_fast_env(30.0);
    let mut random = RandomPolicy::new(*env.action_space());
    let s = shield();
    let mut crashes = 0;
    const EPISODES: u64 = 100;
    for seed in 0..EPISODES {
        let mut rng = rng_from_seed(seed);
        let mut obs = env.reset(Some(seed));
        loop {
            let d = s.decide(&env, random.act(&obs, &mut rng));
            let chosen_safe = d.assessments.iter().any(|a| a.safe && a.action == d.chosen);
            let step = env.step(d.chosen).unwrap();
            if env.ego().crashed {
                crashes += 1;
                assert!(!chosen_safe, "seed {seed}: {d:?}");
            }
            if step.terminated || step.truncated {
                break;
            }
            obs = step.obs;
        }
    }
    println!("{crashes} crashes in {EPISODES} shielded episodes");
    // The seeds include crashes, so the check above did run.
    assert!(crashes > 0);
}
