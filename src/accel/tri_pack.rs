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

#[cfg(test)]
use crate::geom::triangle::WatertightRay;
use crate::geom::triangle::{edge, finish_watertight};
use crate::geom::{RayQuery, Triangle, TriangleHit};
use glam::Vec3;

/// Up to four consecutive triangles of one leaf of a mesh's tree (in leaf order): a leaf
/// of `m` triangles has `ceil(m / 4)` packs of its own ([`LeafPacks`]), lane `i` of its
/// `j`-th pack its triangle `4j + i`, so that a leaf of up to four triangles (the SAH
/// builder's packed leaves, nearly all of them) is one pack test. 144 bytes (36 a
/// triangle); a leaf's last pack holds zeros in the lanes past its triangles, which
/// [`pack_lanes`] leaves out.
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

    /// The corners of lane `lane`'s triangle (the mesh's own values, copied; the walks
    /// read a kept lane from its [`PackFrame`] instead, the tests from here).
    #[cfg(test)]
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

/// The packs of four consecutive triangles of `tris`, for tests.
#[cfg(test)]
#[must_use]
pub fn packs(tris: &[Triangle]) -> Vec<TriPack> {
    tris.chunks(4).map(TriPack::new).collect()
}

/// The packs of a mesh's leaves: each leaf's run of triangles in packs of its own, the
/// leaves in triangle order, and for each pack the index of its lane 0's triangle.
#[derive(Debug, Clone, Default)]
pub struct LeafPacks {
    /// The packs, leaf after leaf.
    pub packs: Vec<TriPack>,
    /// `first[k]`: the triangle in lane 0 of pack `k` (lane `i` holds `first[k] + i`).
    pub first: Vec<u32>,
}

impl LeafPacks {
    /// The packs of `tris` (in leaf order) for the leaves `runs`: `(first triangle,
    /// count)` of every leaf, in triangle order. The packs are made on all cores, each
    /// written in place (an indexed collect: gathered from per-thread pieces, a 1M-triangle
    /// mesh's 39 MB of packs were held twice for a moment, the process's peak).
    #[must_use]
    pub fn new(tris: &[Triangle], runs: &[(u32, u32)]) -> Self {
        use rayon::prelude::*;
        let mut first = Vec::new();
        let mut len = Vec::new();
        for &(f, c) in runs {
            for j in 0..c.div_ceil(4) {
                first.push(f + 4 * j);
                len.push((c - 4 * j).min(4) as u8);
            }
        }
        let packs = first
            .par_iter()
            .zip(len.par_iter())
            .map(|(&f, &n)| TriPack::new(&tris[f as usize..f as usize + usize::from(n)]))
            .collect();
        Self { packs, first }
    }
}

/// The lanes of a leaf's `j`-th pack that hold its triangles, for a leaf of `count`
/// (`count > 4 j`).
#[inline(always)]
#[must_use]
pub fn pack_lanes(count: u32, j: u32) -> u32 {
    (1u32 << (count - 4 * j).min(4)) - 1
}

/// A ray prepared for pack tests: [`WatertightRay::lanes`], with the permutation turned
/// into the pack rows each corner's x, y and z come from.
#[derive(Debug, Clone, Copy)]
pub struct PackRay {
    /// `k[j]`: the axis that becomes the `j`-th (x, y, z), so that corner `c`'s comes
    /// from row `3 * c + k[j]`. Private, so that every value is below 3, as
    /// [`Self::new`] and [`Self::from_query`] make them (the AVX2 test relies on it for
    /// its loads).
    k: [usize; 3],
    /// The origin's components in that order.
    pub(super) o: [f32; 3],
    /// The shears of x and y by z.
    pub(super) sx: f32,
    pub(super) sy: f32,
}

impl PackRay {
    /// Prepares the ray `w` for pack tests (the walks use [`Self::from_query`]; the tests
    /// check it against this).
    #[cfg(test)]
    #[inline(always)]
    #[must_use]
    pub fn new(w: &WatertightRay) -> Self {
        let (k, o, sx, sy) = w.lanes();
        // `k` is a permutation of 0..3; the `min` only makes the bound plain to see.
        Self {
            k: k.map(|a| a.min(2)),
            o,
            sx,
            sy,
        }
    }

    /// [`Self::new`] of [`WatertightRay::from_query`] of `q`, and that preparation's scale
    /// of z ([`WatertightRay::sz`]): the same values, bit for bit (the same axes, the same
    /// components, the same products), made without the preparation in memory. Each
    /// permuted component is one load from the query at the axis's index (the axes are
    /// below 3, and the arrays of three need no check): through glam's component index
    /// each was a branch on the axis, and through the preparation a store and a reload.
    #[inline(always)]
    #[must_use]
    pub fn from_query(q: &RayQuery) -> (Self, f32) {
        let d: &[f32; 3] = q.ray.dir.as_ref();
        let o: &[f32; 3] = q.ray.origin.as_ref();
        let inv: &[f32; 3] = q.inv_dir.as_ref();
        // The axis `WatertightRay::from_query` makes z (the same call on the same values),
        // then the next and the one after, as its table has them.
        let kz = q.ray.dir.abs().max_position().min(2);
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kz == 0 { 2 } else { kz - 1 };
        let sz = inv[kz];
        (
            Self {
                k: [kx, ky, kz],
                o: [o[kx], o[ky], o[kz]],
                sx: -d[kx] * sz,
                sy: -d[ky] * sz,
            },
            sz,
        )
    }

    /// The row of corner `c`'s coordinate that becomes its `j`-th: below 9 for `c`
    /// below 3.
    #[inline(always)]
    #[must_use]
    pub fn row(&self, c: usize, j: usize) -> usize {
        3 * c + self.k[j]
    }
}

/// Lane `lane` of pack `p` in the frame of ray `r`: each corner translated, permuted and
/// sheared, `(x + sx z, y + sy z, z)`, and the three edge functions ([`edge`]), with the
/// scalar test's operations.
#[inline(always)]
fn lane_frame(p: &TriPack, r: &PackRay, lane: usize) -> ([[f32; 3]; 3], [f32; 3]) {
    let corner = |c: usize| {
        let x = p.rows[r.row(c, 0)][lane] - r.o[0];
        let y = p.rows[r.row(c, 1)][lane] - r.o[1];
        let z = p.rows[r.row(c, 2)][lane] - r.o[2];
        [x + r.sx * z, y + r.sy * z, z]
    };
    let [p0, p1, p2] = [corner(0), corner(1), corner(2)];
    let e0 = edge(p1[0], p2[1], p1[1], p2[0]);
    let e1 = edge(p2[0], p0[1], p2[1], p0[0]);
    let e2 = edge(p0[0], p1[1], p0[1], p1[0]);
    ([p0, p1, p2], [e0, e1, e2])
}

/// Whether the edge step of the scalar test keeps a triangle with edge functions `e`:
/// it rejects one when no edge function is 0 and they have both signs.
#[inline(always)]
fn kept(e: [f32; 3]) -> bool {
    let [e0, e1, e2] = e;
    let zero = e0 == 0.0 || e1 == 0.0 || e2 == 0.0;
    zero || !((e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0))
}

/// The pack test lane by lane, in portable code: bit `i` set when the edge step of the
/// scalar test does not reject lane `i`'s triangle. Its operations are the
/// scalar test's: `p - origin` per component, `x + sx * z`, [`edge`], and its sign rule
/// (rejected when no edge function is 0 and they have both signs). The walks use
/// [`candidates_framed`]; this is the reference the tests check it and AVX2 against.
#[cfg(test)]
#[inline(always)]
#[must_use]
pub fn candidates(p: &TriPack, r: &PackRay) -> u32 {
    let mut mask = 0;
    for lane in 0..4 {
        let (_, e) = lane_frame(p, r, lane);
        mask |= u32::from(kept(e)) << lane;
    }
    mask
}

/// The four lanes of a pack in a ray's frame, as the pack test computed them: rows 0-8
/// corner `c`'s sheared x, y and unscaled z (row `3c + j`), rows 9-11 the edge functions.
/// The scalar test's finish ([`finish_watertight`]) takes a kept lane from here instead of
/// repeating its first step.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(16))]
pub struct PackFrame {
    pub(super) rows: [[f32; 4]; 12],
}

impl PackFrame {
    /// Lane `lane`: the corners in the ray's frame and the edge functions.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, lane: usize) -> ([Vec3; 3], [f32; 3]) {
        let r = &self.rows;
        let corner = |c: usize| Vec3::new(r[3 * c][lane], r[3 * c + 1][lane], r[3 * c + 2][lane]);
        (
            [corner(0), corner(1), corner(2)],
            [r[9][lane], r[10][lane], r[11][lane]],
        )
    }

    /// The scalar test's finish of lane `lane` (which the pack test kept) within
    /// `[t_min, t_max]`: the hit [`crate::geom::triangle::intersect_watertight_prepared`]
    /// finds for that triangle, bit for bit ([`Self::finish_scaled`] with the ray's
    /// scale of z, all it needs of `w`). The walks call `finish_scaled`; the tests this.
    #[cfg(test)]
    #[inline(always)]
    #[must_use]
    pub fn finish(
        &self,
        lane: usize,
        w: &WatertightRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        self.finish_scaled(lane, w.sz(), t_min, t_max)
    }

    /// [`Self::finish`] for a ray whose scale of z is `sz` ([`WatertightRay::sz`]). Out
    /// of line: most leaves keep no lane, and the walk that calls it keeps its registers
    /// for itself; given the scale, not the ray's preparation, so that the walk need not
    /// keep that in memory for it.
    #[inline(never)]
    #[must_use]
    pub fn finish_scaled(
        &self,
        lane: usize,
        sz: f32,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let (p, e) = self.lane(lane);
        finish_watertight(p, e, sz, t_min, t_max)
    }
}

/// [`candidates`], also writing the four lanes' frame into `out`.
#[inline(always)]
pub fn candidates_framed(p: &TriPack, r: &PackRay, out: &mut PackFrame) -> u32 {
    let mut mask = 0;
    for lane in 0..4 {
        let (c, e) = lane_frame(p, r, lane);
        for (k, v) in c.into_iter().flatten().chain(e).enumerate() {
            out.rows[k][lane] = v;
        }
        mask |= u32::from(kept(e)) << lane;
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Ray;

    /// `PackRay::from_query` gives what the watertight preparation and `PackRay::new`
    /// give, bit for bit: directions along and between the axes (ties of the largest
    /// component, zeros of both signs), random ones, infinite and NaN components.
    #[test]
    fn pack_ray_from_query_is_the_preparation_s() {
        let mut rng = crate::rng::Rng::seeded(0x2545_f491_4f6c_dd1d);
        let mut dirs = vec![
            Vec3::X,
            -Vec3::Y,
            Vec3::Z,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 1.0),
            Vec3::new(0.0, -1.0, -1.0),
            Vec3::new(-0.0, 0.0, -1.0),
            Vec3::new(1.0, -0.0, 1.0),
            Vec3::new(f32::INFINITY, 1.0, 0.0),
            Vec3::new(f32::NAN, 1.0, 2.0),
            Vec3::new(1.0, f32::NAN, f32::NAN),
        ];
        for _ in 0..2000 {
            dirs.push(point(&mut rng, 2.0));
        }
        for (i, d) in dirs.into_iter().enumerate() {
            let o = point(&mut rng, 1e3 * (i % 7) as f32);
            let q = crate::geom::RayQuery::new(Ray { origin: o, dir: d });
            let w = WatertightRay::from_query(&q);
            let want = PackRay::new(&w);
            let (got, sz) = PackRay::from_query(&q);
            assert_eq!(got.k, want.k, "{d}");
            assert_eq!(got.o.map(f32::to_bits), want.o.map(f32::to_bits), "{d}");
            assert_eq!(
                [got.sx, got.sy, sz].map(f32::to_bits),
                [want.sx, want.sy, w.sz()].map(f32::to_bits),
                "{d}"
            );
        }
    }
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
                        check_frames(p, &r, &w, lanes, &tris[4 * k..(4 * k + 4).min(tris.len())]);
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

    /// The pack's frame, portable and AVX2, gives the same lanes as the pack test, the
    /// same bits in both instruction sets, and for every kept lane the finish gives the
    /// scalar test's answer bit for bit, over the whole range and just short of the hit.
    fn check_frames(p: &TriPack, r: &PackRay, w: &WatertightRay, lanes: u32, tris: &[Triangle]) {
        let mut frame = PackFrame::default();
        assert_eq!(candidates_framed(p, r, &mut frame), lanes);
        let mut avx2 = PackFrame::default();
        if let Some(mask) = crate::accel::simd8::candidates_framed_avx2(p, r, &mut avx2) {
            assert_eq!(mask, lanes);
            for (a, b) in frame.rows.iter().flatten().zip(avx2.rows.iter().flatten()) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
        for (lane, t) in tris.iter().enumerate() {
            if lanes & (1 << lane) == 0 {
                continue;
            }
            let scalar = |t_max| intersect_watertight_prepared(t.a, t.b, t.c, w, 0.0, t_max);
            let whole = scalar(f32::INFINITY);
            assert_eq!(frame.finish(lane, w, 0.0, f32::INFINITY), whole);
            if let Some(h) = whole {
                let short = f32::from_bits(h.t.to_bits() - 1);
                assert_eq!(frame.finish(lane, w, 0.0, short), scalar(short));
                assert_eq!(frame.finish(lane, w, 0.0, h.t), Some(h));
            }
        }
    }

    #[test]
    fn a_leaf_covers_its_lanes_of_its_packs() {
        assert_eq!(pack_lanes(1, 0), 0b0001);
        assert_eq!(pack_lanes(3, 0), 0b0111);
        assert_eq!(pack_lanes(4, 0), 0b1111);
        assert_eq!(pack_lanes(9, 0), 0b1111);
        assert_eq!(pack_lanes(9, 1), 0b1111);
        assert_eq!(pack_lanes(9, 2), 0b0001);
        assert_eq!(pack_lanes(8, 1), 0b1111);
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let u = Triangle::new(Vec3::ZERO, Vec3::Y, Vec3::Z);
        let p = packs(&[t, t, t, t, u]);
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].corners(0), (u.a, u.b, u.c));
        assert_eq!(p[1].corners(1), (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO));
        // Leaves of 2, 5 and 1 triangles: each its own packs, the first triangles named.
        let tris: Vec<Triangle> = (0..8)
            .map(|i| Triangle::new(Vec3::splat(i as f32), Vec3::X, Vec3::Y))
            .collect();
        let l = LeafPacks::new(&tris, &[(0, 2), (2, 5), (7, 1)]);
        assert_eq!(l.first, [0, 2, 6, 7]);
        assert_eq!(l.packs.len(), 4);
        for (k, &f) in l.first.iter().enumerate() {
            assert_eq!(l.packs[k].corners(0).0, tris[f as usize].a);
        }
        assert_eq!(l.packs[0].corners(2).0, Vec3::ZERO);
        assert_eq!(l.packs[2].corners(0).0, Vec3::splat(6.0));
        assert_eq!(l.packs[2].corners(1).0, Vec3::ZERO);
    }
}
