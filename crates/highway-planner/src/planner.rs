//! The search: a tree of action sequences on copies of the env, grown leaf by leaf
//! within a budget of env steps, each new node checked by a short safe continuation.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use env_highway::scenarios::any::AnyScenarioEnv;
use env_highway::{HighwayEnv, MetaAction};
use rl_core::{Env, EnvPolicy, Rng, TimeLimit};

use crate::config::{Expansion, PlannerConfig};
use crate::error::Result;

/// What one decision found.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The action to take.
    pub action: usize,
    /// Env steps the search took (tree edges and safety checks).
    pub env_steps: usize,
    /// Tree nodes expanded (the root included).
    pub expansions: usize,
    /// Deepest tree level reached \[policy steps\].
    pub depth: usize,
    /// Per available action at the root, in the env's order: the action and the best
    /// value found behind it.
    pub values: Vec<(usize, f64)>,
}

/// What the planner has done since it was built or its statistics were reset.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlannerStats {
    /// Decisions taken.
    pub decisions: u64,
    /// Env steps over all decisions.
    pub env_steps: u64,
    /// The most env steps one decision took.
    pub max_env_steps: u64,
    /// Tree nodes expanded over all decisions.
    pub expansions: u64,
    /// Sum over decisions of the deepest tree level reached.
    pub depth_sum: u64,
    /// Decisions that took more env steps than the budget (none, by construction).
    pub over_budget: u64,
}

impl PlannerStats {
    /// Mean env steps per decision (0 before the first).
    pub fn env_steps_per_decision(&self) -> f64 {
        self.env_steps as f64 / self.decisions.max(1) as f64
    }

    /// Mean deepest tree level per decision (0 before the first).
    pub fn mean_depth(&self) -> f64 {
        self.depth_sum as f64 / self.decisions.max(1) as f64
    }

    /// Adds another planner's statistics (of episodes played on another thread).
    pub fn merge(&mut self, other: &PlannerStats) {
        self.decisions += other.decisions;
        self.env_steps += other.env_steps;
        self.max_env_steps = self.max_env_steps.max(other.max_env_steps);
        self.expansions += other.expansions;
        self.depth_sum += other.depth_sum;
        self.over_budget += other.over_budget;
    }
}

/// What the planner needs of an env: copies that predict its future exactly (their
/// generator included, so a copy draws what the env will draw), the actions worth trying
/// and the time left.
pub trait Plannable: Env<Obs = Vec<f32>, Action = usize> + Clone {
    /// Policy steps left before the episode's time limit; [`UNLIMITED_STEPS`] where it
    /// has none (or it is farther).
    fn steps_left(&self) -> usize;
    /// The actions that change something now, in the env's order.
    fn available_actions(&self) -> Vec<usize>;
    /// The action index of a meta-action, if the env has it.
    fn meta_index(&self, meta: MetaAction) -> Option<usize>;
    /// Whether the episode just terminated is lost (the crash penalty applies): a crash,
    /// not a goal reached.
    fn lost(&self) -> bool;
}

/// The steps the planner counts on in an episode without a time limit (merge's).
pub const UNLIMITED_STEPS: usize = 1_000;

impl Plannable for HighwayEnv {
    fn steps_left(&self) -> usize {
        steps_left(self)
    }
    fn available_actions(&self) -> Vec<usize> {
        self.get_available_actions()
    }
    fn meta_index(&self, meta: MetaAction) -> Option<usize> {
        self.action_index(meta)
    }
    /// highway-v0 ends only in a crash (or off the road, where asked): every end is lost.
    fn lost(&self) -> bool {
        true
    }
}

impl Plannable for AnyScenarioEnv {
    fn steps_left(&self) -> usize {
        AnyScenarioEnv::steps_left(self, UNLIMITED_STEPS).unwrap_or(UNLIMITED_STEPS)
    }
    fn available_actions(&self) -> Vec<usize> {
        self.get_available_actions()
    }
    fn meta_index(&self, meta: MetaAction) -> Option<usize> {
        self.action_index(meta)
    }
    /// merge and exit also end at their goal: only a crash is lost.
    fn lost(&self) -> bool {
        self.info().crashed
    }
}

/// An env under a step cap: its own limit or the cap's, whichever comes first.
impl<E: Plannable> Plannable for TimeLimit<E> {
    fn steps_left(&self) -> usize {
        let capped = self
            .max_episode_steps()
            .saturating_sub(self.elapsed_steps());
        self.inner().steps_left().min(capped)
    }
    fn available_actions(&self) -> Vec<usize> {
        self.inner().available_actions()
    }
    fn meta_index(&self, meta: MetaAction) -> Option<usize> {
        self.inner().meta_index(meta)
    }
    fn lost(&self) -> bool {
        self.inner().lost()
    }
}

/// A planner for [`HighwayEnv`] and the scenario envs: searches action sequences on
/// copies of the env and takes the first action of the best one (see the crate docs).
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    stats: PlannerStats,
}

/// One node of the search tree: the scene after its action sequence.
#[derive(Debug)]
struct Node<E> {
    /// The scene, kept until the node is expanded.
    env: Option<E>,
    /// The index among the root's children of the first action of its sequence.
    branch: usize,
    /// The parent's index (the root's own is 0).
    parent: usize,
    /// Whether its children were created (then its value is theirs, not its estimate).
    expanded: bool,
    depth: usize,
    /// Discounted rewards along the sequence.
    sum: f64,
    /// The sum, then the estimated rest (see [`Planner::estimate`]).
    estimate: f64,
    /// Policy steps left in the episode after this node.
    steps_left: usize,
}

/// A leaf waiting in the frontier, ordered by priority, then by age (older first).
#[derive(Debug, PartialEq)]
struct Frontier {
    priority: f64,
    node: usize,
}

impl Eq for Frontier {}

impl Ord for Frontier {
    fn cmp(&self, other: &Self) -> Ordering {
        self.priority
            .total_cmp(&other.priority)
            .then(other.node.cmp(&self.node))
    }
}

impl PartialOrd for Frontier {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Policy steps left in `env`'s episode before its time limit.
pub fn steps_left(env: &HighwayEnv) -> usize {
    let frequency = f64::from(env.config().policy_frequency);
    let left = ((env.config().duration - env.time()) * frequency - 1e-9).ceil();
    if left > 0.0 { left as usize } else { 0 }
}

/// `1 + g + ... + g^(n-1)`.
fn geometric(g: f64, n: usize) -> f64 {
    (1.0 - g.powi(n.min(i32::MAX as usize) as i32)) / (1.0 - g)
}

impl Planner {
    /// A planner with a validated configuration.
    pub fn new(config: PlannerConfig) -> Result<Self> {
        config.validate()?;
        Ok(Planner {
            config,
            stats: PlannerStats::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The statistics so far.
    pub fn stats(&self) -> &PlannerStats {
        &self.stats
    }

    /// Forget the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = PlannerStats::default();
    }

    /// The action to take in `env`'s current scene, recorded in the statistics.
    pub fn act<E: Plannable>(&mut self, env: &E) -> usize {
        let plan = self.plan(env);
        let s = &mut self.stats;
        s.decisions += 1;
        s.env_steps += plan.env_steps as u64;
        s.max_env_steps = s.max_env_steps.max(plan.env_steps as u64);
        s.expansions += plan.expansions as u64;
        s.depth_sum += plan.depth as u64;
        if plan.env_steps > self.config.budget {
            s.over_budget += 1;
        }
        plan.action
    }

    /// The search from `env`'s current scene (the env is not touched); no statistics recorded.
    pub fn plan<E: Plannable>(&self, env: &E) -> Plan {
        let c = &self.config;
        let root_actions = env.available_actions();
        let mut search = Search {
            config: c,
            used: 0,
            nodes: vec![Node {
                env: Some(env.clone()),
                branch: usize::MAX,
                parent: 0,
                expanded: false,
                depth: 0,
                sum: 0.0,
                estimate: 0.0,
                steps_left: env.steps_left(),
            }],
            frontier: BinaryHeap::new(),
            expansions: 0,
            reserved: 0,
        };
        search.expand(0);
        while let Some(top) = search.frontier.peek() {
            let node = &search.nodes[top.node];
            let children = node.env.as_ref().map_or(0, |e| e.available_actions().len());
            if search.used + children * (1 + c.check_steps) > c.budget {
                break;
            }
            let index = top.node;
            search.frontier.pop();
            search.expand(index);
        }
        // Backed-up values: a leaf's is its estimate, an expanded node's the best of its
        // children's (children come after their parent, so one pass from the end does it).
        let mut backed = vec![f64::NEG_INFINITY; search.nodes.len()];
        let mut best = vec![f64::NEG_INFINITY; root_actions.len()];
        let mut depth = 0;
        for (i, n) in search.nodes.iter().enumerate().skip(1).rev() {
            let value = if n.expanded { backed[i] } else { n.estimate };
            backed[n.parent] = backed[n.parent].max(value);
            if n.parent == 0 {
                best[n.branch] = value;
            }
            depth = depth.max(n.depth);
        }
        let values: Vec<(usize, f64)> = root_actions.iter().copied().zip(best).collect();
        // The first of the best in the env's order (IDLE first): ties are settled the same way every time.
        let action = values
            .iter()
            .fold(None::<(usize, f64)>, |acc, &(a, v)| match acc {
                Some((_, w)) if w >= v => acc,
                _ => Some((a, v)),
            })
            .map_or_else(|| env.meta_index(MetaAction::Idle).unwrap_or(0), |b| b.0);
        Plan {
            action,
            env_steps: search.used,
            expansions: search.expansions,
            depth,
            values,
        }
    }
}

/// The state of one decision's search.
struct Search<'a, E> {
    config: &'a PlannerConfig,
    /// Env steps taken so far.
    used: usize,
    nodes: Vec<Node<E>>,
    frontier: BinaryHeap<Frontier>,
    expansions: usize,
    /// Steps held back for the siblings still to be created in the current expansion.
    reserved: usize,
}

impl<E: Plannable> Search<'_, E> {
    /// Whether one more env step fits the budget.
    fn can_step(&self) -> bool {
        self.used + self.reserved < self.config.budget
    }

    /// Steps `env` by `action`, counted: the reward, whether the episode ended lost (a
    /// crash; an action the env refuses counts as one), whether it ended otherwise.
    fn step(&mut self, env: &mut E, action: usize) -> (f64, bool, bool) {
        self.used += 1;
        match env.step(action) {
            Ok(s) if s.terminated && !env.lost() => (s.reward, false, true),
            Ok(s) => (s.reward, s.terminated, s.truncated),
            Err(_) => (0.0, true, false),
        }
    }

    /// Adds a child for every available action of node `index`, each checked, and puts
    /// the ones that can grow further into the frontier.
    fn expand(&mut self, index: usize) {
        let Some(env) = self.nodes[index].env.take() else {
            return;
        };
        self.expansions += 1;
        self.nodes[index].expanded = true;
        let (depth, sum, steps_left, branch) = {
            let n = &self.nodes[index];
            (n.depth, n.sum, n.steps_left, n.branch)
        };
        let g = self.config.discount;
        let weight = g.powi(depth as i32);
        let actions = env.available_actions();
        for (k, &action) in actions.iter().enumerate() {
            // The later siblings' own steps come before this child's safety checks.
            self.reserved = actions.len() - k - 1;
            let mut child = env.clone();
            let (reward, terminated, truncated) = self.step(&mut child, action);
            let sum = sum + weight * reward;
            let left = steps_left.saturating_sub(1);
            let terminal = terminated || truncated || left == 0;
            let estimate = if terminated {
                sum - weight * self.config.crash_penalty
            } else if terminal {
                sum
            } else {
                sum + g * weight * self.rest(&child, reward, left)
            };
            let depth = depth + 1;
            let node = self.nodes.len();
            let grows = !terminal && depth < self.config.horizon;
            self.nodes.push(Node {
                env: grows.then_some(child),
                branch: if index == 0 { k } else { branch },
                parent: index,
                expanded: false,
                depth,
                sum,
                estimate,
                steps_left: left,
            });
            if grows {
                let priority = match self.config.expansion {
                    Expansion::BestFirst => estimate,
                    Expansion::Optimistic => sum + g * weight * geometric(g, left),
                };
                self.frontier.push(Frontier { priority, node });
            }
        }
        self.reserved = 0;
    }

    /// The estimated discounted value from a node on, as seen from the node (its
    /// `reward` was the last step's): the reward held for the `left` remaining steps
    /// when a safety check survives, else the best check's rewards until its crash.
    fn rest(&mut self, env: &E, reward: f64, left: usize) -> f64 {
        let held = reward * geometric(self.config.discount, left);
        let steps = self.config.check_steps.min(left);
        if steps == 0 {
            return held;
        }
        let mut best = f64::NEG_INFINITY;
        for meta in [MetaAction::Slower, MetaAction::Idle] {
            let Some(action) = env.meta_index(meta) else {
                continue;
            };
            if !self.can_step() {
                break;
            }
            match self.check(env, action, steps) {
                None => return held,
                Some(value) => best = best.max(value),
            }
        }
        if best == f64::NEG_INFINITY {
            held
        } else {
            best
        }
    }

    /// Holds `action` for up to `steps` policy steps from `env` (as the budget allows):
    /// `None` when the ego does not crash, else the discounted rewards until the crash,
    /// less the crash penalty.
    fn check(&mut self, env: &E, action: usize, steps: usize) -> Option<f64> {
        let g = self.config.discount;
        let mut sim = env.clone();
        let mut value = 0.0;
        let mut weight = 1.0;
        for _ in 0..steps {
            if !self.can_step() {
                return None;
            }
            let (reward, terminated, truncated) = self.step(&mut sim, action);
            value += weight * reward;
            if terminated {
                return Some(value - weight * self.config.crash_penalty);
            }
            if truncated {
                return None;
            }
            weight *= g;
        }
        None
    }
}

/// A rollout plays the planner as any other policy; it reads the env, not the observation.
/// (One impl per env: a generic one would overlap rl-core's impl for every `Policy`.)
macro_rules! plays_in {
    ($($env:ty),*) => {$(
        impl EnvPolicy<$env> for Planner {
            fn act_in(&mut self, env: &$env, _obs: &Vec<f32>, _rng: &mut Rng) -> usize {
                self.act(env)
            }
        }
    )*};
}

plays_in!(
    HighwayEnv,
    AnyScenarioEnv,
    TimeLimit<HighwayEnv>,
    TimeLimit<AnyScenarioEnv>
);
