//! Triangles (contracts.md, "Triangle"): the assignment's Moller-Trumbore test, and the
//! watertight test of Woop, Benthin and Wald (JCGT 2013) that closed meshes need.

use super::bbox::Aabb;
use super::ray::Ray;
use super::robust::{gamma, is_zero, nearly_parallel};
use super::{canonical_vec, vec_approx_eq};
use crate::diagnostic::{Diagnostic, finite_vec, vec3};
use glam::{DVec3, Vec2, Vec3};
use std::hash::{Hash, Hasher};

/// A triangle with corners `a`, `b`, `c`.
#[derive(Debug, Clone, Copy)]
pub struct Triangle {
    /// First corner.
    pub a: Vec3,
    /// Second corner.
    pub b: Vec3,
    /// Third corner.
    pub c: Vec3,
}

/// A ray/triangle hit: the distance and the barycentric weights `(s, t)` of the second and
/// third corner (the UV of contracts.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    /// Distance along the ray.
    pub t: f32,
    /// Barycentric weights of `b` and `c`.
    pub bary: Vec2,
}

impl Triangle {
    /// The triangle `a, b, c`.
    #[must_use]
    pub const fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        Self { a, b, c }
    }

    /// The min/max of the corners.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        Aabb::new(
            self.a.min(self.b).min(self.c),
            self.a.max(self.b).max(self.c),
        )
    }

    /// `(c - a) x (b - a)`: twice the area, along the normal of contracts.md.
    #[must_use]
    pub fn scaled_normal(&self) -> Vec3 {
        (self.c - self.a).cross(self.b - self.a)
    }

    /// `(c - a) x (b - a)` in f64, with its edges: for any finite corners neither the
    /// products nor the squared length can overflow or underflow, and the direction is
    /// accurate to about 1e-16 relative to `|c - a| |b - a|`.
    fn scaled_normal_f64(&self) -> (DVec3, DVec3, DVec3) {
        let (a, b, c) = (self.a.as_dvec3(), self.b.as_dvec3(), self.c.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        (e2.cross(e1), e1, e2)
    }

    /// The unit geometric normal `normalize((c - a) x (b - a))`, computed in f64 so that it
    /// is right for slivers and for triangles whose f32 cross product would overflow (edges
    /// longer than about 1e19) or underflow (shorter than about 1e-19); `(0, 1, 0)` for a
    /// degenerate triangle.
    #[must_use]
    pub fn normal(&self) -> Vec3 {
        let (n, _, _) = self.scaled_normal_f64();
        let len = n.length();
        if len > 0.0 && len.is_finite() {
            (n / len).as_vec3()
        } else {
            Vec3::Y
        }
    }

    /// Whether the triangle has no area: a corner is not finite, or the corners lie on one
    /// line up to the rounding of the f64 cross product (`|(c - a) x (b - a)|` at most
    /// `4 eps_f64 |b - a| |c - a|`, a sine below 1e-15), so that no normal direction can be
    /// told. The test is scale-free: a triangle of any size, 1e-30 or 1e30, with a
    /// well-defined normal is kept.
    #[must_use]
    pub fn is_degenerate(&self) -> bool {
        let (n, e1, e2) = self.scaled_normal_f64();
        // Written so that NaN (a corner not finite) counts as degenerate.
        let resolved = n.length() > 4.0 * f64::EPSILON * e1.length() * e2.length();
        !resolved
    }

    /// The watertight ray/triangle test (Woop, Benthin, Wald 2013, as in pbrt-v4): the
    /// triangle is sheared into the ray's frame and the edge functions are evaluated there,
    /// falling back to f64 when one is exactly zero, so a ray through an edge shared by two
    /// triangles hits at least one of them. Hits nearer than the distance's own error bound
    /// are refused.
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<TriangleHit> {
        intersect_watertight(self.a, self.b, self.c, ray, t_min, t_max)
    }

    /// The Moller-Trumbore test of the assignment: `e1 = b - a`, `e2 = c - a`, a determinant
    /// that is zero within EPS misses, barycentrics `s, t >= 0`, `s + t <= 1`. (Quirk fixed:
    /// the distance, not the barycentric t, is compared with `[t_min, t_max]`.)
    #[inline]
    #[must_use]
    pub fn intersect_moller_trumbore(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        intersect_moller_trumbore(self.a, self.b, self.c, ray, t_min, t_max)
    }

    /// The point with barycentric weights `bary` of `b` and `c`, and a bound on its rounding
    /// error (pbrt-v4: `gamma(7)` times the sum of the weighted corners' magnitudes).
    #[inline]
    #[must_use]
    pub fn hit_point(&self, bary: Vec2) -> (Vec3, Vec3) {
        let b0 = 1.0 - bary.x - bary.y;
        let (p0, p1, p2) = (self.a * b0, self.b * bary.x, self.c * bary.y);
        let p = p0 + p1 + p2;
        let error = (p0.abs() + p1.abs() + p2.abs()) * gamma(7);
        (p, error)
    }

    /// Whether two triangles agree within EPS corner by corner.
    #[must_use]
    pub fn approx_eq(&self, other: &Triangle) -> bool {
        vec_approx_eq(self.a, other.a)
            && vec_approx_eq(self.b, other.b)
            && vec_approx_eq(self.c, other.c)
    }
}

/// Exact equality of the canonical form (`-0.0 == 0.0`); see [`Triangle::approx_eq`].
impl PartialEq for Triangle {
    fn eq(&self, other: &Self) -> bool {
        canonical_vec(self.a) == canonical_vec(other.a)
            && canonical_vec(self.b) == canonical_vec(other.b)
            && canonical_vec(self.c) == canonical_vec(other.c)
    }
}

impl Eq for Triangle {}

impl Hash for Triangle {
    fn hash<H: Hasher>(&self, state: &mut H) {
        canonical_vec(self.a).hash(state);
        canonical_vec(self.b).hash(state);
        canonical_vec(self.c).hash(state);
    }
}

/// Moller-Trumbore on corners `a, b, c`; see [`Triangle::intersect_moller_trumbore`].
#[inline]
#[must_use]
pub fn intersect_moller_trumbore(
    a: Vec3,
    b: Vec3,
    c: Vec3,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let e1 = b - a;
    let e2 = c - a;
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if is_zero(det) {
        return None;
    }
    let inv = 1.0 / det;
    let tv = ray.origin - a;
    let s = tv.dot(p) * inv;
    if !(0.0..=1.0).contains(&s) {
        return None;
    }
    let q = tv.cross(e1);
    let bt = ray.dir.dot(q) * inv;
    if bt < 0.0 || s + bt > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= t_min && t <= t_max).then_some(TriangleHit {
        t,
        bary: Vec2::new(s, bt),
    })
}

/// A ray prepared for the watertight test, once per ray (Woop et al.): the permutation
/// that makes its largest direction component z, and the shear that turns it into +z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatertightRay {
    origin: Vec3,
    k: [usize; 3],
    sx: f32,
    sy: f32,
    sz: f32,
}

impl WatertightRay {
    /// Prepares `ray`.
    #[inline]
    #[must_use]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        let kz = d.abs().max_position();
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let sz = 1.0 / d[kz];
        Self {
            origin: ray.origin,
            k: [kx, ky, kz],
            sx: -d[kx] * sz,
            sy: -d[ky] * sz,
            sz,
        }
    }

    /// [`Self::new`] for the ray of `q`, whose reciprocal direction is already computed:
    /// `1 / d[kz]` is `q.inv_dir[kz]` (the same division, correctly rounded, so the same
    /// bits), so the shear costs no second division.
    #[inline(always)]
    #[must_use]
    pub fn from_query(q: &super::ray::RayQuery) -> Self {
        let d = q.ray.dir;
        // `kz` is below 3; the `min` makes that plain, so the table needs no check. The
        // table holds what `new` computes: the next axis, then the one after.
        let kz = d.abs().max_position().min(2);
        let [kx, ky] = [[1, 2], [2, 0], [0, 1]][kz];
        let sz = q.inv_dir[kz];
        Self {
            origin: q.ray.origin,
            k: [kx, ky, kz],
            sx: -d[kx] * sz,
            sy: -d[ky] * sz,
            sz,
        }
    }

    /// What a test of several triangles at once needs to repeat this ray's arithmetic lane
    /// by lane (`accel::tri_pack`): the permutation `k` (the axes that become x, y, z),
    /// the origin's components in that order, and the shears `sx`, `sy`.
    #[cfg(test)]
    #[inline(always)]
    #[must_use]
    pub(crate) fn lanes(&self) -> ([usize; 3], [f32; 3], f32, f32) {
        let o = self.origin.to_array();
        (
            self.k,
            [o[self.k[0]], o[self.k[1]], o[self.k[2]]],
            self.sx,
            self.sy,
        )
    }

    /// The scale of z, `1 / d[kz]`: all the finish of the test
    /// ([`finish_watertight`]) needs of the ray.
    #[cfg(test)]
    #[inline(always)]
    #[must_use]
    pub(crate) fn sz(&self) -> f32 {
        self.sz
    }

    /// `p - origin`, permuted.
    #[inline(always)]
    fn local(&self, p: Vec3) -> Vec3 {
        let v = (p - self.origin).to_array();
        Vec3::new(v[self.k[0]], v[self.k[1]], v[self.k[2]])
    }
}

/// `a*b - c*d` with an exact sign: the f32 products are exact in f64, so only the
/// difference is rounded, once, before the cast back. Two triangles sharing an edge get
/// exactly opposite values for it, so no ray slips between them.
#[inline(always)]
pub(crate) fn edge(a: f32, b: f32, c: f32, d: f32) -> f32 {
    edge_f64(a, b, c, d) as f32
}

/// [`edge`] before its rounding to f32: the products are exact in f64, the difference
/// rounded once.
#[inline(always)]
fn edge_f64(a: f32, b: f32, c: f32, d: f32) -> f64 {
    f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d)
}

/// The watertight test on corners `a, b, c`; see [`Triangle::intersect`].
#[inline]
#[must_use]
pub fn intersect_watertight(
    a: Vec3,
    b: Vec3,
    c: Vec3,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    intersect_watertight_prepared(a, b, c, &WatertightRay::new(ray), t_min, t_max)
}

/// The watertight test with the ray's permutation and shear already computed.
#[inline]
#[must_use]
pub fn intersect_watertight_prepared(
    a: Vec3,
    b: Vec3,
    c: Vec3,
    w: &WatertightRay,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    // Translate to the ray origin, permute, shear so the ray runs along +z.
    let mut p0 = w.local(a);
    let mut p1 = w.local(b);
    let mut p2 = w.local(c);
    p0.x += w.sx * p0.z;
    p0.y += w.sy * p0.z;
    p1.x += w.sx * p1.z;
    p1.y += w.sy * p1.z;
    p2.x += w.sx * p2.z;
    p2.y += w.sy * p2.z;
    let e0 = edge(p1.x, p2.y, p1.y, p2.x);
    let e1 = edge(p2.x, p0.y, p2.y, p0.x);
    let e2 = edge(p0.x, p1.y, p0.y, p1.x);
    finish_watertight([p0, p1, p2], [e0, e1, e2], w.sz, t_min, t_max)
}

/// The rest of the watertight test, from the corners in the ray's frame (translated to
/// its origin, permuted, x and y sheared, z not yet scaled) and the three edge functions
/// as [`edge`] rounds them: what [`intersect_watertight_prepared`] computes first, and
/// what a pack test of four triangles ([`crate::accel`]'s `tri_pack`) has already
/// computed, lane by lane with the same operations, for the lanes it keeps. Of the ray's
/// preparation only the scale of z is left to use (`sz`, [`WatertightRay::sz`]).
#[inline(always)]
#[must_use]
pub(crate) fn finish_watertight(
    p: [Vec3; 3],
    e: [f32; 3],
    sz: f32,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let [mut p0, mut p1, mut p2] = p;
    let [e0, e1, e2] = e;
    // An edge function that rounds to 0 in f32 is either exactly 0 (the ray through an edge)
    // or a product too small for f32: a triangle within about 1e-22 of the ray, whose
    // products of two coordinates underflow. Then all three are taken in f64, unrounded,
    // which keeps their signs (pbrt-v4 falls back to double the same way). For coordinates
    // above about 1e-15 a nonzero difference of two f32 products is never that small, so
    // the fallback changes nothing there.
    let (e0d, e1d, e2d) = if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        (
            edge_f64(p1.x, p2.y, p1.y, p2.x),
            edge_f64(p2.x, p0.y, p2.y, p0.x),
            edge_f64(p0.x, p1.y, p0.y, p1.x),
        )
    } else {
        (f64::from(e0), f64::from(e1), f64::from(e2))
    };
    if (e0d < 0.0 || e1d < 0.0 || e2d < 0.0) && (e0d > 0.0 || e1d > 0.0 || e2d > 0.0) {
        return None;
    }
    p0.z *= sz;
    p1.z *= sz;
    p2.z *= sz;
    // The determinant and the scaled distance in f64: an edge function is a product of two
    // coordinates and `t_scaled` of three, which overflows f32 for triangles beyond about
    // 1e12 from the ray origin (issue 10: meshes vanished from 1e13 on) and underflows for
    // tiny ones. In f64 the sums and products of f32 values neither overflow nor lose
    // the sign; t is rounded to f32 once.
    let det = e0d + e1d + e2d;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let t_scaled = e0d * f64::from(p0.z) + e1d * f64::from(p1.z) + e2d * f64::from(p2.z);
    // Early out before the division: the hit must be in front of the origin.
    if (det < 0.0 && t_scaled >= 0.0) || (det > 0.0 && t_scaled <= 0.0) {
        return None;
    }
    let inv_det = 1.0 / det;
    let t = (t_scaled * inv_det) as f32;
    if t < t_min || t > t_max {
        return None;
    }
    // Refuse t that is not certainly positive given the rounding of the computation above
    // (pbrt-v4, "Managing Rounding Error", triangle t bound).
    let max_zt = Vec3::new(p0.z, p1.z, p2.z).abs().max_element();
    let delta_z = gamma(3) * max_zt;
    let max_xt = Vec3::new(p0.x, p1.x, p2.x).abs().max_element();
    let max_yt = Vec3::new(p0.y, p1.y, p2.y).abs().max_element();
    let delta_x = gamma(5) * (max_xt + max_zt);
    let delta_y = gamma(5) * (max_yt + max_zt);
    // The bound in f64 too (its products of three coordinates overflow f32 as t_scaled does).
    let (max_zt, max_xt, max_yt) = (f64::from(max_zt), f64::from(max_xt), f64::from(max_yt));
    let (delta_x, delta_y, delta_z) = (f64::from(delta_x), f64::from(delta_y), f64::from(delta_z));
    let g2 = f64::from(gamma(2));
    let delta_e = 2.0 * (g2 * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0d.abs().max(e1d.abs()).max(e2d.abs());
    let delta_t = 3.0
        * (f64::from(gamma(3)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
        * inv_det.abs();
    if f64::from(t) <= delta_t {
        return None;
    }
    Some(TriangleHit {
        t,
        bary: Vec2::new((e1d * inv_det) as f32, (e2d * inv_det) as f32),
    })
}

impl Triangle {
    /// The triangle `a, b, c`.
    ///
    /// # Errors
    /// Invalid argument: a corner not finite (`a`, `b`, `c` in that order), or the triangle
    /// degenerate (its corners collinear or coincident: no area, no normal).
    pub fn try_new(a: Vec3, b: Vec3, c: Vec3) -> Result<Self, Diagnostic> {
        finite_vec("a", "triangle corner a", a)?;
        finite_vec("b", "triangle corner b", b)?;
        finite_vec("c", "triangle corner c", c)?;
        let tri = Triangle::new(a, b, c);
        if nearly_parallel(b - a, c - a) || tri.is_degenerate() {
            return Err(Diagnostic::invalid(
                "c",
                format!(
                    "triangle is degenerate (its corners lie on one line), found {}, {} and {}",
                    vec3(a),
                    vec3(b),
                    vec3(c)
                ),
            )
            .with_label("collinear with a and b"));
        }
        Ok(tri)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The preparation from a ray's query is the plain one, bit for bit, on random rays
    /// and on rays with zero (either sign), tiny, huge, infinite and NaN components.
    #[test]
    fn watertight_ray_from_query_is_the_plain_preparation() {
        let bits = |w: &WatertightRay| {
            (
                w.origin.to_array().map(f32::to_bits),
                w.k,
                [w.sx, w.sy, w.sz].map(f32::to_bits),
            )
        };
        let mut rng = crate::rng::Rng::seeded(0x9e37_79b9_7f4a_7c15);
        let mut dirs: Vec<Vec3> = (0..2000)
            .map(|_| Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, rng.f32() - 0.5))
            .filter_map(Vec3::try_normalize)
            .collect();
        for special in [0.0, -0.0, 1e-30, -1e-38, 1e30, f32::INFINITY, f32::NAN] {
            dirs.extend([
                Vec3::new(special, 0.6, 0.8),
                Vec3::new(0.6, special, -0.8),
                Vec3::new(-0.8, 0.6, special),
                Vec3::splat(special),
            ]);
        }
        for (i, d) in dirs.into_iter().enumerate() {
            let ray = Ray {
                origin: Vec3::new(i as f32 * 0.37, -3.0, 1e6),
                dir: d,
            };
            let q = super::super::RayQuery::new(ray);
            assert_eq!(
                bits(&WatertightRay::from_query(&q)),
                bits(&WatertightRay::new(&ray)),
                "{ray:?}"
            );
        }
    }

    fn facing_minus_z() -> Triangle {
        // In z = 0; (c-a) x (b-a) points along -z.
        Triangle::new(
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        )
    }

    #[test]
    fn normal_is_c_minus_a_cross_b_minus_a() {
        assert_eq!(facing_minus_z().normal(), Vec3::NEG_Z);
    }

    #[test]
    fn both_tests_agree_on_a_simple_hit() {
        let tri = facing_minus_z();
        let ray = Ray::new(Vec3::new(0.0, 0.0, -10.0), Vec3::Z);
        let a = tri.intersect(&ray, 1e-5, f32::INFINITY).unwrap();
        let b = tri
            .intersect_moller_trumbore(&ray, 1e-5, f32::INFINITY)
            .unwrap();
        assert!((a.t - 10.0).abs() < 1e-5 && (b.t - 10.0).abs() < 1e-5);
        assert!((a.bary - b.bary).abs().max_element() < 1e-6);
        assert!((b.bary - Vec2::new(0.25, 0.5)).abs().max_element() < 1e-6);
    }

    #[test]
    fn distance_not_barycentric_is_compared_with_the_range() {
        // Quirk of the original: it compared the barycentric t with [tmin, tmax].
        let tri = facing_minus_z();
        let ray = Ray::new(Vec3::new(0.0, 0.0, -10.0), Vec3::Z);
        assert!(tri.intersect_moller_trumbore(&ray, 1e-5, 9.0).is_none());
        assert!(tri.intersect(&ray, 1e-5, 9.0).is_none());
        assert!(tri.intersect_moller_trumbore(&ray, 1e-5, 11.0).is_some());
    }

    #[test]
    fn misses_outside_and_behind() {
        let tri = facing_minus_z();
        let outside = Ray::new(Vec3::new(2.0, 0.0, -10.0), Vec3::Z);
        assert!(tri.intersect(&outside, 0.0, f32::INFINITY).is_none());
        assert!(
            tri.intersect_moller_trumbore(&outside, 0.0, f32::INFINITY)
                .is_none()
        );
        let behind = Ray::new(Vec3::new(0.0, 0.0, 10.0), Vec3::Z);
        assert!(tri.intersect(&behind, 0.0, f32::INFINITY).is_none());
        assert!(
            tri.intersect_moller_trumbore(&behind, 0.0, f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn parallel_ray_misses() {
        let tri = facing_minus_z();
        let ray = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        assert!(tri.intersect(&ray, 0.0, f32::INFINITY).is_none());
        assert!(
            tri.intersect_moller_trumbore(&ray, 0.0, f32::INFINITY)
                .is_none()
        );
    }

    #[test]
    fn shared_edge_is_hit_by_one_of_the_two_triangles() {
        let a = Vec3::new(0.0, -1.0, 0.0);
        let b = Vec3::new(0.0, 1.0, 0.0);
        let left = Triangle::new(a, b, Vec3::new(-1.0, 0.0, 0.0));
        let right = Triangle::new(b, a, Vec3::new(1.0, 0.0, 0.0));
        for i in 0..=100 {
            let y = -0.99 + 1.98 * i as f32 / 100.0;
            let ray = Ray::new(Vec3::new(0.0, y, -1.0), Vec3::Z);
            let hit = left.intersect(&ray, 0.0, f32::INFINITY).or(right.intersect(
                &ray,
                0.0,
                f32::INFINITY,
            ));
            assert!(hit.is_some(), "ray at y = {y} passed between the triangles");
        }
    }

    #[test]
    fn a_hit_just_inside_t_max_is_kept() {
        // Whatever t_max is, the test reports t exactly when t <= t_max: the early out on
        // t_max * det must not round a hit one ulp inside the range out of it.
        let tri = Triangle::new(
            Vec3::new(-76731.27, 181.03, 0.42),
            Vec3::new(-76731.27, 181.04, 0.43),
            Vec3::new(-76731.28, 181.03, 0.43),
        );
        let target = (tri.a + tri.b + tri.c) / 3.0;
        let mut seen = 0;
        for k in 0..4000 {
            let f = k as f32;
            let o = target + Vec3::new((f * 0.37).sin(), (f * 0.11).cos(), (f * 0.23).sin()) * 0.05;
            let ray = Ray::new(o, (target - o).normalize());
            let Some(h) = tri.intersect(&ray, 0.0, f32::INFINITY) else {
                continue;
            };
            seen += 1;
            assert_eq!(
                tri.intersect(&ray, 0.0, h.t).map(|g| g.t),
                Some(h.t),
                "ray {k}"
            );
            let above = f32::from_bits(h.t.to_bits() + 1);
            assert_eq!(tri.intersect(&ray, 0.0, above).map(|g| g.t), Some(h.t));
            let below = f32::from_bits(h.t.to_bits() - 1);
            assert_eq!(tri.intersect(&ray, 0.0, below), None);
        }
        assert!(seen > 2000, "{seen}");
    }

    #[test]
    fn hit_point_is_on_the_triangle() {
        let tri = facing_minus_z();
        let (p, err) = tri.hit_point(Vec2::new(0.25, 0.5));
        assert!(p.abs_diff_eq(Vec3::new(0.0, 0.0, 0.0), 1e-6));
        assert!(err.max_element() < 1e-6);
    }

    #[test]
    fn degenerate_triangles_are_detected() {
        assert!(Triangle::new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0).is_degenerate());
        assert!(Triangle::new(Vec3::ONE, Vec3::ONE, Vec3::ONE).is_degenerate());
        let p = Vec3::new(0.1, 0.2, 0.3);
        assert!(Triangle::new(p, p * 2.0, p * 4.0).is_degenerate());
        assert!(Triangle::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y).is_degenerate());
        assert!(!facing_minus_z().is_degenerate());
    }

    #[test]
    fn huge_and_tiny_triangles_keep_their_area_and_normal() {
        for scale in [1e-30f32, 1e-20, 1e20, 1e30] {
            let t = Triangle::new(
                facing_minus_z().a * scale,
                facing_minus_z().b * scale,
                facing_minus_z().c * scale,
            );
            assert!(!t.is_degenerate(), "scale {scale}");
            assert_eq!(t.normal(), Vec3::NEG_Z, "scale {scale}");
        }
        // A sliver one ulp high still has the normal its corners define.
        let up = f32::from_bits(1.0f32.to_bits() + 1);
        let t = Triangle::new(
            Vec3::ZERO,
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::new(0.0, 2.0, 2.0 * up),
        );
        assert!(!t.is_degenerate());
        assert!(t.normal().abs_diff_eq(Vec3::NEG_X, 1e-6), "{}", t.normal());
    }

    /// The watertight test at every scale down to f32's smallest normal numbers: the
    /// products of two coordinates underflow f32 from about 1e-23, where the edge
    /// functions fall back to f64 (before, tiny scenes faded and then vanished).
    #[test]
    fn tiny_triangles_are_hit_and_missed_as_at_scale_1() {
        for e in (-36..=0).rev() {
            let scale = 10f32.powi(e);
            let tri = Triangle::new(
                facing_minus_z().a * scale,
                facing_minus_z().b * scale,
                facing_minus_z().c * scale,
            );
            let origin = Vec3::new(0.1, 0.2, -10.0) * scale;
            let hit = Ray::new(origin, Vec3::new(0.0, 0.0, 1.0));
            let t = tri
                .intersect(&hit, 0.0, f32::INFINITY)
                .unwrap_or_else(|| panic!("scale 1e{e}: the ray through the inside misses"))
                .t;
            assert!(
                (t / (10.0 * scale) - 1.0).abs() < 1e-6,
                "scale 1e{e}: t {t:e}, expected {:e}",
                10.0 * scale
            );
            // Aimed past the corner at (1, -1): a miss at every scale.
            let past = Ray::new(
                origin,
                (Vec3::new(1.05, -1.0, 0.0) * scale - origin).normalize(),
            );
            assert!(
                tri.intersect(&past, 0.0, f32::INFINITY).is_none(),
                "scale 1e{e}: a ray past the corner hits"
            );
        }
    }

    #[test]
    fn triangles_from_the_same_numbers_are_equal_and_hash_equally() {
        use std::collections::HashSet;
        let mut set = HashSet::new();
        for _ in 0..42 {
            set.insert(Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y));
            set.insert(Triangle::new(Vec3::new(-0.0, 0.0, -0.0), Vec3::X, Vec3::Y));
        }
        assert_eq!(set.len(), 1);
    }
}

/// The checks of `try_new`, in the spec's order.
#[cfg(test)]
mod checks {
    use super::*;

    #[test]
    fn degenerate_explicit_triangle_is_refused() {
        assert!(Triangle::try_new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0).is_err());
        assert!(Triangle::try_new(Vec3::ONE, Vec3::ONE, Vec3::ONE).is_err());
        assert_eq!(
            Triangle::try_new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y)
                .unwrap_err()
                .arg(),
            Some("b")
        );
        assert!(Triangle::try_new(Vec3::ZERO, Vec3::X, Vec3::Y).is_ok());
    }
}
