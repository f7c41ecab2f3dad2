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

/// Four triangles of one leaf, lane `i` being triangle `first + i` of the mesh (in leaf
/// order). 160 bytes; lanes past the leaf's end hold zeros and are masked off.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
pub struct TriPack {
    /// Rows 0-2: corner `a`'s x, y, z of the four lanes; 3-5: `b`'s; 6-8: `c`'s.
    pub(super) rows: [[f32; 4]; 9],
    /// The mesh index of lane 0's triangle.
    pub(super) first: u32,
    /// Bit `i` set when lane `i` holds a triangle.
    pub(super) lanes: u32,
}

const _: () = assert!(std::mem::size_of::<TriPack>() == 160);

impl TriPack {
    /// The pack of `tris` (one to four triangles), the first being mesh triangle `first`.
    #[must_use]
    pub fn new(tris: &[Triangle], first: u32) -> Self {
        debug_assert!(!tris.is_empty() && tris.len() <= 4);
        let mut rows = [[0.0f32; 4]; 9];
        for (lane, t) in tris.iter().enumerate() {
            for (corner, p) in [t.a, t.b, t.c].into_iter().enumerate() {
                for axis in 0..3 {
                    rows[3 * corner + axis][lane] = p[axis];
                }
            }
        }
        Self {
            rows,
            first,
            lanes: (1u32 << tris.len()) - 1,
        }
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

/// Packs the leaves of a mesh: `count` triangles from `first` take `count.div_ceil(4)`
/// consecutive packs; returns the index of the first.
pub(super) fn push_leaf(
    packs: &mut Vec<TriPack>,
    tris: &[Triangle],
    first: u32,
    count: u32,
) -> u32 {
    let index = packs.len() as u32;
    let leaf = &tris[first as usize..(first + count) as usize];
    for (k, chunk) in leaf.chunks(4).enumerate() {
        packs.push(TriPack::new(chunk, first + 4 * k as u32));
    }
    index
}

/// A ray prepared for pack tests: [`WatertightRay::lanes`].
#[derive(Debug, Clone, Copy)]
pub struct PackRay {
    /// The rows of a corner that become its x, y and z.
    pub(super) k: [usize; 3],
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
        Self { k, o, sx, sy }
    }
}

/// The pack test lane by lane, in portable code: bit `i` set when lane `i` holds a
/// triangle that the edge step of the scalar test does not reject. Its operations are the
/// scalar test's: `p - origin` per component, `x + sx * z`, [`edge`], and its sign rule
/// (rejected when no edge function is 0 and they have both signs).
#[inline(always)]
#[must_use]
pub fn candidates(p: &TriPack, r: &PackRay) -> u32 {
    let mut mask = 0;
    for lane in 0..4 {
        let corner = |c: usize| {
            let x = p.rows[3 * c + r.k[0]][lane] - r.o[0];
            let y = p.rows[3 * c + r.k[1]][lane] - r.o[1];
            let z = p.rows[3 * c + r.k[2]][lane] - r.o[2];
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
    mask & p.lanes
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
            let packs: Vec<TriPack> = tris
                .chunks(4)
                .enumerate()
                .map(|(k, c)| TriPack::new(c, 4 * k as u32))
                .collect();
            for target in targets(&tris, &mut rng) {
                for _ in 0..4 {
                    let origin = target + point(&mut rng, 4.0 * scale);
                    let Some(dir) = (target - origin).try_normalize() else {
                        continue;
                    };
                    let ray = Ray::new(origin, dir);
                    let w = WatertightRay::new(&ray);
                    let r = PackRay::new(&w);
                    for p in &packs {
                        let lanes = candidates(p, &r);
                        if let Some(avx2) = crate::accel::simd8::candidates_avx2(p, &r) {
                            assert_eq!(avx2, lanes, "scale {scale}, ray {ray:?}");
                        }
                        assert_eq!(lanes & !p.lanes, 0, "an empty lane is a candidate");
                        for lane in 0..p.lanes.count_ones() as usize {
                            let (a, b, c) = p.corners(lane);
                            let t = &tris[(p.first as usize) + lane];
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
    fn leaves_take_whole_packs() {
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let tris = vec![t; 11];
        let mut packs = Vec::new();
        assert_eq!(push_leaf(&mut packs, &tris, 0, 1), 0);
        assert_eq!(push_leaf(&mut packs, &tris, 1, 9), 1);
        assert_eq!(push_leaf(&mut packs, &tris, 10, 1), 4);
        let firsts: Vec<(u32, u32)> = packs.iter().map(|p| (p.first, p.lanes)).collect();
        assert_eq!(firsts, [(0, 1), (1, 15), (5, 15), (9, 1), (10, 1)]);
    }
}
