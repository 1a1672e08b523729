//! The command line of the study's experiments, on the `runner` library: clap's options and
//! their conversion into the runner's ([`args`]), the tasks ([`cli`]), the terminal that
//! prints what a run tells and draws its progress ([`progress`]), and `reproduce all` with
//! its report ([`all`]).

#[cfg(feature = "full")]
pub mod all;
pub mod args;
pub mod cli;
pub mod progress;
