//! The shield's settings, validated before use.

use crate::error::{Error, Result};

/// How the shield decides whether an action is safe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShieldCheck {
    /// Every decision runs look-ahead rollouts on a copy of the env (exact in simulation).
    #[default]
    Rollout,
    /// A cheap pre-check first ([`crate::clearly_safe`]): when every vehicle near the
    /// lanes the action involves is too far to close the gap to `min_gap` within the
    /// horizon, even with its closing speed raised by [`ShieldConfig::precheck_speed_spread`],
    /// the action passes without rollouts; otherwise the rollouts decide.
    PreCheckThenRollout,
}

/// Settings of a [`crate::SafetyShield`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldConfig {
    /// Look-ahead length in policy steps (the proposed action, then the continuation).
    /// At highway-env's `policy_frequency` of 1 Hz the default 3 is 3 s, about the time
    /// a lane change takes.
    pub horizon: usize,
    /// Smallest acceptable bumper-to-bumper gap \[m\] to the vehicle ahead or behind on
    /// the ego's lane or target lane, at the end of every policy step of a rollout.
    pub min_gap: f64,
    /// Smallest acceptable time-to-collision \[s\] (gap over closing speed) to those
    /// vehicles, at the end of every policy step of a rollout.
    pub min_ttc: f64,
    /// Which check to run.
    pub check: ShieldCheck,
    /// Pre-check only: the change of closing speed \[m/s\] assumed possible within the
    /// horizon, on top of the current closing speed. The default 10 m/s is the span of
    /// the ego's target speeds (20 to 30 m/s).
    pub precheck_speed_spread: f64,
}

impl Default for ShieldConfig {
    fn default() -> Self {
        ShieldConfig {
            horizon: 3,
            min_gap: 2.0,
            min_ttc: 1.0,
            check: ShieldCheck::Rollout,
            precheck_speed_spread: 10.0,
        }
    }
}

/// Longest accepted horizon in policy steps: a look-ahead beyond a minute says
/// nothing about a highway scene and costs a minute of simulation per decision.
pub const MAX_HORIZON: usize = 60;

impl ShieldConfig {
    /// Check every field; the error names the first bad one and what is allowed.
    pub fn validate(&self) -> Result<()> {
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(Error::config(
                "horizon",
                format!("{} policy steps; allowed: 1 to {MAX_HORIZON}", self.horizon),
            ));
        }
        let non_negative = |field, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(Error::config(
                    field,
                    format!("{x}; allowed: a finite number >= 0"),
                ))
            }
        };
        non_negative("min_gap", self.min_gap)?;
        non_negative("min_ttc", self.min_ttc)?;
        non_negative("precheck_speed_spread", self.precheck_speed_spread)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_pinned() {
        let c = ShieldConfig::default();
        assert!(c.validate().is_ok());
        assert_eq!(c.horizon, 3);
        assert_eq!(c.min_gap, 2.0);
        assert_eq!(c.min_ttc, 1.0);
        assert_eq!(c.check, ShieldCheck::Rollout);
        assert_eq!(c.precheck_speed_spread, 10.0);
    }

    #[test]
    fn bad_fields_are_named() {
        let field_of = |c: ShieldConfig| match c.validate() {
            Err(Error::Config { field, .. }) => field,
            Ok(()) => "ok",
            Err(other) => panic!("unexpected error {other}"),
        };
        let d = ShieldConfig::default();
        assert_eq!(field_of(ShieldConfig { horizon: 0, ..d }), "horizon");
        assert_eq!(field_of(ShieldConfig { horizon: 61, ..d }), "horizon");
        assert_eq!(field_of(ShieldConfig { min_gap: -1.0, ..d }), "min_gap");
        assert_eq!(
            field_of(ShieldConfig {
                min_ttc: f64::NAN,
                ..d
            }),
            "min_ttc"
        );
        assert_eq!(
            field_of(ShieldConfig {
                precheck_speed_spread: f64::INFINITY,
                ..d
            }),
            "precheck_speed_spread"
        );
        let msg = ShieldConfig { horizon: 0, ..d }
            .validate()
            .unwrap_err()
            .to_string();
        assert!(msg.contains("horizon") && msg.contains("1 to 60"), "{msg}");
    }
}
