//! CartPole-v1 exactly as Gymnasium 1.4.0 has it, allocation-free and fast.
