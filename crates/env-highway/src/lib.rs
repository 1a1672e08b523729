//! A faithful, fast Rust port of highway-env 1.12.1's highway-v0 and highway-fast-v0.
