//! The box test of an eight-wide node ([`super::bvh8`]), in AVX2 where the processor has
//! it and in SSE (pairs of four-lane operations) where it does not, and the choice between
//! them, made at run time.
//!
//! # Why this module may use `unsafe`
//! The crate forbids `unsafe` everywhere else. The release build targets x86-64-v2, which
//! has no AVX, so the eight-lane test can only use AVX2 from a function compiled for it
//! (`#[target_feature(enable = "avx2")]`), and Rust makes the call into such a function
//! `unsafe`: the caller must know the processor has the feature. Here that is known,
//! because the call is made only when [`has_avx2`] said so (the flag a tree records when
//! it is built). The other `unsafe` blocks are the unaligned loads and stores of eight
//! `f32` from and to `[f32; 8]` arrays, which are always in bounds. Nothing else here is
//! `unsafe`.
//!
//! Both tests compute the same IEEE operations in the same order (subtract, multiply,
//! NaN replacement, `max`/`min` with the same operand order, an ordered `<=`), so they give
//! the same lanes and distances bit for bit: the image does not depend on the machine.
#![allow(unsafe_code)]

use super::bvh8::{Bvh8, Node8, Stack};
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
    /// Per axis, all bits set in every lane when the direction is negative (the near
    /// plane is then the box's maximum): the blend mask that picks near and far planes.
    neg: [[f32; 8]; 3],
    /// Replace NaN slab distances (a ray inside a slab plane, `0 * inf`): safe boxes and a
    /// direction component with an infinite reciprocal.
    fix_nan: bool,
}

impl Query8 {
    /// Prepares `q` for the box tests of kernel `K`.
    #[inline]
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
        let mask = |axis: usize| [f32::from_bits(if q.dir_is_neg[axis] { u32::MAX } else { 0 }); 8];
        Self {
            origin: o.to_array(),
            inv_near: n.to_array(),
            inv_far: f.to_array(),
            neg: [mask(0), mask(1), mask(2)],
            fix_nan: K::NUMERICS.safe_boxes && !i.is_finite(),
        }
    }
}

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

/// One axis of [`Sse::test`]: near and far slab distances of the eight children.
#[inline(always)]
fn sse_slab(n: &Node8, q: &Query8, axis: usize) -> (f32x8, f32x8) {
    let (lo, hi) = (f32x8::from(n.bounds[axis]), f32x8::from(n.bounds[3 + axis]));
    let neg = f32x8::from(q.neg[axis]);
    let (lo, hi) = (neg.select(hi, lo), neg.select(lo, hi));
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
        use std::arch::x86_64::{
            _CMP_LE_OQ, _mm256_cmp_ps, _mm256_max_ps, _mm256_min_ps, _mm256_movemask_ps,
            _mm256_set1_ps, _mm256_storeu_ps,
        };
        // SAFETY: only reached from functions compiled with AVX2 enabled, which are only
        // called when the processor has it (see above); the loads read eight f32 of a
        // `[f32; 8]` and the store writes eight into one, with no alignment required.
        unsafe {
            let (nx, fx) = avx2_slab(n, q, 0);
            let (ny, fy) = avx2_slab(n, q, 1);
            let (nz, fz) = avx2_slab(n, q, 2);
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
}

/// One axis of [`Avx2::test`] (a function, not a closure, so that it is always inlined
/// into the AVX2 body with the intrinsics it calls).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn avx2_slab(
    n: &Node8,
    q: &Query8,
    axis: usize,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    use std::arch::x86_64::{
        _CMP_UNORD_Q, _mm256_blendv_ps, _mm256_cmp_ps, _mm256_loadu_ps, _mm256_mul_ps,
        _mm256_set1_ps, _mm256_sub_ps,
    };
    // SAFETY: as in `Avx2::test`, its only caller.
    unsafe {
        let lo = _mm256_loadu_ps(n.bounds[axis].as_ptr());
        let hi = _mm256_loadu_ps(n.bounds[3 + axis].as_ptr());
        let neg = _mm256_loadu_ps(q.neg[axis].as_ptr());
        let (lo, hi) = (_mm256_blendv_ps(lo, hi, neg), _mm256_blendv_ps(hi, lo, neg));
        let o = _mm256_set1_ps(q.origin[axis]);
        let mut near = _mm256_mul_ps(_mm256_sub_ps(lo, o), _mm256_set1_ps(q.inv_near[axis]));
        let mut far = _mm256_mul_ps(_mm256_sub_ps(hi, o), _mm256_set1_ps(q.inv_far[axis]));
        if q.fix_nan {
            let lo = _mm256_set1_ps(f32::NEG_INFINITY);
            let hi = _mm256_set1_ps(f32::INFINITY);
            near = _mm256_blendv_ps(near, lo, _mm256_cmp_ps::<_CMP_UNORD_Q>(near, near));
            far = _mm256_blendv_ps(far, hi, _mm256_cmp_ps::<_CMP_UNORD_Q>(far, far));
        }
        (near, far)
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
    bvh.walk_any::<Avx2>(q8, stack, root, t_min, t_max, leaf)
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
    bvh.walk_any::<Sse>(q8, stack, root, t_min, t_max, leaf)
}
