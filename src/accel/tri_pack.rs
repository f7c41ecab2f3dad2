//! A mesh's triangles copied into packs of four, laid out for testing the four at once,
//! and the first step of the watertight test on a pack.
//!
//! The watertight test ([`crate::geom::triangle::intersect_watertight_prepared`]) spends
//! most of its work on triangles the ray's line misses: it translates, permutes and shears
//! the three corners, and the signs of the three edge functions reject the triangle. On a
//! pack that step runs for four triangles side by side, with the same IEEE operations in
//! the same order per lane (the f32 shear, the edge functions' f32 products exact in f64,
//! their difference rounded once to f64 and once to f32). A lane it does not reject (the
//! ray's line passes through the triangle, or an edge function rounds to 0 and the scalar
//! test would fall back to f64) is tested again by the scalar test itself, in lane order
//! with the running `t_max`. So the pack test is only a filter: it rejects exactly the
//! triangles the scalar test rejects at its edge step, and every hit, distance and
//! barycentric weight comes from the scalar test, bit for bit, whichever instruction set
//! ran the filter ([`super::simd8`] chooses AVX2 or this module's portable lanes at run
//! time; both are tested against each other and against the scalar test below).

use crate::geom::Triangle;
use crate::geom::triangle::{WatertightRay, edge};
use glam::Vec3;

/// Four consecutive triangles of a mesh (in leaf order): pack `p` holds triangles
/// `4p..4p + 4`, lane `i` triangle `4p + i`, so a leaf's run of triangles is a run of
/// lanes of one or a few packs, and the packs take what the triangles take (36 bytes a
/// triangle). 144 bytes; the last pack of a mesh whose length is not a multiple of four
/// holds zeros in its spare lanes, which no leaf covers.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
pub struct TriPack {
    /// Rows 0-2: corner `a`'s x, y, z of the four lanes; 3-5: `b`'s; 6-8: `c`'s.
    pub(super) rows: [[f32; 4]; 9],
}

const _: () = assert!(std::mem::size_of::<TriPack>() == 144);

impl TriPack {
    /// The pack of `tris` (one to four triangles).
    #[must_use]
    pub fn new(tris: &[Triangle]) -> Self {
        debug_assert!(!tris.is_empty() && tris.len() <= 4);
        let mut rows = [[0.0f32; 4]; 9];
        for (lane, t) in tris.iter().enumerate() {
            for (corner, p) in [t.a, t.b, t.c].into_iter().enumerate() {
                for axis in 0..3 {
                    rows[3 * corner + axis][lane] = p[axis];
                }
            }
        }
        Self { rows }
    }

    /// The corners of lane `lane`'s triangle (the mesh's own values, copied).
    #[inline(always)]
    #[must_use]
    pub fn corners(&self, lane: usize) -> (Vec3, Vec3, Vec3) {
        let r = &self.rows;
        (
            Vec3::new(r[0][lane], r[1][lane], r[2][lane]),
            Vec3::new(r[3][lane], r[4][lane], r[5][lane]),
            Vec3::new(r[6][lane], r[7][lane], r[8][lane]),
        )
    }
}

/// The packs of a mesh's triangles (in leaf order), made on all cores.
#[must_use]
pub fn packs(tris: &[Triangle]) -> Vec<TriPack> {
    use rayon::prelude::*;
    tris.par_chunks(4).map(TriPack::new).collect()
}

/// The lanes of pack `p` that the leaf of `count` triangles from `first` covers.
#[inline(always)]
#[must_use]
pub fn leaf_lanes(p: u32, first: u32, count: u32) -> u32 {
    let lo = first.max(4 * p) - 4 * p;
    let hi = (first + count).min(4 * p + 4) - 4 * p;
    ((1u32 << hi) - 1) & !((1u32 << lo) - 1)
}

/// A ray prepared for pack tests: [`WatertightRay::lanes`], with the permutation turned
/// into the pack rows each corner's x, y and z come from.
#[derive(Debug, Clone, Copy)]
pub struct PackRay {
    /// `rows[3 * c + j]`: the row of corner `c`'s coordinate that becomes its `j`-th
    /// (x, y, z). Private, so that every value is below 9, as [`Self::new`] makes them
    /// (the AVX2 test relies on it for its loads).
    rows: [usize; 9],
    /// The origin's components in that order.
    pub(super) o: [f32; 3],
    /// The shears of x and y by z.
    pub(super) sx: f32,
    pub(super) sy: f32,
}

impl PackRay {
    /// Prepares the ray `w` for pack tests.
    #[inline(always)]
    #[must_use]
    pub fn new(w: &WatertightRay) -> Self {
        let (k, o, sx, sy) = w.lanes();
        let mut rows = [0; 9];
        for c in 0..3 {
            for j in 0..3 {
                // `k` is a permutation of 0..3.
                rows[3 * c + j] = 3 * c + k[j].min(2);
            }
        }
        Self { rows, o, sx, sy }
    }

    /// The row of corner `c`'s coordinate that becomes its `j`-th: always below 9.
    #[inline(always)]
    #[must_use]
    pub fn row(&self, c: usize, j: usize) -> usize {
        self.rows[3 * c + j]
    }
}

/// The pack test lane by lane, in portable code: bit `i` set when the edge step of the
/// scalar test does not reject lane `i`'s triangle. Its operations are the
/// scalar test's: `p - origin` per component, `x + sx * z`, [`edge`], and its sign rule
/// (rejected when no edge function is 0 and they have both signs).
#[inline(always)]
#[must_use]
pub fn candidates(p: &TriPack, r: &PackRay) -> u32 {
    let mut mask = 0;
    for lane in 0..4 {
        let corner = |c: usize| {
            let x = p.rows[r.row(c, 0)][lane] - r.o[0];
            let y = p.rows[r.row(c, 1)][lane] - r.o[1];
            let z = p.rows[r.row(c, 2)][lane] - r.o[2];
            (x + r.sx * z, y + r.sy * z)
        };
        let (p0x, p0y) = corner(0);
        let (p1x, p1y) = corner(1);
        let (p2x, p2y) = corner(2);
        let e0 = edge(p1x, p2y, p1y, p2x);
        let e1 = edge(p2x, p0y, p2y, p0x);
        let e2 = edge(p0x, p1y, p0y, p1x);
        let zero = e0 == 0.0 || e1 == 0.0 || e2 == 0.0;
        let reject =
            !zero && (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0);
        mask |= u32::from(!reject) << lane;
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Ray;
    use crate::geom::triangle::intersect_watertight_prepared;
    use crate::rng::Rng;

    fn point(rng: &mut Rng, scale: f32) -> Vec3 {
        (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * scale
    }

    /// Triangles of a fan around a shared vertex (so rays through its edges and its centre
    /// meet edge functions of exactly 0) and random ones, at scales where the f32 products
    /// underflow and where they are large.
    fn triangles(rng: &mut Rng, scale: f32) -> Vec<Triangle> {
        let centre = point(rng, scale);
        let mut v: Vec<Triangle> = (0..6)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / 6.0;
                let b = (i + 1) as f32 * std::f32::consts::TAU / 6.0;
                let r = 0.3 * scale;
                Triangle::new(
                    centre,
                    centre + Vec3::new(a.cos(), a.sin(), 0.1) * r,
                    centre + Vec3::new(b.cos(), b.sin(), -0.1) * r,
                )
            })
            .collect();
        for _ in 0..10 {
            let a = point(rng, scale);
            v.push(Triangle::new(
                a,
                a + point(rng, 0.5 * scale),
                a + point(rng, 0.5 * scale),
            ));
        }
        v
    }

    /// Rays from random points at the corners, the centre and points of the edges of the
    /// triangles, and at random points.
    fn targets(tris: &[Triangle], rng: &mut Rng) -> Vec<Vec3> {
        let mut v = Vec::new();
        for t in tris {
            v.extend([t.a, t.b, t.c, (t.a + t.b) * 0.5, (t.a + t.b + t.c) / 3.0]);
            let w = rng.f32();
            v.push(t.b * w + t.c * (1.0 - w));
        }
        v
    }

    /// The pack test rejects a lane only when the scalar test misses it, and its AVX2 and
    /// portable forms give the same lanes.
    #[test]
    fn pack_test_rejects_only_misses_and_both_instruction_sets_agree() {
        let mut rng = Rng::seeded(0x2545_f491_4f6c_dd1d);
        let (mut kept, mut rejected, mut hits) = (0, 0, 0);
        for scale in [1e-30f32, 1e-12, 1.0, 3e4, 1e12] {
            let tris = triangles(&mut rng, scale);
            let packs = packs(&tris);
            for target in targets(&tris, &mut rng) {
                for _ in 0..4 {
                    let origin = target + point(&mut rng, 4.0 * scale);
                    let Some(dir) = (target - origin).try_normalize() else {
                        continue;
                    };
                    let ray = Ray::new(origin, dir);
                    let w = WatertightRay::new(&ray);
                    let r = PackRay::new(&w);
                    for (k, p) in packs.iter().enumerate() {
                        let lanes = candidates(p, &r);
                        if let Some(avx2) = crate::accel::simd8::candidates_avx2(p, &r) {
                            assert_eq!(avx2, lanes, "scale {scale}, ray {ray:?}");
                        }
                        for lane in 0..(tris.len() - 4 * k).min(4) {
                            let (a, b, c) = p.corners(lane);
                            let t = &tris[4 * k + lane];
                            assert_eq!((a, b, c), (t.a, t.b, t.c));
                            let hit =
                                intersect_watertight_prepared(a, b, c, &w, 0.0, f32::INFINITY);
                            if lanes & (1 << lane) == 0 {
                                rejected += 1;
                                assert!(hit.is_none(), "a hit lane was rejected: {ray:?}, {t:?}");
                            } else {
                                kept += 1;
                                hits += usize::from(hit.is_some());
                            }
                        }
                    }
                }
            }
        }
        assert!(
            rejected > 10_000 && kept > 1_000 && hits > 1_000,
            "{rejected} {kept} {hits}"
        );
    }

    #[test]
    fn a_leaf_covers_its_lanes_of_its_packs() {
        assert_eq!(leaf_lanes(0, 0, 4), 0b1111);
        assert_eq!(leaf_lanes(0, 1, 2), 0b0110);
        assert_eq!(leaf_lanes(0, 3, 3), 0b1000);
        assert_eq!(leaf_lanes(1, 3, 3), 0b0011);
        assert_eq!(leaf_lanes(2, 3, 9), 0b1111);
        assert_eq!(leaf_lanes(3, 3, 9), 0b0000);
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let u = Triangle::new(Vec3::ZERO, Vec3::Y, Vec3::Z);
        let p = packs(&[t, t, t, t, u]);
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].corners(0), (u.a, u.b, u.c));
        assert_eq!(p[1].corners(1), (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO));
    }
}
