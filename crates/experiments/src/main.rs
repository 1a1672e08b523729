//! The command-line runner behind `cargo xtask`: reproduce, golden, evaluate.
fn main() {}
