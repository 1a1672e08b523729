//! The planner's settings and presets, validated before use.

use crate::error::{Error, Result};

/// How the search picks the next leaf to expand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Expansion {
    /// The leaf with the highest estimate (the rewards along its path, then its last
    /// reward held for the rest of the episode, or what its safety check collected
    /// before a crash).
    BestFirst,
    /// Optimistic planning (OPD, Hren and Munos 2008): the leaf with the highest upper
    /// bound, its path's rewards plus the largest reward (1) at every later step up to
    /// the episode's end. Highway rewards lie close to 1 (exactly 1 at 30 m/s on the
    /// right lane), so the bound of a fast safe path hardly falls and the search dives
    /// along it, widening only where rewards drop or a crash ends a path.
    #[default]
    Optimistic,
}

/// Settings of a [`crate::Planner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Env steps the search may take per decision: every step of a copy of the env,
    /// tree edges and safety checks alike. Never exceeded, except that the root's
    /// children (at most 5 steps) are always expanded.
    pub budget: usize,
    /// Deepest tree level in policy steps (the episode's end cuts it shorter).
    pub horizon: usize,
    /// Discount factor of the plan's value, in (0, 1).
    pub discount: f64,
    /// Policy steps of the safety check run from every new tree node: SLOWER held
    /// (then IDLE, when SLOWER crashes); a node whose checks both crash is valued by what
    /// it collects until the crash. 0 turns the checks off.
    pub check_steps: usize,
    /// Value lost at a crash on top of the rewards it ends (discounted like a reward).
    pub crash_penalty: f64,
    /// Which leaf the search expands next.
    pub expansion: Expansion,
}

/// Largest accepted budget: a million env steps is over a minute of search per decision.
pub const MAX_BUDGET: usize = 1_000_000;
/// Smallest accepted budget: one expansion of the root, one step per action.
pub const MIN_BUDGET: usize = 5;
/// Longest accepted horizon or safety check \[policy steps\].
pub const MAX_HORIZON: usize = 100;
/// The presets' safety check \[policy steps\] from [`LONG_CHECK_BUDGET`] on: long enough
/// to see a jam ahead that braking to 20 m/s does not escape.
pub const LONG_CHECK: usize = 8;
/// The presets' safety check \[policy steps\] below [`LONG_CHECK_BUDGET`].
pub const SHORT_CHECK: usize = 3;
/// The smallest budget \[env steps\] whose preset runs [`LONG_CHECK`]s.
pub const LONG_CHECK_BUDGET: usize = 50;

impl Default for PlannerConfig {
    /// [`PlannerConfig::with_budget`] of 100 env steps.
    fn default() -> Self {
        PlannerConfig::with_budget(100)
    }
}

impl PlannerConfig {
    /// The settings tuned on highway-v0 (the crate docs have the measurements), with
    /// `budget` env steps per decision: optimistic expansion (OPD), discount 0.8, no
    /// horizon but the episode's end ([`MAX_HORIZON`]), no safety checks, no crash
    /// penalty. A crash is valued as the loss of every later reward.
    pub fn with_budget(budget: usize) -> Self {
        PlannerConfig {
            budget,
            horizon: MAX_HORIZON,
            discount: 0.8,
            check_steps: 0,
            crash_penalty: 0.0,
            expansion: Expansion::Optimistic,
        }
    }

    /// The alternative measured beside [`PlannerConfig::with_budget`]: best-first
    /// expansion to a horizon of 10, discount 0.8, every new node checked for
    /// [`LONG_CHECK`] policy steps from a budget of [`LONG_CHECK_BUDGET`] on (3,
    /// [`SHORT_CHECK`], below it, where long checks leave no budget for the tree).
    /// Safe, but slower and lower-scoring than OPD at every budget measured.
    pub fn checked_best_first(budget: usize) -> Self {
        PlannerConfig {
            budget,
            horizon: 10,
            discount: 0.8,
            check_steps: if budget >= LONG_CHECK_BUDGET {
                LONG_CHECK
            } else {
                SHORT_CHECK
            },
            crash_penalty: 0.0,
            expansion: Expansion::BestFirst,
        }
    }

    /// Check every field; the error names the first bad one and what is allowed.
    pub fn validate(&self) -> Result<()> {
        if !(MIN_BUDGET..=MAX_BUDGET).contains(&self.budget) {
            return Err(Error::config(
                "budget",
                format!(
                    "{} env steps; allowed: {MIN_BUDGET} to {MAX_BUDGET}",
                    self.budget
                ),
            ));
        }
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(Error::config(
                "horizon",
                format!("{} policy steps; allowed: 1 to {MAX_HORIZON}", self.horizon),
            ));
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(Error::config(
                "discount",
                format!(
                    "{}; allowed: a number strictly between 0 and 1",
                    self.discount
                ),
            ));
        }
        if self.check_steps > MAX_HORIZON {
            return Err(Error::config(
                "check_steps",
                format!(
                    "{} policy steps; allowed: 0 to {MAX_HORIZON}",
                    self.check_steps
                ),
            ));
        }
        if !(self.crash_penalty.is_finite() && self.crash_penalty >= 0.0) {
            return Err(Error::config(
                "crash_penalty",
                format!("{}; allowed: a finite number >= 0", self.crash_penalty),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_pinned() {
        let c = PlannerConfig::default();
        assert!(c.validate().is_ok());
        assert_eq!(
            (c.budget, c.horizon, c.discount, c.check_steps),
            (100, 100, 0.8, 0)
        );
        assert_eq!((c.crash_penalty, c.expansion), (0.0, Expansion::Optimistic));
        let b = PlannerConfig::checked_best_first(200);
        assert!(b.validate().is_ok());
        assert_eq!(
            (b.budget, b.horizon, b.discount, b.check_steps),
            (200, 10, 0.8, 8)
        );
        assert_eq!((b.crash_penalty, b.expansion), (0.0, Expansion::BestFirst));
        assert_eq!(PlannerConfig::checked_best_first(49).check_steps, 3);
        assert_eq!(PlannerConfig::checked_best_first(50).check_steps, 8);
    }

    #[test]
    fn bad_fields_are_named() {
        let field_of = |c: PlannerConfig| match c.validate() {
            Err(Error::Config { field, .. }) => field,
            Ok(()) => "ok",
        };
        let d = PlannerConfig::default();
        assert_eq!(field_of(PlannerConfig { budget: 4, ..d }), "budget");
        assert_eq!(field_of(PlannerConfig { budget: 5, ..d }), "ok");
        assert_eq!(
            field_of(PlannerConfig {
                budget: MAX_BUDGET + 1,
                ..d
            }),
            "budget"
        );
        assert_eq!(field_of(PlannerConfig { horizon: 0, ..d }), "horizon");
        assert_eq!(field_of(PlannerConfig { discount: 1.0, ..d }), "discount");
        assert_eq!(
            field_of(PlannerConfig {
                discount: f64::NAN,
                ..d
            }),
            "discount"
        );
        assert_eq!(
            field_of(PlannerConfig {
                check_steps: 101,
                ..d
            }),
            "check_steps"
        );
        assert_eq!(
            field_of(PlannerConfig {
                crash_penalty: -1.0,
                ..d
            }),
            "crash_penalty"
        );
        let msg = PlannerConfig { budget: 0, ..d }
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("budget") && msg.contains("5 to 1000000"),
            "{msg}"
        );
    }
}
