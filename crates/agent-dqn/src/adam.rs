//! Adam (Kingma and Ba 2015) as one fused in-place pass over the flat parameter, gradient and moment buffers.
//!
//! candle's `AdamW::step` builds several new tensors per parameter per step
//! (about 3 ms per update of the study's network); this pass allocates
//! nothing and touches each value once. No weight decay: plain Adam.

/// Adam's state: step count and the two moment estimates, one float per parameter each.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    /// Step size.
    pub learning_rate: f32,
    /// First-moment decay.
    pub beta1: f32,
    /// Second-moment decay.
    pub beta2: f32,
    /// Denominator offset.
    pub eps: f32,
    /// Steps taken.
    pub(crate) t: u64,
    pub(crate) m: Vec<f32>,
    pub(crate) v: Vec<f32>,
}

impl Adam {
    /// Zero moments for `n` parameters.
    pub fn new(n: usize, learning_rate: f32, beta1: f32, beta2: f32, eps: f32) -> Self {
        Adam {
            learning_rate,
            beta1,
            beta2,
            eps,
            t: 0,
            m: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// One step, PyTorch's formulation:
    /// `m = b1 m + (1 - b1) g`, `v = b2 v + (1 - b2) g^2`,
    /// `p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(
            params.len(),
            self.m.len(),
            "Adam state sized for another network"
        );
        assert_eq!(
            grads.len(),
            self.m.len(),
            "gradient sized for another network"
        );
        self.t += 1;
        let t = self.t as i32;
        let (b1, b2) = (self.beta1, self.beta2);
        let step_size = self.learning_rate / (1.0 - b1.powi(t));
        let inv_sqrt_bc2 = 1.0 / (1.0 - b2.powi(t)).sqrt();
        let eps = self.eps;
        let (moments, second) = (&mut self.m, &mut self.v);
        crate::linalg::elementwise(|| {
            for (((p, &g), m), v) in params
                .iter_mut()
                .zip(grads)
                .zip(moments.iter_mut())
                .zip(second.iter_mut())
            {
                *m = flush_tiny(b1 * *m + (1.0 - b1) * g);
                *v = flush_tiny(b2 * *v + (1.0 - b2) * g * g);
                *p -= step_size * *m / (v.sqrt() * inv_sqrt_bc2 + eps);
            }
        });
    }
}

/// Moments below this are set to zero.
///
/// The moments of parameters whose gradient stays zero (dead ReLUs, an
/// unused action) decay geometrically into subnormal floats, and arithmetic
/// on subnormals is about a hundred times slower on x86: without this the
/// Adam pass took 6 ms instead of a few tens of microseconds after some
/// thousand steps. A moment this small moves a parameter by less than
/// `lr * 1e-30 / eps`, nothing at all in `f32`.
const TINY: f32 = 1e-30;

#[inline(always)]
fn flush_tiny(x: f32) -> f32 {
    if x.abs() < TINY { 0.0 } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first Adam step moves each parameter by almost exactly `lr * sign(g)`.
    #[test]
    fn first_step_is_lr_times_sign() {
        let mut adam = Adam::new(3, 0.01, 0.9, 0.999, 1e-8);
        let mut p = [1.0f32, 1.0, 1.0];
        adam.step(&mut p, &[0.5, -2.0, 0.0]);
        assert!((p[0] - 0.99).abs() < 1e-6);
        assert!((p[1] - 1.01).abs() < 1e-6);
        assert_eq!(p[2], 1.0);
        // Second step with the same gradient: m_hat = g, v_hat = g^2 again.
        adam.step(&mut p, &[0.5, -2.0, 0.0]);
        assert!((p[0] - 0.98).abs() < 1e-5);
    }

    /// A gradient that falls to zero lets the moments decay to exactly zero, never to subnormals.
    #[test]
    fn decayed_moments_flush_to_zero() {
        let mut adam = Adam::new(1, 0.01, 0.9, 0.999, 1e-8);
        let mut p = [0.0f32];
        adam.step(&mut p, &[1.0]);
        for _ in 0..100_000 {
            adam.step(&mut p, &[0.0]);
        }
        assert_eq!(adam.m[0], 0.0);
        assert_eq!(adam.v[0], 0.0);
        assert!(p[0].is_finite());
    }
}
