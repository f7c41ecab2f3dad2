//! Four spheres tested against one ray at once, with 4-lane SIMD (the `wide` crate).
//!
//! Leaves of the sphere BVH hold packs of up to four spheres. Each lane computes exactly
//! what [`Sphere::intersect`] (or, for the naive kernel, [`Sphere::intersect_naive`])
//! computes for its sphere, operation for operation, so a pack and the scalar test agree to
//! the last bit (a test checks it).

use super::ray::Ray;
use super::sphere::Sphere;
use wide::f32x4;

/// Up to four spheres, coordinates by lane; one cache line.
///
/// An empty lane has a NaN centre: every comparison of its discriminant is false, so it
/// never reports a hit (and no mask of the lanes in use is needed).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct SpherePack {
    cx: f32x4,
    cy: f32x4,
    cz: f32x4,
    r: f32x4,
}

/// A ray splatted into four lanes.
#[derive(Debug, Clone, Copy)]
pub struct Ray4 {
    o: [f32x4; 3],
    d: [f32x4; 3],
}

impl Ray4 {
    /// `ray` in every lane.
    #[inline]
    #[must_use]
    pub fn new(ray: &Ray) -> Self {
        let (o, d) = (ray.origin, ray.dir);
        Self {
            o: [f32x4::splat(o.x), f32x4::splat(o.y), f32x4::splat(o.z)],
            d: [f32x4::splat(d.x), f32x4::splat(d.y), f32x4::splat(d.z)],
        }
    }
}

#[inline(always)]
fn dot(a: &[f32x4; 3], b: &[f32x4; 3]) -> f32x4 {
    // The order of glam's `Vec3::dot`: (x + y) + z.
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl SpherePack {
    /// A pack of `spheres` (one to four).
    ///
    /// # Panics
    /// If `spheres` is empty or holds more than four.
    #[must_use]
    pub fn new(spheres: &[Sphere]) -> Self {
        Self::from_fn(spheres.len(), |lane| spheres[lane])
    }

    /// A pack of the `n` spheres `sphere(0)`, ..., `sphere(n - 1)` (one to four).
    ///
    /// # Panics
    /// If `n` is not one to four.
    #[inline]
    #[must_use]
    pub fn from_fn(n: usize, sphere: impl Fn(usize) -> Sphere) -> Self {
        assert!((1..=4).contains(&n), "a pack holds one to four spheres");
        let mut c = [[f32::NAN; 4]; 3];
        let mut r = [1f32; 4];
        for lane in 0..n {
            let s = sphere(lane);
            let center = s.center();
            c[0][lane] = center.x;
            c[1][lane] = center.y;
            c[2][lane] = center.z;
            r[lane] = s.radius();
        }
        Self {
            cx: f32x4::from(c[0]),
            cy: f32x4::from(c[1]),
            cz: f32x4::from(c[2]),
            r: f32x4::from(r),
        }
    }

    /// `o - c` per lane.
    #[inline(always)]
    fn offset(&self, ray: &Ray4) -> [f32x4; 3] {
        [ray.o[0] - self.cx, ray.o[1] - self.cy, ray.o[2] - self.cz]
    }

    /// The smaller root per lane, as [`Sphere::intersect`] computes it, and the lanes whose
    /// root lies in `[t_min, t_max]` (bit `i` for lane `i`).
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray4, t_min: f32, t_max: f32) -> ([f32; 4], u32) {
        let f = self.offset(ray);
        let b = -dot(&f, &ray.d);
        let l = [
            f[0] + ray.d[0] * b,
            f[1] + ray.d[1] * b,
            f[2] + ray.d[2] * b,
        ];
        let r2 = self.r * self.r;
        let disc = r2 - dot(&l, &l);
        let zero = f32x4::ZERO;
        let real = disc.simd_ge(zero);
        if !real.any() {
            // Most packs a ray reaches are missed: skip the root and its division.
            return ([0.0; 4], 0);
        }
        let c = dot(&f, &f) - r2;
        let s = disc.sqrt();
        let q = b + b.is_sign_negative().select(-s, s);
        let q_zero = q.simd_eq(zero);
        let r0 = q_zero.select(zero, c / q);
        let r1 = q_zero.select(zero, q);
        let t = r0.min(r1);
        let ok = real & t.simd_ge(f32x4::splat(t_min)) & t.simd_le(f32x4::splat(t_max));
        (t.to_array(), ok.to_bitmask())
    }

    /// The textbook root per lane, as [`Sphere::intersect_naive`] computes it.
    #[inline]
    #[must_use]
    pub fn intersect_naive(&self, ray: &Ray4, t_min: f32, t_max: f32) -> ([f32; 4], u32) {
        let f = self.offset(ray);
        let b = f32x4::splat(2.0) * dot(&ray.d, &f);
        let k = dot(&f, &f) - self.r * self.r;
        let disc = b * b - f32x4::splat(4.0) * k;
        let zero = f32x4::ZERO;
        let real = disc.simd_ge(zero);
        if !real.any() {
            return ([0.0; 4], 0);
        }
        let t = (-b - disc.sqrt()) / f32x4::splat(2.0);
        let ok = real & t.simd_ge(f32x4::splat(t_min)) & t.simd_le(f32x4::splat(t_max));
        (t.to_array(), ok.to_bitmask())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    use crate::rng::Rng;

    #[test]
    fn lanes_agree_with_the_scalar_tests_to_the_bit() {
        let mut rng = Rng::seeded(0x1234_5678_9abc_def1);
        for _ in 0..5000 {
            let n = 1 + (rng.f32() * 4.0) as usize % 4;
            let spheres: Vec<Sphere> = (0..n)
                .map(|_| {
                    Sphere::new(
                        Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 20.0 - 10.0,
                        0.01 + rng.f32() * 3.0,
                    )
                })
                .collect();
            let pack = SpherePack::new(&spheres);
            let o = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 40.0 - 20.0;
            let target =
                spheres[0].center() + Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0;
            let Some(d) = (target - o).try_normalize() else {
                continue;
            };
            let ray = Ray::new(o, d);
            let r4 = Ray4::new(&ray);
            let (t, mask) = pack.intersect(&r4, 1e-5, f32::INFINITY);
            let (tn, mask_n) = pack.intersect_naive(&r4, 1e-5, f32::INFINITY);
            for (lane, s) in spheres.iter().enumerate() {
                let scalar = s.intersect(&ray, 1e-5, f32::INFINITY);
                assert_eq!(
                    scalar.map(f32::to_bits),
                    (mask >> lane & 1 == 1).then(|| t[lane].to_bits())
                );
                let naive = s.intersect_naive(&ray, 1e-5, f32::INFINITY);
                assert_eq!(
                    naive.map(f32::to_bits),
                    (mask_n >> lane & 1 == 1).then(|| tn[lane].to_bits())
                );
            }
            assert_eq!(mask >> n, 0, "empty lanes never hit");
        }
    }
}
