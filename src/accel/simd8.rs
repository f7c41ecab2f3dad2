//! The box test of an eight-wide node ([`super::bvh8`]) and the pack test of four
//! triangles ([`super::tri_pack`]), in AVX2 where the processor has it and in SSE (pairs
//! of four-lane operations) or portable lanes where it does not, and the choice between
//! them, made at run time.
//!
//! # Why this module may use `unsafe`
//! The crate forbids `unsafe` everywhere else. The release build targets x86-64-v2, which
//! has no AVX, so the eight-lane test can only use AVX2 from a function compiled for it
//! (`#[target_feature(enable = "avx2")]`), and Rust makes the call into such a function
//! `unsafe`: the caller must know the processor has the feature. Here that is known,
//! because the call is made only when [`has_avx2`] said so (the flag a tree records when
//! it is built). The other `unsafe` blocks are loads and stores that are always in
//! bounds: eight `f32` of a node's bounds row (aligned: rows are 32 bytes in a node
//! aligned to 64, and the row indices a ray chooses are below 6), of a `[f32; 8]`, four of
//! a pack's `[f32; 4]` row, the eight `u16` child counts of a node (SSE2, which every
//! x86-64 processor has: [`zero_lanes`]), and the stores of four f32 into a row of a
//! [`PackFrame`]. Nothing else here is `unsafe`.
//!
//! Both box tests compute the same IEEE operations in the same order (subtract, multiply,
//! NaN replacement, `max`/`min` with the same operand order, an ordered `<=`), so they give
//! the same lanes and distances bit for bit: the image does not depend on the machine.
//! Both pack tests repeat the scalar watertight test's first step lane by lane (f32
//! shear, f64 edge products, one rounding to f32; no fused multiply-add), and a lane they
//! keep is decided by the scalar test itself.
#![allow(unsafe_code)]

use super::bvh8::{Bvh8, Node8, Stack};
use super::tri_pack::{self, PackFrame, PackRay, TriPack};
use crate::geom::RayQuery;
use crate::geom::numerics::Kernel;
use crate::geom::robust::gamma;
use wide::f32x8;

/// A ray prepared for eight-wide box tests: what [`super::bvh4::Query4`] holds, plus the
/// rows of a node's bounds that give each axis's near and far plane.
#[derive(Debug, Clone, Copy)]
pub struct Query8 {
    origin: [f32; 3],
    /// The reciprocal direction for near distances (rounded down for safe boxes).
    inv_near: [f32; 3],
    /// For far distances (rounded up for safe boxes).
    inv_far: [f32; 3],
    /// Per axis, the row of [`Node8::bounds`] that holds the near planes (the minimum,
    /// `axis`, for a direction component that is not negative; the maximum, `3 + axis`,
    /// otherwise) and the row of the far planes: always below 6. Choosing the rows once
    /// per ray picks the same planes a per-lane blend on the sign would. Kept as the
    /// rows' byte offsets in `bounds` (32 bytes a row: below 192), which the AVX2 loads
    /// use as they are (from row numbers, the walk recomputed them at every node).
    near: [usize; 3],
    far: [usize; 3],
    /// Replace NaN slab distances (a ray inside a slab plane, `0 * inf`): safe boxes and a
    /// direction component with an infinite reciprocal.
    fix_nan: bool,
}

impl Query8 {
    /// Prepares `q` for the box tests of kernel `K`. Always inlined, so that a walk that
    /// makes it in its own body ([`intersect_packs`]) keeps it in registers.
    #[inline(always)]
    #[must_use]
    pub fn new<K: Kernel>(q: &RayQuery) -> Self {
        let o = q.ray.origin;
        let i = q.inv_dir;
        let (n, f) = if K::NUMERICS.safe_boxes {
            // As `Query4`: far distances rounded up, near ones down, by `2 gamma(3)`.
            (i * (1.0 - 2.0 * gamma(3)), i * (1.0 + 2.0 * gamma(3)))
        } else {
            (i, i)
        };
        // The axes whose direction is negative, from the sign bits of the reciprocal in one
        // mask: what `q.dir_is_neg` holds (`RayQuery::new` takes it from the same bits).
        let neg = glam::Vec3A::from(i).is_negative_bitmask() as usize;
        let near = |axis: usize| axis + 3 * (neg >> axis & 1);
        let far = |axis: usize| axis + 3 - 3 * (neg >> axis & 1);
        debug_assert_eq!(
            [0, 1, 2].map(|a| neg >> a & 1 == 1),
            q.dir_is_neg,
            "the signs of {q:?}"
        );
        Self {
            origin: o.to_array(),
            inv_near: n.to_array(),
            inv_far: f.to_array(),
            near: [ROW * near(0), ROW * near(1), ROW * near(2)],
            far: [ROW * far(0), ROW * far(1), ROW * far(2)],
            // In SSE lanes: one compare and mask for the three components.
            fix_nan: K::NUMERICS.safe_boxes && !glam::Vec3A::from(i).is_finite(),
        }
    }
}

const _: () = assert!(std::mem::align_of::<Node8>() == 64);

/// The bytes of one row of [`Node8::bounds`] (eight `f32`).
const ROW: usize = 32;
const _: () = assert!(std::mem::size_of::<[f32; 8]>() == ROW);

/// Whether this processor has AVX2.
#[must_use]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// An eight-lane box test: the enter distances of the eight children of `n` and which of
/// them the ray enters within `[t_min, t_max]` (bit `i` for child `i`). A trait with
/// `#[inline(always)]` methods, so that the test is compiled into the body of the walk
/// that uses it (for AVX2: a body compiled for AVX2).
pub(super) trait BoxTest {
    /// Tests the children of `n`.
    fn test(n: &Node8, q: &Query8, t_min: f32, t_max: f32) -> ([f32; 8], u32);
}

/// The first step of the watertight test on a pack of four triangles
/// ([`super::tri_pack`]): the lanes it does not reject. Inlined into the walk like
/// [`BoxTest`].
pub(super) trait PackTest {
    /// The candidate lanes of `p` for the ray `r`. (Both walks use the framed form;
    /// this one is the reference the tests check both instruction sets with.)
    #[cfg(test)]
    fn candidates(p: &TriPack, r: &PackRay) -> u32;
    /// The same lanes, and the pack in the ray's frame written to `out` ([`PackFrame`])
    /// for the scalar test's finish of the lanes kept.
    fn candidates_framed(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> u32;
}

/// What a nearest-hit walk over packed leaves does at a leaf (a leaf child's `first` is
/// its first pack, `count` its triangle count): tests it for the nearest hit before
/// `t_max` and returns its distance. Generic over the pack test, as [`PackLeaves`].
pub(super) trait NearestPacks {
    /// What the walk gives back of the leaf tests at its end (the nearest hit): only
    /// that, not the leaf tests themselves (whose ray forms, copied back to the caller,
    /// cost more than their making).
    type Found;
    /// The nearest hit found.
    fn found(&self) -> Self::Found;
    /// Tests the leaf, with `frame` (the thread's, [`Stack::frame`]) for the packs in
    /// the ray's frame.
    fn nearest<T: PackTest>(
        &mut self,
        frame: &mut PackFrame,
        first: u32,
        count: u32,
        t_max: f32,
    ) -> Option<f32>;
}

/// What a walk over packed leaves does at a leaf: a leaf child's `first` is its first
/// pack, `count` its triangle count. Generic over the pack test, so that the AVX2 walk
/// tests packs in AVX2 and the portable walk in portable code.
pub(super) trait PackLeaves {
    /// Whether the leaf blocks the ray.
    fn any<T: PackTest>(&mut self, first: u32, count: u32) -> bool;
}

/// One axis of [`Sse::test`]: near and far slab distances of the eight children.
#[inline(always)]
fn sse_slab(n: &Node8, q: &Query8, axis: usize) -> (f32x8, f32x8) {
    let lo = f32x8::from(n.bounds[q.near[axis] / ROW]);
    let hi = f32x8::from(n.bounds[q.far[axis] / ROW]);
    let o = f32x8::splat(q.origin[axis]);
    let near = (lo - o) * f32x8::splat(q.inv_near[axis]);
    let far = (hi - o) * f32x8::splat(q.inv_far[axis]);
    if q.fix_nan {
        (
            near.is_nan().select(f32x8::splat(f32::NEG_INFINITY), near),
            far.is_nan().select(f32x8::splat(f32::INFINITY), far),
        )
    } else {
        (near, far)
    }
}

/// The test in SSE, two four-lane halves (`wide`).
pub(super) struct Sse;

impl BoxTest for Sse {
    #[inline(always)]
    fn test(n: &Node8, q: &Query8, t_min: f32, t_max: f32) -> ([f32; 8], u32) {
        let (nx, fx) = sse_slab(n, q, 0);
        let (ny, fy) = sse_slab(n, q, 1);
        let (nz, fz) = sse_slab(n, q, 2);
        let t0 = nx.fast_max(ny).fast_max(nz).fast_max(f32x8::splat(t_min));
        let t1 = fx.fast_min(fy).fast_min(fz).fast_min(f32x8::splat(t_max));
        (t0.to_array(), t0.simd_le(t1).to_bitmask() & n.lanes)
    }
}

impl PackTest for Sse {
    #[cfg(test)]
    #[inline(always)]
    fn candidates(p: &TriPack, r: &PackRay) -> u32 {
        tri_pack::candidates(p, r)
    }

    #[inline(always)]
    fn candidates_framed(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> u32 {
        tri_pack::candidates_framed(p, r, out)
    }
}

/// The test in AVX2: the same operations in the same order, eight lanes at once. Its
/// intrinsics are compiled as AVX2 only inside a function with the feature enabled, so
/// [`Avx2::test`] must be reached only from [`intersect_avx2`] and [`any_hit_avx2`]
/// (it is private to this module, and they are its only users).
#[cfg(target_arch = "x86_64")]
struct Avx2;

#[cfg(target_arch = "x86_64")]
impl BoxTest for Avx2 {
    #[inline(always)]
    fn test(n: &Node8, q: &Query8, t_min: f32, t_max: f32) -> ([f32; 8], u32) {
        // One branch on `fix_nan` per node, not one per axis: each arm is the whole test
        // with the NaN repair compiled in or out (the same operations either way).
        if q.fix_nan {
            avx2_test::<true>(n, q, t_min, t_max)
        } else {
            avx2_test::<false>(n, q, t_min, t_max)
        }
    }
}

/// [`Avx2`]'s box test with the NaN repair compiled in (`FIX_NAN`) or out, for a walk
/// that chooses once per ray ([`intersect_packs_avx2`]) instead of at every node: the
/// same operations as [`Avx2::test`] for the query's `fix_nan`, so the same lanes.
#[cfg(target_arch = "x86_64")]
struct Avx2Fixed<const FIX_NAN: bool>;

#[cfg(target_arch = "x86_64")]
impl<const FIX_NAN: bool> BoxTest for Avx2Fixed<FIX_NAN> {
    #[inline(always)]
    fn test(n: &Node8, q: &Query8, t_min: f32, t_max: f32) -> ([f32; 8], u32) {
        debug_assert_eq!(q.fix_nan, FIX_NAN);
        avx2_test::<FIX_NAN>(n, q, t_min, t_max)
    }
}

/// [`Avx2::test`] with the NaN repair of [`avx2_slab`] when `FIX_NAN` (the caller passes
/// the query's `fix_nan`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx2_test<const FIX_NAN: bool>(
    n: &Node8,
    q: &Query8,
    t_min: f32,
    t_max: f32,
) -> ([f32; 8], u32) {
    use std::arch::x86_64::{
        _CMP_LE_OQ, _mm256_cmp_ps, _mm256_max_ps, _mm256_min_ps, _mm256_movemask_ps,
        _mm256_set1_ps, _mm256_storeu_ps,
    };
    // SAFETY: only reached from functions compiled with AVX2 enabled, which are only
    // called when the processor has it (see above); the loads read eight f32 of a
    // `[f32; 8]` and the store writes eight into one, with no alignment required.
    unsafe {
        let (nx, fx) = avx2_slab::<FIX_NAN>(n, q, 0);
        let (ny, fy) = avx2_slab::<FIX_NAN>(n, q, 1);
        let (nz, fz) = avx2_slab::<FIX_NAN>(n, q, 2);
        let t0 = _mm256_max_ps(
            _mm256_max_ps(_mm256_max_ps(nx, ny), nz),
            _mm256_set1_ps(t_min),
        );
        let t1 = _mm256_min_ps(
            _mm256_min_ps(_mm256_min_ps(fx, fy), fz),
            _mm256_set1_ps(t_max),
        );
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32;
        let mut out = [0.0f32; 8];
        _mm256_storeu_ps(out.as_mut_ptr(), t0);
        (out, mask & n.lanes)
    }
}

/// One axis of [`Avx2::test`] (a function, not a closure, so that it is always inlined
/// into the AVX2 body with the intrinsics it calls).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx2_slab<const FIX_NAN: bool>(
    n: &Node8,
    q: &Query8,
    axis: usize,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::{
        _CMP_UNORD_Q, _mm256_blendv_ps, _mm256_cmp_ps, _mm256_load_ps, _mm256_mul_ps,
        _mm256_set1_ps, _mm256_sub_ps,
    };
    debug_assert!(q.near[axis] < 6 * ROW && q.far[axis] < 6 * ROW);
    debug_assert!(q.near[axis].is_multiple_of(ROW) && q.far[axis].is_multiple_of(ROW));
    // SAFETY: as in `avx2_test`, its only caller. The offsets `near` and `far` are those
    // of rows below 6 (`Query8::new` makes them `ROW` times such a row, and its fields are
    // private to this module), so each load reads the eight f32 of one row of `bounds`;
    // a row starts at a multiple of 32 bytes in a node aligned to 64 (asserted above), as
    // the aligned load requires.
    unsafe {
        let rows = n.bounds.as_ptr().cast::<u8>();
        let lo = _mm256_load_ps(rows.add(q.near[axis]).cast::<f32>());
        let hi = _mm256_load_ps(rows.add(q.far[axis]).cast::<f32>());
        let o = _mm256_set1_ps(q.origin[axis]);
        let mut near = _mm256_mul_ps(_mm256_sub_ps(lo, o), _mm256_set1_ps(q.inv_near[axis]));
        let mut far = _mm256_mul_ps(_mm256_sub_ps(hi, o), _mm256_set1_ps(q.inv_far[axis]));
        if FIX_NAN {
            let lo = _mm256_set1_ps(f32::NEG_INFINITY);
            let hi = _mm256_set1_ps(f32::INFINITY);
            near = _mm256_blendv_ps(near, lo, _mm256_cmp_ps::<_CMP_UNORD_Q>(near, near));
            far = _mm256_blendv_ps(far, hi, _mm256_cmp_ps::<_CMP_UNORD_Q>(far, far));
        }
        (near, far)
    }
}

/// The pack test in AVX (f32 in four lanes, f64 in four lanes): the operations of
/// [`tri_pack::candidates`], in the same order, lane for lane.
#[cfg(target_arch = "x86_64")]
impl PackTest for Avx2 {
    #[cfg(test)]
    #[inline(always)]
    fn candidates(p: &TriPack, r: &PackRay) -> u32 {
        avx2_pack_frame(p, r).0
    }

    #[inline(always)]
    fn candidates_framed(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> u32 {
        use std::arch::x86_64::_mm_storeu_ps;
        // SAFETY: as in `candidates`; each store writes four f32 into one `[f32; 4]` row
        // of `out` (rows 0 to 11 of its 12).
        unsafe {
            let (mask, corners, edges) = avx2_pack_frame(p, r);
            // Stored whatever the mask: a branch on it is mispredicted for about a
            // third of the packs a ray tests, twelve stores cost less.
            let rows = out.rows.as_mut_ptr();
            let store = |k: usize, v| _mm_storeu_ps(rows.add(k).cast::<f32>(), v);
            let [[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]] = corners;
            let [e0, e1, e2] = edges;
            store(0, x0);
            store(1, y0);
            store(2, z0);
            store(3, x1);
            store(4, y1);
            store(5, z1);
            store(6, x2);
            store(7, y2);
            store(8, z2);
            store(9, e0);
            store(10, e1);
            store(11, e2);
            mask
        }
    }
}

/// The pack test in AVX: the kept lanes, the corners in the ray's frame (`x`, `y`, `z`
/// of each) and the edge functions, four lanes each.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::type_complexity)]
fn avx2_pack_frame(
    p: &TriPack,
    r: &PackRay,
) -> (
    u32,
    [[std::arch::x86_64::__m128; 3]; 3],
    [std::arch::x86_64::__m128; 3],
) {
    use std::arch::x86_64::{
        _mm_and_ps, _mm_andnot_ps, _mm_cmpeq_ps, _mm_cmpgt_ps, _mm_cmplt_ps, _mm_movemask_ps,
        _mm_or_ps, _mm_setzero_ps,
    };
    // SAFETY: as in `PackTest for Avx2`, its only caller (only reached from functions
    // compiled with AVX2, called when the processor has it); the loads in `avx2_corner`
    // read four f32 of a `[f32; 4]` row.
    unsafe {
        let c0 = avx2_corner(p, r, 0);
        let c1 = avx2_corner(p, r, 1);
        let c2 = avx2_corner(p, r, 2);
        let ([p0x, p0y, _], [p1x, p1y, _], [p2x, p2y, _]) = (c0, c1, c2);
        let e0 = avx2_edge(p1x, p2y, p1y, p2x);
        let e1 = avx2_edge(p2x, p0y, p2y, p0x);
        let e2 = avx2_edge(p0x, p1y, p0y, p1x);
        let z = _mm_setzero_ps();
        let zero = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(e0, z), _mm_cmpeq_ps(e1, z)),
            _mm_cmpeq_ps(e2, z),
        );
        let neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(e0, z), _mm_cmplt_ps(e1, z)),
            _mm_cmplt_ps(e2, z),
        );
        let pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(e0, z), _mm_cmpgt_ps(e1, z)),
            _mm_cmpgt_ps(e2, z),
        );
        let reject = _mm_movemask_ps(_mm_andnot_ps(zero, _mm_and_ps(neg, pos))) as u32;
        (!reject & 0xF, [c0, c1, c2], [e0, e1, e2])
    }
}

/// Corner `c` of the four lanes, translated, permuted and sheared: `(x + sx z, y + sy z,
/// z)`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx2_corner(p: &TriPack, r: &PackRay, c: usize) -> [std::arch::x86_64::__m128; 3] {
    use std::arch::x86_64::{_mm_add_ps, _mm_loadu_ps, _mm_mul_ps, _mm_set1_ps, _mm_sub_ps};
    debug_assert!(c < 3 && r.row(c, 0) < 9 && r.row(c, 1) < 9 && r.row(c, 2) < 9);
    // SAFETY: as in `PackTest for Avx2`, its only caller (with `c` below 3, from
    // `avx2_pack_frame`). `r.row(c, j)` is `3 c + k[j]` with `k[j]` below 3 (`PackRay`
    // keeps its axes private and makes them so), so below 9: each load reads the four
    // f32 of one of the pack's nine rows.
    unsafe {
        let rows = p.rows.as_ptr();
        let x = _mm_loadu_ps(rows.add(r.row(c, 0)).cast::<f32>());
        let y = _mm_loadu_ps(rows.add(r.row(c, 1)).cast::<f32>());
        let z = _mm_loadu_ps(rows.add(r.row(c, 2)).cast::<f32>());
        let x = _mm_sub_ps(x, _mm_set1_ps(r.o[0]));
        let y = _mm_sub_ps(y, _mm_set1_ps(r.o[1]));
        let z = _mm_sub_ps(z, _mm_set1_ps(r.o[2]));
        [
            _mm_add_ps(x, _mm_mul_ps(_mm_set1_ps(r.sx), z)),
            _mm_add_ps(y, _mm_mul_ps(_mm_set1_ps(r.sy), z)),
            z,
        ]
    }
}

/// [`crate::geom::triangle::edge`] in four lanes: `a*b - c*d` in f64 (the products
/// exact), rounded once to f32.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx2_edge(
    a: std::arch::x86_64::__m128,
    b: std::arch::x86_64::__m128,
    c: std::arch::x86_64::__m128,
    d: std::arch::x86_64::__m128,
) -> std::arch::x86_64::__m128 {
    use std::arch::x86_64::{_mm256_cvtpd_ps, _mm256_cvtps_pd, _mm256_mul_pd, _mm256_sub_pd};
    // SAFETY: as in `PackTest for Avx2`, its only caller; no memory is touched.
    unsafe {
        let ab = _mm256_mul_pd(_mm256_cvtps_pd(a), _mm256_cvtps_pd(b));
        let cd = _mm256_mul_pd(_mm256_cvtps_pd(c), _mm256_cvtps_pd(d));
        _mm256_cvtpd_ps(_mm256_sub_pd(ab, cd))
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn intersect_avx2(
    bvh: &Bvh8,
    q8: &Query8,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
) -> f32 {
    bvh.walk::<Avx2>(q8, stack, root, t_min, t_max, leaf)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn any_hit_avx2(
    bvh: &Bvh8,
    q8: &Query8,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaf: impl FnMut(u32, u32) -> bool,
) -> bool {
    bvh.walk_any::<Avx2, false>(q8, stack, root, t_min, t_max, leaf)
}

/// The nearest-first walk of `bvh` from inner node `root`, with the AVX2 test when `avx2`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn intersect(
    bvh: &Bvh8,
    avx2: bool,
    q8: &Query8,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is `has_avx2()` of this processor, recorded when `bvh` was built.
        return unsafe { intersect_avx2(bvh, q8, stack, root, t_min, t_max, leaf) };
    }
    let _ = avx2;
    bvh.walk::<Sse>(q8, stack, root, t_min, t_max, leaf)
}

/// The any-hit walk of `bvh` from inner node `root`, with the AVX2 test when `avx2`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn any_hit(
    bvh: &Bvh8,
    avx2: bool,
    q8: &Query8,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaf: impl FnMut(u32, u32) -> bool,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: as in `intersect`.
        return unsafe { any_hit_avx2(bvh, q8, stack, root, t_min, t_max, leaf) };
    }
    let _ = avx2;
    bvh.walk_any::<Sse, false>(q8, stack, root, t_min, t_max, leaf)
}

/// The ray's eight-wide form and the leaf tests (with the ray's pack form) are made here,
/// inside the body compiled for AVX2, from the query: made by the caller they went
/// through memory (their fields stored, then loaded back at the walk's start).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn intersect_packs_avx2<K: Kernel, L: NearestPacks>(
    bvh: &Bvh8,
    q: &RayQuery,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    make: impl FnOnce() -> L,
) -> L::Found {
    let q8 = Query8::new::<K>(q);
    let mut leaves = make();
    let Stack { entries, frame, .. } = stack;
    // The NaN repair chosen once for the whole walk: two walks, one with it, one without
    // (nearly every ray), instead of a branch at every node. Each has its own leaf
    // closure: one closure called from both would be kept out of line.
    if q8.fix_nan {
        bvh.walk_entries::<Avx2Fixed<true>>(&q8, entries, root, t_min, t_max, |f, c, t| {
            leaves.nearest::<Avx2>(frame, f, c, t)
        });
    } else {
        bvh.walk_entries::<Avx2Fixed<false>>(&q8, entries, root, t_min, t_max, |f, c, t| {
            leaves.nearest::<Avx2>(frame, f, c, t)
        });
    }
    leaves.found()
}

/// [`intersect_packs_avx2`] with the SSE box test and the portable pack test. Out of
/// line, so that the choice between them ([`intersect_packs`]) stays small enough to be
/// inlined into the caller.
#[inline(never)]
fn intersect_packs_sse<K: Kernel, L: NearestPacks>(
    bvh: &Bvh8,
    q: &RayQuery,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    make: impl FnOnce() -> L,
) -> L::Found {
    let q8 = Query8::new::<K>(q);
    let mut leaves = make();
    let Stack { entries, frame, .. } = stack;
    bvh.walk_entries::<Sse>(&q8, entries, root, t_min, t_max, |first, count, t_max| {
        leaves.nearest::<Sse>(frame, first, count, t_max)
    });
    leaves.found()
}

/// The nearest-first walk of `bvh` over packed leaves from inner node `root`, for the ray
/// of `q` with the box tests of kernel `K` and the leaf tests `make` makes: box and pack
/// tests in AVX2 when `avx2`, portable otherwise. Returns what the leaf tests found
/// ([`NearestPacks::found`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn intersect_packs<K: Kernel, L: NearestPacks>(
    bvh: &Bvh8,
    avx2: bool,
    q: &RayQuery,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    make: impl FnOnce() -> L,
) -> L::Found {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: as in `intersect`.
        return unsafe { intersect_packs_avx2::<K, L>(bvh, q, stack, root, t_min, t_max, make) };
    }
    let _ = avx2;
    intersect_packs_sse::<K, L>(bvh, q, stack, root, t_min, t_max, make)
}

/// As [`intersect_packs_avx2`], the ray's eight-wide form and the leaf tests are made
/// here, inside the body compiled for AVX2, from the query.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn any_hit_packs_avx2<K: Kernel, L: PackLeaves>(
    bvh: &Bvh8,
    q: &RayQuery,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaves: impl FnOnce() -> L,
) -> bool {
    let q8 = Query8::new::<K>(q);
    let mut leaves = leaves();
    bvh.walk_any::<Avx2, true>(&q8, stack, root, t_min, t_max, |first, count| {
        leaves.any::<Avx2>(first, count)
    })
}

/// The any-hit walk of `bvh` over packed leaves from inner node `root`, for the ray of
/// `q` with the box tests of kernel `K` and the leaf tests `leaves` makes, as
/// [`intersect_packs`].
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn any_hit_packs<K: Kernel, L: PackLeaves>(
    bvh: &Bvh8,
    avx2: bool,
    q: &RayQuery,
    stack: &mut Stack,
    root: u32,
    t_min: f32,
    t_max: f32,
    leaves: impl FnOnce() -> L,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: as in `intersect`.
        return unsafe { any_hit_packs_avx2::<K, L>(bvh, q, stack, root, t_min, t_max, leaves) };
    }
    let _ = avx2;
    let q8 = Query8::new::<K>(q);
    let mut leaves = leaves();
    bvh.walk_any::<Sse, true>(&q8, stack, root, t_min, t_max, |first, count| {
        leaves.any::<Sse>(first, count)
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn any_packs_avx2<L: PackLeaves>(leaves: &mut L, first: u32, count: u32) -> bool {
    leaves.any::<Avx2>(first, count)
}

/// One leaf's test of an any-hit walk over packs, outside the walk (the shadow cache's
/// remembered leaf, [`super::mesh_tree`]): the AVX2 pack test when `avx2`, portable
/// otherwise, as the walk's own leaf tests.
#[inline]
pub(super) fn any_packs<L: PackLeaves>(avx2: bool, leaves: &mut L, first: u32, count: u32) -> bool {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: as in `intersect`.
        return unsafe { any_packs_avx2(leaves, first, count) };
    }
    let _ = avx2;
    leaves.any::<Sse>(first, count)
}

/// Bit `i` set when `count[i]` is 0 (a wide node's inner children, [`super::bvh8`]): one
/// SSE2 compare of the eight counts and a move of its mask, where the lane-by-lane loop
/// cost about 24 instructions a node. SSE2 is part of every x86-64 processor, so no run-time
/// check is needed; elsewhere, the loop.
#[inline(always)]
#[must_use]
pub(super) fn zero_lanes(count: &[u16; 8]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            __m128i, _mm_cmpeq_epi16, _mm_loadu_si128, _mm_movemask_epi8, _mm_packs_epi16,
            _mm_setzero_si128,
        };
        // SAFETY: SSE2 is in the x86-64 baseline, so these intrinsics run on every
        // processor this code is compiled for; the load reads the 16 bytes of `count`,
        // with no alignment required.
        unsafe {
            let v = _mm_loadu_si128(count.as_ptr().cast::<__m128i>());
            let zero = _mm_cmpeq_epi16(v, _mm_setzero_si128());
            // Each 16-bit lane of all ones or zeros packs to one byte of the same.
            (_mm_movemask_epi8(_mm_packs_epi16(zero, zero)) as u32) & 0xFF
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut bits = 0;
        for (lane, &c) in count.iter().enumerate() {
            bits |= u32::from(c == 0) << lane;
        }
        bits
    }
}

/// The AVX2 pack test, for tests: `None` when this processor has no AVX2.
#[cfg(test)]
pub(super) fn candidates_avx2(p: &TriPack, r: &PackRay) -> Option<u32> {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn run(p: &TriPack, r: &PackRay) -> u32 {
            <Avx2 as PackTest>::candidates(p, r)
        }
        if has_avx2() {
            // SAFETY: the processor has AVX2 (checked just now).
            return Some(unsafe { run(p, r) });
        }
    }
    let _ = (p, r);
    None
}

/// The AVX2 pack test with its frame, for tests: `None` when this processor has no AVX2.
#[cfg(test)]
pub(super) fn candidates_framed_avx2(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> Option<u32> {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn run(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> u32 {
            <Avx2 as PackTest>::candidates_framed(p, r, out)
        }
        if has_avx2() {
            // SAFETY: the processor has AVX2 (checked just now).
            return Some(unsafe { run(p, r, out) });
        }
    }
    let _ = (p, r, out);
    None
}
