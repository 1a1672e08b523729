//! Segment trees over priorities: a sum tree for proportional sampling, a min tree for the largest weight.

/// A complete binary tree whose leaves are priorities and whose inner nodes
/// hold the sum of their children, so that the total, an update and a
/// prefix-sum search each cost `O(log n)`.
///
/// The leaf count is rounded up to a power of two, as in the segment trees
/// of OpenAI baselines and Stable-Baselines 2; node 1 is the root, node `i`
/// has children `2i` and `2i + 1`, leaf `j` is node `leaves + j`. Sums are
/// kept in `f64` so that many updates do not drift.
#[derive(Debug, Clone, PartialEq)]
pub struct SumTree {
    leaves: usize,
    nodes: Vec<f64>,
}

impl SumTree {
    /// A tree of at least `capacity` zero leaves.
    pub fn new(capacity: usize) -> Self {
        let leaves = capacity.max(1).next_power_of_two();
        SumTree {
            leaves,
            nodes: vec![0.0; 2 * leaves],
        }
    }

    /// Number of leaves (a power of two, at least the requested capacity).
    pub fn leaves(&self) -> usize {
        self.leaves
    }

    /// Sets leaf `index` to `value` and refreshes the sums above it.
    ///
    /// # Panics
    /// If `index` is not below [`SumTree::leaves`] (callers check it first).
    pub fn set(&mut self, index: usize, value: f64) {
        let mut node = self.leaves + index;
        self.nodes[node] = value;
        while node > 1 {
            node /= 2;
            self.nodes[node] = self.nodes[2 * node] + self.nodes[2 * node + 1];
        }
    }

    /// The value of leaf `index`.
    pub fn get(&self, index: usize) -> f64 {
        self.nodes[self.leaves + index]
    }

    /// The sum of all leaves.
    pub fn total(&self) -> f64 {
        self.nodes[1]
    }

    /// The first leaf `j` whose inclusive prefix sum exceeds `mass`, for `0 <= mass < total`.
    ///
    /// A `mass` at or past the total (possible only through rounding) runs
    /// off to the right and may end on an empty leaf; callers clamp the
    /// result to the stored range.
    pub fn find_prefix_sum(&self, mut mass: f64) -> usize {
        let mut node = 1;
        while node < self.leaves {
            let left = self.nodes[2 * node];
            if left > mass {
                node *= 2;
            } else {
                mass -= left;
                node = 2 * node + 1;
            }
        }
        node - self.leaves
    }
}

/// The same tree shape holding minima, so that the smallest priority is at the root.
#[derive(Debug, Clone, PartialEq)]
pub struct MinTree {
    leaves: usize,
    nodes: Vec<f64>,
}

impl MinTree {
    /// A tree of at least `capacity` leaves, all `+inf` (empty slots never win).
    pub fn new(capacity: usize) -> Self {
        let leaves = capacity.max(1).next_power_of_two();
        MinTree {
            leaves,
            nodes: vec![f64::INFINITY; 2 * leaves],
        }
    }

    /// Sets leaf `index` to `value` and refreshes the minima above it.
    pub fn set(&mut self, index: usize, value: f64) {
        let mut node = self.leaves + index;
        self.nodes[node] = value;
        while node > 1 {
            node /= 2;
            self.nodes[node] = self.nodes[2 * node].min(self.nodes[2 * node + 1]);
        }
    }

    /// The smallest leaf.
    pub fn min(&self) -> f64 {
        self.nodes[1]
    }
}
