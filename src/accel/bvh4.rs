//! A four-wide BVH for traversal: the binary tree of a builder collapsed so that every
//! node holds the boxes of up to four children side by side, tested in one go with 4-lane
//! SIMD (the `wide` crate; no `unsafe` here). Embree's BVH4 is the model.
//!
//! The binary tree stays the tree of record (its shape is what `--stats` and the spec's
//! tests describe); this one is derived from it and visits the same leaves, so a ray finds
//! exactly the same nearest hit through either.

use super::bvh::{Bvh, DEPTH_BOUND};
use crate::geom::numerics::Kernel;
use crate::geom::robust::gamma;
use crate::geom::{Aabb, RayQuery};
use wide::f32x4;

/// Four child boxes (lane `i` is child `i`) and what each child is.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
pub struct Node4 {
    /// Minimum corners: x, y and z of the four children.
    min: [f32x4; 3],
    /// Maximum corners.
    max: [f32x4; 3],
    /// An inner child's node index, or a leaf child's first item.
    child: [u32; 4],
    /// 0 for an inner child, the item count for a leaf child, [`EMPTY`] for no child.
    count: [u16; 4],
    /// Bit `i` set when child `i` exists. Traversal masks its box tests with it: a NaN
    /// slab distance (a NaN ray) must never make a ray enter an empty slot, whose
    /// `count` is no item count (issue 10's panic: index out of bounds in the leaf loop).
    lanes: u32,
}

/// The `count` of an unused child slot.
const EMPTY: u16 = u16::MAX;

/// The deepest a traversal stack gets: three pending children per level of a tree whose
/// depth is at most [`DEPTH_BOUND`] (collapsing never deepens a tree), and a margin.
pub const STACK_SIZE: usize = 3 * DEPTH_BOUND + 4;

/// A pending child on the traversal stack.
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    child: u32,
    count: u16,
    t: f32,
}

/// A traversal stack, reused from ray to ray so that no ray pays for initialising one.
#[derive(Debug, Clone)]
pub struct Stack {
    entries: [Entry; STACK_SIZE],
}

impl Default for Stack {
    fn default() -> Self {
        Self {
            entries: [Entry::default(); STACK_SIZE],
        }
    }
}

/// The four-wide BVH.
#[derive(Debug, Clone, Default)]
pub struct Bvh4 {
    nodes: Vec<Node4>,
    /// The root, as a child reference: a leaf root is a leaf child of no node.
    root: (u32, u16),
    bounds: Aabb,
}

/// A ray prepared for four-wide box tests.
#[derive(Debug, Clone, Copy)]
pub struct Query4 {
    origin: [f32x4; 3],
    inv: [f32x4; 3],
    /// `inv` times `1 + 2 gamma(3)`: far distances computed with it are rounded up enough
    /// that no box the ray touches is culled (pbrt-v4 scales `tFar` instead; the bound is
    /// the same: four roundings of at most one ulp each stay below `2 gamma(3)`).
    inv_far: [f32x4; 3],
    /// `inv` times `1 - 2 gamma(3)`: positive near distances rounded down by as much, so a
    /// primitive a few ulps in front of its box's computed entry is not culled either.
    inv_near: [f32x4; 3],
    neg: [bool; 3],
    /// Some direction component has an infinite reciprocal, so a slab can give
    /// `0 * inf = NaN`.
    infinite_inv: bool,
}

impl Query4 {
    /// Prepares `q` for four-wide tests.
    #[inline]
    #[must_use]
    pub fn new(q: &RayQuery) -> Self {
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

impl Bvh4 {
    /// Collapses a binary BVH whose items are contiguous in leaf order.
    #[must_use]
    pub fn from_binary(bvh: &Bvh) -> Self {
        let nodes2 = bvh.nodes();
        if nodes2.is_empty() {
            return Self {
                nodes: Vec::new(),
                root: (0, EMPTY),
                bounds: Aabb::EMPTY,
            };
        }
        let mut out = Self {
            nodes: Vec::with_capacity(nodes2.len() / 2 + 1),
            root: (0, EMPTY),
            bounds: nodes2[0].bounds,
        };
        if nodes2[0].is_leaf() {
            out.root = (nodes2[0].offset, nodes2[0].count);
        } else {
            let index = out.collapse(nodes2, 0);
            out.root = (index, 0);
        }
        out
    }

    /// Builds the wide node for binary inner node `i`; returns its index.
    fn collapse(&mut self, nodes2: &[super::bvh::Node], i: usize) -> u32 {
        // Open the largest inner child until there are four, keeping the order (a
        // child's two children take its place).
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
        let kids = &kids[..len];
        let index = self.nodes.len();
        self.nodes.push(Node4 {
            min: [f32x4::splat(f32::INFINITY); 3],
            max: [f32x4::splat(f32::NEG_INFINITY); 3],
            child: [0; 4],
            count: [EMPTY; 4],
            lanes: 0,
        });
        let mut min = [[f32::INFINITY; 4]; 3];
        let mut max = [[f32::NEG_INFINITY; 4]; 3];
        let mut child = [0u32; 4];
        let mut count = [EMPTY; 4];
        for (lane, &c) in kids.iter().enumerate() {
            let n = nodes2[c];
            for axis in 0..3 {
                min[axis][lane] = n.bounds.min[axis];
                max[axis][lane] = n.bounds.max[axis];
            }
            if n.is_leaf() {
                child[lane] = n.offset;
                count[lane] = n.count;
            } else {
                child[lane] = self.collapse(nodes2, c);
                count[lane] = 0;
            }
        }
        self.nodes[index] = Node4 {
            min: min.map(f32x4::from),
            max: max.map(f32x4::from),
            child,
            count,
            lanes: (1u32 << len) - 1,
        };
        index as u32
    }

    /// Renumbers every leaf: `f(first, count)` gives the new `first` of the leaf of
    /// `count` items starting at item `first` (leaves visited in item order).
    pub fn remap_leaves(&mut self, mut f: impl FnMut(u32, u16) -> u32) {
        // (first item, count, where: None for the root, else (node, lane)).
        type Leaf = (u32, u16, Option<(usize, usize)>);
        let mut leaves: Vec<Leaf> = Vec::new();
        if self.root.1 != EMPTY && self.root.1 > 0 {
            leaves.push((self.root.0, self.root.1, None));
        }
        for (i, n) in self.nodes.iter().enumerate() {
            for lane in 0..4 {
                if n.count[lane] != EMPTY && n.count[lane] > 0 {
                    leaves.push((n.child[lane], n.count[lane], Some((i, lane))));
                }
            }
        }
        leaves.sort_by_key(|l| l.0);
        for (first, count, at) in leaves {
            let new = f(first, count);
            match at {
                None => self.root.0 = new,
                Some((i, lane)) => self.nodes[i].child[lane] = new,
            }
        }
    }

    /// The number of wide nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the tree has no nodes (it may still be a single leaf).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Enter distances of the four children of `node` and which of them the ray enters
    /// within `[t_min, t_max]` (bit `i` of the mask for child `i`).
    #[inline(always)]
    fn test<K: Kernel>(node: &Node4, q: &Query4, t_min: f32, t_max: f32) -> (f32x4, u32) {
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
            // 0 * inf: a ray running inside a slab plane. Such a slab must not cut
            // the interval (Ize, "Robust BVH Ray Traversal").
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

    /// Visits the leaves whose boxes the ray enters before `t_max`, nearest first.
    /// `leaf(first, count, t_max)` tests items `first..first + count` and returns the
    /// distance of a hit nearer than `t_max`, which becomes the new `t_max`. Returns the
    /// final `t_max`.
    ///
    /// Always inlined, so that an empty tree and a root leaf (a layer of a few objects)
    /// cost their caller a test or two, not a call; the walk of a tree with nodes is
    /// [`Self::walk`].
    #[inline(always)]
    pub fn intersect<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        mut t_max: f32,
        mut leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
    ) -> f32 {
        let (root, root_count) = self.root;
        if root_count == EMPTY {
            return t_max;
        }
        if root_count > 0 {
            if K::aabb(&self.bounds, q, t_min, t_max)
                && let Some(t) = leaf(root, u32::from(root_count), t_max)
            {
                t_max = t;
            }
            return t_max;
        }
        self.walk::<K>(q, stack, root, t_min, t_max, leaf)
    }

    /// The nearest-first walk of [`Self::intersect`] from the inner node `root`.
    #[inline]
    fn walk<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        root: u32,
        t_min: f32,
        mut t_max: f32,
        mut leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
    ) -> f32 {
        let q4 = Query4::new(q);
        let entries = &mut stack.entries;
        let mut top = 0usize;
        let mut node = root as usize;
        'nodes: loop {
            let n = &self.nodes[node];
            let (t0, mut mask) = Self::test::<K>(n, &q4, t_min, t_max);
            if mask != 0 {
                let t0 = t0.to_array();
                // The children entered, nearest first (`test` never reports an empty slot).
                let mut hits = [(0u32, 0u16, 0f32); 4];
                let mut k = 0;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    debug_assert!(n.count[lane] != EMPTY);
                    let mut j = k;
                    while j > 0 && hits[j - 1].2 > t0[lane] {
                        hits[j] = hits[j - 1];
                        j -= 1;
                    }
                    hits[j] = (n.child[lane], n.count[lane], t0[lane]);
                    k += 1;
                }
                // Keep the others for later, farthest deepest; go on with the nearest.
                for &(child, count, t) in hits[1..k].iter().rev() {
                    entries[top] = Entry { child, count, t };
                    top += 1;
                }
                let (child, count, _) = hits[0];
                if count == 0 {
                    node = child as usize;
                    continue 'nodes;
                }
                if let Some(t) = leaf(child, u32::from(count), t_max) {
                    t_max = t;
                }
            }
            // Next: the nearest pending child the ray may still reach before `t_max`.
            loop {
                if top == 0 {
                    return t_max;
                }
                top -= 1;
                let e = entries[top];
                if e.t > t_max {
                    continue;
                }
                if e.count == 0 {
                    node = e.child as usize;
                    continue 'nodes;
                }
                if let Some(t) = leaf(e.child, u32::from(e.count), t_max) {
                    t_max = t;
                }
            }
        }
    }

    /// Whether any leaf reports a blocker before `t_max`: `leaf(first, count)` says
    /// whether one of its items blocks the ray; traversal stops at the first that does.
    #[inline]
    pub fn any_hit<K: Kernel>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
        mut leaf: impl FnMut(u32, u32) -> bool,
    ) -> bool {
        let (root, root_count) = self.root;
        if root_count == EMPTY {
            return false;
        }
        if root_count > 0 {
            return K::aabb(&self.bounds, q, t_min, t_max) && leaf(root, u32::from(root_count));
        }
        let q4 = Query4::new(q);
        let entries = &mut stack.entries;
        let mut top = 0usize;
        let mut node = root as usize;
        loop {
            let n = &self.nodes[node];
            let (_, mut mask) = Self::test::<K>(n, &q4, t_min, t_max);
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                match n.count[lane] {
                    0 => {
                        entries[top] = Entry {
                            child: n.child[lane],
                            count: 0,
                            t: 0.0,
                        };
                        top += 1;
                    }
                    count => {
                        if leaf(n.child[lane], u32::from(count)) {
                            return true;
                        }
                    }
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            node = entries[top].child as usize;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::SplitMethod;
    use crate::geom::Ray;
    use crate::geom::numerics::Robust;
    use glam::Vec3;

    fn boxes(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let p = Vec3::new(
                    (i * 7 % 23) as f32,
                    (i * 5 % 19) as f32,
                    (i * 3 % 17) as f32,
                );
                Aabb::new(p, p + Vec3::splat(0.6))
            })
            .collect()
    }

    /// Every leaf item whose box a ray enters, found through the binary and the wide tree.
    #[test]
    fn wide_tree_visits_what_the_binary_tree_visits() {
        for method in [SplitMethod::Spec, SplitMethod::Sah] {
            for n in [1, 3, 4, 5, 17, 300] {
                let b = boxes(n);
                let mut bvh = Bvh::build(&b, method);
                let order = bvh.make_items_contiguous();
                let wide = Bvh4::from_binary(&bvh);
                let mut stack = Stack::default();
                for k in 0..200 {
                    let o = Vec3::new(-5.0 + (k % 7) as f32, -3.0 + (k % 5) as f32, -10.0);
                    let d = Vec3::new(0.6 + (k % 3) as f32 * 0.1, 0.5, 1.0).normalize();
                    let q = RayQuery::new(Ray::new(o, d));
                    let mut binary = Vec::new();
                    bvh.intersect::<Robust>(&q, 0.0, f32::INFINITY, |i, _| {
                        binary.push(order[i as usize]);
                        None
                    });
                    let mut four = Vec::new();
                    wide.intersect::<Robust>(
                        &q,
                        &mut stack,
                        0.0,
                        f32::INFINITY,
                        |first, count, _| {
                            four.extend((first..first + count).map(|i| order[i as usize]));
                            None
                        },
                    );
                    binary.sort_unstable();
                    four.sort_unstable();
                    assert_eq!(binary, four, "{method:?}, n = {n}, ray {k}");
                    let expect = b
                        .iter()
                        .any(|bb| bb.intersect(&q, 0.0, f32::INFINITY).is_some());
                    let any =
                        wide.any_hit::<Robust>(&q, &mut stack, 0.0, f32::INFINITY, |_, _| true);
                    assert_eq!(any, !four.is_empty());
                    assert!(!expect || any, "a box the ray enters was skipped");
                }
            }
        }
    }

    #[test]
    fn rays_inside_a_slab_plane_do_not_lose_boxes() {
        // Origin on the face x = 0 of the boxes, direction x = +0 and -0.
        let b = vec![
            Aabb::new(Vec3::ZERO, Vec3::ONE),
            Aabb::new(Vec3::new(0.0, 2.0, 0.0), Vec3::new(1.0, 3.0, 1.0)),
            Aabb::new(Vec3::splat(5.0), Vec3::splat(6.0)),
            Aabb::new(Vec3::splat(7.0), Vec3::splat(8.0)),
            Aabb::new(Vec3::splat(9.0), Vec3::splat(10.0)),
        ];
        let mut bvh = Bvh::build(&b, SplitMethod::Sah);
        bvh.make_items_contiguous();
        let wide = Bvh4::from_binary(&bvh);
        let mut stack = Stack::default();
        for dx in [0.0f32, -0.0] {
            let q = RayQuery::new(Ray::new(Vec3::new(0.0, 0.5, -1.0), Vec3::new(dx, 0.0, 1.0)));
            let mut seen = 0;
            wide.intersect::<Robust>(&q, &mut stack, 0.0, f32::INFINITY, |_, c, _| {
                seen += c;
                None
            });
            assert!(
                seen >= 1,
                "the box the ray runs along was culled (dx = {dx:?})"
            );
        }
    }
}
