//! Taxi-v3 (and the v4 options) exactly as Gymnasium 1.4.0 has it.
