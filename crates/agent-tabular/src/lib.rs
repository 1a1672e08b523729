//! Tabular Q-learning, greedy and random policies, and value iteration for discrete environments.
