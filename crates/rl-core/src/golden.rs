//! The shape of a golden-trace comparison, shared by every environment's replay.
//!
//! Each environment crate parses its own golden format and replays it, comparing
//! every value through one [`Comparer`]; the runner only needs to know how many
//! values were compared and where the first difference was.

use std::fmt;

/// The first place where a replay differs from the recorded reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// Where in the file: for example `episode 2, step 14` or `state 328, action 4`.
    pub location: String,
    /// Which field: for example `obs[3]` or `vehicles[7].position[0]`.
    pub field: String,
    /// The recorded value, formatted.
    pub expected: String,
    /// The value the Rust environment produced, formatted.
    pub got: String,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} expected {} got {}",
            self.location, self.field, self.expected, self.got
        )
    }
}

/// The result of replaying one golden document through an environment.
///
/// `D` is the document type of the environment's golden format (JSON in the
/// env crates); rl-core itself parses nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay<D> {
    /// Number of values compared.
    pub checked: usize,
    /// The first difference, if any.
    pub divergence: Option<Divergence>,
    /// The input's shape with every value the env computes replaced by the Rust env's.
    pub emitted: D,
}

/// Counts the values a replay compares and keeps the first that differs: what every
/// environment's replay compares through.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Comparer {
    checked: usize,
    divergence: Option<Divergence>,
}

impl Comparer {
    /// Nothing compared yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts one comparison, `same` being its outcome. Where and what are only
    /// formatted for the first difference, so that a replay of many thousand values
    /// that match formats none of them.
    pub fn check(
        &mut self,
        same: bool,
        location: impl FnOnce() -> String,
        field: impl FnOnce() -> String,
        expected: impl fmt::Display,
        got: impl fmt::Display,
    ) {
        self.checked += 1;
        if !same && self.divergence.is_none() {
            self.divergence = Some(Divergence {
                location: location(),
                field: field(),
                expected: expected.to_string(),
                got: got.to_string(),
            });
        }
    }

    /// The number of values compared so far.
    pub fn checked(&self) -> usize {
        self.checked
    }

    /// The first difference so far, if any.
    pub fn divergence(&self) -> Option<&Divergence> {
        self.divergence.as_ref()
    }

    /// The replay's result, with `emitted` as the document the env produced.
    pub fn finish<D>(self, emitted: D) -> Replay<D> {
        Replay {
            checked: self.checked,
            divergence: self.divergence,
            emitted,
        }
    }
}

/// Absolute-or-relative closeness used by the replays: `|a - b| <= abs + rel * |b|`.
pub fn close(a: f64, b: f64, abs: f64, rel: f64) -> bool {
    (a - b).abs() <= abs + rel * b.abs() || (a.is_nan() && b.is_nan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_comparer_counts_every_value_and_keeps_only_the_first_difference() {
        let mut cmp = Comparer::new();
        let unformatted = || -> String { panic!("a match is never formatted") };
        cmp.check(true, unformatted, unformatted, 1, 1);
        cmp.check(false, || "step 3".into(), || "obs[1]".into(), 0.5, 0.25);
        cmp.check(false, || "step 4".into(), || "reward".into(), 1, 2);
        assert_eq!(cmp.checked(), 3);
        let replay = cmp.finish("emitted");
        assert_eq!(replay.checked, 3);
        assert_eq!(replay.emitted, "emitted");
        let first = replay.divergence.expect("two values differed");
        assert_eq!(first.to_string(), "step 3: obs[1] expected 0.5 got 0.25");
    }
}
