//! The planner as a teacher: imitation with data aggregation (DAgger, Ross, Gordon and
//! Bagnell 2011) of [`highway_planner::Planner`] by a Q-network that sees only the
//! observation.
//!
//! Round 0 lets the planner drive and records what it saw; every later round lets the
//! network drive (the planner takes over a step with probability `teacher_share^round`),
//! and the planner labels every state the network visits. Each label is the planner's
//! value of every action ([`highway_planner::Plan::values`]; an action the env does not
//! offer, such as LANE_LEFT in the leftmost lane, does what IDLE does and gets IDLE's
//! value), or only its chosen action; after each round the network is fitted to all the
//! labels so far ([`agent_dqn::Supervised`]), then validated greedily, and the best
//! validated network is kept.
//!
//! The planner knows the scene's exact future, so it drives at 30 m/s through gaps that
//! only exact prediction makes safe; a network that imitates it a step late crashes. So
//! the teacher keeps margins: it takes the best-valued action among those after which a
//! safety shield with wider margins than the default finds a safe continuation
//! ([`safety_shield::SafetyShield::assess`]), and the value labels of the other actions are
//! lowered by a penalty. `docs/reproduction.md` has the measurements behind this.
//!
//! Episodes of a round are played on every thread at once, each from its own reset seed
//! and generator, with the network fixed for the round, so the result does not depend on
//! the number of threads.

use std::time::Instant;

use agent_dqn::{DqnConfig, GreedyPolicy, QNetwork, Supervised, Targets};
use anyhow::{Result, bail};
use env_highway::{CrashAndSpeed, Driving, HighwayConfig, HighwayEnv, MetaAction};
use highway_planner::{Planner, PlannerConfig};
use rand::RngExt;
use rl_core::{Env, EnvPolicy, Episode, Policy, Rng, play_episode, rng_from_seed};
use safety_shield::{SafetyShield, ShieldConfig};
use serde::{Deserialize, Serialize};

use crate::rollout::{Measures, play};
use crate::seeds::{self, TrainSeeds};
use crate::train::{Best, EpisodeRecord};

/// How a run imitates the planner: the run's DQN config gives the network (layers,
/// dueling, initialisation) and the batch size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Imitation {
    /// Rounds of collection and fitting; each collects about `steps / rounds` labels.
    pub rounds: usize,
    /// The planner's budget per label \[env steps\] (`PlannerConfig::with_budget`).
    pub teacher_budget: usize,
    /// The planner drives a step of round `k` with probability `teacher_share^k`.
    pub teacher_share: f64,
    /// Gradient steps after each round.
    pub updates_per_round: usize,
    /// Adam's learning rate.
    pub learning_rate: f32,
    /// What the network learns from the planner.
    pub labels: Labels,
    /// The margins the teacher keeps: among the actions after which the safety shield's
    /// look-ahead keeps at least this bumper gap \[m\] ...
    pub margin_gap: f64,
    /// ... and this time-to-collision \[s\], it takes the one the planner values most
    /// (any action, when none keeps them).
    pub margin_ttc: f64,
    /// Each action that breaks the margins has its value label lowered by this much, so
    /// the network learns to keep them too.
    pub unsafe_penalty: f64,
}

/// What the network is fitted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Labels {
    /// The planner's value of every action (mean squared error).
    Values,
    /// The planner's action (cross-entropy).
    Actions,
}

/// The settings of one imitation run.
#[derive(Debug, Clone)]
pub struct ImitationPlan {
    /// Rounds of collection and fitting (round 0: the planner drives).
    pub rounds: usize,
    /// Episodes played per round.
    pub episodes_per_round: usize,
    /// The teacher.
    pub teacher: PlannerConfig,
    /// What the network learns from each label.
    pub labels: Labels,
    /// The planner drives a step of round `k` with probability `teacher_share^k`.
    pub teacher_share: f64,
    /// Gradient steps after each round.
    pub updates_per_round: usize,
    /// Labels per gradient step.
    pub batch_size: usize,
    /// Adam's learning rate.
    pub learning_rate: f32,
    /// Greedy validation episodes after each round.
    pub validation_episodes: usize,
    /// Margins the teacher keeps: it takes the best of the actions a shield with these
    /// settings judges safe (all, when none is), and each unsafe action's value label is
    /// lowered by `unsafe_penalty`.
    pub margins: Option<ShieldConfig>,
    /// See `margins`.
    pub unsafe_penalty: f64,
}

impl ImitationPlan {
    /// The plan of a run's [`Imitation`] settings for about `labels` labels in all, with
    /// `dqn`'s batch size; each round plays `labels / rounds / 40` episodes (rounded up:
    /// an episode of highway-v0 has at most 40 steps).
    pub fn new(im: &Imitation, dqn: &DqnConfig, labels: u64) -> Result<Self> {
        if im.rounds == 0 {
            bail!("an imitation run needs at least one round");
        }
        let teacher = PlannerConfig::with_budget(im.teacher_budget);
        teacher.validate()?;
        if !(im.unsafe_penalty.is_finite() && im.unsafe_penalty >= 0.0) {
            bail!(
                "imitation unsafe_penalty = {}: allowed: a finite number >= 0",
                im.unsafe_penalty
            );
        }
        if !(0.0..=1.0).contains(&im.teacher_share) {
            bail!(
                "imitation teacher_share = {}: allowed: a probability in [0, 1]",
                im.teacher_share
            );
        }
        if !(im.learning_rate.is_finite() && im.learning_rate > 0.0) {
            bail!(
                "imitation learning_rate = {}: allowed: a finite number > 0",
                im.learning_rate
            );
        }
        ShieldConfig {
            min_gap: im.margin_gap,
            min_ttc: im.margin_ttc,
            ..ShieldConfig::default()
        }
        .validate()?;
        let per_round = labels.div_ceil(im.rounds as u64);
        Ok(ImitationPlan {
            rounds: im.rounds,
            episodes_per_round: per_round.div_ceil(EPISODE_STEPS).max(1) as usize,
            teacher,
            labels: im.labels,
            teacher_share: im.teacher_share,
            updates_per_round: im.updates_per_round,
            batch_size: dqn.batch_size,
            learning_rate: im.learning_rate,
            validation_episodes: ROUND_VALIDATION_EPISODES,
            margins: Some(ShieldConfig {
                min_gap: im.margin_gap,
                min_ttc: im.margin_ttc,
                ..ShieldConfig::default()
            }),
            unsafe_penalty: im.unsafe_penalty,
        })
    }
}

/// Greedy validation episodes after each round: the network alone plays them in
/// well under a second, so there are more than a DQN run's validations have.
pub const ROUND_VALIDATION_EPISODES: usize = 100;

/// Policy steps of a highway-v0 episode (40 s at 1 Hz), for sizing rounds.
const EPISODE_STEPS: u64 = 40;

/// What one imitation run produced.
#[derive(Debug)]
pub struct Imitated {
    /// The best validated network.
    pub best: Best,
    /// The network after the last round.
    pub last: QNetwork,
    /// Every collected episode (its step is the labels gathered so far at its end).
    pub episodes: Vec<EpisodeRecord>,
    /// Every validation: (labels so far, mean greedy return).
    pub validations: Vec<(u64, f64)>,
    /// Labels gathered (one per env step of collection).
    pub labels: u64,
    /// Wall time \[s\].
    pub seconds: f64,
    /// Of it, in collection (planner and env) \[s\].
    pub collect_seconds: f64,
}

/// The labelled states so far.
#[derive(Debug, Default)]
struct Dataset {
    obs: Vec<f32>,
    values: Vec<f32>,
    actions: Vec<usize>,
}

/// One episode's labels and outcome.
struct Collected {
    data: Dataset,
    outcome: Episode<Driving>,
}

/// The planner's values as a full row over the env's actions, unavailable ones at IDLE's value.
fn value_row(env: &HighwayEnv, values: &[(usize, f64)], n: usize) -> Vec<f32> {
    let idle = env
        .action_index(MetaAction::Idle)
        .and_then(|i| values.iter().find(|(a, _)| *a == i))
        .map_or(0.0, |&(_, v)| v);
    let mut row = vec![idle as f32; n];
    for &(a, v) in values {
        row[a] = v as f32;
    }
    row
}

/// The planner with the margins it keeps.
struct Teacher {
    planner: Planner,
    shield: Option<SafetyShield>,
    unsafe_penalty: f64,
}

impl Teacher {
    /// The teacher's action in `env`'s scene and its value of every available action:
    /// the planner's, or, with margins, the best-valued action that keeps them, the
    /// others' values lowered by the penalty (unchanged when no action keeps them).
    fn label(&self, env: &HighwayEnv) -> (usize, Vec<(usize, f64)>) {
        let mut plan = self.planner.plan(env);
        let mut action = plan.action;
        if let Some(shield) = &self.shield {
            let safe: Vec<bool> = plan
                .values
                .iter()
                .map(|&(a, _)| shield.assess(env, a).safe)
                .collect();
            if safe.iter().any(|&s| s) {
                let mut best = f64::NEG_INFINITY;
                for (&(a, v), &ok) in plan.values.iter().zip(&safe) {
                    if ok && v > best {
                        best = v;
                        action = a;
                    }
                }
                for ((_, v), ok) in plan.values.iter_mut().zip(safe) {
                    if !ok {
                        *v -= self.unsafe_penalty;
                    }
                }
            }
        }
        (action, plan.values)
    }
}

/// The policy of a collection episode: the teacher labels every state; the network
/// drives, or the teacher with probability `teacher_drives` (always without a network).
struct Collector<'a> {
    teacher: &'a Teacher,
    network: Option<GreedyPolicy>,
    teacher_drives: f64,
    data: Dataset,
}

impl EnvPolicy<HighwayEnv> for Collector<'_> {
    fn act_in(&mut self, env: &HighwayEnv, obs: &Vec<f32>, rng: &mut Rng) -> usize {
        let (teacher, values) = self.teacher.label(env);
        self.data.obs.extend_from_slice(obs);
        self.data
            .values
            .extend(value_row(env, &values, env.action_space().n));
        self.data.actions.push(teacher);
        match &mut self.network {
            Some(net) if !rng.random_bool(self.teacher_drives) => net.act(obs, rng),
            _ => teacher,
        }
    }
}

/// Imitates the planner with a network starting from `network`, on `env_config`; after
/// each round's validation, calls `on_round(round, labels so far, validation, seconds)`, whose error stops it.
pub fn imitate(
    network: QNetwork,
    env_config: &HighwayConfig,
    plan: &ImitationPlan,
    seed: u64,
    threads: usize,
    mut on_round: impl FnMut(usize, usize, &Measures, f64) -> Result<()>,
) -> Result<Imitated> {
    let started = Instant::now();
    let train_seeds = TrainSeeds::highway(seed);
    let teacher = Teacher {
        planner: Planner::new(plan.teacher)?,
        shield: plan.margins.map(SafetyShield::new).transpose()?,
        unsafe_penalty: plan.unsafe_penalty,
    };
    let probe = HighwayEnv::new(env_config.clone())?;
    let env_dim: usize = probe.observation_space().shape().iter().product();
    let env_actions = probe.action_space().n;
    let shape = network.shape();
    if (shape.obs_dim, shape.n_actions) != (env_dim, env_actions) {
        bail!(
            "the network takes {} inputs and gives {} action values, but the env has \
             observations of {env_dim} values and {env_actions} actions",
            shape.obs_dim,
            shape.n_actions
        );
    }
    let mut fit = Supervised::new(network, plan.learning_rate, Some(10.0))?;
    let dim = fit.network().shape().obs_dim;
    let n = fit.network().shape().n_actions;
    let mut data = Dataset::default();
    let mut episodes = Vec::new();
    let mut validations = Vec::new();
    let mut best: Option<Best> = None;
    let mut rng = rng_from_seed(train_seeds.generator);
    let mut collect_seconds = 0.0;
    let mut episode_index = 0u64;

    for round in 0..plan.rounds {
        let t0 = Instant::now();
        let driver = (round > 0).then(|| fit.network().clone());
        let teacher_drives = plan.teacher_share.powi(round as i32);
        let first = episode_index;
        let collected = super::parallel::map_on_threads(plan.episodes_per_round, threads, |k| {
            let mut env = HighwayEnv::new(env_config.clone())?;
            let e = first + k as u64;
            let mut collector = Collector {
                teacher: &teacher,
                network: driver.clone().map(GreedyPolicy::new),
                teacher_drives,
                data: Dataset::default(),
            };
            let mut rng = rng_from_seed(train_seeds.episode_generator(e));
            let obs = env.reset(Some(train_seeds.episode(e)));
            let outcome = play_episode(
                &mut env,
                &mut collector,
                obs,
                &mut rng,
                usize::MAX,
                CrashAndSpeed,
            )?;
            Ok(Collected {
                data: collector.data,
                outcome,
            })
        })?;
        episode_index += plan.episodes_per_round as u64;
        collect_seconds += t0.elapsed().as_secs_f64();
        for c in collected {
            data.obs.extend(c.data.obs);
            data.values.extend(c.data.values);
            data.actions.extend(c.data.actions);
            episodes.push(EpisodeRecord {
                step: data.actions.len() as u64,
                ret: c.outcome.episode_return,
                crashed: c.outcome.record.crashed,
                length: c.outcome.length as u64,
            });
        }

        // Fit on every label so far.
        let rows = data.actions.len();
        let batch = plan.batch_size.min(rows);
        let (mut obs, mut values, mut actions) = (
            Vec::with_capacity(batch * dim),
            Vec::with_capacity(batch * n),
            Vec::with_capacity(batch),
        );
        for _ in 0..plan.updates_per_round {
            obs.clear();
            values.clear();
            actions.clear();
            for _ in 0..batch {
                let i = rng.random_range(0..rows);
                obs.extend_from_slice(&data.obs[i * dim..(i + 1) * dim]);
                values.extend_from_slice(&data.values[i * n..(i + 1) * n]);
                actions.push(data.actions[i]);
            }
            let targets = match plan.labels {
                Labels::Values => Targets::Values(&values),
                Labels::Actions => Targets::Actions(&actions),
            };
            fit.fit(&obs, batch, targets)?;
        }

        // Validate.
        let mut env = HighwayEnv::new(env_config.clone())?;
        let mut greedy = GreedyPolicy::new(fit.network().clone());
        let first_seed = seeds::highway_validation(seed);
        let outcomes = play(
            &mut env,
            &mut greedy,
            plan.validation_episodes,
            first_seed,
            &mut rng_from_seed(first_seed),
            CrashAndSpeed,
        )?;
        let m = Measures::of(&outcomes);
        validations.push((rows as u64, m.mean_return));
        if best.as_ref().is_none_or(|b| m.mean_return > b.score) {
            best = Some(Best {
                step: rows as u64,
                score: m.mean_return,
                network: fit.network().clone(),
            });
        }
        on_round(round, rows, &m, started.elapsed().as_secs_f64())?;
    }
    let Some(best) = best else {
        bail!("an imitation run needs at least one round");
    };
    Ok(Imitated {
        best,
        last: fit.into_network(),
        episodes,
        validations,
        labels: data.actions.len() as u64,
        seconds: started.elapsed().as_secs_f64(),
        collect_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use agent_dqn::{Init, NetworkShape};

    fn tiny() -> (QNetwork, HighwayConfig, ImitationPlan) {
        let config = HighwayConfig::highway_fast_v0();
        let shape = NetworkShape {
            obs_dim: 25,
            n_actions: 5,
            hidden_layers: vec![16],
            dueling: true,
        };
        let net = QNetwork::new(shape, Init::GlorotUniform, &mut rng_from_seed(3)).unwrap();
        let plan = ImitationPlan {
            rounds: 2,
            episodes_per_round: 3,
            teacher: PlannerConfig::with_budget(10),
            labels: Labels::Values,
            teacher_share: 0.5,
            updates_per_round: 5,
            batch_size: 8,
            learning_rate: 1e-3,
            validation_episodes: 2,
            margins: Some(ShieldConfig::default()),
            unsafe_penalty: 1.0,
        };
        (net, config, plan)
    }

    #[test]
    fn the_result_does_not_depend_on_the_threads_and_every_step_is_a_label() {
        let (net, config, plan) = tiny();
        let mut rounds = Vec::new();
        let one = imitate(net.clone(), &config, &plan, 7, 1, |r, _, _, _| {
            rounds.push(r);
            Ok(())
        })
        .unwrap();
        assert_eq!(rounds, vec![0, 1]);
        let two = imitate(net.clone(), &config, &plan, 7, 2, |_, _, _, _| Ok(())).unwrap();
        assert_eq!(one.last.params(), two.last.params());
        assert_eq!(one.validations, two.validations);
        assert_eq!(one.episodes.len(), 6);
        let steps: u64 = one.episodes.iter().map(|e| e.length).sum();
        assert_eq!(one.labels, steps);
        assert_eq!(one.episodes.last().unwrap().step, steps);
        assert_ne!(one.last.params(), net.params(), "the network was fitted");
        let other = imitate(net, &config, &plan, 8, 2, |_, _, _, _| Ok(())).unwrap();
        assert_ne!(
            one.last.params(),
            other.last.params(),
            "another seed, other scenes"
        );
    }

    #[test]
    fn unavailable_actions_get_idles_value() {
        let mut env = HighwayEnv::new(HighwayConfig::highway_fast_v0()).unwrap();
        env.reset(Some(0));
        let idle = env.action_index(MetaAction::Idle).unwrap();
        let row = value_row(&env, &[(idle, 2.5), (3, 4.0)], 5);
        assert_eq!(row[idle], 2.5);
        assert_eq!(row[3], 4.0);
        assert_eq!(row.iter().filter(|&&v| v == 2.5).count(), 4);
    }

    #[test]
    fn a_plan_of_no_rounds_is_refused() {
        let im = Imitation {
            rounds: 0,
            teacher_budget: 50,
            teacher_share: 0.5,
            updates_per_round: 1,
            learning_rate: 1e-3,
            labels: Labels::Values,
            margin_gap: 2.0,
            margin_ttc: 1.0,
            unsafe_penalty: 1.0,
        };
        let dqn = DqnConfig::highway_recommended();
        assert!(ImitationPlan::new(&im, &dqn, 1000).is_err());
        let plan = ImitationPlan::new(&Imitation { rounds: 4, ..im }, &dqn, 1000).unwrap();
        assert_eq!(
            plan.episodes_per_round, 7,
            "250 labels a round, 40 steps an episode"
        );
        let bad = Imitation {
            rounds: 4,
            teacher_budget: 1,
            ..im
        };
        let err = ImitationPlan::new(&bad, &dqn, 1000)
            .unwrap_err()
            .to_string();
        assert!(err.contains("budget"), "{err}");
    }
}
