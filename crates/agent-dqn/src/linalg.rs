//! The matrix products of the hot path: thin, bounds-checked calls into the `gemm-f32` crate.
//!
//! candle's CPU backend runs every `matmul` through the same kernels (the
//! `gemm` crate is a front for `gemm-f32`, `gemm-f64`, the complex and f16
//! ones); calling them directly lets the learner pass strided (transposed)
//! views, accumulate into a bias-filled output and reuse its buffers, so that
//! an update allocates nothing, and builds the f32 kernels alone. Products
//! run on the calling thread (`Parallelism::None`): on two shared cores,
//! threaded GEMM was slower for these shapes (a 64 x 512 x 256 product takes
//! about 0.15 ms).
//!
//! The workspace turns on `gemm-f32`'s `x86-v4` feature, which adds AVX-512
//! kernels (picked at run time, so other CPUs still run the AVX2 ones):
//! it cut the study network's update from 3.3 ms to 1.8 ms on this machine.
//! Weights are stored `[in, out]` so that the forward product `x * W`
//! reads both operands row-major, the fastest layout measured.

/// A read-only matrix view: `rows x cols` elements at `data[r * row_stride + c * col_stride]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    row_stride: usize,
    col_stride: usize,
}

impl<'a> View<'a> {
    /// The first `rows * cols` elements of `data` as a row-major matrix.
    pub(crate) fn row_major(data: &'a [f32], rows: usize, cols: usize) -> Self {
        assert!(
            data.len() >= rows * cols,
            "matrix view of {rows}x{cols} over {} elements",
            data.len()
        );
        View {
            data,
            rows,
            cols,
            row_stride: cols,
            col_stride: 1,
        }
    }

    /// The transpose, without moving any element.
    pub(crate) fn t(self) -> Self {
        View {
            data: self.data,
            rows: self.cols,
            cols: self.rows,
            row_stride: self.col_stride,
            col_stride: self.row_stride,
        }
    }
}

/// `out = a * b` (or `out += a * b` with `accumulate`), `out` row-major `[a.rows, b.cols]`.
pub(crate) fn matmul(out: &mut [f32], accumulate: bool, a: View<'_>, b: View<'_>) {
    assert_eq!(a.cols, b.rows, "inner dimensions of a matrix product");
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert!(out.len() >= m * n, "product output too small");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            out[..m * n].fill(0.0);
        }
        return;
    }
    // `gemm::gemm` swaps the operands when the output's columns are closer
    // together than its rows (its kernels prefer column-major outputs) and
    // then calls the f32 kernel; the same here, so the kernel sees the same
    // arguments and gives the same bits. Strides are never negative here.
    let (dst_cs, dst_rs) = (1isize, n as isize);
    let (lhs, lhs_cs, lhs_rs) = (
        a.data.as_ptr(),
        a.col_stride as isize,
        a.row_stride as isize,
    );
    let (rhs, rhs_cs, rhs_rs) = (
        b.data.as_ptr(),
        b.col_stride as isize,
        b.row_stride as isize,
    );
    let (m, n, dst_cs, dst_rs, lhs, lhs_cs, lhs_rs, rhs, rhs_cs, rhs_rs) =
        if dst_cs.abs() < dst_rs.abs() {
            (
                n, m, dst_rs, dst_cs, rhs, rhs_rs, rhs_cs, lhs, lhs_rs, lhs_cs,
            )
        } else {
            (
                m, n, dst_cs, dst_rs, lhs, lhs_cs, lhs_rs, rhs, rhs_cs, rhs_rs,
            )
        };
    // SAFETY: the views were checked to lie inside their slices (row_major
    // asserts len >= rows * cols and `t` only swaps strides), `out` holds
    // m * n elements, and the output does not alias the inputs (it is a
    // distinct `&mut`). Swapping the operands and the output's strides
    // describes the same product, transposed.
    unsafe {
        gemm_f32::gemm::f32::get_gemm_fn()(
            m,
            n,
            k,
            out.as_mut_ptr(),
            dst_cs,
            dst_rs,
            accumulate,
            lhs,
            lhs_cs,
            lhs_rs,
            rhs,
            rhs_cs,
            rhs_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm_common::Parallelism::None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_with_transposes_match_the_definition() {
        // a: 2x3, b: 3x2
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let b = [7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
        let mut out = [0.0; 4];
        matmul(
            &mut out,
            false,
            View::row_major(&a, 2, 3),
            View::row_major(&b, 3, 2),
        );
        assert_eq!(out, [58.0, 64.0, 139.0, 154.0]);
        // a^T (3x2) times a (2x3) is 3x3.
        let mut gram = [0.0; 9];
        let av = View::row_major(&a, 2, 3);
        matmul(&mut gram, false, av.t(), av);
        assert_eq!(gram, [17.0, 22.0, 27.0, 22.0, 29.0, 36.0, 27.0, 36.0, 45.0]);
        // accumulate adds onto the output.
        let mut acc = [1.0; 4];
        matmul(
            &mut acc,
            true,
            View::row_major(&a, 2, 3),
            View::row_major(&b, 3, 2),
        );
        assert_eq!(acc, [59.0, 65.0, 140.0, 155.0]);
    }
}
