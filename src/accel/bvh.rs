//! A bounding volume hierarchy over a list of boxes, flattened into one array of 32-byte
//! nodes (pbrt-v4's `LinearBVHNode`), with nearest-hit and any-hit traversal.
//!
//! The BVH knows only boxes and item indices. What an item is (a triangle of a mesh, an
//! object of the scene) is the caller's business: traversal calls back with each candidate
//! item, so one traversal serves meshes and the top level alike without dynamic dispatch.

use super::{sah, spec};
use crate::geom::numerics::Kernel;
use crate::geom::{Aabb, RayQuery};

/// How a BVH chooses its splits (`--bvh`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum SplitMethod {
    /// A binned surface-area-heuristic build: the default, and several times faster to
    /// trace on real meshes.
    #[default]
    #[value(help = "Surface area heuristic (binned)")]
    Sah,
    /// The original assignment's rule (contracts.md, "The BVH of the original"): split at
    /// the midpoint between the box minimum and the max-of-min point, on the axis where
    /// they differ most; leaves of at most 4.
    #[value(help = "The original assignment's split rule")]
    Spec,
}

impl SplitMethod {
    /// The name used on the command line and in statistics.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SplitMethod::Spec => "spec",
            SplitMethod::Sah => "sah",
        }
    }
}

/// Leaves of the spec builder hold at most this many items, unless all items' minimum
/// points coincide.
pub const MAX_LEAF: usize = 4;

/// Splitting stops below this depth (root = 0); deeper nodes become leaves. The original
/// has no limit, but its rule can chain on pathological input (coordinates spread over many
/// orders of magnitude) and traversal keeps one pending node per level.
pub const MAX_DEPTH: usize = 64;

/// The deepest any tree gets: past [`MAX_DEPTH`] a node becomes a leaf, unless it holds
/// more items than a leaf can count (65,535), which halving settles within 16 more levels.
pub const DEPTH_BOUND: usize = MAX_DEPTH + 16;

/// One node: its box, and either its items (`count > 0`: `offset` is the first item in
/// [`Bvh::items`]) or its children (`count == 0`: the first child is the next node,
/// `offset` is the second; `axis` is the split axis).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Node {
    /// The minimal box of everything below.
    pub bounds: Aabb,
    /// First item (leaf) or second child (inner node).
    pub offset: u32,
    /// Number of items; 0 for an inner node.
    pub count: u16,
    /// Split axis of an inner node (0 = x).
    pub axis: u8,
    _pad: u8,
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

impl Node {
    /// A leaf of `count` items starting at `offset`.
    #[must_use]
    pub fn leaf(bounds: Aabb, offset: u32, count: u16) -> Self {
        Self {
            bounds,
            offset,
            count,
            axis: 0,
            _pad: 0,
        }
    }

    /// An inner node whose second child is at `second`.
    #[must_use]
    pub fn inner(bounds: Aabb, second: u32, axis: u8) -> Self {
        Self {
            bounds,
            offset: second,
            count: 0,
            axis,
            _pad: 0,
        }
    }

    /// Whether this is a leaf.
    #[inline]
    #[must_use]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// The node as eight words, bit for bit, for a builder's scratch array of them, which
    /// can start as zeroed pages that no pass has to write ([`Self::from_words`] reads it
    /// back).
    #[inline]
    pub(super) fn to_words(self) -> [u32; 8] {
        let (lo, hi) = (self.bounds.min, self.bounds.max);
        [
            lo.x.to_bits(),
            lo.y.to_bits(),
            lo.z.to_bits(),
            hi.x.to_bits(),
            hi.y.to_bits(),
            hi.z.to_bits(),
            self.offset,
            u32::from(self.count) | u32::from(self.axis) << 16,
        ]
    }

    /// The node that [`Self::to_words`] made `w` from.
    #[inline]
    pub(super) fn from_words(w: [u32; 8]) -> Self {
        let v = |i: usize| {
            glam::Vec3::new(
                f32::from_bits(w[i]),
                f32::from_bits(w[i + 1]),
                f32::from_bits(w[i + 2]),
            )
        };
        Self {
            bounds: Aabb::new(v(0), v(3)),
            offset: w[6],
            count: (w[7] & 0xffff) as u16,
            axis: (w[7] >> 16) as u8,
            _pad: 0,
        }
    }
}

/// A flattened BVH.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
    method: SplitMethod,
}

/// The shape of a BVH, for `--stats` and tests.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BvhStats {
    /// Inner nodes.
    pub inner_nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Depth of the deepest leaf, the root at depth 0.
    pub depth: usize,
    /// Items in the largest leaf.
    pub largest_leaf: usize,
    /// Items in the smallest leaf.
    pub smallest_leaf: usize,
    /// Items in all leaves.
    pub items: usize,
    /// Leaf sizes: `(items, leaves with that many)`, smallest first.
    pub leaf_sizes: Vec<(usize, usize)>,
    /// The tree's surface-area-heuristic cost, in units of one item test: the expected
    /// number of node visits (cost 1 each) and item tests for a ray through the root box.
    pub sah_cost: f64,
}

impl Bvh {
    /// Builds a BVH over items with boxes `bounds` (item `i` has box `bounds[i]`).
    #[must_use]
    pub fn build(bounds: &[Aabb], method: SplitMethod) -> Self {
        Self::build_with(bounds.len(), |i| bounds[i], method)
    }

    /// Builds a BVH over `n` items, item `i` having the box `bounds(i)` (without a list of
    /// boxes in memory, for big meshes).
    #[must_use]
    pub fn build_with(
        n: usize,
        bounds: impl Fn(usize) -> Aabb + Sync,
        method: SplitMethod,
    ) -> Self {
        Self::build_items(n, bounds, method, false)
    }

    /// Like [`Self::build_with`], for items that are tested four at a time: the SAH
    /// builder then fills leaves of four (the spec builder's rule has no costs to weigh).
    #[must_use]
    pub fn build_packed(
        n: usize,
        bounds: impl Fn(usize) -> Aabb + Sync,
        method: SplitMethod,
    ) -> Self {
        Self::build_items(n, bounds, method, true)
    }

    fn build_items(
        n: usize,
        bounds: impl Fn(usize) -> Aabb + Sync,
        method: SplitMethod,
        packed: bool,
    ) -> Self {
        let (nodes, items) = match method {
            SplitMethod::Spec => spec::build(&(0..n).map(&bounds).collect::<Vec<_>>()),
            SplitMethod::Sah => sah::build(n, bounds, packed),
        };
        Self {
            nodes,
            items,
            method,
        }
    }

    /// The nodes, root first.
    #[must_use]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Item indices in leaf order.
    #[must_use]
    pub fn items(&self) -> &[u32] {
        &self.items
    }

    /// How it was built.
    #[must_use]
    pub fn method(&self) -> SplitMethod {
        self.method
    }

    /// The root's box (empty for an empty BVH).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Renumbers items to leaf order: afterwards item `k` of a leaf is the `k`-th of
    /// [`Self::items`], so the caller can store its items in that order and drop the
    /// indirection. Returns the permutation (new position -> old index).
    pub fn make_items_contiguous(&mut self) -> Vec<u32> {
        let order = std::mem::take(&mut self.items);
        self.items = (0..order.len() as u32).collect();
        order
    }

    /// Counts nodes, leaves, depth and leaf sizes.
    #[must_use]
    pub fn stats(&self) -> BvhStats {
        let mut s = BvhStats::default();
        if self.nodes.is_empty() {
            return s;
        }
        s.smallest_leaf = usize::MAX;
        let root_area = f64::from(self.nodes[0].bounds.surface_area());
        let relative = |b: &Aabb| {
            if root_area > 0.0 && root_area.is_finite() {
                f64::from(b.surface_area()) / root_area
            } else {
                1.0
            }
        };
        let mut sizes: Vec<usize> = Vec::new();
        // In array order, which is depth first (a node's children follow it), so the
        // pass reads the nodes front to back instead of jumping to every second child (on
        // a 1M-triangle mesh, 17 MB of nodes read out of order took 30 ms). Each node's
        // depth is noted by its parent; a slot no parent names is not part of the tree.
        const UNREACHED: u8 = u8::MAX;
        const _: () = assert!(DEPTH_BOUND < UNREACHED as usize);
        let mut depths = vec![UNREACHED; self.nodes.len()];
        depths[0] = 0;
        for (i, n) in self.nodes.iter().enumerate() {
            let depth = depths[i];
            if depth == UNREACHED {
                continue;
            }
            s.depth = s.depth.max(usize::from(depth));
            if n.is_leaf() {
                s.leaves += 1;
                s.items += n.count as usize;
                s.largest_leaf = s.largest_leaf.max(n.count as usize);
                s.smallest_leaf = s.smallest_leaf.min(n.count as usize);
                let size = n.count as usize;
                if sizes.len() <= size {
                    sizes.resize(size + 1, 0);
                }
                sizes[size] += 1;
                s.sah_cost += relative(&n.bounds) * f64::from(n.count);
            } else {
                s.sah_cost += relative(&n.bounds) * f64::from(sah::TRAVERSAL_COST);
                s.inner_nodes += 1;
                let right = n.offset as usize;
                assert!(
                    right > i + 1 && right < self.nodes.len(),
                    "a node's children follow it"
                );
                depths[i + 1] = depth + 1;
                depths[right] = depth + 1;
            }
        }
        s.leaf_sizes = sizes
            .into_iter()
            .enumerate()
            .filter(|&(_, n)| n > 0)
            .collect();
        s
    }

    /// Visits the items whose leaf boxes the ray enters before `t_max`, nearest box
    /// first. `test(item, t_max)` returns the distance of a hit nearer than `t_max`, which
    /// then becomes the new `t_max`, so boxes beyond the nearest hit are skipped. Returns
    /// the final `t_max`.
    #[inline]
    pub fn intersect<K: Kernel>(
        &self,
        q: &RayQuery,
        t_min: f32,
        mut t_max: f32,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        if self.nodes.is_empty() {
            return t_max;
        }
        let mut stack = [0u32; DEPTH_BOUND + 2];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if K::aabb(&node.bounds, q, t_min, t_max) {
                if node.is_leaf() {
                    let first = node.offset as usize;
                    for &item in &self.items[first..first + node.count as usize] {
                        if let Some(t) = test(item, t_max) {
                            t_max = t;
                        }
                    }
                } else {
                    // Visit the child on the near side of the split first.
                    let (near, far) = if q.dir_is_neg[node.axis as usize] {
                        (node.offset as usize, current + 1)
                    } else {
                        (current + 1, node.offset as usize)
                    };
                    stack[top] = far as u32;
                    top += 1;
                    current = near;
                    continue;
                }
            }
            if top == 0 {
                return t_max;
            }
            top -= 1;
            current = stack[top] as usize;
        }
    }

    /// Whether any item is hit before `t_max`: `test(item)` says whether that item blocks
    /// the ray; traversal stops at the first that does (for shadow rays).
    #[inline]
    pub fn any_hit<K: Kernel>(
        &self,
        q: &RayQuery,
        t_min: f32,
        t_max: f32,
        mut test: impl FnMut(u32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = [0u32; DEPTH_BOUND + 2];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if K::aabb(&node.bounds, q, t_min, t_max) {
                if node.is_leaf() {
                    let first = node.offset as usize;
                    for &item in &self.items[first..first + node.count as usize] {
                        if test(item) {
                            return true;
                        }
                    }
                } else {
                    stack[top] = node.offset;
                    top += 1;
                    current += 1;
                    continue;
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            current = stack[top] as usize;
        }
    }
}
