//! The shape of a golden-trace comparison, shared by every environment's replay.
//!
//! Each environment crate parses its own golden format and replays it; the
//! runner only needs to know where the first difference was.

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

/// Absolute-or-relative closeness used by the replays: `|a - b| <= abs + rel * |b|`.
pub fn close(a: f64, b: f64, abs: f64, rel: f64) -> bool {
    (a - b).abs() <= abs + rel * b.abs() || (a.is_nan() && b.is_nan())
}
