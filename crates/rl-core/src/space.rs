//! Action and observation spaces: `Discrete` and a bounded `BoxSpace`.

use std::fmt;
use std::marker::PhantomData;

use rand::{Rng, RngExt};

/// A set of values an environment accepts or produces.
pub trait Space: fmt::Debug {
    /// The values of the space.
    type Item;
    /// Draw a value uniformly (or as Gymnasium does for unbounded boxes).
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::Item;
    /// Whether `x` lies in the space.
    fn contains(&self, x: &Self::Item) -> bool;
}

/// The integers `start, start + 1, ..., start + n - 1`, as Gymnasium's `Discrete(n, start)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Discrete {
    /// Number of elements.
    pub n: usize,
    /// The smallest element.
    pub start: usize,
}

impl Discrete {
    /// `Discrete(n)`: the integers `0..n`. `n` must be positive.
    pub fn new(n: usize) -> Self {
        assert!(n > 0, "Discrete space needs at least one element");
        Discrete { n, start: 0 }
    }

    /// Draw an element whose mask entry is true; `None` when the mask allows none.
    ///
    /// Mirrors Gymnasium's `Discrete.sample(mask=...)`.
    pub fn sample_masked<R: Rng + ?Sized>(&self, rng: &mut R, mask: &[bool]) -> Option<usize> {
        let allowed = mask.iter().filter(|&&m| m).count();
        if allowed == 0 {
            return None;
        }
        let k = rng.random_range(0..allowed);
        mask.iter()
            .enumerate()
            .filter(|&(_, &m)| m)
            .nth(k)
            .map(|(i, _)| self.start + i)
    }
}

impl fmt::Display for Discrete {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.start == 0 {
            write!(f, "Discrete({})", self.n)
        } else {
            write!(f, "Discrete({}, start={})", self.n, self.start)
        }
    }
}

impl Space for Discrete {
    type Item = usize;

    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        self.start + rng.random_range(0..self.n)
    }

    fn contains(&self, x: &usize) -> bool {
        (self.start..self.start + self.n).contains(x)
    }
}

/// A float observation that can be built from and viewed as a flat slice.
pub trait FloatArray: AsRef<[f32]> + Clone + fmt::Debug {
    /// Build a value from a flat slice of the right length.
    fn from_slice(values: &[f32]) -> Self;
}

impl FloatArray for Vec<f32> {
    fn from_slice(values: &[f32]) -> Self {
        values.to_vec()
    }
}

impl<const N: usize> FloatArray for [f32; N] {
    fn from_slice(values: &[f32]) -> Self {
        let mut out = [0.0; N];
        out.copy_from_slice(values);
        out
    }
}

/// A box in `R^n` with per-dimension bounds (possibly infinite), as Gymnasium's `Box`.
///
/// `shape` is kept for display and for consumers that reshape the flat data
/// (for example a 5 x 5 Kinematics observation); values are stored row-major.
pub struct BoxSpace<T = Vec<f32>> {
    low: Vec<f32>,
    high: Vec<f32>,
    shape: Vec<usize>,
    item: PhantomData<fn() -> T>,
}

impl<T> Clone for BoxSpace<T> {
    fn clone(&self) -> Self {
        BoxSpace {
            low: self.low.clone(),
            high: self.high.clone(),
            shape: self.shape.clone(),
            item: PhantomData,
        }
    }
}

impl<T> fmt::Debug for BoxSpace<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Box(shape={:?})", self.shape)
    }
}

impl<T: FloatArray> BoxSpace<T> {
    /// A box with the given bounds and shape; `low[i] <= high[i]` for every `i`.
    pub fn new(low: Vec<f32>, high: Vec<f32>, shape: Vec<usize>) -> Self {
        assert_eq!(low.len(), high.len(), "bounds of different lengths");
        assert_eq!(
            low.len(),
            shape.iter().product::<usize>(),
            "bounds do not match the shape"
        );
        assert!(
            low.iter().zip(&high).all(|(l, h)| l <= h),
            "a lower bound exceeds its upper bound"
        );
        BoxSpace {
            low,
            high,
            shape,
            item: PhantomData,
        }
    }

    /// A box with the same bounds in every one of `shape`'s cells.
    pub fn uniform(low: f32, high: f32, shape: Vec<usize>) -> Self {
        let n = shape.iter().product();
        Self::new(vec![low; n], vec![high; n], shape)
    }

    /// Lower bounds, flat.
    pub fn low(&self) -> &[f32] {
        &self.low
    }
    /// Upper bounds, flat.
    pub fn high(&self) -> &[f32] {
        &self.high
    }
    /// The shape of one observation.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }
    /// Number of scalars in one observation.
    pub fn flat_dim(&self) -> usize {
        self.low.len()
    }
}

impl<T: FloatArray> Space for BoxSpace<T> {
    type Item = T;

    /// Uniform where both bounds are finite; as Gymnasium does otherwise:
    /// normal where both are infinite, shifted exponential where one is.
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> T {
        let values: Vec<f32> = self
            .low
            .iter()
            .zip(&self.high)
            .map(|(&l, &h)| match (l.is_finite(), h.is_finite()) {
                (true, true) if l == h => l,
                (true, true) => rng.random_range(l..=h),
                (false, false) => standard_normal(rng),
                (true, false) => l + exponential(rng),
                (false, true) => h - exponential(rng),
            })
            .collect();
        T::from_slice(&values)
    }

    fn contains(&self, x: &T) -> bool {
        let x = x.as_ref();
        x.len() == self.low.len()
            && x.iter()
                .zip(self.low.iter().zip(&self.high))
                .all(|(v, (l, h))| l <= v && v <= h)
    }
}

fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    // Box-Muller; 1 - u keeps the logarithm finite.
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
}

fn exponential<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    let u: f64 = 1.0 - rng.random::<f64>();
    (-u.ln()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng_from_seed;

    #[test]
    fn discrete_samples_every_element_and_nothing_else() {
        let space = Discrete::new(6);
        let mut rng = rng_from_seed(0);
        let mut seen = [0usize; 6];
        for _ in 0..6000 {
            let a = space.sample(&mut rng);
            assert!(space.contains(&a));
            seen[a] += 1;
        }
        assert!(seen.iter().all(|&c| (800..1200).contains(&c)), "{seen:?}");
        assert!(!space.contains(&6));
        assert_eq!(space.to_string(), "Discrete(6)");
    }

    #[test]
    fn masked_sampling_respects_the_mask() {
        let space = Discrete::new(4);
        let mut rng = rng_from_seed(1);
        let mask = [false, true, false, true];
        for _ in 0..200 {
            let a = space.sample_masked(&mut rng, &mask).unwrap();
            assert!(a == 1 || a == 3);
        }
        assert_eq!(space.sample_masked(&mut rng, &[false; 4]), None);
    }

    #[test]
    fn box_samples_lie_inside_and_contains_checks_bounds() {
        let space: BoxSpace<[f32; 3]> = BoxSpace::new(
            vec![-1.0, f32::NEG_INFINITY, 0.0],
            vec![1.0, f32::INFINITY, f32::INFINITY],
            vec![3],
        );
        let mut rng = rng_from_seed(2);
        for _ in 0..1000 {
            let x = space.sample(&mut rng);
            assert!(space.contains(&x), "{x:?}");
        }
        assert!(!space.contains(&[1.5, 0.0, 0.0]));
        assert!(!space.contains(&[0.0, 0.0, -0.1]));
    }

    #[test]
    fn same_seed_same_samples() {
        let space: BoxSpace = BoxSpace::uniform(-2.0, 2.0, vec![2, 2]);
        let a = space.sample(&mut rng_from_seed(3));
        let b = space.sample(&mut rng_from_seed(3));
        assert_eq!(a, b);
        assert_eq!(a.len(), 4);
    }
}
