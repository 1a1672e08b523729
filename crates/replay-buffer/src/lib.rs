//! Uniform and prioritized experience replay, stored flat.
