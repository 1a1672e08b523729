//! What an episode on the highway told beyond its return: whether the ego crashed and how
//! fast it went, kept by a [`rl_core::StepObserver`] for the one episode loop.

use rl_core::{Step, StepObserver};

use crate::env::HighwayEnv;

/// One highway episode's crash and speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Driving {
    /// The ego crashed at some step.
    pub crashed: bool,
    /// Sum of the ego's speed after each step \[m/s\] (divided by the length for a mean).
    pub speed_sum: f64,
}

/// Keeps a [`Driving`] record of every episode, from the env's `info` after each step.
#[derive(Debug, Clone, Copy, Default)]
pub struct CrashAndSpeed;

impl StepObserver<HighwayEnv> for CrashAndSpeed {
    type Record = Driving;

    fn start(&mut self, _env: &HighwayEnv) -> Driving {
        Driving::default()
    }

    fn after_step(
        &mut self,
        record: &mut Driving,
        env: &HighwayEnv,
        _action: &usize,
        _step: &Step<Vec<f32>>,
    ) {
        let info = env.info();
        record.crashed |= info.crashed;
        record.speed_sum += info.speed;
    }
}
