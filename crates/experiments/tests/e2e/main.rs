//! End-to-end tests of the experiment runner, by subject: short smoke versions of each
//! experiment, the golden replay over `data/golden/`, checkpoints and what interrupts a
//! run (kills, aborts, full or read-only disks, a second run into the same folder), and the
//! runner's answers to bad input. One test binary, so the trained highway run is shared.

mod cartpole;
mod cli;
mod concurrent;
mod disk;
mod evaluate;
mod golden;
mod highway;
mod integrity;
mod planner;
mod reference;
mod resume;
mod support;
mod taxi;
