//! The study's experiments as library functions, shared by the runner binary and the end-to-end tests.
