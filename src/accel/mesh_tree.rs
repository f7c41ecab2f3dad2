//! A mesh's tree: the eight-wide collapse of its binary BVH ([`Bvh8`]) and the mesh's
//! triangles copied into packs of four ([`super::tri_pack`]), so that the watertight
//! test's edge step runs on four triangles at once in the walk's instruction set. Each
//! leaf has packs of its own, its first lanes first: the SAH builder's packed leaves
//! (at most four triangles, [`super::Bvh::build_packed`]) are one pack test each.
//!
//! Kernels with the watertight test walk the packs; the others (Moller-Trumbore) walk the
//! same tree and test the mesh's own triangles one by one. Either way a leaf's triangles
//! are tested in mesh order with the running `t_max`, as [`super::nearest_triangle`] does,
//! so the hit is the one the scalar loop finds, bit for bit.

use super::LazyTriangleRay;
use super::bvh8::{Bvh8, NO_BLOCKER, Stack};
use super::simd8::{NearestPacks, PackLeaves, PackTest};
use super::tri_pack::{self, LeafPacks, PackFrame, PackRay, TriPack};
use crate::geom::numerics::Kernel;
use crate::geom::{RayQuery, Triangle, TriangleHit};

/// The tree of one mesh and its packs.
#[derive(Debug, Clone, Default)]
pub struct MeshBvh {
    /// Leaf children: a leaf's first pack and its triangle count.
    tree: Bvh8,
    /// The triangles, up to four to a pack, each leaf in packs of its own ([`TriPack`]),
    /// and each pack's first triangle.
    packs: LeafPacks,
}

impl MeshBvh {
    /// The tree `tree`, whose leaf children are runs of `tris` (in leaf order), with its
    /// leaves turned to the packs of their runs.
    #[must_use]
    pub fn new(mut tree: Bvh8, tris: &[Triangle]) -> Self {
        let n = tris.len();
        // Each run's count at its first triangle, then (read in triangle order, from run
        // to run) its first pack there instead; a root leaf (no wide node) is one run.
        let mut at = vec![0u32; n];
        tree.remap_leaves(|_, _, first, count| {
            at[first as usize] = u32::from(count);
            first
        });
        if tree.is_empty() && n > 0 {
            at[0] = n as u32;
        }
        let mut runs = Vec::new();
        let (mut first, mut pack) = (0u32, 0u32);
        while (first as usize) < n {
            let count = at[first as usize];
            assert!(
                count > 0,
                "the leaves of a mesh's tree cover its triangles in order"
            );
            runs.push((first, count));
            at[first as usize] = pack;
            pack += count.div_ceil(4);
            first += count;
        }
        // A root leaf starts at triangle 0 and pack 0: nothing to turn.
        tree.remap_leaves(|_, _, first, _| at[first as usize]);
        drop(at);
        Self {
            tree,
            packs: LeafPacks::new(tris, &runs),
        }
    }

    /// The box of the mesh.
    #[must_use]
    pub(super) fn bounds(&self) -> &crate::geom::Aabb {
        self.tree.bounds()
    }

    /// Boxes whose union holds every triangle of the mesh, at most `max` of them (the
    /// tree's box when its root has more children): [`Bvh8::cut`].
    #[must_use]
    pub(super) fn cut(&self, max: usize) -> Vec<crate::geom::Aabb> {
        self.tree.cut(max)
    }

    /// The number of packs.
    #[must_use]
    pub fn pack_count(&self) -> usize {
        self.packs.packs.len()
    }

    /// The same tree and packs, tested without AVX2 (for tests).
    #[cfg(test)]
    #[must_use]
    pub(super) fn portable(&self) -> Self {
        Self {
            tree: self.tree.portable(),
            packs: self.packs.clone(),
        }
    }

    /// The nearest hit among `tris` (the mesh's triangles, in leaf order) in
    /// `[t_min, t_max]`: the triangle's index and hit. Always inlined, as
    /// [`super::Accel::intersect`]'s use of it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn intersect<K: Kernel>(
        &self,
        tris: &[Triangle],
        q: &RayQuery,
        ray: &mut LazyTriangleRay,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> Option<(u32, TriangleHit)> {
        if K::NUMERICS.watertight_triangles {
            // The ray's pack form made at the walk's start, in the walk's own body
            // ([`Bvh8::intersect_packs`]): a walk that reaches the mesh's tree almost
            // always reaches a leaf, and made there it is in the walk's registers from the
            // start, not checked and reloaded at every leaf. Made from the query
            // ([`PackRay::from_query`]), not through the lazy preparation (a store, a
            // reload and a copy of the ray the watertight test does not use); another
            // mesh the ray enters makes it again, for less than those cost.
            let (packs, firsts) = (&self.packs.packs[..], &self.packs.first[..]);
            return self
                .tree
                .intersect_packs::<K, _>(q, stack, t_min, t_max, move || {
                    let (ray, sz) = PackRay::from_query(q);
                    Nearest {
                        packs,
                        firsts,
                        ray,
                        sz,
                        t_min,
                        best: None,
                    }
                });
        }
        let mut found = None;
        let firsts = &self.packs.first;
        self.tree
            .intersect::<K>(q, stack, t_min, t_max, |pack, count, t_max| {
                let first = firsts[pack as usize];
                let (k, h) =
                    super::nearest_triangle::<K>(tris, first, count, ray.get_for(q), t_min, t_max)?;
                found = Some((k, h));
                Some(h.t)
            });
        found
    }

    /// The shadow cache: whether the leaf child `slot` (`node * 8 + lane`, the one that
    /// blocked this thread's last shadow ray, if that ray was blocked) blocks this ray,
    /// tested as the walk tests it: its box in its node by the walk's box test (a one-lane
    /// copy, [`super::sphere_tree::lane_enters`]), then its packs. Neighbouring pixels'
    /// shadow rays tend to meet the same triangles. The answer is the walk's whatever is
    /// remembered (a slot of another mesh's tree is a leaf of this one, or none, and then
    /// skipped): a ray that enters a box by the robust test enters every box around it by
    /// the same test (each rounded step is monotonic in the box's corners, and a wide
    /// node's boxes contain its children's, the boxes of the binary tree), so the walk
    /// reaches that leaf too, or stops earlier at another blocker. Only after a blocked
    /// ray: an unblocked ray, most of them, never pays for a leaf it does not enter.
    #[inline(never)]
    fn remembered_blocks<K: Kernel>(
        &self,
        leaves: &mut Leaves,
        q: &RayQuery,
        slot: u32,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        let lane = (slot % 8) as usize;
        let Some((n, first, count)) = self.tree.leaf_at(slot / 8, lane) else {
            return false;
        };
        // `first` is the leaf's first pack, and the leaf has packs of its own.
        let end = u32::from(count).div_ceil(4).checked_add(first);
        end.is_some_and(|end| end as usize <= self.packs.packs.len())
            && super::sphere_tree::lane_enters::<K>(n, lane, q, t_min, t_max)
            && self.tree.any_leaf_packs(leaves, first, u32::from(count))
    }

    /// Whether any of `tris` blocks the ray in `[t_min, t_max]`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn any_hit<K: Kernel>(
        &self,
        tris: &[Triangle],
        q: &RayQuery,
        ray: &mut LazyTriangleRay,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        if K::NUMERICS.watertight_triangles {
            // The ray's watertight and pack forms are made with the walk's eight-wide form,
            // inside the walk's body, from the query (`Bvh8::any_hit_packs`): a shadow ray
            // that reaches the mesh's tree almost always reaches a leaf (on the bench
            // bunny 196k of 234k), and the walk then holds the pack form in its registers
            // instead of checking for it and reloading it at every leaf.
            let packs = &self.packs.packs;
            let leaves = || {
                let (ray, sz) = PackRay::from_query(q);
                Leaves {
                    packs,
                    ray,
                    sz,
                    t_min,
                    t_max,
                    frame: PackFrame::default(),
                }
            };
            if K::NUMERICS.safe_boxes
                && stack.blocker != NO_BLOCKER
                && self.remembered_blocks::<K>(&mut leaves(), q, stack.blocker, t_min, t_max)
            {
                return true;
            }
            stack.blocker = NO_BLOCKER;
            // A blocker found by the walk is remembered in the stack (`Stack::blocker`).
            return self
                .tree
                .any_hit_packs::<K, _>(q, stack, t_min, t_max, leaves);
        }
        let firsts = &self.packs.first;
        self.tree
            .any_hit::<K>(q, stack, t_min, t_max, |pack, count| {
                let first = firsts[pack as usize];
                super::any_triangle::<K>(tris, first, count, ray.get_for(q), t_min, t_max)
            })
    }
}

/// The leaf tests of one ray's any-hit walk over the packs (watertight kernels).
struct Leaves<'a> {
    packs: &'a [TriPack],
    /// The ray's pack form, and the scale of z of its watertight preparation (all the
    /// finish needs of it, as for [`Nearest`]).
    ray: PackRay,
    sz: f32,
    t_min: f32,
    /// The walk's `t_max` (the distance to the light).
    t_max: f32,
    /// The last pack tested, in the ray's frame.
    frame: PackFrame,
}

/// The leaf tests of one ray's nearest-hit walk over the packs (watertight kernels).
struct Nearest<'a> {
    packs: &'a [TriPack],
    /// Each pack's first triangle ([`LeafPacks::first`]).
    firsts: &'a [u32],
    /// The ray's pack form, and the scale of z of its watertight preparation (all the
    /// finish needs of it: the preparation itself need not be kept in memory).
    ray: PackRay,
    sz: f32,
    t_min: f32,
    /// The nearest hit so far: triangle index and hit.
    best: Option<(u32, TriangleHit)>,
}

impl NearestPacks for Nearest<'_> {
    type Found = Option<(u32, TriangleHit)>;

    #[inline(always)]
    fn found(&self) -> Self::Found {
        self.best
    }

    /// The leaf's triangles in mesh order with the running `t_max`, as the scalar loop
    /// tests them: the pack test drops the lanes the scalar test's first step rejects,
    /// and each kept lane is finished by the scalar test's own finish from the values
    /// the pack test computed for it (the same operations, so the same bits).
    #[inline(always)]
    fn nearest<T: PackTest>(
        &mut self,
        frame: &mut PackFrame,
        first: u32,
        count: u32,
        mut t_max: f32,
    ) -> Option<f32> {
        let mut hit = None;
        // `first` is the leaf's first pack.
        for j in 0..count.div_ceil(4) {
            let k = first + j;
            let p = &self.packs[k as usize];
            let mut lanes =
                T::candidates_framed(p, &self.ray, frame) & tri_pack::pack_lanes(count, j);
            while lanes != 0 {
                let lane = lanes.trailing_zeros();
                lanes &= lanes - 1;
                if let Some(h) = frame.finish_scaled(lane as usize, self.sz, self.t_min, t_max) {
                    t_max = h.t;
                    hit = Some(h.t);
                    self.best = Some((self.firsts[k as usize] + lane, h));
                }
            }
        }
        hit
    }
}

impl PackLeaves for Leaves<'_> {
    /// Whether a triangle of the leaf blocks the ray: the pack test drops the lanes the
    /// scalar test's first step rejects, and each kept lane is finished by the scalar
    /// test's own finish from the values the pack test computed for it (the frame), not
    /// by the whole scalar test again: the same operations, so the same answer.
    #[inline(always)]
    fn any<T: PackTest>(&mut self, first: u32, count: u32) -> bool {
        // `first` is the leaf's first pack.
        for j in 0..count.div_ceil(4) {
            let p = &self.packs[(first + j) as usize];
            let mut lanes = T::candidates_framed(p, &self.ray, &mut self.frame)
                & tri_pack::pack_lanes(count, j);
            while lanes != 0 {
                let lane = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                if self
                    .frame
                    .finish_scaled(lane, self.sz, self.t_min, self.t_max)
                    .is_some()
                {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::{Bvh, SplitMethod};
    use crate::factory::obj;
    use crate::geom::numerics::{NaiveTriangles, Robust};
    use crate::geom::{Mesh, Ray};
    use crate::rng::Rng;
    use crate::shade::ShaderId;
    use glam::Vec3;
    use std::path::Path;

    /// The bunny in leaf order, its tree over packs and the plain eight-wide tree of the
    /// same binary tree (leaves leading to the triangles), built for packs (leaves of up
    /// to four, as the renderer builds them) or not (smaller leaves, runs that do not
    /// start at a multiple of four).
    fn bunny(method: SplitMethod, packed: bool) -> (Mesh, MeshBvh, Bvh8) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bunny.obj");
        let bytes = std::fs::read(&path).unwrap();
        let mut mesh = obj::parse(&path, &bytes, ShaderId(0), 25.0, Vec3::new(-3.0, 0.0, 0.0))
            .unwrap()
            .mesh;
        let tris = &mesh.triangles;
        let mut bvh = if packed {
            Bvh::build_packed(tris.len(), |k| tris[k].bounds(), method)
        } else {
            Bvh::build_with(tris.len(), |k| tris[k].bounds(), method)
        };
        let order = bvh.make_items_contiguous();
        mesh.triangles = order.iter().map(|&k| mesh.triangles[k as usize]).collect();
        let plain = Bvh8::from_binary_filled(&bvh);
        let packed = MeshBvh::new(plain.clone(), &mesh.triangles);
        (mesh, packed, plain)
    }

    /// Rays at the bunny's corners, edge midpoints and random points, from all around,
    /// and rays along the axes (both ways) through corners and centroids: their zero
    /// direction components make infinite reciprocals, and through a corner (a box's
    /// bound) the slab distances NaN, which the walks repair.
    fn rays(mesh: &Mesh, rng: &mut Rng) -> Vec<Ray> {
        let mut v = rays_around(mesh, rng);
        for (i, t) in mesh.triangles.iter().enumerate().step_by(37) {
            let target = if i % 2 == 0 {
                t.a
            } else {
                (t.a + t.b + t.c) / 3.0
            };
            for d in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
                v.push(Ray::new(target - 20.0 * d, d));
            }
        }
        v
    }

    /// Rays at the bunny's corners, edge midpoints and random points, from all around.
    fn rays_around(mesh: &Mesh, rng: &mut Rng) -> Vec<Ray> {
        let c = mesh.bounds().centroid();
        let mut v = Vec::new();
        for (i, t) in mesh.triangles.iter().enumerate().step_by(3) {
            let target = match i % 4 {
                0 => t.a,
                1 => (t.b + t.c) * 0.5,
                2 => (t.a + t.b + t.c) / 3.0,
                _ => c + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 3.0,
            };
            let origin = c + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 12.0;
            if let Some(d) = (target - origin).try_normalize() {
                v.push(Ray::new(origin, d));
            }
        }
        v
    }

    /// The walk over packs finds what the plain walk with the scalar leaf loop finds
    /// (triangle, distance and barycentric weights, bit for bit), with and without AVX2,
    /// and the nearest distance of testing every triangle; any-hit agrees.
    fn check<K: Kernel>(method: SplitMethod, packed: bool) {
        let (mesh, packed, plain) = bunny(method, packed);
        let portable = packed.portable();
        let tris = &mesh.triangles;
        let mut rng = Rng::seeded(0x5851_f42d_4c95_7f2d);
        let mut stack = Stack::default();
        let mut hits = 0;
        for ray in rays(&mesh, &mut rng) {
            let q = RayQuery::new(ray);
            let tri_ray = crate::geom::numerics::TriangleRay::new(&ray);
            let mut expect = None;
            plain.intersect::<K>(
                &q,
                &mut stack,
                1e-5,
                f32::INFINITY,
                |first, count, t_max| {
                    let (k, h) = super::super::nearest_triangle::<K>(
                        tris, first, count, &tri_ray, 1e-5, t_max,
                    )?;
                    expect = Some((k, h));
                    Some(h.t)
                },
            );
            let brute = tris
                .iter()
                .filter_map(|t| K::triangle(t.a, t.b, t.c, &ray, 1e-5, f32::INFINITY))
                .map(|h| h.t)
                .min_by(f32::total_cmp);
            assert_eq!(expect.map(|e| e.1.t), brute, "{ray:?}");
            for tree in [&packed, &portable] {
                let mut lazy = LazyTriangleRay::new(&ray);
                let got = tree.intersect::<K>(tris, &q, &mut lazy, &mut stack, 1e-5, f32::INFINITY);
                assert_eq!(got, expect, "{ray:?}");
                let mut lazy = LazyTriangleRay::new(&ray);
                let any = tree.any_hit::<K>(tris, &q, &mut lazy, &mut stack, 1e-5, f32::INFINITY);
                assert_eq!(any, expect.is_some(), "{ray:?}");
                if let Some((_, h)) = expect {
                    // Short of the hit, nothing blocks.
                    let mut lazy = LazyTriangleRay::new(&ray);
                    let t_max = f32::from_bits(h.t.to_bits() - 1);
                    let short = tree.intersect::<K>(tris, &q, &mut lazy, &mut stack, 1e-5, t_max);
                    let mut lazy = LazyTriangleRay::new(&ray);
                    let any = tree.any_hit::<K>(tris, &q, &mut lazy, &mut stack, 1e-5, t_max);
                    assert_eq!((short.is_some(), any), (false, false), "{ray:?}");
                }
            }
            hits += usize::from(expect.is_some());
        }
        assert!(hits > 600, "{hits}");
    }

    #[test]
    fn packed_walk_finds_the_scalar_hit_robust() {
        check::<Robust>(SplitMethod::Sah, true);
        check::<Robust>(SplitMethod::Sah, false);
        check::<Robust>(SplitMethod::Spec, false);
    }

    #[test]
    fn packed_walk_finds_the_scalar_hit_moller_trumbore() {
        check::<NaiveTriangles>(SplitMethod::Sah, true);
        check::<NaiveTriangles>(SplitMethod::Sah, false);
    }

    /// Leaves of many packs: 150 triangles with one box, so that nothing separates them
    /// below 64 (leaves of 37 or 38 triangles, ten packs each, the last partly filled).
    /// The walk over packs finds the plain walk's triangle and hit, with either kernel.
    #[test]
    fn leaves_of_many_packs_find_the_scalar_hit() {
        let tris: Vec<Triangle> = (0..150)
            .map(|i| {
                let s = (i as f32 * 0.37).sin() * 0.9;
                let c = (i as f32 * 0.23).cos() * 0.9;
                // Every box is [-1, 1] x [-1, 1] x [-0.1, 0.1].
                Triangle::new(
                    Vec3::new(-1.0, -1.0, -0.1),
                    Vec3::new(1.0, s, 0.1),
                    Vec3::new(c, 1.0, 0.08 * s),
                )
            })
            .collect();
        let mut bvh = Bvh::build_packed(tris.len(), |k| tris[k].bounds(), SplitMethod::Sah);
        let order = bvh.make_items_contiguous();
        let tris: Vec<Triangle> = order.iter().map(|&k| tris[k as usize]).collect();
        let s = bvh.stats();
        assert!(s.largest_leaf > 8, "{s:?}");
        let plain = Bvh8::from_binary_filled(&bvh);
        let packed = MeshBvh::new(plain.clone(), &tris);
        assert_eq!(
            packed.pack_count(),
            s.leaf_sizes
                .iter()
                .map(|&(size, n)| size.div_ceil(4) * n)
                .sum::<usize>()
        );
        let mut stack = Stack::default();
        let mut hits = 0;
        for k in 0..400 {
            // From around (0.3, -0.2, -5) at points of the box's middle plane.
            let (i, j) = ((k % 20) as f32, (k / 20) as f32);
            let o = Vec3::new(0.3 + 0.01 * i, -0.2 - 0.01 * j, -5.0);
            let target = Vec3::new(-0.95 + 0.1 * i, -0.95 + 0.1 * j, 0.0);
            let ray = Ray::new(o, (target - o).normalize());
            let q = RayQuery::new(ray);
            let tri_ray = crate::geom::numerics::TriangleRay::new(&ray);
            let (mut expect, mut naive) = (None, None);
            plain.intersect::<Robust>(&q, &mut stack, 1e-5, f32::INFINITY, |f, c, t_max| {
                let (k, h) =
                    super::super::nearest_triangle::<Robust>(&tris, f, c, &tri_ray, 1e-5, t_max)?;
                expect = Some((k, h));
                Some(h.t)
            });
            plain.intersect::<NaiveTriangles>(&q, &mut stack, 1e-5, f32::INFINITY, |f, c, t| {
                let (k, h) = super::super::nearest_triangle::<NaiveTriangles>(
                    &tris, f, c, &tri_ray, 1e-5, t,
                )?;
                naive = Some((k, h));
                Some(h.t)
            });
            for tree in [&packed, &packed.portable()] {
                let mut lazy = LazyTriangleRay::new(&ray);
                let got =
                    tree.intersect::<Robust>(&tris, &q, &mut lazy, &mut stack, 1e-5, f32::INFINITY);
                assert_eq!(got, expect, "{ray:?}");
                let mut lazy = LazyTriangleRay::new(&ray);
                let got = tree.intersect::<NaiveTriangles>(
                    &tris,
                    &q,
                    &mut lazy,
                    &mut stack,
                    1e-5,
                    f32::INFINITY,
                );
                assert_eq!(got, naive, "{ray:?}");
                let mut lazy = LazyTriangleRay::new(&ray);
                let any =
                    tree.any_hit::<Robust>(&tris, &q, &mut lazy, &mut stack, 1e-5, f32::INFINITY);
                assert_eq!(any, expect.is_some(), "{ray:?}");
            }
            hits += usize::from(expect.is_some());
        }
        assert!(hits > 100, "{hits}");
    }

    /// Shadow rays from a grid of floor points under the bunny to a light above it, in scan
    /// order as a tile traces them, with one stack kept from ray to ray (the shadow cache
    /// engaged) and with a fresh stack each (no cache): the same answers, the distance to
    /// the light and just short of a blocker alike, and the remembered leaf is reused.
    #[test]
    fn the_shadow_cache_gives_the_walks_answers() {
        let builds = [SplitMethod::Sah, SplitMethod::Spec]
            .into_iter()
            .flat_map(|method| [(method, true), (method, false)]);
        for (method, packed_leaves) in builds {
            let (mesh, packed, _) = bunny(method, packed_leaves);
            let tris = &mesh.triangles;
            let b = mesh.bounds();
            let light = b.centroid() + Vec3::new(3.0, 40.0, 2.0);
            let mut kept = Stack::default();
            let (mut blocked, mut remembered) = (0, 0);
            for tree in [&packed, &packed.portable()] {
                for j in 0..60 {
                    for i in 0..60 {
                        let from = Vec3::new(
                            b.min.x - 1.0 + (b.max.x - b.min.x + 2.0) * i as f32 / 59.0,
                            b.min.y - 0.01,
                            b.min.z - 1.0 + (b.max.z - b.min.z + 2.0) * j as f32 / 59.0,
                        );
                        let ray = Ray::new(from, (light - from).normalize());
                        let q = RayQuery::new(ray);
                        let far = (light - from).length();
                        for t_max in [far, 0.5 * far, 1e-3] {
                            let before = kept.blocker;
                            let mut lazy = LazyTriangleRay::new(&ray);
                            let got =
                                tree.any_hit::<Robust>(tris, &q, &mut lazy, &mut kept, 1e-5, t_max);
                            let mut lazy = LazyTriangleRay::new(&ray);
                            let mut fresh = Stack::default();
                            let want = tree
                                .any_hit::<Robust>(tris, &q, &mut lazy, &mut fresh, 1e-5, t_max);
                            assert_eq!(got, want, "{ray:?} to {t_max}");
                            blocked += usize::from(got);
                            remembered += usize::from(
                                got && before != super::NO_BLOCKER && kept.blocker == before,
                            );
                        }
                    }
                }
            }
            assert!(
                blocked > 1000 && remembered > blocked / 4,
                "{blocked} {remembered}"
            );
        }
    }

    /// A mesh small enough to be one leaf: the root is a leaf of packs.
    #[test]
    fn a_leaf_root_leads_into_packs() {
        let tris: Vec<Triangle> = (0..3)
            .map(|i| {
                let z = i as f32;
                Triangle::new(
                    Vec3::new(-1.0, -1.0, z),
                    Vec3::new(1.0, -1.0, z),
                    Vec3::new(0.0, 1.0, z),
                )
            })
            .collect();
        let mut bvh = Bvh::build_with(tris.len(), |k| tris[k].bounds(), SplitMethod::Sah);
        bvh.make_items_contiguous();
        let tree = MeshBvh::new(Bvh8::from_binary(&bvh), &tris);
        let ray = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let q = RayQuery::new(ray);
        let mut lazy = LazyTriangleRay::new(&ray);
        let mut stack = Stack::default();
        let (k, h) = tree
            .intersect::<Robust>(&tris, &q, &mut lazy, &mut stack, 1e-5, f32::INFINITY)
            .unwrap();
        assert_eq!(h.t, 5.0);
        assert_eq!(tris[k as usize].a.z, 0.0);
    }
}
