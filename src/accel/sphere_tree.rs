//! The sphere layer: every sphere of the scene in packs of four ([`SpherePack`]), under an
//! eight-wide collapse ([`Bvh8`], whose box test is AVX2 where the processor has it,
//! [`super::simd8`]) of the binary BVH the builder made. A leaf of the wide tree refers to
//! its packs directly: `(first pack, sphere count)`.
//!
//! Nearest hits visit leaves nearest box first, and every leaf whose box the ray enters
//! before the nearest hit so far, so the sphere found is the nearest (a tie of two spheres
//! at the very same distance goes to the one tested last).
//!
//! Shadow rays take the children of a node in slot order and stop at the first blocker,
//! after trying the leaf that blocked the thread's last blocked shadow ray (see
//! [`SphereTree::occluded`]).

use super::bvh::{Bvh, BvhStats, SplitMethod};
use super::bvh8::Node8;
use super::bvh8::{self, Bvh8};
use crate::geom::numerics::Kernel;
use crate::geom::robust::gamma;
use crate::geom::sphere4::{Ray4, SpherePack};
use crate::geom::{Aabb, RayQuery, Sphere};

/// No remembered blocker, or no slot.
const NONE: u32 = u32::MAX;

/// A traversal stack, reused from ray to ray, and the leaf that blocked the thread's last
/// blocked shadow ray.
#[derive(Debug, Clone)]
pub struct Stack {
    /// That leaf's first pack; at first none.
    blocker: u32,
    wide: bvh8::Stack,
}

impl Default for Stack {
    fn default() -> Self {
        Self {
            blocker: NONE,
            wide: bvh8::Stack::default(),
        }
    }
}

/// The spheres, their packs and tree.
#[derive(Debug, Clone, Default)]
pub(super) struct SphereTree {
    /// The eight-wide tree; its leaves are `(first pack, sphere count)`.
    wide: Bvh8,
    packs: Vec<SpherePack>,
    /// The scene object of each lane of each pack (`u32::MAX` for an empty lane).
    objects: Vec<u32>,
    /// For the first pack of each leaf under a wide node, where that leaf is:
    /// `node * 8 + lane` ([`NONE`] for every other pack).
    slot: Vec<u32>,
    /// A tree that is one leaf (a few spheres): their number and box, tested without the
    /// wide tree's dispatch (scenes of a few spheres trace millions of shadow rays).
    root_leaf: Option<(u32, Aabb)>,
}

/// Whether the ray enters the box of child `lane` of `n` within `[t_min, t_max]`: the
/// eight-lane test of the walk ([`super::simd8`]: `Sse` and `Avx2`, which agree to the bit)
/// for one lane, operation for operation: the same reciprocals rounded outwards, the same
/// NaN replacement, `max`/`min` as the instructions compute them (`a > b ? a : b`,
/// `a < b ? a : b`) in the same order, an ordered `<=`. A test checks it against `Sse`.
#[inline(always)]
fn lane_enters<K: Kernel>(n: &Node8, lane: usize, q: &RayQuery, t_min: f32, t_max: f32) -> bool {
    let max = |a: f32, b: f32| if a > b { a } else { b };
    let min = |a: f32, b: f32| if a < b { a } else { b };
    let i = q.inv_dir;
    let (inv_near, inv_far) = if K::NUMERICS.safe_boxes {
        (i * (1.0 - 2.0 * gamma(3)), i * (1.0 + 2.0 * gamma(3)))
    } else {
        (i, i)
    };
    let fix_nan = K::NUMERICS.safe_boxes && !i.is_finite();
    let slab = |axis: usize| {
        let (lo, hi) = (n.bounds[axis][lane], n.bounds[3 + axis][lane]);
        let (lo, hi) = if q.dir_is_neg[axis] {
            (hi, lo)
        } else {
            (lo, hi)
        };
        let o = q.ray.origin[axis];
        let near = (lo - o) * inv_near[axis];
        let far = (hi - o) * inv_far[axis];
        if fix_nan {
            (
                if near.is_nan() {
                    f32::NEG_INFINITY
                } else {
                    near
                },
                if far.is_nan() { f32::INFINITY } else { far },
            )
        } else {
            (near, far)
        }
    };
    let (nx, fx) = slab(0);
    let (ny, fy) = slab(1);
    let (nz, fz) = slab(2);
    let t0 = max(max(max(nx, ny), nz), t_min);
    let t1 = min(min(min(fx, fy), fz), t_max);
    t0 <= t1 && n.lanes >> lane & 1 == 1
}

impl SphereTree {
    /// Builds the tree over `items` (each sphere with its scene object) with `method`;
    /// returns it and the stats of the binary tree it was collapsed from.
    pub(super) fn build(mut items: Vec<(Sphere, u32)>, method: SplitMethod) -> (Self, BvhStats) {
        let mut bvh = Bvh::build_packed(items.len(), |k| items[k].0.bounds(), method);
        let order = bvh.make_items_contiguous();
        // Three passes that only read the tree, side by side.
        let (stats, (mut wide, ())) = rayon::join(
            || bvh.stats(),
            || {
                rayon::join(
                    || Bvh8::from_binary(&bvh),
                    || super::permute_in_place(&mut items, order),
                )
            },
        );
        // The leaves' runs of spheres, in item order, each to its first pack.
        let mut runs: Vec<(u32, u16)> = bvh
            .nodes()
            .iter()
            .filter(|n| n.is_leaf())
            .map(|n| (n.offset, n.count))
            .collect();
        runs.sort_unstable();
        let pack_count: usize = runs.iter().map(|r| usize::from(r.1).div_ceil(4)).sum();
        let mut packs = Vec::with_capacity(pack_count);
        let mut objects = Vec::with_capacity(pack_count * 4);
        let mut first_pack = Vec::with_capacity(runs.len());
        for &(offset, count) in &runs {
            first_pack.push(packs.len() as u32);
            let run = &items[offset as usize..offset as usize + usize::from(count)];
            for chunk in run.chunks(4) {
                packs.push(SpherePack::from_fn(chunk.len(), |lane| chunk[lane].0));
                objects.extend((0..4).map(|lane| chunk.get(lane).map_or(u32::MAX, |(_, o)| *o)));
            }
        }
        let mut slot = if wide.is_empty() {
            Vec::new()
        } else {
            vec![NONE; pack_count]
        };
        wide.remap_leaves(|node, lane, first, _| {
            let k = runs.partition_point(|r| r.0 < first);
            debug_assert_eq!(runs[k].0, first);
            let pack = first_pack[k];
            slot[pack as usize] = node * 8 + lane as u32;
            pack
        });
        // A root leaf (no wide node) is the run at item 0, whose first pack is 0.
        let root_leaf = match bvh.nodes().first() {
            Some(root) if root.is_leaf() => Some((u32::from(root.count), root.bounds)),
            _ => None,
        };
        let tree = Self {
            wide,
            packs,
            objects,
            slot,
            root_leaf,
        };
        (tree, stats)
    }

    /// Whether the scene has no spheres.
    pub(super) fn is_empty(&self) -> bool {
        self.packs.is_empty()
    }

    /// The packs (for the memory count).
    pub(super) fn pack_count(&self) -> usize {
        self.packs.len()
    }

    /// The number of eight-wide nodes.
    pub(super) fn eight_wide_len(&self) -> usize {
        self.wide.len()
    }

    /// The leaf slots of the packs (for the memory count).
    pub(super) fn slot_count(&self) -> usize {
        self.slot.len()
    }

    /// The lanes' objects (for the memory count).
    pub(super) fn object_slots(&self) -> usize {
        self.objects.len()
    }

    /// Tests the packs `first..first + packs` and keeps the nearest hit at most `t_max`
    /// (lane order, each at most as far as the nearest so far: the same winner as testing
    /// the spheres one by one).
    #[inline(always)]
    fn leaf_nearest<K: Kernel>(
        &self,
        first: u32,
        packs: u32,
        r4: &Ray4,
        t_min: f32,
        t_max: &mut f32,
        hit: &mut u32,
    ) {
        for p in first..first + packs {
            let (t, mut lanes) = K::sphere_pack(&self.packs[p as usize], r4, t_min, *t_max);
            while lanes != 0 {
                let lane = lanes.trailing_zeros();
                lanes &= lanes - 1;
                if t[lane as usize] <= *t_max {
                    *t_max = t[lane as usize];
                    *hit = p * 4 + lane;
                }
            }
        }
    }

    /// The nearest sphere `ray` hits in `[t_min, t_max]`: its distance and scene object.
    /// Always inlined into [`super::Accel::intersect`], so that a root leaf of a few
    /// spheres costs no call.
    #[inline(always)]
    pub(super) fn intersect<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, u32)> {
        let r4 = Ray4::new(&q.ray);
        let mut hit = NONE;
        let leaf = |first: u32, count: u32, t_max: f32| {
            let before = hit;
            let mut t = t_max;
            self.leaf_nearest::<K>(first, count.div_ceil(4), &r4, t_min, &mut t, &mut hit);
            (hit != before).then_some(t)
        };
        let t = match &self.root_leaf {
            // What the wide tree does with a root leaf.
            Some((count, bounds)) => {
                let mut leaf = leaf;
                if K::aabb(bounds, q, t_min, t_max)
                    && let Some(t) = leaf(0, *count, t_max)
                {
                    t
                } else {
                    t_max
                }
            }
            None => self
                .wide
                .intersect::<K>(q, &mut stack.wide, t_min, t_max, leaf),
        };
        (hit != NONE).then(|| (t, self.objects[hit as usize]))
    }

    /// Whether some sphere blocks `ray` in `[t_min, t_max]`: stops at the first found.
    /// Any blocker will do, so children are taken in slot order, unsorted.
    ///
    /// First, with the robust kernel, the leaf that blocked this thread's last blocked
    /// shadow ray is tried (a shadow cache: neighbouring points' shadow rays tend to meet
    /// the same spheres). The answer is the walk's, whatever is remembered: the leaf is
    /// tested exactly as the walk tests it, its box in its node by the walk's box test and
    /// then its packs, and a ray that enters a box by that test enters every box around it
    /// by the same test (each rounded step is monotonic in the box's corners, and a node's
    /// box contains its children's: they are the boxes of the binary tree), so the walk
    /// would reach that leaf too, or stop earlier. The naive kernel's box test (a NaN slab
    /// is not healed) has no such order, so it walks.
    #[inline]
    pub(super) fn occluded<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        let r4 = Ray4::new(&q.ray);
        let blocks = |first: u32, count: u32| {
            self.packs[first as usize..(first + count.div_ceil(4)) as usize]
                .iter()
                .any(|p| K::sphere_pack(p, &r4, t_min, t_max).1 != 0)
        };
        if let Some((count, bounds)) = &self.root_leaf {
            // What the wide tree does with a root leaf.
            return K::aabb(bounds, q, t_min, t_max) && blocks(0, *count);
        }
        self.occluded_walk::<K>(q, &r4, stack, t_min, t_max)
    }

    /// [`Self::occluded`] below a wide root: the remembered leaf, then the walk. Out of
    /// line, so that the shading loop of a scene with a few spheres stays small.
    #[inline(never)]
    fn occluded_walk<K: Kernel>(
        &self,
        q: &RayQuery,
        r4: &Ray4,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        let blocks = |first: u32, count: u32| {
            self.packs[first as usize..(first + count.div_ceil(4)) as usize]
                .iter()
                .any(|p| K::sphere_pack(p, r4, t_min, t_max).1 != 0)
        };
        let cache = K::NUMERICS.safe_boxes;
        if cache {
            // A remembered pack of another tree (a scratch reused across scenes) is
            // still a leaf of this one, or none, and then skipped.
            if let Some(&slot) = self.slot.get(stack.blocker as usize)
                && let Some((n, first, count)) = self.wide.leaf_at(slot / 8, (slot % 8) as usize)
                && first == stack.blocker
                && lane_enters::<K>(n, (slot % 8) as usize, q, t_min, t_max)
                && blocks(first, count.into())
            {
                return true;
            }
        }
        let mut blocker = NONE;
        let found = self
            .wide
            .any_hit::<K>(q, &mut stack.wide, t_min, t_max, |first, count| {
                let b = blocks(first, count);
                if b {
                    blocker = first;
                }
                b
            });
        if cache && found {
            stack.blocker = blocker;
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Ray;
    use crate::geom::numerics::{Naive, NaiveSpheres, Robust};
    use crate::rng::Rng;
    use glam::Vec3;

    /// A cloud of small spheres like many-spheres', each its own object.
    fn cloud(rng: &mut Rng, n: usize) -> Vec<(Sphere, u32)> {
        (0..n)
            .map(|i| {
                let c = Vec3::new(
                    rng.f32() * 20.0 - 10.0,
                    rng.f32() * 6.0,
                    rng.f32() * 20.0 - 10.0,
                );
                (Sphere::new(c, 0.05 + rng.f32() * 0.15), i as u32)
            })
            .collect()
    }

    fn nearest(spheres: &[(Sphere, u32)], ray: &Ray, t_max: f32) -> Option<f32> {
        spheres
            .iter()
            .filter_map(|(s, _)| s.intersect(ray, 1e-4, t_max))
            .min_by(f32::total_cmp)
    }

    /// Shadow rays from a grid of points under the cloud toward a light above it, in
    /// scan order, so neighbours share blockers: the remembered leaf answers many of them,
    /// and every answer is brute force's and a fresh walk's.
    fn shadow_rays_agree<K: Kernel>(method: SplitMethod) -> (usize, usize, u32) {
        let mut rng = Rng::seeded(0x5eed_0f5a_d0e5);
        let spheres = cloud(&mut rng, 3000);
        let (tree, _) = SphereTree::build(spheres.clone(), method);
        let light = Vec3::new(10.0, 30.0, 20.0);
        let mut stack = Stack::default();
        let (mut blocked, mut remembered) = (0, 0);
        for k in 0..4000 {
            let p = Vec3::new(
                -8.0 + (k % 80) as f32 * 0.2,
                0.0,
                -8.0 + (k / 80) as f32 * 0.3,
            );
            let to = light - p;
            let ray = Ray::new(p, to.normalize());
            let t_max = to.length();
            let q = RayQuery::new(ray);
            let expect = nearest(&spheres, &ray, t_max).is_some();
            let before = stack.blocker;
            let got = tree.occluded::<K>(&q, &mut stack, 1e-4, t_max);
            let fresh = tree.occluded::<K>(&q, &mut Stack::default(), 1e-4, t_max);
            assert_eq!(
                got, fresh,
                "ray {k}: the remembered leaf changed the answer"
            );
            if K::NUMERICS.stable_spheres && K::NUMERICS.safe_boxes {
                assert_eq!(got, expect, "ray {k}");
            }
            blocked += usize::from(got);
            remembered += usize::from(got && stack.blocker == before);
        }
        (blocked, remembered, stack.blocker)
    }

    #[test]
    fn shadow_rays_through_a_cloud_agree_with_brute_force_and_reuse_blockers() {
        for method in [SplitMethod::Sah, SplitMethod::Spec] {
            // Blocked rays whose blocking leaf was the one remembered.
            let (blocked, remembered, _) = shadow_rays_agree::<Robust>(method);
            assert!(blocked > 400, "{method:?}: only {blocked} rays blocked");
            assert!(
                remembered * 4 > blocked,
                "{method:?}: the remembered leaf answered {remembered} of {blocked}"
            );
            shadow_rays_agree::<NaiveSpheres>(method);
            let (blocked, _, blocker) = shadow_rays_agree::<Naive>(method);
            // The naive kernel never remembers (its box test has no order to rely on).
            assert!(blocked > 400);
            assert_eq!(blocker, Stack::default().blocker);
        }
    }

    #[test]
    fn a_blocker_remembered_from_another_tree_changes_nothing() {
        let mut rng = Rng::seeded(42);
        let big = cloud(&mut rng, 2000);
        let small = cloud(&mut rng, 40);
        let (big_tree, _) = SphereTree::build(big, SplitMethod::Sah);
        let (small_tree, _) = SphereTree::build(small.clone(), SplitMethod::Sah);
        let light = Vec3::new(10.0, 30.0, 20.0);
        for k in 0..2000 {
            let p = Vec3::new(rng.f32() * 20.0 - 10.0, 0.0, rng.f32() * 20.0 - 10.0);
            let to = light - p;
            let ray = Ray::new(p, to.normalize());
            let q = RayQuery::new(ray);
            // Whatever the big tree left behind, the small tree answers as a fresh walk.
            let mut stack = Stack::default();
            big_tree.occluded::<Robust>(&q, &mut stack, 1e-4, to.length());
            let got = small_tree.occluded::<Robust>(&q, &mut stack, 1e-4, to.length());
            assert_eq!(got, nearest(&small, &ray, to.length()).is_some(), "ray {k}");
        }
    }

    /// Trees of every small size (a root leaf, part-filled nodes) and leaves of more than
    /// four spheres (coincident spheres no split can separate: several packs per leaf),
    /// with both kernels: nearest hits (distance and object) and shadow rays, remembered
    /// blocker or not, are brute force's.
    #[test]
    fn small_trees_and_big_leaves_agree_with_brute_force() {
        let mut rng = Rng::seeded(0x0b16_1eaf);
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 16, 17, 33, 100, 257] {
            let mut spheres = cloud(&mut rng, n);
            if n >= 16 {
                // A stack of identical spheres, then a few more at one other point.
                let s = Sphere::new(Vec3::new(1.0, 2.0, 3.0), 0.5);
                spheres.extend((0..n as u32 / 2).map(|i| (s, n as u32 + i)));
                let s = Sphere::new(Vec3::new(-4.0, 1.0, -2.0), 0.3);
                spheres.extend((0..7).map(|i| (s, 2 * n as u32 + i)));
            }
            for method in [SplitMethod::Sah, SplitMethod::Spec] {
                let (tree, stats) = SphereTree::build(spheres.clone(), method);
                assert_eq!(stats.items, spheres.len());
                if n >= 16 {
                    assert!(stats.largest_leaf > 4, "{n}, {method:?}: {stats:?}");
                }
                let mut stack = Stack::default();
                for k in 0..400 {
                    let o = Vec3::new(rng.f32() * 30.0 - 15.0, 8.0, rng.f32() * 30.0 - 15.0);
                    let (target, _) = spheres[k % spheres.len()];
                    let aim = target.center() + Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5;
                    let ray = Ray::new(o, (aim - o).normalize());
                    let q = RayQuery::new(ray);
                    let t_max = if k % 3 == 0 {
                        f32::INFINITY
                    } else {
                        rng.f32() * 25.0
                    };
                    let expect = spheres
                        .iter()
                        .filter_map(|(s, o)| s.intersect(&ray, 1e-4, t_max).map(|t| (t, *o)))
                        .min_by(|a, b| a.0.total_cmp(&b.0));
                    let got = tree.intersect::<Robust>(&q, &mut stack, 1e-4, t_max);
                    assert_eq!(got.map(|h| h.0), expect.map(|h| h.0), "{n}, ray {k}");
                    if let (Some(g), Some(e)) = (got, expect) {
                        let (s, _) = spheres.iter().find(|(_, o)| *o == g.1).unwrap();
                        assert_eq!(s.intersect(&ray, 1e-4, t_max), Some(e.0), "{n}, ray {k}");
                    }
                    let naive = tree.intersect::<Naive>(&q, &mut stack, 1e-4, t_max);
                    let expect_naive = spheres
                        .iter()
                        .filter_map(|(s, _)| s.intersect_naive(&ray, 1e-4, t_max))
                        .min_by(f32::total_cmp);
                    assert_eq!(naive.map(|h| h.0), expect_naive, "{n}, naive ray {k}");
                    let blocked = tree.occluded::<Robust>(&q, &mut stack, 1e-4, t_max);
                    let fresh = tree.occluded::<Robust>(&q, &mut Stack::default(), 1e-4, t_max);
                    assert_eq!(blocked, expect.is_some(), "{n}, shadow ray {k}");
                    assert_eq!(fresh, blocked, "{n}, shadow ray {k}");
                    let naive = tree.occluded::<Naive>(&q, &mut stack, 1e-4, t_max);
                    assert_eq!(naive, expect_naive.is_some(), "{n}, naive shadow ray {k}");
                }
            }
        }
        let (empty, _) = SphereTree::build(Vec::new(), SplitMethod::Sah);
        let q = RayQuery::new(Ray::new(Vec3::ZERO, Vec3::Z));
        let mut stack = Stack::default();
        assert!(empty.is_empty());
        assert_eq!(
            empty.intersect::<Robust>(&q, &mut stack, 0.0, f32::INFINITY),
            None
        );
        assert!(!empty.occluded::<Robust>(&q, &mut stack, 0.0, f32::INFINITY));
    }

    /// The one-lane box test of the shadow cache is the walk's eight-lane test, lane for
    /// lane, bit for bit: rays in every direction, along the axes (infinite reciprocals)
    /// and inside the slab planes of boxes (0 * inf), both kernels.
    #[test]
    fn the_cache_box_test_is_the_walks() {
        use super::super::simd8::{BoxTest, Query8, Sse};
        let mut rng = Rng::seeded(0x00b0_c5e5);
        let spheres = cloud(&mut rng, 2000);
        let (tree, _) = SphereTree::build(spheres.clone(), SplitMethod::Sah);
        let nodes = tree.wide.len() as u32;
        fn check<K: Kernel>(tree: &SphereTree, nodes: u32, q: &RayQuery, t_max: f32) {
            let q8 = Query8::new::<K>(q);
            for node in 0..nodes {
                let n =
                    tree.wide.leaf_at(node, 0).map(|l| l.0).or_else(|| {
                        (1..8).find_map(|lane| tree.wide.leaf_at(node, lane).map(|l| l.0))
                    });
                let Some(n) = n else { continue };
                let mask = Sse::test(n, &q8, 1e-4, t_max).1;
                for lane in 0..8 {
                    assert_eq!(
                        lane_enters::<K>(n, lane, q, 1e-4, t_max),
                        mask >> lane & 1 == 1,
                        "node {node}, lane {lane}, {:?}",
                        q.ray
                    );
                }
            }
        }
        for k in 0..600 {
            let (s, _) = spheres[k % spheres.len()];
            let c = s.center();
            let (o, d) = match k % 4 {
                0 => {
                    let o = Vec3::new(rng.f32() * 30.0 - 15.0, 9.0, rng.f32() * 30.0 - 15.0);
                    (o, (c - o).normalize())
                }
                // Along an axis, from a box corner's plane or a sphere's centre.
                1 => (Vec3::new(c.x, c.y, -20.0), Vec3::Z),
                // In the plane of a box's side (some leaf box has this sphere's side).
                2 => (Vec3::new(s.bounds().max.x, -5.0, c.z), Vec3::Y),
                _ => (Vec3::new(30.0, s.bounds().min.y, c.z), -Vec3::X),
            };
            let q = RayQuery::new(Ray::new(o, d));
            for t_max in [f32::INFINITY, 12.0] {
                check::<Robust>(&tree, nodes, &q, t_max);
                check::<Naive>(&tree, nodes, &q, t_max);
            }
        }
    }

    #[test]
    fn nearest_hits_agree_with_brute_force() {
        let mut rng = Rng::seeded(7);
        let spheres = cloud(&mut rng, 3000);
        for method in [SplitMethod::Sah, SplitMethod::Spec] {
            let (tree, _) = SphereTree::build(spheres.clone(), method);
            let mut stack = Stack::default();
            for k in 0..3000 {
                let o = Vec3::new(rng.f32() * 30.0 - 15.0, 8.0, 16.0);
                let target = Vec3::new(
                    rng.f32() * 20.0 - 10.0,
                    rng.f32() * 6.0,
                    rng.f32() * 20.0 - 10.0,
                );
                let ray = Ray::new(o, (target - o).normalize());
                let q = RayQuery::new(ray);
                let got = tree.intersect::<Robust>(&q, &mut stack, 1e-4, f32::INFINITY);
                assert_eq!(
                    got.map(|h| h.0),
                    nearest(&spheres, &ray, f32::INFINITY),
                    "{method:?}, ray {k}"
                );
            }
        }
    }
}
