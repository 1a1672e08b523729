//! End-to-end tests of the experiment runner, from the workspace's top-level `tests/` folder.
