//! The sphere layer: every sphere of the scene in packs of four ([`SpherePack`]), under two
//! collapses of the binary BVH the builder made.
//!
//! Nearest hits walk the eight-wide collapse ([`Bvh8`], whose box test is AVX2 where the
//! processor has it, [`super::simd8`]); its leaves are runs of spheres, mapped to their
//! packs by `leaf_pack`. It visits leaves nearest box first, and every leaf whose box the
//! ray enters before the nearest hit so far, so the sphere found is the nearest (a tie of
//! two spheres at the very same distance goes to the one tested last; no golden image,
//! reference or numerics test has one whose winner changed against the four-wide walk).
//!
//! Shadow rays walk the four-wide collapse (as [`super::bvh4`] collapses the mesh trees),
//! written for spheres: a leaf's packs are tested inside the loop, children in slot order,
//! and a cache of the last blocking leaf whose proof needs the leaf's box in its node.

use super::bvh::{Bvh, BvhStats, DEPTH_BOUND, Node, SplitMethod};
use super::bvh8::{self, Bvh8};
use crate::geom::numerics::Kernel;
use crate::geom::robust::gamma;
use crate::geom::sphere4::{Ray4, SpherePack};
use crate::geom::{Aabb, RayQuery, Sphere};
use wide::f32x4;

/// Four child boxes (lane `i` is child `i`) and what each child is.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct SphereNode {
    min: [f32x4; 3],
    max: [f32x4; 3],
    /// An inner child's node index, or a leaf child's first pack.
    child: [u32; 4],
    /// 0 for an inner child, the number of packs for a leaf child, [`EMPTY`] for none.
    packs: [u16; 4],
    /// Bit `i` set when child `i` exists (box tests are masked with it, so a NaN ray
    /// never enters an empty slot).
    lanes: u32,
}

/// The `packs` of an unused child slot.
const EMPTY: u16 = u16::MAX;

/// The deepest a traversal stack gets: three pending children per level of a tree whose
/// depth is at most [`DEPTH_BOUND`], and a margin.
const STACK_SIZE: usize = 3 * DEPTH_BOUND + 4;

/// A pending inner child of the any-hit walk.
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    child: u32,
}

/// A traversal stack, reused from ray to ray, and the leaf that blocked the thread's last
/// blocked shadow ray.
#[derive(Debug, Clone)]
pub struct Stack {
    entries: [Entry; STACK_SIZE],
    /// That leaf as `(node, lane)`; at first none (no such node).
    blocker: (u32, u8),
    /// The stack of the eight-wide walk of nearest hits.
    wide: bvh8::Stack,
}

impl Default for Stack {
    fn default() -> Self {
        Self {
            entries: [Entry::default(); STACK_SIZE],
            blocker: (u32::MAX, 0),
            wide: bvh8::Stack::default(),
        }
    }
}

/// The spheres, their packs and tree.
#[derive(Debug, Clone)]
pub(super) struct SphereTree {
    nodes: Vec<SphereNode>,
    /// The root as a child reference `(child, packs)`: a leaf root is a leaf of no node.
    root: (u32, u16),
    bounds: Aabb,
    packs: Vec<SpherePack>,
    /// The scene object of each lane of each pack (`u32::MAX` for an empty lane).
    objects: Vec<u32>,
    /// The eight-wide collapse of the same binary tree, walked by nearest hits; its
    /// leaves are runs of spheres, `leaf_pack[first]` the first pack of the run at `first`.
    wide: Bvh8,
    leaf_pack: Vec<u32>,
}

impl Default for SphereTree {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            root: (0, EMPTY),
            bounds: Aabb::EMPTY,
            packs: Vec::new(),
            objects: Vec::new(),
            wide: Bvh8::default(),
            leaf_pack: Vec::new(),
        }
    }
}

/// A ray prepared for four-wide box tests (the same bounds as [`super::bvh4`]'s).
#[derive(Debug, Clone, Copy)]
struct Query4 {
    origin: [f32x4; 3],
    inv: [f32x4; 3],
    /// `inv` times `1 + 2 gamma(3)`, for far distances rounded up.
    inv_far: [f32x4; 3],
    /// `inv` times `1 - 2 gamma(3)`, for near distances rounded down.
    inv_near: [f32x4; 3],
    neg: [bool; 3],
    infinite_inv: bool,
}

impl Query4 {
    #[inline(always)]
    fn new(q: &RayQuery) -> Self {
        let o = q.ray.origin;
        let i = q.inv_dir;
        let f = i * (1.0 + 2.0 * gamma(3));
        let n = i * (1.0 - 2.0 * gamma(3));
        Self {
            origin: [f32x4::splat(o.x), f32x4::splat(o.y), f32x4::splat(o.z)],
            inv: [f32x4::splat(i.x), f32x4::splat(i.y), f32x4::splat(i.z)],
            inv_far: [f32x4::splat(f.x), f32x4::splat(f.y), f32x4::splat(f.z)],
            inv_near: [f32x4::splat(n.x), f32x4::splat(n.y), f32x4::splat(n.z)],
            neg: q.dir_is_neg,
            infinite_inv: !i.is_finite(),
        }
    }
}

/// Enter distances of the four children of `node` and which of them the ray enters
/// within `[t_min, t_max]` (bit `i` for child `i`): the test of [`super::bvh4`].
#[inline(always)]
fn test<K: Kernel>(node: &SphereNode, q: &Query4, t_min: f32, t_max: f32) -> (f32x4, u32) {
    let (near_inv, far_inv) = if K::NUMERICS.safe_boxes {
        (&q.inv_near, &q.inv_far)
    } else {
        (&q.inv, &q.inv)
    };
    let pick = |axis: usize| {
        let (lo, hi) = if q.neg[axis] {
            (node.max[axis], node.min[axis])
        } else {
            (node.min[axis], node.max[axis])
        };
        (
            (lo - q.origin[axis]) * near_inv[axis],
            (hi - q.origin[axis]) * far_inv[axis],
        )
    };
    let (mut nx, mut fx) = pick(0);
    let (mut ny, mut fy) = pick(1);
    let (mut nz, mut fz) = pick(2);
    if K::NUMERICS.safe_boxes && q.infinite_inv {
        // 0 * inf: a ray running inside a slab plane; that slab must not cut the interval.
        let lo = f32x4::splat(f32::NEG_INFINITY);
        let hi = f32x4::splat(f32::INFINITY);
        nx = nx.is_nan().select(lo, nx);
        ny = ny.is_nan().select(lo, ny);
        nz = nz.is_nan().select(lo, nz);
        fx = fx.is_nan().select(hi, fx);
        fy = fy.is_nan().select(hi, fy);
        fz = fz.is_nan().select(hi, fz);
    }
    let t0 = nx.fast_max(ny).fast_max(nz).fast_max(f32x4::splat(t_min));
    let t1 = fx.fast_min(fy).fast_min(fz).fast_min(f32x4::splat(t_max));
    (t0, t0.simd_le(t1).to_bitmask() & node.lanes)
}

impl SphereTree {
    /// Builds the tree over `items` (each sphere with its scene object) with `method`;
    /// returns it and the stats of the binary tree it was collapsed from.
    pub(super) fn build(mut items: Vec<(Sphere, u32)>, method: SplitMethod) -> (Self, BvhStats) {
        let mut bvh = Bvh::build_packed(items.len(), |k| items[k].0.bounds(), method);
        let order = bvh.make_items_contiguous();
        let stats = bvh.stats();
        super::permute_in_place(&mut items, order);
        let nodes2 = bvh.nodes();
        let wide = Bvh8::from_binary(&bvh);
        // Only runs under a wide node are looked up (a root leaf's run is at pack 0).
        let leaf_pack = if wide.is_empty() {
            Vec::new()
        } else {
            vec![0; items.len()]
        };
        let mut tree = Self {
            wide,
            leaf_pack,
            nodes: Vec::with_capacity(nodes2.len() / 2 + 1),
            packs: Vec::with_capacity(items.len().div_ceil(4)),
            objects: Vec::with_capacity(items.len().div_ceil(4) * 4),
            ..Self::default()
        };
        if let Some(root) = nodes2.first() {
            tree.bounds = root.bounds;
            tree.root = if root.is_leaf() {
                tree.leaf(&items, root)
            } else {
                (tree.collapse(nodes2, 0, &items), 0)
            };
        }
        (tree, stats)
    }

    /// Packs the spheres of binary leaf `n`; returns its child reference.
    fn leaf(&mut self, items: &[(Sphere, u32)], n: &Node) -> (u32, u16) {
        let first = self.packs.len() as u32;
        if let Some(slot) = self.leaf_pack.get_mut(n.offset as usize) {
            *slot = first;
        }
        let run = &items[n.offset as usize..n.offset as usize + n.count as usize];
        for chunk in run.chunks(4) {
            let spheres: Vec<Sphere> = chunk.iter().map(|(s, _)| *s).collect();
            self.packs.push(SpherePack::new(&spheres));
            self.objects
                .extend((0..4).map(|lane| chunk.get(lane).map_or(u32::MAX, |(_, o)| *o)));
        }
        (first, n.count.div_ceil(4))
    }

    /// Builds the wide node for binary inner node `i` (the collapse of [`super::bvh4`]:
    /// the largest inner child is opened until there are four); returns its index.
    fn collapse(&mut self, nodes2: &[Node], i: usize, items: &[(Sphere, u32)]) -> u32 {
        let mut kids = [i + 1, nodes2[i].offset as usize, 0, 0];
        let mut len = 2;
        while len < 4 {
            let mut open = None;
            let mut largest = f32::NEG_INFINITY;
            for (k, &c) in kids[..len].iter().enumerate() {
                let area = nodes2[c].bounds.surface_area();
                if !nodes2[c].is_leaf() && area > largest {
                    largest = area;
                    open = Some(k);
                }
            }
            let Some(k) = open else { break };
            let c = kids[k];
            kids.copy_within(k + 1..len, k + 2);
            kids[k] = c + 1;
            kids[k + 1] = nodes2[c].offset as usize;
            len += 1;
        }
        let index = self.nodes.len();
        self.nodes.push(SphereNode {
            min: [f32x4::splat(f32::INFINITY); 3],
            max: [f32x4::splat(f32::NEG_INFINITY); 3],
            child: [0; 4],
            packs: [EMPTY; 4],
            lanes: 0,
        });
        let mut min = [[f32::INFINITY; 4]; 3];
        let mut max = [[f32::NEG_INFINITY; 4]; 3];
        let mut child = [0u32; 4];
        let mut packs = [EMPTY; 4];
        for (lane, &c) in kids[..len].iter().enumerate() {
            let n = nodes2[c];
            for axis in 0..3 {
                min[axis][lane] = n.bounds.min[axis];
                max[axis][lane] = n.bounds.max[axis];
            }
            (child[lane], packs[lane]) = if n.is_leaf() {
                self.leaf(items, &n)
            } else {
                (self.collapse(nodes2, c, items), 0)
            };
        }
        self.nodes[index] = SphereNode {
            min: min.map(f32x4::from),
            max: max.map(f32x4::from),
            child,
            packs,
            lanes: (1u32 << len) - 1,
        };
        index as u32
    }

    /// Whether the scene has no spheres.
    pub(super) fn is_empty(&self) -> bool {
        self.packs.is_empty()
    }

    /// The number of wide nodes.
    pub(super) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// The packs (for the memory count).
    pub(super) fn pack_count(&self) -> usize {
        self.packs.len()
    }

    /// The number of eight-wide nodes (the walk of nearest hits).
    pub(super) fn eight_wide_len(&self) -> usize {
        self.wide.len()
    }

    /// The first packs of the runs under eight-wide nodes (for the memory count).
    pub(super) fn leaf_pack_slots(&self) -> usize {
        self.leaf_pack.len()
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
    #[inline]
    pub(super) fn intersect<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, u32)> {
        const NONE: u32 = u32::MAX;
        let r4 = Ray4::new(&q.ray);
        let mut hit = NONE;
        let leaf = |first: u32, count: u32, t_max: f32| {
            let before = hit;
            let mut t = t_max;
            // A root leaf (no wide node) is the run at 0, whose first pack is 0.
            let first = self.leaf_pack.get(first as usize).copied().unwrap_or(0);
            self.leaf_nearest::<K>(first, count.div_ceil(4), &r4, t_min, &mut t, &mut hit);
            (hit != before).then_some(t)
        };
        let t = self
            .wide
            .intersect::<K>(q, &mut stack.wide, t_min, t_max, leaf);
        (hit != NONE).then(|| (t, self.objects[hit as usize]))
    }

    /// Whether some sphere blocks `ray` in `[t_min, t_max]`: stops at the first found.
    /// Any blocker will do, so children are taken in slot order, unsorted: a node's leaves
    /// are tested at once, its inner children kept for later (sorting them nearest first
    /// cost more than it saved on many-spheres' shadow rays).
    ///
    /// First, with the robust kernel, the leaf that blocked this thread's last blocked
    /// shadow ray is tried (a shadow cache: neighbouring points' shadow rays tend to meet
    /// the same spheres). The answer is the walk's, whatever is remembered: the leaf is
    /// tested exactly as the walk tests it, its box in its node and then its packs, and a
    /// ray that enters a box by that test enters every box around it by the same test
    /// (each rounded step is monotonic in the box's corners, and a node's box contains
    /// its children's), so the walk would reach that leaf too, or stop earlier. The
    /// naive kernel's box test (a NaN slab is not healed) has no such order, so it walks.
    #[inline]
    pub(super) fn occluded<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
    ) -> bool {
        let (root, root_packs) = self.root;
        if root_packs == EMPTY {
            return false;
        }
        let r4 = Ray4::new(&q.ray);
        let blocks = |first: u32, packs: u32| {
            self.packs[first as usize..(first + packs) as usize]
                .iter()
                .any(|p| K::sphere_pack(p, &r4, t_min, t_max).1 != 0)
        };
        if root_packs > 0 {
            return K::aabb(&self.bounds, q, t_min, t_max) && blocks(root, root_packs.into());
        }
        let q4 = Query4::new(q);
        let cache = K::NUMERICS.safe_boxes;
        if cache {
            // A remembered slot of another tree (a scratch reused across scenes) is
            // still a leaf test of this one, or no leaf, and then skipped.
            let (node, lane) = (stack.blocker.0, usize::from(stack.blocker.1));
            if let Some(n) = self.nodes.get(node as usize)
                && !matches!(n.packs[lane], 0 | EMPTY)
                && test::<K>(n, &q4, t_min, t_max).1 >> lane & 1 == 1
                && blocks(n.child[lane], n.packs[lane].into())
            {
                return true;
            }
        }
        let entries = &mut stack.entries;
        let mut top = 0usize;
        let mut node = root;
        loop {
            let n = &self.nodes[node as usize];
            let (_, mut mask) = test::<K>(n, &q4, t_min, t_max);
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                match n.packs[lane] {
                    0 => {
                        entries[top].child = n.child[lane];
                        top += 1;
                    }
                    packs => {
                        if blocks(n.child[lane], packs.into()) {
                            if cache {
                                stack.blocker = (node, lane as u8);
                            }
                            return true;
                        }
                    }
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            node = entries[top].child;
        }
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
    fn shadow_rays_agree<K: Kernel>(method: SplitMethod) -> (usize, usize, (u32, u8)) {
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
