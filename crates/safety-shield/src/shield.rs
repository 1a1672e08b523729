//! The shield: look-ahead rollouts on a copy of the env, the safety rule and the fallback ranking.

use std::cmp::Ordering;

use env_highway::vehicle::LENGTH;
use env_highway::{HighwayEnv, LaneIndex, MetaAction};
use rl_core::Env;

use crate::config::{ShieldCheck, ShieldConfig};
use crate::error::Result;

/// The continuations tried after the assessed action, in this order: an action is
/// safe when one of them, held for the rest of the horizon, keeps the ego safe.
pub const CONTINUATIONS: [MetaAction; 2] = [MetaAction::Idle, MetaAction::Slower];

/// The replacements for a vetoed action, most preferred first: keep the lane and the
/// speed, then brake, then change lanes (right first, as the reward favours the right
/// lanes), and speeding up last.
pub const FALLBACK_ORDER: [MetaAction; 5] = [
    MetaAction::Idle,
    MetaAction::Slower,
    MetaAction::LaneRight,
    MetaAction::LaneLeft,
    MetaAction::Faster,
];

/// How close the ego came to the other vehicles during one look-ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// The ego crashed within the horizon.
    pub crashed: bool,
    /// Smallest bumper-to-bumper gap \[m\] to the vehicle ahead or behind on the ego's
    /// lane or target lane, over the ends of the policy steps (infinite when alone).
    pub min_gap: f64,
    /// Smallest time-to-collision \[s\] to those vehicles (infinite when none closes in).
    pub min_ttc: f64,
}

impl Margins {
    const CLEAR: Margins = Margins {
        crashed: false,
        min_gap: f64::INFINITY,
        min_ttc: f64::INFINITY,
    };
    const CRASHED: Margins = Margins {
        crashed: true,
        min_gap: f64::NEG_INFINITY,
        min_ttc: 0.0,
    };

    fn merge(&mut self, other: Margins) {
        self.crashed |= other.crashed;
        self.min_gap = self.min_gap.min(other.min_gap);
        self.min_ttc = self.min_ttc.min(other.min_ttc);
    }

    /// Margins `a` better than `b`: no crash first, then the larger gap, then the larger TTC.
    fn cmp_better(a: &Margins, b: &Margins) -> Ordering {
        b.crashed
            .cmp(&a.crashed)
            .then(a.min_gap.total_cmp(&b.min_gap))
            .then(a.min_ttc.total_cmp(&b.min_ttc))
    }
}

/// The verdict on one action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// The action index.
    pub action: usize,
    /// Whether the action is safe under the shield's rule.
    pub safe: bool,
    /// The margins of the first safe continuation, or of the best one when none is
    /// safe; [`Margins`] of an empty road when the pre-check passed the action.
    pub margins: Margins,
    /// The continuation the margins come from (`None` when the pre-check decided,
    /// or the action is not in the env's action space).
    pub continuation: Option<MetaAction>,
    /// Look-ahead rollouts run for this verdict.
    pub rollouts: usize,
}

/// What the shield decided for one proposed action.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The action the policy proposed.
    pub proposed: usize,
    /// The action to take.
    pub chosen: usize,
    /// The verdict on the proposed action, then on every other candidate assessed
    /// (only when the proposal was unsafe), in the order they were assessed.
    pub assessments: Vec<Assessment>,
}

impl Decision {
    /// Whether the shield replaced the proposed action.
    pub fn intervened(&self) -> bool {
        self.chosen != self.proposed
    }
}

/// What the shield has done since it was built or its statistics were reset.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ShieldStats {
    /// Decisions taken ([`SafetyShield::act`] calls).
    pub decisions: u64,
    /// Decisions where the proposed action was replaced.
    pub interventions: u64,
    /// Decisions where the proposed action was unsafe but no candidate was better, so it was kept.
    pub unsafe_kept: u64,
    /// Per proposed action index, how often it was replaced (grown on demand).
    pub vetoes: Vec<u64>,
    /// Look-ahead rollouts run.
    pub rollouts: u64,
    /// Assessments the pre-check settled without rollouts.
    pub prechecks_passed: u64,
}

impl ShieldStats {
    /// Interventions over decisions (0 before the first decision).
    pub fn intervention_rate(&self) -> f64 {
        if self.decisions == 0 {
            0.0
        } else {
            self.interventions as f64 / self.decisions as f64
        }
    }

    /// How often action `action` was replaced.
    pub fn vetoes_of(&self, action: usize) -> u64 {
        self.vetoes.get(action).copied().unwrap_or(0)
    }
}

/// A safety shield for [`HighwayEnv`]: vetoes actions whose look-ahead is unsafe and
/// replaces them with the safest available one (see the crate docs for the rule).
#[derive(Debug, Clone)]
pub struct SafetyShield {
    config: ShieldConfig,
    stats: ShieldStats,
}

impl SafetyShield {
    /// A shield with a validated configuration.
    pub fn new(config: ShieldConfig) -> Result<Self> {
        config.validate()?;
        Ok(SafetyShield {
            config,
            stats: ShieldStats::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ShieldConfig {
        &self.config
    }

    /// The statistics so far.
    pub fn stats(&self) -> &ShieldStats {
        &self.stats
    }

    /// Forget the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = ShieldStats::default();
    }

    /// The action to take instead of `proposed` in the current scene, recorded in the
    /// statistics. A proposal outside the env's action space is replaced too.
    pub fn act(&mut self, env: &HighwayEnv, proposed: usize) -> usize {
        let decision = self.decide(env, proposed);
        let s = &mut self.stats;
        s.decisions += 1;
        for a in &decision.assessments {
            s.rollouts += a.rollouts as u64;
            if a.safe && a.continuation.is_none() {
                s.prechecks_passed += 1;
            }
        }
        if decision.intervened() {
            s.interventions += 1;
            if s.vetoes.len() <= proposed {
                s.vetoes.resize(proposed + 1, 0);
            }
            s.vetoes[proposed] += 1;
        } else if !decision.assessments[0].safe {
            s.unsafe_kept += 1;
        }
        decision.chosen
    }

    /// The decision for `proposed`, with every verdict behind it; no statistics recorded.
    ///
    /// A safe proposal passes unchanged. Otherwise every available action
    /// ([`HighwayEnv::get_available_actions`]) is assessed and the best one taken: safe
    /// actions first, and among them the one closest to the proposal's intent
    /// ([`FALLBACK_ORDER`]); when none is safe, no crash first, then the largest
    /// minimum gap, then the largest minimum TTC, then the intent. Remaining ties go
    /// to the smaller action index.
    pub fn decide(&self, env: &HighwayEnv, proposed: usize) -> Decision {
        let first = self.assess(env, proposed);
        if first.safe {
            return Decision {
                proposed,
                chosen: proposed,
                assessments: vec![first],
            };
        }
        let mut assessments = vec![first];
        for a in env.get_available_actions() {
            if a != proposed {
                assessments.push(self.assess(env, a));
            }
        }
        let intent = |a: usize| -> usize {
            if a == proposed {
                return 0;
            }
            env.meta_action(a)
                .and_then(|m| FALLBACK_ORDER.iter().position(|&f| f == m))
                .map_or(FALLBACK_ORDER.len() + 1, |p| p + 1)
        };
        let best = assessments
            .iter()
            .min_by(|x, y| {
                let tier = |a: &Assessment| match (a.safe, a.margins.crashed) {
                    (true, _) => 0,
                    (false, false) => 1,
                    (false, true) => 2,
                };
                tier(x).cmp(&tier(y)).then_with(|| {
                    let by_intent = intent(x.action).cmp(&intent(y.action));
                    let by_margin = Margins::cmp_better(&y.margins, &x.margins);
                    if x.safe {
                        by_intent.then(by_margin)
                    } else {
                        by_margin.then(by_intent)
                    }
                    .then(x.action.cmp(&y.action))
                })
            })
            .map_or(proposed, |a| a.action);
        Decision {
            proposed,
            chosen: best,
            assessments,
        }
    }

    /// The verdict on `action` in the current scene (the env is not touched).
    ///
    /// Safe means: some continuation in [`CONTINUATIONS`] (in the action space), held
    /// after `action` for the rest of the horizon, gives no crash, a gap of at least
    /// `min_gap` and a time-to-collision of at least `min_ttc` at the end of every
    /// policy step. With [`ShieldCheck::PreCheckThenRollout`] an action with no vehicle
    /// near the lanes it involves passes without rollouts.
    pub fn assess(&self, env: &HighwayEnv, action: usize) -> Assessment {
        let Some(meta) = env.meta_action(action) else {
            return Assessment {
                action,
                safe: false,
                margins: Margins::CRASHED,
                continuation: None,
                rollouts: 0,
            };
        };
        if self.config.check == ShieldCheck::PreCheckThenRollout
            && clearly_safe(env, meta, &self.config)
        {
            return Assessment {
                action,
                safe: true,
                margins: Margins::CLEAR,
                continuation: None,
                rollouts: 0,
            };
        }
        // The first policy step is shared by every continuation.
        let mut after_first = env.clone();
        let (first, first_done) = match after_first.step(action) {
            Ok(s) => (step_margins(&after_first), s.terminated || s.truncated),
            Err(_) => (Margins::CRASHED, true),
        };
        let continuations: Vec<(MetaAction, usize)> = CONTINUATIONS
            .iter()
            .filter_map(|&m| env.action_index(m).map(|i| (m, i)))
            .collect();
        let mut best: Option<(MetaAction, Margins)> = None;
        let mut rollouts = 0;
        for &(m, c) in &continuations {
            rollouts += 1;
            let mut margins = first;
            if !first_done {
                let mut sim = after_first.clone();
                for _ in 1..self.config.horizon {
                    match sim.step(c) {
                        Ok(s) => {
                            margins.merge(step_margins(&sim));
                            if s.terminated || s.truncated {
                                break;
                            }
                        }
                        Err(_) => {
                            margins.merge(Margins::CRASHED);
                            break;
                        }
                    }
                }
            }
            if self.is_safe(&margins) {
                return Assessment {
                    action,
                    safe: true,
                    margins,
                    continuation: Some(m),
                    rollouts,
                };
            }
            if best.is_none_or(|(_, b)| Margins::cmp_better(&margins, &b) == Ordering::Greater) {
                best = Some((m, margins));
            }
            if first_done {
                // Every continuation would repeat the same finished rollout.
                break;
            }
        }
        let (continuation, margins) = match best {
            Some((m, b)) => (Some(m), b),
            None => (None, first),
        };
        Assessment {
            action,
            safe: self.is_safe(&margins),
            margins,
            continuation,
            rollouts,
        }
    }

    fn is_safe(&self, m: &Margins) -> bool {
        !m.crashed && m.min_gap >= self.config.min_gap && m.min_ttc >= self.config.min_ttc
    }
}

/// The ego's margins in the current scene: gaps and TTCs to the vehicles directly
/// ahead and behind on its lane and on its target lane.
pub fn step_margins(env: &HighwayEnv) -> Margins {
    let ego = env.ego();
    if ego.crashed {
        return Margins::CRASHED;
    }
    let road = env.road();
    let i = env.ego_index();
    let x = ego.position[0];
    let vx = ego.velocity()[0];
    let mut m = Margins::CLEAR;
    let lanes = if ego.lane_index == ego.target_lane_index {
        &[ego.lane_index][..]
    } else {
        &[ego.lane_index, ego.target_lane_index][..]
    };
    for &lane in lanes {
        let (front, rear) = road.neighbour_vehicles(i, lane);
        if let Some(f) = front {
            let other = &road.vehicles[f];
            let gap = other.position[0] - x - LENGTH;
            let closing = vx - other.velocity()[0];
            m.merge(gap_margins(gap, closing));
        }
        if let Some(r) = rear {
            let other = &road.vehicles[r];
            let gap = x - other.position[0] - LENGTH;
            let closing = other.velocity()[0] - vx;
            m.merge(gap_margins(gap, closing));
        }
    }
    m
}

fn gap_margins(gap: f64, closing: f64) -> Margins {
    let ttc = if closing > 0.0 {
        (gap.max(0.0)) / closing
    } else {
        f64::INFINITY
    };
    Margins {
        crashed: false,
        min_gap: gap,
        min_ttc: ttc,
    }
}

/// The pre-check: every other vehicle whose lane or target lane is within one lane of
/// the ego's lane, its target lane or the lane `action` steers to, stays out of reach:
/// its bumper gap exceeds `min_gap` plus the distance it could close within the
/// horizon at its current closing speed raised by `precheck_speed_spread`. A heuristic
/// bound (the traffic's braking is not bounded by it), off by default.
pub fn clearly_safe(env: &HighwayEnv, action: MetaAction, config: &ShieldConfig) -> bool {
    let ego = env.ego();
    if ego.crashed {
        return false;
    }
    let lanes = env.road().network.lanes_count();
    let here = ego.lane_index.0;
    let steer_to = match action {
        MetaAction::LaneLeft => here.saturating_sub(1),
        MetaAction::LaneRight => (here + 1).min(lanes.saturating_sub(1)),
        _ => ego.target_lane_index.0,
    };
    let involved = [here, ego.target_lane_index.0, steer_to];
    let near = |l: LaneIndex| involved.iter().any(|&k| k.abs_diff(l.0) <= 1);
    let horizon_s = config.horizon as f64 / env.config().policy_frequency as f64;
    let i = env.ego_index();
    let (x, vx) = (ego.position[0], ego.velocity()[0]);
    env.road().vehicles.iter().enumerate().all(|(k, v)| {
        if k == i || !(near(v.lane_index) || near(v.target_lane_index)) {
            return true;
        }
        let dx = v.position[0] - x;
        let closing = if dx >= 0.0 {
            vx - v.velocity()[0]
        } else {
            v.velocity()[0] - vx
        };
        let reach = (closing.max(0.0) + config.precheck_speed_spread) * horizon_s;
        dx.abs() - LENGTH >= config.min_gap + reach
    })
}
