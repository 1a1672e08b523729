//! The greedy policy of a Q-table.

use rl_core::{Policy, Rng};

use crate::QTable;

/// Acts greedily with respect to a Q-table (the study's evaluation agent).
#[derive(Debug, Clone, Copy)]
pub struct GreedyPolicy<'a> {
    table: &'a QTable,
}

impl<'a> GreedyPolicy<'a> {
    /// The greedy policy of `table`.
    pub fn new(table: &'a QTable) -> Self {
        GreedyPolicy { table }
    }
}

impl Policy<usize, usize> for GreedyPolicy<'_> {
    fn act(&mut self, obs: &usize, _rng: &mut Rng) -> usize {
        self.table.greedy_action(*obs)
    }
}
