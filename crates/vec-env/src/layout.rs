//! Where one observation lies in a vector env's flat buffers: one Box, or the named fields of
//! a Dict, or the members of a Tuple, each a block of `f32`s of its own shape.

/// The layout of one env's observation in the batch buffers, as Gymnasium's spaces nest.
///
/// Each env writes its observation into one row of `row_len()` values, the fields one after
/// the other in the order given; a consumer reads field `k` of env `i` at
/// `row(i)[offset(k)..offset(k) + len(k)]` and reshapes it to the field's shape (numpy
/// builds one `(num_envs, *shape)` array per field).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ObsLayout {
    /// One array (Gymnasium's `Box`), of this shape.
    Box(Vec<usize>),
    /// Named arrays (Gymnasium's `Dict`, e.g. a goal env's `observation`,
    /// `achieved_goal` and `desired_goal`), in this order.
    Dict(Vec<(String, Vec<usize>)>),
    /// Arrays by position (Gymnasium's `Tuple`, e.g. one per controlled vehicle).
    Tuple(Vec<Vec<usize>>),
}

impl ObsLayout {
    /// The shapes of the fields, in row order.
    pub fn shapes(&self) -> Vec<&[usize]> {
        match self {
            ObsLayout::Box(shape) => vec![shape],
            ObsLayout::Dict(fields) => fields.iter().map(|(_, s)| s.as_slice()).collect(),
            ObsLayout::Tuple(shapes) => shapes.iter().map(Vec::as_slice).collect(),
        }
    }

    /// Each field's `(offset, len)` in a row.
    pub fn spans(&self) -> Vec<(usize, usize)> {
        let mut offset = 0;
        self.shapes()
            .into_iter()
            .map(|shape| {
                let len = shape.iter().product::<usize>();
                let span = (offset, len);
                offset += len;
                span
            })
            .collect()
    }

    /// Values in one row: every field's, added up.
    pub fn row_len(&self) -> usize {
        self.shapes()
            .iter()
            .map(|s| s.iter().product::<usize>())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_follow_one_another_in_a_row() {
        let dict = ObsLayout::Dict(vec![
            ("observation".into(), vec![6]),
            ("achieved_goal".into(), vec![2, 3]),
            ("desired_goal".into(), vec![1]),
        ]);
        assert_eq!(dict.spans(), [(0, 6), (6, 6), (12, 1)]);
        assert_eq!(dict.row_len(), 13);
        let single = ObsLayout::Box(vec![5, 5]);
        assert_eq!(single.spans(), [(0, 25)]);
        let tuple = ObsLayout::Tuple(vec![vec![4], vec![4]]);
        assert_eq!(tuple.shapes(), [&[4][..], &[4][..]]);
        assert_eq!(tuple.row_len(), 8);
    }
}
