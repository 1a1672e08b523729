//! The random draws of a scenario that draws while it runs (the intersection spawns
//! traffic after every step): from the env's seeded ChaCha8 generator, or handed back in
//! order from a recording of the reference's numpy draws, so that a replay builds the
//! reference's scenes and spawns its vehicles.
//!
//! A recorded draw is the method numpy was called with, its arguments and the value it
//! returned (`tools/record_intersection.py`). A replay that asks for another method or
//! other arguments than the next recorded draw, or for more draws than were recorded,
//! diverged from the reference: the tape notes the first such problem (see
//! [`Source::problem`]) and answers with neutral values from then on.

use rand_distr::StandardNormal;
use rl_core::Rng;
use rl_core::rand::RngExt;
use serde_json::Value;

use crate::error::{Error, Result};

/// What a scenario draws: numpy `Generator`'s methods, one value at a time.
pub trait Draws {
    /// `uniform(low, high)`: a number in `[low, high)`.
    fn uniform(&mut self, low: f64, high: f64) -> f64;
    /// `normal(loc, scale)`: `loc + scale * z`, `z` standard normal.
    fn normal(&mut self, loc: f64, scale: f64) -> f64;
    /// `integers(low, high)`: an integer in `[low, high)`.
    fn integers(&mut self, low: i64, high: i64) -> i64;
    /// `choice(range(n), size, replace=False)`: `size` distinct numbers below `n`, in the
    /// order drawn.
    fn choice_distinct(&mut self, n: usize, size: usize) -> Vec<usize>;
}

impl Draws for Rng {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        if high > low {
            self.random_range(low..high)
        } else {
            low
        }
    }

    fn normal(&mut self, loc: f64, scale: f64) -> f64 {
        let z: f64 = self.sample(StandardNormal);
        loc + scale * z
    }

    fn integers(&mut self, low: i64, high: i64) -> i64 {
        if high > low {
            self.random_range(low..high)
        } else {
            low
        }
    }

    /// A partial Fisher-Yates shuffle: each ordered selection equally likely, as numpy's.
    fn choice_distinct(&mut self, n: usize, size: usize) -> Vec<usize> {
        let mut pool: Vec<usize> = (0..n).collect();
        let size = size.min(n);
        for k in 0..size {
            let j = self.random_range(k..n);
            pool.swap(k, j);
        }
        pool.truncate(size);
        pool
    }
}

/// One recorded draw.
#[derive(Debug, Clone, PartialEq)]
pub enum Draw {
    /// `uniform(low, high)` returned `value`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
        /// What it returned.
        value: f64,
    },
    /// `normal(loc, scale)` returned `value`.
    Normal {
        /// Mean.
        loc: f64,
        /// Standard deviation.
        scale: f64,
        /// What it returned.
        value: f64,
    },
    /// `integers(low, high)` returned `value`.
    Integers {
        /// Lower bound.
        low: i64,
        /// Upper bound (excluded).
        high: i64,
        /// What it returned.
        value: i64,
    },
    /// `choice(range(n), size, replace=False)` returned `value`.
    Choice {
        /// Population size.
        n: usize,
        /// What it returned.
        value: Vec<usize>,
    },
}

impl Draw {
    /// A draw as the recorder writes it: `{"f": "uniform", "low": .., "high": .., "value": ..}`
    /// and the like.
    pub fn from_json(v: &Value, location: &str) -> Result<Draw> {
        let bad = |what: &str| Error::Golden(format!("{location}: {what}"));
        let num = |key: &str| {
            v.get(key)
                .and_then(Value::as_f64)
                .ok_or_else(|| bad(&format!("`{key}` must be a number")))
        };
        let int = |key: &str| {
            v.get(key)
                .and_then(Value::as_i64)
                .ok_or_else(|| bad(&format!("`{key}` must be an integer")))
        };
        Ok(match v.get("f").and_then(Value::as_str) {
            Some("uniform") => Draw::Uniform {
                low: num("low")?,
                high: num("high")?,
                value: num("value")?,
            },
            Some("normal") => Draw::Normal {
                loc: num("loc")?,
                scale: num("scale")?,
                value: num("value")?,
            },
            Some("integers") => Draw::Integers {
                low: int("low")?,
                high: int("high")?,
                value: int("value")?,
            },
            Some("choice") => {
                if v.get("replace").and_then(Value::as_bool) != Some(false) {
                    return Err(bad("only choices without replacement are known"));
                }
                let n = usize::try_from(int("n")?).map_err(|_| bad("`n` must be positive"))?;
                let value: Vec<usize> = v
                    .get("value")
                    .and_then(Value::as_array)
                    .and_then(|a| {
                        a.iter()
                            .map(|x| x.as_u64().map(|x| x as usize).filter(|&x| x < n))
                            .collect()
                    })
                    .ok_or_else(|| bad("`value` must be a list of numbers below `n`"))?;
                if value.len() as i64 != int("size")? {
                    return Err(bad("`value` must hold `size` numbers"));
                }
                Draw::Choice { n, value }
            }
            other => {
                return Err(bad(&format!(
                    "draw {other:?}; known: uniform, normal, integers, choice"
                )));
            }
        })
    }

    /// The call, as the reference would write it.
    fn call(&self) -> String {
        match self {
            Draw::Uniform { low, high, .. } => format!("uniform({low}, {high})"),
            Draw::Normal { loc, scale, .. } => format!("normal({loc}, {scale})"),
            Draw::Integers { low, high, .. } => format!("integers({low}, {high})"),
            Draw::Choice { n, value } => {
                format!("choice(range({n}), size={}, replace=False)", value.len())
            }
        }
    }
}

/// Recorded draws, handed back in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tape {
    draws: Vec<Draw>,
    next: usize,
    problem: Option<String>,
}

impl Tape {
    /// A tape of these draws.
    pub fn new(draws: Vec<Draw>) -> Self {
        Tape {
            draws,
            next: 0,
            problem: None,
        }
    }

    /// A tape of recorded draws (a JSON list of [`Draw::from_json`]'s objects).
    pub fn from_json(v: &Value, location: &str) -> Result<Self> {
        let list = v
            .as_array()
            .ok_or_else(|| Error::Golden(format!("{location}: the draws must be a list")))?;
        let draws = list
            .iter()
            .enumerate()
            .map(|(k, d)| Draw::from_json(d, &format!("{location}, draw {k}")))
            .collect::<Result<_>>()?;
        Ok(Tape::new(draws))
    }

    /// Appends draws to the end of the tape.
    pub fn extend(&mut self, more: impl IntoIterator<Item = Draw>) {
        self.draws.extend(more);
    }

    /// The draws, handed back or not.
    pub fn into_draws(self) -> Vec<Draw> {
        self.draws
    }

    /// Draws not handed back yet.
    pub fn remaining(&self) -> usize {
        self.draws.len() - self.next
    }

    /// The first divergence from the recording, if any.
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// The next draw if it is `wanted`'s kind with its arguments; otherwise the problem is
    /// noted and `None` returned.
    fn take(&mut self, wanted: &Draw, same: impl Fn(&Draw) -> bool) -> Option<Draw> {
        if self.problem.is_some() {
            return None;
        }
        match self.draws.get(self.next) {
            Some(d) if same(d) => {
                self.next += 1;
                Some(d.clone())
            }
            Some(d) => {
                self.problem = Some(format!(
                    "draw {} was {} in the recording; the replay asked for {}",
                    self.next,
                    d.call(),
                    wanted.call()
                ));
                None
            }
            None => {
                self.problem = Some(format!(
                    "the recording has {} draws; the replay asked for one more, {}",
                    self.draws.len(),
                    wanted.call()
                ));
                None
            }
        }
    }
}

impl Draws for Tape {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        let wanted = Draw::Uniform {
            low,
            high,
            value: low,
        };
        match self.take(
            &wanted,
            |d| matches!(d, Draw::Uniform { low: l, high: h, .. } if *l == low && *h == high),
        ) {
            Some(Draw::Uniform { value, .. }) => value,
            _ => low,
        }
    }

    fn normal(&mut self, loc: f64, scale: f64) -> f64 {
        let wanted = Draw::Normal {
            loc,
            scale,
            value: loc,
        };
        match self.take(
            &wanted,
            |d| matches!(d, Draw::Normal { loc: l, scale: s, .. } if *l == loc && *s == scale),
        ) {
            Some(Draw::Normal { value, .. }) => value,
            _ => loc,
        }
    }

    fn integers(&mut self, low: i64, high: i64) -> i64 {
        let wanted = Draw::Integers {
            low,
            high,
            value: low,
        };
        match self.take(
            &wanted,
            |d| matches!(d, Draw::Integers { low: l, high: h, .. } if *l == low && *h == high),
        ) {
            Some(Draw::Integers { value, .. }) => value,
            _ => low,
        }
    }

    fn choice_distinct(&mut self, n: usize, size: usize) -> Vec<usize> {
        let neutral: Vec<usize> = (0..size.min(n)).collect();
        let wanted = Draw::Choice {
            n,
            value: neutral.clone(),
        };
        match self.take(
            &wanted,
            |d| matches!(d, Draw::Choice { n: m, value } if *m == n && value.len() == size),
        ) {
            Some(Draw::Choice { value, .. }) => value,
            _ => neutral,
        }
    }
}

/// Where an env's draws come from.
#[derive(Debug, Clone, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "an env holds one source for its lifetime; boxing the generator would add a \
              pointer chase to every draw"
)]
pub enum Source {
    /// The env's seeded generator.
    Seeded(Rng),
    /// A recording of the reference's draws.
    Recorded(Tape),
}

impl Source {
    /// The first divergence from a recording, if any (never for a generator).
    pub fn problem(&self) -> Option<&str> {
        match self {
            Source::Seeded(_) => None,
            Source::Recorded(t) => t.problem(),
        }
    }

    /// Recorded draws not handed back yet (0 for a generator).
    pub fn remaining(&self) -> usize {
        match self {
            Source::Seeded(_) => 0,
            Source::Recorded(t) => t.remaining(),
        }
    }

    /// The generator, for the draws that no recording replaces (a shuffled observation's
    /// order); `None` on a recording.
    pub fn generator(&mut self) -> Option<&mut Rng> {
        match self {
            Source::Seeded(rng) => Some(rng),
            Source::Recorded(_) => None,
        }
    }
}

impl Draws for Source {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        match self {
            Source::Seeded(r) => r.uniform(low, high),
            Source::Recorded(t) => t.uniform(low, high),
        }
    }
    fn normal(&mut self, loc: f64, scale: f64) -> f64 {
        match self {
            Source::Seeded(r) => r.normal(loc, scale),
            Source::Recorded(t) => t.normal(loc, scale),
        }
    }
    fn integers(&mut self, low: i64, high: i64) -> i64 {
        match self {
            Source::Seeded(r) => r.integers(low, high),
            Source::Recorded(t) => t.integers(low, high),
        }
    }
    fn choice_distinct(&mut self, n: usize, size: usize) -> Vec<usize> {
        match self {
            Source::Seeded(r) => r.choice_distinct(n, size),
            Source::Recorded(t) => t.choice_distinct(n, size),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_tape_hands_back_its_draws_and_notes_the_first_divergence() {
        let doc = json!([
            {"f": "uniform", "low": 0.0, "high": 1.0, "value": 0.25},
            {"f": "choice", "n": 4, "size": 2, "replace": false, "value": [3, 1]},
            {"f": "normal", "loc": 1.0, "scale": 1.0, "value": 0.5},
        ]);
        let mut tape = Tape::from_json(&doc, "test").unwrap();
        assert_eq!(tape.uniform(0.0, 1.0), 0.25);
        assert_eq!(tape.choice_distinct(4, 2), vec![3, 1]);
        // The wrong arguments: the recorded normal had loc 1.
        assert_eq!(tape.normal(0.0, 1.0), 0.0);
        let problem = tape.problem().unwrap().to_string();
        assert!(problem.contains("normal(1, 1)") && problem.contains("normal(0, 1)"));
        // Past the first problem, only neutral values.
        assert_eq!(tape.uniform(3.5, 4.5), 3.5);
        assert_eq!(tape.problem().unwrap(), problem);

        let mut short = Tape::from_json(&json!([]), "test").unwrap();
        short.integers(1, 4);
        assert!(short.problem().unwrap().contains("has 0 draws"));

        for bad in [
            json!([{"f": "shuffle"}]),
            json!([{"f": "uniform", "low": 0.0}]),
            json!([{"f": "choice", "n": 4, "size": 2, "replace": true, "value": [0, 0]}]),
            json!([{"f": "choice", "n": 4, "size": 2, "replace": false, "value": [5, 0]}]),
        ] {
            assert!(Tape::from_json(&bad, "test").is_err(), "{bad}");
        }
    }

    #[test]
    fn the_generator_s_distinct_choices_are_distinct_and_cover_every_order() {
        let mut rng = rl_core::rng_from_seed(3);
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..400 {
            let c = rng.choice_distinct(4, 2);
            assert_eq!(c.len(), 2);
            assert_ne!(c[0], c[1]);
            assert!(c.iter().all(|&x| x < 4));
            seen.insert((c[0], c[1]));
        }
        assert_eq!(seen.len(), 12);
        assert_eq!(rng.integers(2, 3), 2);
        assert!((0..100).all(|_| (1..4).contains(&rng.integers(1, 4))));
        assert_eq!(rng.uniform(3.0, 3.0), 3.0);
    }
}
