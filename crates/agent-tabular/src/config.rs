//! The Q-learning hyperparameters and the study's preset.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Every hyperparameter of tabular Q-learning with an epsilon-greedy behaviour policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QLearningConfig {
    /// Step size `alpha` of the update `Q <- (1 - alpha) Q + alpha (r + gamma max Q')`.
    pub learning_rate: f64,
    /// Discount factor `gamma`.
    pub gamma: f64,
    /// Exploration rate at the first episode.
    pub epsilon_start: f64,
    /// Floor of the exploration rate.
    pub epsilon_end: f64,
    /// Factor epsilon is multiplied by once per episode (after `decay_after_episode`).
    pub epsilon_decay: f64,
    /// Epsilon stays at its start value until this many episodes have been played.
    pub decay_after_episode: usize,
    /// Number of training episodes.
    pub episodes: usize,
}

impl QLearningConfig {
    /// The study's Table 1.1 and its training loop: epsilon 1 -> 0.1, multiplied
    /// by 0.995 once per episode only after episode 200, learning rate 0.1,
    /// discount 0.95, 100,000 episodes, Q-table initialised to zeros.
    pub fn study_taxi() -> Self {
        QLearningConfig {
            learning_rate: 0.1,
            gamma: 0.95,
            epsilon_start: 1.0,
            epsilon_end: 0.1,
            epsilon_decay: 0.995,
            decay_after_episode: 200,
            episodes: 100_000,
        }
    }

    /// Checks every field, naming the first bad one and what it may be.
    pub fn validate(&self) -> Result<()> {
        let unit = |key, v: f64, allowed| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::Config {
                    key,
                    value: v.to_string(),
                    allowed,
                })
            }
        };
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return Err(Error::Config {
                key: "learning_rate",
                value: self.learning_rate.to_string(),
                allowed: "a number in (0, 1]",
            });
        }
        unit("gamma", self.gamma, "a number in [0, 1]")?;
        unit("epsilon_start", self.epsilon_start, "a number in [0, 1]")?;
        unit("epsilon_end", self.epsilon_end, "a number in [0, 1]")?;
        unit("epsilon_decay", self.epsilon_decay, "a number in [0, 1]")?;
        if self.epsilon_end > self.epsilon_start {
            return Err(Error::Config {
                key: "epsilon_end",
                value: self.epsilon_end.to_string(),
                allowed: "at most epsilon_start",
            });
        }
        if self.episodes == 0 {
            return Err(Error::Config {
                key: "episodes",
                value: "0".into(),
                allowed: "at least 1",
            });
        }
        Ok(())
    }
}

impl Default for QLearningConfig {
    fn default() -> Self {
        Self::study_taxi()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_preset_is_table_1_1() {
        let c = QLearningConfig::study_taxi();
        assert_eq!(c.learning_rate, 0.1);
        assert_eq!(c.gamma, 0.95);
        assert_eq!(c.epsilon_start, 1.0);
        assert_eq!(c.epsilon_end, 0.1);
        assert_eq!(c.epsilon_decay, 0.995);
        assert_eq!(c.decay_after_episode, 200);
        assert_eq!(c.episodes, 100_000);
        c.validate().unwrap();
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut c = QLearningConfig::study_taxi();
        c.gamma = 1.5;
        let msg = c.validate().unwrap_err().to_string();
        assert_eq!(msg, "invalid config: `gamma` = 1.5: a number in [0, 1]");
        let mut c = QLearningConfig::study_taxi();
        c.learning_rate = 0.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("learning_rate")
        );
    }

    #[test]
    fn unknown_keys_are_refused() {
        let err = serde_json::from_str::<QLearningConfig>(
            r#"{"learning_rate":0.1,"gamma":0.9,"epsilon_start":1,"epsilon_end":0.1,
                "epsilon_decay":0.99,"decay_after_episode":0,"episodes":10,"alpha":0.5}"#,
        )
        .unwrap_err();
        assert!(err.to_string().contains("unknown field `alpha`"), "{err}");
    }
}
