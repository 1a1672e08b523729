//! The learners' matrix products, in one order of arithmetic that no CPU changes.
//!
//! Every output element is one chain of fused multiply-adds over the inner
//! dimension, `c = fma(a[i][k], b[k][j], c)` for `k = 0, 1, ..., K - 1`,
//! starting from the output's value (`accumulate`) or from `+0.0`. The
//! kernels vectorise across output columns and never along `k`, so a wider
//! vector runs more chains side by side but never reorders one: the AVX-512
//! kernel (16 lanes), the AVX2 one (8 lanes) and the portable one (one
//! `f32::mul_add` at a time) give the same bits, and so do the register tile
//! sizes and the blocking of `k` (a block hands its chains to the next one
//! through the output). A fused multiply-add rounds once, exactly as IEEE 754
//! defines it, in hardware or in libm's `fmaf`, so the portable kernel agrees
//! with the vector ones on any CPU. Tests check the three against each other
//! bit for bit on every shape the networks use and on ragged ones.
//!
//! [`Kernel::active`] picks the widest kernel the CPU runs; the environment
//! variable `RL_DRIVING_KERNEL` (`avx512`, `avx2`, `portable`, `auto`) forces
//! one, so that one AVX-512 machine checks the AVX2 path.
//!
//! An operand whose rows are not contiguous is copied transposed first (the
//! backward pass's `g * W^T`): the cheaper of packing `b`, or packing `a` and
//! computing the transposed product (`(a b)^T = b^T a^T`) and transposing the
//! result back. Weights are stored `[in, out]` so that the forward product
//! `x * W` reads both operands as they lie. Products run on the calling
//! thread: on two shared cores, threads were slower for these shapes.

use crate::{Error, Result};
use std::cell::{Cell, RefCell};
use std::sync::OnceLock;

/// The environment variable that forces a kernel.
pub const KERNEL_VARIABLE: &str = "RL_DRIVING_KERNEL";

/// Which implementation of the matrix products runs; all give the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// 16 lanes of AVX-512F, on x86-64 CPUs that have it.
    Avx512,
    /// 8 lanes of AVX2 with FMA.
    Avx2,
    /// Plain Rust, one `f32::mul_add` at a time: every CPU.
    Portable,
}

impl Kernel {
    /// Every kernel, widest first.
    pub const ALL: [Kernel; 3] = [Kernel::Avx512, Kernel::Avx2, Kernel::Portable];

    /// The name `RL_DRIVING_KERNEL` takes for this kernel.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Avx512 => "avx512",
            Kernel::Avx2 => "avx2",
            Kernel::Portable => "portable",
        }
    }

    /// Whether this CPU runs the kernel.
    pub fn is_supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx512 | Kernel::Avx2 => false,
            Kernel::Portable => true,
        }
    }

    /// The widest kernel this CPU runs.
    pub fn widest() -> Kernel {
        Kernel::ALL
            .into_iter()
            .find(|k| k.is_supported())
            .unwrap_or(Kernel::Portable)
    }

    /// The kernel the products use: `RL_DRIVING_KERNEL`'s, or the widest.
    ///
    /// The variable is read once per process; [`Kernel::run`] overrides it on one
    /// thread. An unknown name, or a kernel this CPU cannot run, is an error
    /// naming what is allowed; network constructors return it.
    pub fn active() -> Result<Kernel> {
        if let Some(kernel) = OVERRIDE.get() {
            return Ok(kernel);
        }
        active_setting().clone().map_err(Error::Kernel)
    }

    /// Runs `f` with this kernel's products on the calling thread, then restores
    /// the one before; an error if the CPU cannot run it. Results are the same
    /// bits whichever kernel runs: this is for checking that, and for timing.
    pub fn run<R>(self, f: impl FnOnce() -> R) -> Result<R> {
        if !self.is_supported() {
            return Err(Error::Kernel(format!(
                "kernel {}: this CPU cannot run it",
                self.name()
            )));
        }
        struct Restore(Option<Kernel>);
        impl Drop for Restore {
            fn drop(&mut self) {
                OVERRIDE.set(self.0);
            }
        }
        let _restore = Restore(OVERRIDE.replace(Some(self)));
        Ok(f())
    }

    /// The kernel a value of `RL_DRIVING_KERNEL` asks for (`None`: unset), in any case.
    pub fn from_setting(value: Option<&str>) -> std::result::Result<Kernel, String> {
        let value = match value.map(str::trim) {
            None | Some("") | Some("auto") => return Ok(Kernel::widest()),
            Some(value) => value,
        };
        let kernel = Kernel::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(value))
            .ok_or_else(|| {
                format!(
                    "{KERNEL_VARIABLE}={value:?}: allowed values are auto, avx512, avx2, portable"
                )
            })?;
        if kernel.is_supported() {
            Ok(kernel)
        } else {
            let supported: Vec<_> = Kernel::ALL
                .into_iter()
                .filter(|k| k.is_supported())
                .map(Kernel::name)
                .collect();
            Err(format!(
                "{KERNEL_VARIABLE}={value:?}: this CPU cannot run it; it runs {}",
                supported.join(", ")
            ))
        }
    }
}

thread_local! {
    /// The kernel `Kernel::run` set on this thread.
    static OVERRIDE: Cell<Option<Kernel>> = const { Cell::new(None) };
}

fn active_setting() -> &'static std::result::Result<Kernel, String> {
    static ACTIVE: OnceLock<std::result::Result<Kernel, String>> = OnceLock::new();
    ACTIVE.get_or_init(|| Kernel::from_setting(std::env::var(KERNEL_VARIABLE).ok().as_deref()))
}

/// The active kernel: `Kernel::run`'s, `RL_DRIVING_KERNEL`'s, or the widest if that
/// is wrong (networks are only built once [`Kernel::active`] succeeded, so that
/// is never used).
fn active_kernel() -> Kernel {
    if let Some(kernel) = OVERRIDE.get() {
        return kernel;
    }
    match active_setting() {
        Ok(kernel) => *kernel,
        Err(_) => Kernel::widest(),
    }
}

/// Runs the element-wise pass `f` compiled for the active kernel's vector width.
///
/// No lane of an element-wise pass depends on another, and Rust never fuses
/// a multiply and an add unless asked (`mul_add`), so every width gives the
/// same bits; only the speed changes.
#[inline(always)]
pub(crate) fn elementwise<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f,avx2,fma")]
        fn wide<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        #[target_feature(enable = "avx2,fma")]
        fn narrow<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        match active_kernel() {
            // SAFETY: the active kernel is one the CPU runs.
            Kernel::Avx512 => unsafe { wide(f) },
            // SAFETY: as above.
            Kernel::Avx2 => unsafe { narrow(f) },
            Kernel::Portable => f(),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    f()
}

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

    #[cfg(test)]
    fn get(&self, r: usize, c: usize) -> f32 {
        self.data[r * self.row_stride + c * self.col_stride]
    }
}

/// `out = a * b` (or `out += a * b` with `accumulate`), `out` row-major `[a.rows, b.cols]`.
pub(crate) fn matmul(out: &mut [f32], accumulate: bool, a: View<'_>, b: View<'_>) {
    matmul_with(active_kernel(), out, accumulate, a, b);
}

thread_local! {
    /// Transposed copies of operands (and of a transposed product), reused.
    static PACKED: RefCell<[Vec<f32>; 3]> = const { RefCell::new([Vec::new(), Vec::new(), Vec::new()]) };
}

/// [`matmul`] on a given kernel.
pub(crate) fn matmul_with(
    kernel: Kernel,
    out: &mut [f32],
    accumulate: bool,
    a: View<'_>,
    b: View<'_>,
) {
    assert_eq!(a.cols, b.rows, "inner dimensions of a matrix product");
    assert!(
        kernel.is_supported(),
        "kernel {} on a CPU without it",
        kernel.name()
    );
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert!(out.len() >= m * n, "product output too small");
    let out = &mut out[..m * n];
    if !accumulate {
        out.fill(0.0);
    }
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    if b.col_stride == 1 {
        run(kernel, out, a, b.data, b.row_stride, m, k, n);
        return;
    }
    // The element copies each route costs: packing `b`, or packing `a`
    // (unless its columns are contiguous) and transposing the product back.
    let transposed_cost = if a.row_stride == 1 { 0 } else { m * k } + m * n;
    PACKED.with_borrow_mut(|[pa, pb, pc]| {
        if transposed_cost < k * n {
            // out^T = b^T a^T, with a^T's rows packed unless already contiguous.
            let (at, at_stride) = if a.row_stride == 1 {
                (a.data, a.col_stride)
            } else {
                transpose_into(pa, a);
                (&pa[..], m)
            };
            if accumulate {
                transpose_into(pc, View::row_major(out, m, n));
            } else {
                pc.clear();
                pc.resize(m * n, 0.0);
            }
            run(kernel, pc, b.t(), at, at_stride, n, k, m);
            transpose_back(out, pc, m, n);
        } else {
            transpose_into(pb, b.t());
            run(kernel, out, a, pb, n, m, k, n);
        }
    });
}

/// `dst = v^T`, row-major `[v.cols, v.rows]`.
fn transpose_into(dst: &mut Vec<f32>, v: View<'_>) {
    dst.clear();
    dst.resize(v.rows * v.cols, 0.0);
    transpose(dst, v.data, v.rows, v.cols, v.row_stride, v.col_stride);
}

/// `out [m, n] = t^T` where `t` is row-major `[n, m]`.
fn transpose_back(out: &mut [f32], t: &[f32], m: usize, n: usize) {
    transpose(out, t, n, m, m, 1);
}

/// `dst [cols, rows] = src^T`, `src` a `rows x cols` view with the given strides, in
/// tiles that keep both sides in cache.
fn transpose(
    dst: &mut [f32],
    src: &[f32],
    rows: usize,
    cols: usize,
    row_stride: usize,
    col_stride: usize,
) {
    const TILE: usize = 16;
    if rows == 0 || cols == 0 {
        return;
    }
    assert!(dst.len() >= rows * cols);
    assert!(src.len() > (rows - 1) * row_stride + (cols - 1) * col_stride);
    let (d, s) = (dst.as_mut_ptr(), src.as_ptr());
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            for r in r0..(r0 + TILE).min(rows) {
                for c in c0..(c0 + TILE).min(cols) {
                    // SAFETY: r < rows and c < cols, inside both slices as asserted.
                    unsafe { *d.add(c * rows + r) = *s.add(r * row_stride + c * col_stride) };
                }
            }
        }
    }
}

/// `out [m, n] += a [m, k] * b`, `b` row-major with rows `b_stride` apart.
#[allow(clippy::too_many_arguments)]
fn run(
    kernel: Kernel,
    out: &mut [f32],
    a: View<'_>,
    b: &[f32],
    b_stride: usize,
    m: usize,
    k: usize,
    n: usize,
) {
    assert!(a.rows == m && a.cols == k && out.len() >= m * n);
    assert!(
        b.len() >= (k - 1) * b_stride + n,
        "product operand too small"
    );
    let operands = Product {
        a: a.data.as_ptr(),
        a_rs: a.row_stride,
        a_cs: a.col_stride,
        b: b.as_ptr(),
        b_rs: b_stride,
        c: out.as_mut_ptr(),
        c_rs: n,
        m,
        k,
        n,
    };
    // SAFETY: `View::row_major` checked that `a` lies in its slice, the
    // assertions above that `b` and `out` do, and `is_supported` (asserted by
    // `matmul_with`) that the CPU has the kernel's instructions. `out` is a
    // distinct `&mut`, so it aliases neither operand.
    unsafe {
        match kernel {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => x86::avx512(&operands),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => x86::avx2(&operands),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx512 | Kernel::Avx2 => unreachable!("no x86 kernels off x86-64"),
            Kernel::Portable => product::<Portable, 4, 1>(&operands),
        }
    }
}

/// One product's operands: `c [m, n] += a [m, k] * b [k, n]`, `b` and `c` with unit column stride.
struct Product {
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    b_rs: usize,
    c: *mut f32,
    c_rs: usize,
    m: usize,
    k: usize,
    n: usize,
}

/// The lanes of one vector kernel.
trait Lanes {
    /// A vector of `WIDTH` floats.
    type V: Copy;
    const WIDTH: usize;
    /// Loads the first `len <= WIDTH` floats at `p`, zeros in the rest.
    unsafe fn load(p: *const f32, len: usize) -> Self::V;
    /// Stores the first `len <= WIDTH` lanes at `p`.
    unsafe fn store(p: *mut f32, v: Self::V, len: usize);
    unsafe fn splat(x: f32) -> Self::V;
    /// `a * b + c`, rounded once.
    unsafe fn fma(a: Self::V, b: Self::V, c: Self::V) -> Self::V;
}

/// Inner-dimension block: a block's panel of `b` stays in the first-level cache.
const K_BLOCK: usize = 128;
/// The widest panel that is packed (AVX-512's 4 vectors).
const MAX_PANEL: usize = 64;
/// Floats of one packed panel.
const PACKED_PANEL: usize = K_BLOCK * MAX_PANEL;

/// [`drive`] in tiles of `MR` rows by `NV` vectors, or of one row by 8 vectors when the
/// product has one row (a batch of one), which `MR x NV` tiles would leave with too few
/// independent chains.
///
/// # Safety
/// As [`drive`].
#[inline(always)]
unsafe fn product<L: Lanes, const MR: usize, const NV: usize>(p: &Product) {
    // SAFETY: the caller's.
    unsafe {
        if p.m == 1 {
            drive::<L, 1, 8>(p)
        } else {
            drive::<L, MR, NV>(p)
        }
    }
}

/// Walks `c` in tiles of `MR <= 8` rows by `NV <= 8` vectors, `k` in blocks.
///
/// # Safety
/// `p` describes valid, non-aliasing memory and the CPU runs `L`'s instructions.
#[inline(always)]
unsafe fn drive<L: Lanes, const MR: usize, const NV: usize>(p: &Product) {
    let panel = NV * L::WIDTH;
    // Rows are split evenly over the fewest tiles of at most MR rows, so that
    // no tile is left with a row or two, too few independent chains to keep
    // the multiply-add units busy (32 rows in tiles of 6: 6, 6, 5, 5, 5, 5).
    let tiles = p.m.div_ceil(MR);
    let (base, longer) = (p.m / tiles, p.m % tiles);
    // A panel of `b` that several row tiles read is first copied into
    // contiguous rows: read in place, its rows lie a whole row of `b` apart and
    // fall into few cache sets.
    let pack = tiles > 1;
    let mut packed = std::mem::MaybeUninit::<[f32; PACKED_PANEL]>::uninit();
    let packed = packed.as_mut_ptr().cast::<f32>();
    for k0 in (0..p.k).step_by(K_BLOCK) {
        let kb = K_BLOCK.min(p.k - k0);
        let mut j = 0;
        while j < p.n {
            let cols = panel.min(p.n - j);
            let (b_panel, b_rs) = if pack && panel <= MAX_PANEL {
                for kk in 0..kb {
                    // SAFETY: row k0 + kk, columns j..j+cols of `b` lie inside it,
                    // and row kk of the packed panel inside its PACKED_PANEL floats.
                    unsafe {
                        std::ptr::copy_nonoverlapping(
                            p.b.add((k0 + kk) * p.b_rs + j),
                            packed.add(kk * panel),
                            cols,
                        )
                    };
                }
                (packed.cast_const(), panel)
            } else {
                // SAFETY: row k0, column j lies inside `b`.
                (unsafe { p.b.add(k0 * p.b_rs + j) }, p.b_rs)
            };
            let mut i = 0;
            for index in 0..tiles {
                let rows = base + usize::from(index < longer);
                // SAFETY: rows i..i+rows, columns j..j+cols and inner
                // indices k0..k0+kb lie inside the product.
                unsafe {
                    let a = p.a.add(i * p.a_rs + k0 * p.a_cs);
                    let c = p.c.add(i * p.c_rs + j);
                    let t = Tile {
                        a,
                        a_rs: p.a_rs,
                        a_cs: p.a_cs,
                        b: b_panel,
                        b_rs,
                        c,
                        c_rs: p.c_rs,
                        kb,
                    };
                    macro_rules! rows {
                        ($($r:literal)*) => {
                            match rows {
                                $($r => if cols == panel {
                                    tile::<L, $r, NV, false>(&t, 0)
                                } else {
                                    columns::<L, $r>(&t, cols)
                                },)*
                                _ => unreachable!("tile of {rows} rows"),
                            }
                        };
                    }
                    rows!(1 2 3 4 5 6 7 8)
                }
                i += rows;
            }
            j += cols;
        }
    }
}

/// One tile's operands, at its first row, column and inner index.
#[derive(Clone, Copy)]
struct Tile {
    a: *const f32,
    a_rs: usize,
    a_cs: usize,
    b: *const f32,
    b_rs: usize,
    c: *mut f32,
    c_rs: usize,
    kb: usize,
}

/// A tile of `R` rows narrower than a panel: its whole vectors, then a partial one.
#[inline(always)]
unsafe fn columns<L: Lanes, const R: usize>(t: &Tile, cols: usize) {
    let whole = cols / L::WIDTH;
    let rest = cols % L::WIDTH;
    // SAFETY: the caller's tile has `cols` columns.
    unsafe {
        match whole {
            0 => {}
            1 => tile::<L, R, 1, false>(t, 0),
            2 => tile::<L, R, 2, false>(t, 0),
            3 => tile::<L, R, 3, false>(t, 0),
            4 => tile::<L, R, 4, false>(t, 0),
            5 => tile::<L, R, 5, false>(t, 0),
            6 => tile::<L, R, 6, false>(t, 0),
            7 => tile::<L, R, 7, false>(t, 0),
            _ => unreachable!("{whole} vectors in a partial panel"),
        }
        if rest > 0 {
            let off = whole * L::WIDTH;
            let t = Tile {
                b: t.b.add(off),
                c: t.c.add(off),
                ..*t
            };
            tile::<L, R, 1, true>(&t, rest);
        }
    }
}

/// `c [R, NV * WIDTH] += a [R, kb] * b [kb, NV * WIDTH]`, each element one chain over `k` in order.
///
/// With `PARTIAL`, `NV` is 1 and the vector holds only `len < WIDTH` columns.
#[inline(always)]
unsafe fn tile<L: Lanes, const R: usize, const NV: usize, const PARTIAL: bool>(
    t: &Tile,
    len: usize,
) {
    let Tile {
        a,
        a_rs,
        a_cs,
        b,
        b_rs,
        c,
        c_rs,
        kb,
    } = *t;
    let width = if PARTIAL { len } else { L::WIDTH };
    // SAFETY: the caller's tile lies inside the product, and every pointer
    // below stays inside the tile.
    unsafe {
        let mut acc = [[L::splat(0.0); NV]; R];
        for (r, row) in acc.iter_mut().enumerate() {
            for (v, x) in row.iter_mut().enumerate() {
                *x = L::load(c.add(r * c_rs + v * L::WIDTH), width);
            }
        }
        for kk in 0..kb {
            let bk = b.add(kk * b_rs);
            let mut bv = [L::splat(0.0); NV];
            for (v, x) in bv.iter_mut().enumerate() {
                *x = L::load(bk.add(v * L::WIDTH), width);
            }
            let ak = a.add(kk * a_cs);
            for (r, row) in acc.iter_mut().enumerate() {
                let x = L::splat(*ak.add(r * a_rs));
                for (v, y) in row.iter_mut().enumerate() {
                    *y = L::fma(x, bv[v], *y);
                }
            }
        }
        for (r, row) in acc.iter().enumerate() {
            for (v, &x) in row.iter().enumerate() {
                L::store(c.add(r * c_rs + v * L::WIDTH), x, width);
            }
        }
    }
}

/// One lane of plain Rust.
struct Portable;

impl Lanes for Portable {
    type V = f32;
    const WIDTH: usize = 1;
    #[inline(always)]
    unsafe fn load(p: *const f32, _len: usize) -> f32 {
        // SAFETY: the caller's pointer is valid.
        unsafe { *p }
    }
    #[inline(always)]
    unsafe fn store(p: *mut f32, v: f32, _len: usize) {
        // SAFETY: the caller's pointer is valid.
        unsafe { *p = v }
    }
    #[inline(always)]
    unsafe fn splat(x: f32) -> f32 {
        x
    }
    #[inline(always)]
    unsafe fn fma(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The AVX2 and AVX-512 lanes, and the entry points that enable them.

    use super::{Lanes, Product, product};
    use std::arch::x86_64::*;

    pub(super) struct Avx2;

    /// A mask of the first `len` of 8 lanes, for masked loads and stores.
    #[inline(always)]
    unsafe fn mask8(len: usize) -> __m256i {
        const LANES: [i32; 16] = [-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0];
        // SAFETY: 8 - len is in 0..=7, so the 8 lanes read lie in LANES.
        unsafe { _mm256_loadu_si256(LANES.as_ptr().add(8 - len).cast()) }
    }

    impl Lanes for Avx2 {
        type V = __m256;
        const WIDTH: usize = 8;
        #[inline(always)]
        unsafe fn load(p: *const f32, len: usize) -> __m256 {
            // SAFETY: the caller's `len` floats at `p` are valid and the CPU has AVX2.
            unsafe {
                if len == 8 {
                    _mm256_loadu_ps(p)
                } else {
                    _mm256_maskload_ps(p, mask8(len))
                }
            }
        }
        #[inline(always)]
        unsafe fn store(p: *mut f32, v: __m256, len: usize) {
            // SAFETY: as `load`.
            unsafe {
                if len == 8 {
                    _mm256_storeu_ps(p, v)
                } else {
                    _mm256_maskstore_ps(p, mask8(len), v)
                }
            }
        }
        #[inline(always)]
        unsafe fn splat(x: f32) -> __m256 {
            // SAFETY: the CPU has AVX.
            unsafe { _mm256_set1_ps(x) }
        }
        #[inline(always)]
        unsafe fn fma(a: __m256, b: __m256, c: __m256) -> __m256 {
            // SAFETY: the CPU has FMA.
            unsafe { _mm256_fmadd_ps(a, b, c) }
        }
    }

    pub(super) struct Avx512;

    impl Lanes for Avx512 {
        type V = __m512;
        const WIDTH: usize = 16;
        #[inline(always)]
        unsafe fn load(p: *const f32, len: usize) -> __m512 {
            // SAFETY: the caller's `len` floats at `p` are valid (masked
            // lanes are not read) and the CPU has AVX-512F.
            unsafe {
                if len == 16 {
                    _mm512_loadu_ps(p)
                } else {
                    _mm512_maskz_loadu_ps(((1u32 << len) - 1) as u16, p)
                }
            }
        }
        #[inline(always)]
        unsafe fn store(p: *mut f32, v: __m512, len: usize) {
            // SAFETY: as `load`.
            unsafe {
                if len == 16 {
                    _mm512_storeu_ps(p, v)
                } else {
                    _mm512_mask_storeu_ps(p, ((1u32 << len) - 1) as u16, v)
                }
            }
        }
        #[inline(always)]
        unsafe fn splat(x: f32) -> __m512 {
            // SAFETY: the CPU has AVX-512F.
            unsafe { _mm512_set1_ps(x) }
        }
        #[inline(always)]
        unsafe fn fma(a: __m512, b: __m512, c: __m512) -> __m512 {
            // SAFETY: the CPU has AVX-512F.
            unsafe { _mm512_fmadd_ps(a, b, c) }
        }
    }

    /// # Safety
    /// As [`drive`], on a CPU with AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn avx2(p: &Product) {
        // SAFETY: the caller's.
        unsafe { product::<Avx2, 6, 2>(p) }
    }

    /// # Safety
    /// As [`drive`], on a CPU with AVX-512F.
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) unsafe fn avx512(p: &Product) {
        // SAFETY: the caller's.
        unsafe { product::<Avx512, 6, 4>(p) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_with_transposes_match_the_definition() {
        for kernel in Kernel::ALL.into_iter().filter(|k| k.is_supported()) {
            // a: 2x3, b: 3x2
            let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
            let b = [7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
            let mut out = [0.0; 4];
            let (av, bv) = (View::row_major(&a, 2, 3), View::row_major(&b, 3, 2));
            matmul_with(kernel, &mut out, false, av, bv);
            assert_eq!(out, [58.0, 64.0, 139.0, 154.0], "{kernel:?}");
            // a^T (3x2) times a (2x3) is 3x3.
            let mut gram = [0.0; 9];
            matmul_with(kernel, &mut gram, false, av.t(), av);
            let expected = [17.0, 22.0, 27.0, 22.0, 29.0, 36.0, 27.0, 36.0, 45.0];
            assert_eq!(gram, expected, "{kernel:?}");
            // a (2x3) times a^T (3x2): both operands strided.
            let mut outer = [0.0; 4];
            matmul_with(kernel, &mut outer, false, av, av.t());
            assert_eq!(outer, [14.0, 32.0, 32.0, 77.0], "{kernel:?}");
            // accumulate adds onto the output.
            let mut acc = [1.0; 4];
            matmul_with(kernel, &mut acc, true, av, bv);
            assert_eq!(acc, [59.0, 65.0, 140.0, 155.0], "{kernel:?}");
        }
    }

    /// Pseudo-random values of mixed signs and magnitudes, so that rounding order shows.
    fn values(len: usize, seed: u32) -> Vec<f32> {
        let mut state = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
        (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                let unit = (state >> 8) as f32 / (1u32 << 24) as f32 - 0.5;
                unit * [1.0, 1e-3, 37.0, 1e4][(state & 3) as usize]
            })
            .collect()
    }

    /// The definition, one chain per element in order of `k`.
    fn reference(out: &mut [f32], accumulate: bool, a: View<'_>, b: View<'_>) {
        for i in 0..a.rows {
            for j in 0..b.cols {
                let mut c = if accumulate { out[i * b.cols + j] } else { 0.0 };
                for k in 0..a.cols {
                    c = a.get(i, k).mul_add(b.get(k, j), c);
                }
                out[i * b.cols + j] = c;
            }
        }
    }

    #[test]
    fn every_kernel_gives_the_definitions_bits_in_every_layout() {
        let kernels: Vec<_> = Kernel::ALL
            .into_iter()
            .filter(|k| k.is_supported())
            .collect();
        // The networks' shapes (batch 64 and 1, the study's and the highway
        // nets' layers) and ragged ones around the tiles, the vectors and the
        // inner block.
        let shapes = [
            (64, 4, 512),
            (64, 512, 256),
            (64, 256, 64),
            (64, 64, 2),
            (1, 512, 256),
            (32, 25, 64),
            (64, 105, 256),
            (7, 300, 33),
            (13, 257, 17),
            (9, 1, 40),
            (3, 5, 1),
            (50, 513, 23),
        ];
        for (case, &(m, k, n)) in shapes.iter().enumerate() {
            let case = case as u32;
            let a_data = values(m * k, 3 * case);
            let b_data = values(k * n, 3 * case + 1);
            let init = values(m * n, 3 * case + 2);
            let a = View::row_major(&a_data, m, k);
            let b = View::row_major(&b_data, k, n);
            // The same matrices read through transposed views.
            let at_data: Vec<f32> = (0..k * m).map(|x| a.get(x % m, x / m)).collect();
            let bt_data: Vec<f32> = (0..n * k).map(|x| b.get(x % k, x / k)).collect();
            let at = View::row_major(&at_data, k, m).t();
            let bt = View::row_major(&bt_data, n, k).t();
            for accumulate in [false, true] {
                let mut expected = init.clone();
                reference(&mut expected, accumulate, a, b);
                for &kernel in &kernels {
                    for (la, lb) in [(a, b), (at, b), (a, bt), (at, bt)] {
                        let mut out = init.clone();
                        matmul_with(kernel, &mut out, accumulate, la, lb);
                        let same = out
                            .iter()
                            .zip(&expected)
                            .all(|(x, y)| x.to_bits() == y.to_bits());
                        assert!(
                            same,
                            "{kernel:?} {m}x{k}x{n} accumulate {accumulate}, strides a {} {} b {} {}",
                            la.row_stride, la.col_stride, lb.row_stride, lb.col_stride
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_kernel_setting_is_checked() {
        assert_eq!(Kernel::from_setting(None), Ok(Kernel::widest()));
        assert_eq!(Kernel::from_setting(Some("auto")), Ok(Kernel::widest()));
        assert_eq!(Kernel::from_setting(Some("portable")), Ok(Kernel::Portable));
        let err = Kernel::from_setting(Some("sse")).unwrap_err();
        assert!(
            err.contains("allowed values are auto, avx512, avx2, portable"),
            "{err}"
        );
        for kernel in Kernel::ALL {
            let got = Kernel::from_setting(Some(kernel.name()));
            assert_eq!(got.is_ok(), kernel.is_supported(), "{kernel:?}: {got:?}");
        }
    }
}
