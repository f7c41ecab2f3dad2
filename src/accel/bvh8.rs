//! An eight-wide BVH for the meshes: the binary tree of a builder collapsed so that every
//! node holds the boxes of up to eight children side by side (Embree's BVH8). A ray that
//! reaches a mesh's box visits about half as many nodes as in the four-wide tree, and the
//! eight box tests of a node are one AVX2 instruction each where the processor has AVX2
//! (chosen at run time, [`super::simd8`]), two SSE instructions each where it does not.
//! Both give the same bits, so an image does not depend on the machine.
//!
//! Two collapses: [`Bvh8::from_binary`] opens the largest child until a node has eight
//! (the spheres' tree), [`Bvh8::from_binary_filled`] chooses by surface area which binary
//! nodes become wide nodes, which fills them (the meshes' trees, [`super::mesh_tree`]).
//!
//! Like [`super::bvh4`], the tree is derived from the binary tree of record and visits the
//! same leaves: a triangle a ray hits lies in boxes the ray enters (the box test is
//! conservative), so the nearest hit is the one testing every triangle finds.

use super::bvh::{Bvh, DEPTH_BOUND};
use super::simd8::{self, BoxTest, NearestPacks, PackLeaves, Query8, Sse};
use super::tri_pack::PackFrame;
use crate::geom::numerics::Kernel;
use crate::geom::{Aabb, RayQuery};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Child boxes (lane `i` is child `i`) and what each child is. 256 bytes, four cache
/// lines, aligned to a cache line: each row of eight bounds is one aligned AVX load, and
/// a node is four whole lines (aligned to 32 only, a node could start in the middle of a
/// line and span five).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct Node8 {
    /// Rows 0-2: minimum x, y, z of the eight children; rows 3-5: maximum x, y, z.
    pub(super) bounds: [[f32; 8]; 6],
    /// An inner child's node index, or a leaf child's first item.
    child: [u32; 8],
    /// 0 for an inner child, the item count for a leaf child, [`EMPTY`] for no child.
    count: [u16; 8],
    /// Bit `i` set when child `i` exists; box tests are masked with it, so that a NaN
    /// ray never enters an empty slot (issue 10).
    pub(super) lanes: u32,
}

const _: () = assert!(std::mem::size_of::<Node8>() == 256);

impl Node8 {
    /// A node of `len` children (lanes `0..len`), all still empty: boxes that no ray
    /// enters, no counts.
    fn blank(len: usize) -> Self {
        Self {
            bounds: [
                [f32::INFINITY; 8],
                [f32::INFINITY; 8],
                [f32::INFINITY; 8],
                [f32::NEG_INFINITY; 8],
                [f32::NEG_INFINITY; 8],
                [f32::NEG_INFINITY; 8],
            ],
            child: [0; 8],
            count: [EMPTY; 8],
            lanes: (1u32 << len) - 1,
        }
    }

    /// Makes lane `lane` the child of binary node `n`: its box, and its items (a leaf)
    /// or `inner`, the index of the wide node made for it.
    fn set_lane(&mut self, lane: usize, n: &super::bvh::Node, inner: u32) {
        for axis in 0..3 {
            self.bounds[axis][lane] = n.bounds.min[axis];
            self.bounds[3 + axis][lane] = n.bounds.max[axis];
        }
        if n.is_leaf() {
            self.child[lane] = n.offset;
            self.count[lane] = n.count;
        } else {
            self.child[lane] = inner;
            self.count[lane] = 0;
        }
    }

    /// Bit `i` set when child `i` is an inner node (its count is 0; an empty slot's is
    /// [`EMPTY`], a leaf's its item count), from the eight counts at once.
    #[inline(always)]
    fn inner_lanes(&self) -> u32 {
        simd8::zero_lanes(&self.count)
    }
}

/// The `count` of an unused child slot.
const EMPTY: u16 = u16::MAX;

/// The deepest a traversal stack gets: seven pending children per level of a tree whose
/// depth is at most [`DEPTH_BOUND`] (collapsing never deepens a tree), and a margin.
pub const STACK_SIZE: usize = 7 * DEPTH_BOUND + 8;

/// A pending child on the traversal stack.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Entry {
    child: u32,
    count: u16,
    t: f32,
}

/// A traversal stack, reused from ray to ray so that no ray pays for initialising one.
#[derive(Debug, Clone)]
pub struct Stack {
    pub(super) entries: Box<[Entry; STACK_SIZE]>,
    /// The last pack a nearest-hit walk over packs tested, in its ray's frame
    /// ([`super::mesh_tree`]): kept here, with the thread's stack, so that a ray need not
    /// make (zero) one of its own. A walk reads back only lanes its own pack test just
    /// wrote, so what an earlier ray left in it is never read.
    pub(super) frame: PackFrame,
    /// The leaf child that stopped the last any-hit walk that found a blocker, as
    /// `node * 8 + lane` (what a shadow cache may try first, [`super::mesh_tree`]), or
    /// [`NO_BLOCKER`]. Only the any-hit walk writes it.
    pub(super) blocker: u32,
}

/// [`Stack::blocker`] when nothing is remembered.
pub(super) const NO_BLOCKER: u32 = u32::MAX;

impl Default for Stack {
    fn default() -> Self {
        Self {
            entries: Box::new([Entry::default(); STACK_SIZE]),
            frame: PackFrame::default(),
            blocker: NO_BLOCKER,
        }
    }
}

/// The eight-wide BVH.
#[derive(Debug, Clone)]
pub struct Bvh8 {
    nodes: Vec<Node8>,
    /// The root, as a child reference: a leaf root is a leaf child of no node.
    root: (u32, u16),
    bounds: Aabb,
    /// Whether this processor has AVX2 (checked once, when the tree is built).
    avx2: bool,
}

impl Default for Bvh8 {
    fn default() -> Self {
        Self {
            nodes: Vec::new(),
            root: (0, EMPTY),
            bounds: Aabb::EMPTY,
            avx2: simd8::has_avx2(),
        }
    }
}

impl Bvh8 {
    /// Collapses a binary BVH whose items are contiguous in leaf order.
    #[must_use]
    pub fn from_binary(bvh: &Bvh) -> Self {
        let nodes2 = bvh.nodes();
        let mut out = Self::default();
        if nodes2.is_empty() {
            return out;
        }
        // At most one wide node per binary inner node, (n - 1) / 2 of n nodes: reserved
        // once, so the vector never grows by copying (a copy of a million-triangle mesh's
        // nodes held two arrays of them at once: 37 MB more peak memory). Pages of the
        // reserve that are never written are never resident.
        out.nodes.reserve_exact(nodes2.len() / 2);
        out.bounds = nodes2[0].bounds;
        if nodes2[0].is_leaf() {
            out.root = (nodes2[0].offset, nodes2[0].count);
        } else {
            let index = out.collapse(nodes2, 0);
            out.root = (index, 0);
        }
        out
    }

    /// Collapses a binary BVH whose items are contiguous in leaf order, choosing which
    /// binary nodes become wide nodes by the surface area heuristic (the collapse of
    /// Ylitie, Karras and Laine 2017, without merging leaves): of all the ways to give
    /// every wide node at most eight children, the one whose wide nodes have the least
    /// total surface area, which is the expected number of wide-node tests of a ray
    /// through the root's box, plus a small charge per node so that equal choices take
    /// fewer, fuller nodes. The greedy collapse of [`Self::from_binary`] fills the top
    /// of the tree and leaves many nodes of two or three children below.
    #[must_use]
    pub fn from_binary_filled(bvh: &Bvh) -> Self {
        Self::from_binary_filled_with(bvh, PARALLEL_NODES)
    }

    /// [`Self::from_binary_filled`], making wide subtrees of at least `parallel` nodes
    /// on another thread (the tree is the same whatever `parallel` is).
    fn from_binary_filled_with(bvh: &Bvh, parallel: usize) -> Self {
        let nodes2 = bvh.nodes();
        let mut out = Self::default();
        if nodes2.is_empty() {
            return out;
        }
        out.bounds = nodes2[0].bounds;
        if nodes2[0].is_leaf() {
            out.root = (nodes2[0].offset, nodes2[0].count);
            return out;
        }
        let mut plan = vec![Plan::default(); nodes2.len()];
        let root_area = nodes2[0].bounds.surface_area().max(f32::MIN_POSITIVE);
        plan_subtree(nodes2, 0, nodes2.len(), &mut plan, 1.0 / root_area);
        // Every wide subtree's node count first (on all cores), so that the nodes are
        // then made at once in their final places: each subtree's in its own part of the
        // array, large ones on all cores, in the order a depth-first collapse appends
        // them (a node, then the subtree of each inner child in lane order). Allocated
        // once at its size (grown by doubling, a 1M-triangle mesh's 27 MB of nodes
        // briefly took 60 MB, the process's peak) and blanked on all cores.
        let wide: Vec<AtomicU32> = (0..nodes2.len()).map(|_| AtomicU32::new(0)).collect();
        let planned = Planned {
            nodes2,
            plan: &plan,
            wide: &wide,
        };
        let total = planned.count(0, 0) as usize;
        (0..total)
            .into_par_iter()
            .map(|_| Node8::blank(0))
            .collect_into_vec(&mut out.nodes);
        planned.fill(0, &mut out.nodes, 0, parallel);
        out.root = (0, 0);
        debug_assert_eq!(out.nodes.len(), out.nodes.capacity());
        out
    }

    /// Builds the wide node for binary inner node `i`; returns its index.
    fn collapse(&mut self, nodes2: &[super::bvh::Node], i: usize) -> u32 {
        // Open the largest inner child until there are eight, keeping the order (a
        // child's two children take its place), as the four-wide collapse does.
        let mut kids = [i + 1, nodes2[i].offset as usize, 0, 0, 0, 0, 0, 0];
        let mut len = 2;
        while len < 8 {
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
        self.push_node(nodes2, &kids[..len], |wide, c| wide.collapse(nodes2, c))
    }

    /// Appends the wide node over binary nodes `kids` (one lane each, in order) and
    /// returns its index; an inner kid's lane points at the node `inner` builds for it.
    fn push_node(
        &mut self,
        nodes2: &[super::bvh::Node],
        kids: &[usize],
        mut inner: impl FnMut(&mut Self, usize) -> u32,
    ) -> u32 {
        let index = self.nodes.len();
        let mut node = Node8::blank(kids.len());
        self.nodes.push(node);
        for (lane, &c) in kids.iter().enumerate() {
            let n = nodes2[c];
            let child = if n.is_leaf() { 0 } else { inner(self, c) };
            node.set_lane(lane, &n, child);
        }
        self.nodes[index] = node;
        index as u32
    }

    /// The same tree, tested without AVX2 (the portable path), for tests.
    #[cfg(test)]
    #[must_use]
    pub(super) fn portable(&self) -> Self {
        Self {
            avx2: false,
            ..self.clone()
        }
    }

    /// The nearest-first walk of [`Self::intersect`] over packed leaves: `leaves.nearest`
    /// at each leaf, with the pack test of the instruction set the walk runs in; returns
    /// what they found ([`NearestPacks::found`]). The leaf tests are made by
    /// `make` inside the walk's own body (for AVX2 the body compiled for it), so that the
    /// ray's pack form is made in the registers the walk uses, not in memory for the walk
    /// to load.
    #[inline(always)]
    pub(super) fn intersect_packs<K: Kernel, L: NearestPacks>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
        make: impl FnOnce() -> L,
    ) -> L::Found {
        let (root, root_count) = self.root;
        if root_count > 0 && root_count != EMPTY {
            return self.root_leaf_packs::<K, L>(q, stack, t_min, t_max, make);
        }
        if root_count == EMPTY {
            return make().found();
        }
        simd8::intersect_packs::<K, L>(self, self.avx2, q, stack, root, t_min, t_max, make)
    }

    /// [`Self::intersect_packs`] for a tree that is one leaf, the root (a mesh of a few
    /// triangles): its box, then its packs. Out of line: few meshes are one leaf.
    #[inline(never)]
    fn root_leaf_packs<K: Kernel, L: NearestPacks>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
        make: impl FnOnce() -> L,
    ) -> L::Found {
        let (root, root_count) = self.root;
        let mut leaves = make();
        if K::aabb(&self.bounds, q, t_min, t_max) {
            leaves.nearest::<Sse>(&mut stack.frame, root, u32::from(root_count), t_max);
        }
        leaves.found()
    }

    /// The any-hit walk of [`Self::any_hit`] over packed leaves, for the ray of `q`, with
    /// the leaf tests `leaves` makes (`.any` at each leaf). The ray's eight-wide form and
    /// the leaf tests are made inside the walk's body (for AVX2, the body compiled for
    /// it), from the query: made by the caller, they went through memory (stored there,
    /// loaded back at the walk's start), about a hundred instructions a shadow ray.
    #[inline]
    pub(super) fn any_hit_packs<K: Kernel, L: PackLeaves>(
        &self,
        q: &RayQuery,
        stack: &mut Stack,
        t_min: f32,
        t_max: f32,
        leaves: impl FnOnce() -> L,
    ) -> bool {
        let (root, root_count) = self.root;
        if root_count == EMPTY {
            return false;
        }
        if root_count > 0 {
            return K::aabb(&self.bounds, q, t_min, t_max)
                && leaves().any::<Sse>(root, u32::from(root_count));
        }
        simd8::any_hit_packs::<K, L>(self, self.avx2, q, stack, root, t_min, t_max, leaves)
    }

    /// `leaves.any` on one leaf of this tree (`first`, `count`), with the pack test of the
    /// instruction set the walks use.
    #[inline]
    pub(super) fn any_leaf_packs<L: PackLeaves>(
        &self,
        leaves: &mut L,
        first: u32,
        count: u32,
    ) -> bool {
        simd8::any_packs(self.avx2, leaves, first, count)
    }

    /// The box of the whole tree.
    #[must_use]
    pub(super) fn bounds(&self) -> &Aabb {
        &self.bounds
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

    /// Visits the leaves whose boxes the ray enters before `t_max`, nearest first.
    /// `leaf(first, count, t_max)` tests items `first..first + count` and returns the
    /// distance of a hit nearer than `t_max`, which becomes the new `t_max`. Returns the
    /// final `t_max`.
    #[inline]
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
        let q8 = Query8::new::<K>(q);
        simd8::intersect(self, self.avx2, &q8, stack, root, t_min, t_max, leaf)
    }

    /// The nearest-first walk of [`Self::intersect`] with the box test `test` (one of
    /// [`super::simd8`]'s, inlined into a body compiled for its instruction set).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn walk<T: BoxTest>(
        &self,
        q8: &Query8,
        stack: &mut Stack,
        root: u32,
        t_min: f32,
        t_max: f32,
        leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
    ) -> f32 {
        self.walk_entries::<T>(q8, &mut stack.entries, root, t_min, t_max, leaf)
    }

    /// [`Self::walk`] on the stack's entries alone, so that the leaf test may borrow the
    /// rest of the stack (the pack frame of a walk over packs).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn walk_entries<T: BoxTest>(
        &self,
        q8: &Query8,
        entries: &mut [Entry; STACK_SIZE],
        root: u32,
        t_min: f32,
        mut t_max: f32,
        mut leaf: impl FnMut(u32, u32, f32) -> Option<f32>,
    ) -> f32 {
        let mut top = 0usize;
        // The child being visited: an inner node (`count` 0) or a leaf. One place tests
        // leaves, so that the leaf test is compiled into the walk (two call sites made
        // the compiler keep it out of line, its ray state reloaded at every leaf).
        let (mut child, mut count) = (root, 0u16);
        loop {
            if count == 0 {
                let n = &self.nodes[child as usize];
                let (t0, mut mask) = T::test(n, q8, t_min, t_max);
                if mask & mask.wrapping_sub(1) == 0 {
                    // One child entered (or none): no sorting; on with it.
                    if mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        (child, count) = (n.child[lane], n.count[lane]);
                        continue;
                    }
                } else {
                    // Several: onto the stack, sorted so that the nearest is on top (on a
                    // tie, the lower lane), then on with the nearest.
                    let base = top;
                    while mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        debug_assert!(n.count[lane] != EMPTY);
                        let e = Entry {
                            child: n.child[lane],
                            count: n.count[lane],
                            t: t0[lane],
                        };
                        let mut j = top;
                        while j > base && entries[j - 1].t <= e.t {
                            entries[j] = entries[j - 1];
                            j -= 1;
                        }
                        entries[j] = e;
                        top += 1;
                    }
                }
            } else if let Some(t) = leaf(child, u32::from(count), t_max) {
                t_max = t;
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
                (child, count) = (e.child, e.count);
                break;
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
        let q8 = Query8::new::<K>(q);
        simd8::any_hit(self, self.avx2, &q8, stack, root, t_min, t_max, leaf)
    }

    /// The walk of [`Self::any_hit`] with the box test `test`; with `REMEMBER` (the
    /// meshes' walks over packs) the blocking leaf is noted in [`Stack::blocker`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn walk_any<T: BoxTest, const REMEMBER: bool>(
        &self,
        q8: &Query8,
        stack: &mut Stack,
        root: u32,
        t_min: f32,
        t_max: f32,
        mut leaf: impl FnMut(u32, u32) -> bool,
    ) -> bool {
        let Stack {
            entries, blocker, ..
        } = stack;
        let mut top = 0usize;
        let mut node = root as usize;
        loop {
            let n = &self.nodes[node];
            let (_, mask) = T::test(n, q8, t_min, t_max);
            // The entered lanes split into leaves and inner nodes by one mask, not by a
            // branch on each lane's kind (which the processor could not predict): the
            // leaves are tested first, then the inner nodes pushed, each in lane order.
            // Any leaf that blocks the ray gives the same answer, so the order changes
            // nothing but which blocker is found first.
            let inner = mask & n.inner_lanes();
            let mut leaves = mask & !inner;
            while leaves != 0 {
                let lane = leaves.trailing_zeros() as usize;
                leaves &= leaves - 1;
                if leaf(n.child[lane], u32::from(n.count[lane])) {
                    if REMEMBER {
                        *blocker = node as u32 * 8 + lane as u32;
                    }
                    return true;
                }
            }
            if inner != 0 {
                // The highest inner lane is the one the stack would give back next (it
                // would be pushed last), so the walk goes on with it directly: through
                // the stack, a store and a load lay on the path from one node's test to
                // the next's, and a shadow ray near its origin mostly enters one inner
                // child a node. The others are pushed in lane order, as before: the
                // same nodes in the same order.
                let last = 31 - inner.leading_zeros();
                // Only the node index is written: this walk reads nothing else of an
                // entry.
                let mut rest = inner & !(1 << last);
                while rest != 0 {
                    let lane = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    entries[top].child = n.child[lane];
                    top += 1;
                }
                node = n.child[last as usize] as usize;
                continue;
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            node = entries[top].child as usize;
        }
    }
}

/// The cost of a wide node beyond its surface area (relative to the root's): a tie
/// breaker that prefers fewer nodes.
const NODE_CHARGE: f32 = 1e-6;

/// The collapse's choice at one binary inner node, for [`Bvh8::from_binary_filled`].
#[derive(Debug, Clone, Copy, Default)]
struct Plan {
    /// `split[j]` (`j` in 2..=8): given at most `j` lanes for this node's subtree, how
    /// many its first child's subtree takes when the node is opened.
    split: [u8; 9],
    /// Bit `j`: with at most `j` lanes, the node is opened (its children's lanes take its
    /// place) rather than kept as one lane (then it is a wide node of its own).
    open: u16,
}

/// Fills the plan of the subtree of binary node `i`, which is the nodes `i..end`, into
/// `plan` (slot `k - i` for node `k`), and returns `forest[j]`: the least cost of the
/// subtree given at most `j` lanes (`j` in 1..=8; entry 0 unused). Large subtrees are
/// planned on all cores; the result does not depend on how.
fn plan_subtree(
    nodes2: &[super::bvh::Node],
    i: usize,
    end: usize,
    plan: &mut [Plan],
    scale: f32,
) -> [f32; 9] {
    let n = nodes2[i];
    if n.is_leaf() {
        // A leaf is one lane wherever it goes; its cost is the same in every plan.
        return [0.0; 9];
    }
    let (left, right) = (i + 1, n.offset as usize);
    let (mine, rest) = plan.split_at_mut(1);
    let (lp, rp) = rest.split_at_mut(right - left);
    let (fl, fr) = if end - i > 8192 {
        rayon::join(
            || plan_subtree(nodes2, left, right, lp, scale),
            || plan_subtree(nodes2, right, end, rp, scale),
        )
    } else {
        (
            plan_subtree(nodes2, left, right, lp, scale),
            plan_subtree(nodes2, right, end, rp, scale),
        )
    };
    let p = &mut mine[0];
    // dist[j]: the two children's subtrees in at most j lanes together.
    let mut dist = [f32::INFINITY; 9];
    for j in 2..=8 {
        for a in 1..j {
            let c = fl[a] + fr[j - a];
            if c < dist[j] {
                dist[j] = c;
                p.split[j] = a as u8;
            }
        }
    }
    // Kept as one lane, the node is a wide node over its children's best eight lanes.
    let keep = n.bounds.surface_area() * scale + NODE_CHARGE + dist[8];
    let mut forest = [keep; 9];
    for j in 2..=8 {
        if dist[j] < keep {
            forest[j] = dist[j];
            p.open |= 1 << j;
        }
    }
    forest
}

/// The lanes of the wide node that `plan` makes for binary inner node `i`, and how many.
fn planned_kids(nodes2: &[super::bvh::Node], plan: &[Plan], i: usize) -> ([usize; 8], usize) {
    let mut lanes = Lanes {
        nodes2,
        plan,
        kids: [0; 8],
        len: 0,
    };
    let a = plan[i].split[8] as usize;
    lanes.expand(i + 1, a);
    lanes.expand(nodes2[i].offset as usize, 8 - a);
    (lanes.kids, lanes.len)
}

/// The lanes [`planned_kids`] gathers.
struct Lanes<'a> {
    nodes2: &'a [super::bvh::Node],
    plan: &'a [Plan],
    kids: [usize; 8],
    len: usize,
}

impl Lanes<'_> {
    /// Appends the lanes that binary node `c` takes given at most `j` of them.
    fn expand(&mut self, c: usize, j: usize) {
        let n = self.nodes2[c];
        let p = self.plan[c];
        if n.is_leaf() || j < 2 || p.open & (1 << j) == 0 {
            self.kids[self.len] = c;
            self.len += 1;
            return;
        }
        let a = p.split[j] as usize;
        self.expand(c + 1, a);
        self.expand(n.offset as usize, j - a);
    }
}

/// Wide subtrees of at least this many nodes are made on another thread.
const PARALLEL_NODES: usize = 2048;

/// Wide nodes this close to the root count their subtrees on all cores.
const PARALLEL_DEPTH: usize = 3;

/// A planned collapse ([`plan_subtree`]) being carried out.
struct Planned<'a> {
    nodes2: &'a [super::bvh::Node],
    plan: &'a [Plan],
    /// `wide[i]`: for a binary node `i` that becomes a wide node, the number of wide
    /// nodes of its subtree (it and those below it), once [`Self::count`] has run.
    wide: &'a [AtomicU32],
}

impl Planned<'_> {
    /// Counts (and notes in `wide`) the wide nodes of the subtree of binary inner node
    /// `i`, a wide node at wide depth `depth`.
    fn count(&self, i: usize, depth: usize) -> u32 {
        let (kids, len) = planned_kids(self.nodes2, self.plan, i);
        let inner = kids[..len]
            .iter()
            .copied()
            .filter(|&c| !self.nodes2[c].is_leaf());
        let below: u32 = if depth < PARALLEL_DEPTH {
            inner
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|c| self.count(c, depth + 1))
                .sum()
        } else {
            inner.map(|c| self.count(c, depth + 1)).sum()
        };
        self.wide[i].store(1 + below, Ordering::Relaxed);
        1 + below
    }

    /// The count [`Self::count`] noted for binary node `c`.
    fn size(&self, c: usize) -> u32 {
        self.wide[c].load(Ordering::Relaxed)
    }

    /// Writes the wide node for binary inner node `i` into `out[0]` and the wide nodes
    /// below it after it, each inner lane's subtree in lane order: `out` is exactly that
    /// subtree's part of the array, which starts at node `index`. Subtrees of at least
    /// `parallel_from` nodes are made side by side.
    fn fill(&self, i: usize, out: &mut [Node8], index: u32, parallel_from: usize) {
        debug_assert_eq!(out.len(), self.size(i) as usize);
        let parallel = out.len() >= parallel_from;
        let (kids, len) = planned_kids(self.nodes2, self.plan, i);
        let Some((head, mut rest)) = out.split_first_mut() else {
            return;
        };
        let mut node = Node8::blank(len);
        let mut next = index + 1;
        // The large subtrees below, made side by side once this node is written.
        let mut jobs = Vec::new();
        for (lane, &c) in kids[..len].iter().enumerate() {
            let n = self.nodes2[c];
            if n.is_leaf() {
                node.set_lane(lane, &n, 0);
                continue;
            }
            node.set_lane(lane, &n, next);
            let size = self.size(c);
            let (part, tail) = std::mem::take(&mut rest).split_at_mut(size as usize);
            rest = tail;
            if parallel {
                jobs.push((c, part, next));
            } else {
                self.fill(c, part, next, parallel_from);
            }
            next += size;
        }
        *head = node;
        debug_assert!(rest.is_empty());
        if !jobs.is_empty() {
            rayon::scope(|s| {
                for (c, part, at) in jobs {
                    s.spawn(move |_| self.fill(c, part, at, parallel_from));
                }
            });
        }
    }
}

/// Leaf access for the sphere tree ([`super::sphere_tree`], the `spheres` engineer's
/// lines): its leaves refer to packs of four spheres, and its shadow cache re-tests one
/// remembered leaf with the walk's own box test.
impl Bvh8 {
    /// Replaces each leaf child's first item with `f(node, lane, first, count)`.
    pub(crate) fn remap_leaves(&mut self, mut f: impl FnMut(u32, usize, u32, u16) -> u32) {
        for (i, n) in self.nodes.iter_mut().enumerate() {
            for lane in 0..8 {
                if !matches!(n.count[lane], 0 | EMPTY) {
                    n.child[lane] = f(i as u32, lane, n.child[lane], n.count[lane]);
                }
            }
        }
    }

    /// Boxes whose union holds every item of the tree: the children of the deepest level
    /// of the tree with at most `max` of them (a leaf child met on the way down stays one
    /// box), or the tree's own box when even the root's children are more than `max`.
    /// Each is a child box as the traversal tests it, so it holds the child's items.
    pub(crate) fn cut(&self, max: usize) -> Vec<Aabb> {
        let (root, root_count) = self.root;
        if root_count == EMPTY {
            return Vec::new();
        }
        // A level of the tree: each child's box and, for an inner child, its node.
        let mut level = vec![(self.bounds, (root_count == 0).then_some(root))];
        loop {
            let opened: usize = level
                .iter()
                .map(|(_, inner)| {
                    inner.map_or(1, |i| {
                        let n = &self.nodes[i as usize];
                        n.count.iter().filter(|&&c| c != EMPTY).count()
                    })
                })
                .sum();
            if opened == level.len() || opened > max {
                return level.into_iter().map(|(b, _)| b).collect();
            }
            let mut next = Vec::with_capacity(opened);
            for (b, inner) in level {
                let Some(i) = inner else {
                    next.push((b, None));
                    continue;
                };
                let n = &self.nodes[i as usize];
                for lane in (0..8).filter(|&lane| n.count[lane] != EMPTY) {
                    let child = Aabb::new(
                        Vec3::new(n.bounds[0][lane], n.bounds[1][lane], n.bounds[2][lane]),
                        Vec3::new(n.bounds[3][lane], n.bounds[4][lane], n.bounds[5][lane]),
                    );
                    next.push((child, (n.count[lane] == 0).then_some(n.child[lane])));
                }
            }
            level = next;
        }
    }

    /// Node `i` and its child `lane` as `(first, count)`, if that child is a leaf.
    pub(crate) fn leaf_at(&self, i: u32, lane: usize) -> Option<(&Node8, u32, u16)> {
        let n = self.nodes.get(i as usize)?;
        let count = *n.count.get(lane)?;
        (!matches!(count, 0 | EMPTY)).then_some((n, n.child[lane], count))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::SplitMethod;
    use crate::accel::bvh4::{self, Bvh4};
    use crate::geom::Ray;
    use crate::geom::numerics::{NaiveBoxes, Robust};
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

    /// Every leaf child (first item, count) of the tree, sorted; each exactly once.
    fn leaf_lanes(tree: &Bvh8) -> Vec<(u32, u16)> {
        let mut v: Vec<(u32, u16)> = tree
            .nodes
            .iter()
            .flat_map(|n| {
                (0..8)
                    .filter(|&l| n.lanes & (1 << l) != 0)
                    .map(|l| (n.child[l], n.count[l]))
            })
            .filter(|&(_, c)| c > 0)
            .collect();
        if tree.root.1 != EMPTY && tree.root.1 > 0 {
            v.push(tree.root);
        }
        v.sort_unstable();
        v
    }

    /// A cut of the tree ([`Bvh8::cut`]) holds every item in one of its boxes, has at most
    /// the boxes asked for (or the tree's box alone), and is the leaves themselves when
    /// more boxes than leaves are allowed: trees of 1 to 3,000 items, cuts of 1 to 10,000.
    #[test]
    fn cuts_hold_every_item() {
        for n in [1usize, 3, 9, 64, 500, 3000] {
            let b = boxes(n);
            let mut bvh = Bvh::build(&b, SplitMethod::Sah);
            let order = bvh.make_items_contiguous();
            let items: Vec<Aabb> = order.iter().map(|&i| b[i as usize]).collect();
            let tree = Bvh8::from_binary_filled(&bvh);
            let leaves = leaf_lanes(&tree).len().max(1);
            for max in [1usize, 7, 8, 60, 512, 10_000] {
                let cut = tree.cut(max);
                assert!(
                    cut.len() <= max || cut == vec![*tree.bounds()],
                    "{n} items, at most {max}: {} boxes",
                    cut.len()
                );
                for (k, item) in items.iter().enumerate() {
                    assert!(
                        cut.iter().any(|c| c.contains_box(item)),
                        "{n} items, at most {max}: item {k} in no box"
                    );
                }
                if max >= leaves {
                    assert_eq!(cut.len(), leaves, "{n} items, at most {max}");
                }
            }
        }
        assert!(Bvh8::default().cut(8).is_empty());
    }

    /// The filled collapse of a large tree has fuller nodes: on the bunny (SAH) at least
    /// six children a node on average, against the greedy collapse's fewer.
    #[test]
    fn the_filled_collapse_fills_its_nodes() {
        use crate::geom::Triangle;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bunny.obj");
        let bytes = std::fs::read(&path).unwrap();
        let mesh =
            crate::factory::obj::parse(&path, &bytes, crate::shade::ShaderId(0), 1.0, Vec3::ZERO)
                .unwrap()
                .mesh;
        let b: Vec<Aabb> = mesh.triangles.iter().map(Triangle::bounds).collect();
        let mut bvh = Bvh::build(&b, SplitMethod::Sah);
        bvh.make_items_contiguous();
        let (greedy, filled) = (Bvh8::from_binary(&bvh), Bvh8::from_binary_filled(&bvh));
        let lanes = |t: &Bvh8| {
            t.nodes
                .iter()
                .map(|n| n.lanes.count_ones() as usize)
                .sum::<usize>() as f64
                / t.len() as f64
        };
        assert!(lanes(&filled) >= 6.0, "{} children a node", lanes(&filled));
        assert!(
            lanes(&filled) > lanes(&greedy) + 1.0,
            "{} vs {}",
            lanes(&filled),
            lanes(&greedy)
        );
        // Every inner child is a node, every node but the root a child once.
        let inner: usize = filled
            .nodes
            .iter()
            .map(|n| {
                (0..8)
                    .filter(|&l| n.lanes & (1 << l) != 0 && n.count[l] == 0)
                    .count()
            })
            .sum();
        assert_eq!(inner + 1, filled.len());
    }

    /// The filled collapse writes the same nodes, bit for bit, whether its subtrees are
    /// made one after another or side by side (from every node down, and from the
    /// default size), in depth-first order: each inner lane's node follows the subtree
    /// of the lane before it.
    #[test]
    fn the_filled_collapse_is_the_same_made_in_parallel() {
        let mut rng = crate::rng::Rng::seeded(0x9e37_79b9_7f4a_7c15);
        for n in [2, 9, 300, 5000, 100_000] {
            // Small boxes at random places (the `boxes` lattice repeats itself).
            let b: Vec<Aabb> = (0..n)
                .map(|_| {
                    let p = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 100.0;
                    Aabb::new(p, p + Vec3::splat(0.2))
                })
                .collect();
            let mut bvh = Bvh::build_packed(n, |k| b[k], SplitMethod::Sah);
            bvh.make_items_contiguous();
            let serial = Bvh8::from_binary_filled_with(&bvh, usize::MAX);
            let bits = |t: &Bvh8| {
                t.nodes
                    .iter()
                    .map(|n| {
                        let b: Vec<u32> = n.bounds.iter().flatten().map(|v| v.to_bits()).collect();
                        (b, n.child, n.count, n.lanes)
                    })
                    .collect::<Vec<_>>()
            };
            for parallel in [1, 2, PARALLEL_NODES] {
                let t = Bvh8::from_binary_filled_with(&bvh, parallel);
                assert_eq!(t.root, serial.root, "n = {n}");
                assert_eq!(bits(&t), bits(&serial), "n = {n}, parallel from {parallel}");
            }
            assert!(
                n < 100_000 || serial.len() > 2 * PARALLEL_NODES,
                "{}",
                serial.len()
            );
            // Depth-first: the subtree sizes, read back from the tree, place every node.
            fn size(t: &Bvh8, i: usize) -> usize {
                let n = &t.nodes[i];
                let mut next = i + 1;
                for lane in 0..8 {
                    if n.lanes & (1 << lane) != 0 && n.count[lane] == 0 {
                        assert_eq!(n.child[lane] as usize, next);
                        next += size(t, next);
                    }
                }
                next - i
            }
            if !serial.is_empty() {
                assert_eq!(size(&serial, 0), serial.len());
            }
            assert_eq!(leaf_lanes(&serial), leaf_lanes(&Bvh8::from_binary(&bvh)));
        }
    }

    fn leaves<K: Kernel>(wide: &Bvh8, q: &RayQuery, stack: &mut Stack) -> Vec<u32> {
        let mut v = Vec::new();
        wide.intersect::<K>(q, stack, 0.0, f32::INFINITY, |first, count, _| {
            v.extend(first..first + count);
            None
        });
        v.sort_unstable();
        v
    }

    /// Every leaf item whose box a ray enters, found through the four- and eight-wide
    /// trees, with and without AVX2, and any-hit agreeing.
    #[test]
    fn eight_wide_tree_visits_what_the_four_wide_tree_visits() {
        for method in [SplitMethod::Spec, SplitMethod::Sah] {
            for n in [1, 3, 4, 5, 9, 17, 300, 2000] {
                let b = boxes(n);
                let mut bvh = Bvh::build(&b, method);
                bvh.make_items_contiguous();
                let four = Bvh4::from_binary(&bvh);
                let eight = Bvh8::from_binary(&bvh);
                let portable = Bvh8 {
                    avx2: false,
                    ..eight.clone()
                };
                // Opening the largest child first can leave more, emptier nodes on a
                // small tree; on a large one there are fewer.
                assert!(
                    n < 300 || eight.len() < four.len(),
                    "{method:?}, n = {n}: {} eight-wide nodes, {} four-wide",
                    eight.len(),
                    four.len()
                );
                let filled = Bvh8::from_binary_filled(&bvh);
                let filled_portable = filled.portable();
                assert!(
                    filled.len() <= eight.len(),
                    "{method:?}, n = {n}: {} filled nodes, {} greedy",
                    filled.len(),
                    eight.len()
                );
                assert_eq!(
                    leaf_lanes(&filled),
                    leaf_lanes(&eight),
                    "{method:?}, n = {n}"
                );
                let mut stack4 = bvh4::Stack::default();
                let mut stack = Stack::default();
                for k in 0..300 {
                    let o = Vec3::new(-5.0 + (k % 7) as f32, -3.0 + (k % 5) as f32, -10.0);
                    let d = Vec3::new(0.6 - (k % 3) as f32 * 0.4, 0.5, 1.0 - (k % 4) as f32 * 0.6)
                        .normalize();
                    let q = RayQuery::new(Ray::new(o, d));
                    let mut expect = Vec::new();
                    four.intersect::<Robust>(&q, &mut stack4, 0.0, f32::INFINITY, |f, c, _| {
                        expect.extend(f..f + c);
                        None
                    });
                    expect.sort_unstable();
                    assert_eq!(leaves::<Robust>(&eight, &q, &mut stack), expect);
                    assert_eq!(leaves::<Robust>(&portable, &q, &mut stack), expect);
                    assert_eq!(leaves::<Robust>(&filled, &q, &mut stack), expect);
                    assert_eq!(leaves::<Robust>(&filled_portable, &q, &mut stack), expect);
                    assert_eq!(
                        leaves::<NaiveBoxes>(&eight, &q, &mut stack),
                        leaves::<NaiveBoxes>(&portable, &q, &mut stack)
                    );
                    for tree in [&eight, &portable, &filled, &filled_portable] {
                        let any =
                            tree.any_hit::<Robust>(&q, &mut stack, 0.0, f32::INFINITY, |_, _| true);
                        assert_eq!(any, !expect.is_empty());
                    }
                }
            }
        }
    }

    /// The nearest-first order: with every leaf reporting a hit at its box's entry, the
    /// walk ends at the nearest leaf, through either instruction set.
    #[test]
    fn nearest_leaf_wins_with_and_without_avx2() {
        let b = boxes(500);
        let mut bvh = Bvh::build(&b, SplitMethod::Sah);
        let order = bvh.make_items_contiguous();
        let eight = Bvh8::from_binary(&bvh);
        let portable = Bvh8 {
            avx2: false,
            ..eight.clone()
        };
        let mut stack = Stack::default();
        for k in 0..200 {
            let o = Vec3::new(-5.0 + (k % 9) as f32, -4.0 + (k % 7) as f32, -10.0);
            let d = Vec3::new(0.7, 0.4 + (k % 5) as f32 * 0.1, 1.0).normalize();
            let q = RayQuery::new(Ray::new(o, d));
            let nearest = |tree: &Bvh8, stack: &mut Stack| {
                let mut best = None;
                tree.intersect::<Robust>(&q, stack, 0.0, f32::INFINITY, |first, count, t_max| {
                    let mut hit = None;
                    for i in first..first + count {
                        let bb = b[order[i as usize] as usize];
                        if let Some((t0, _)) = bb.intersect(&q, 0.0, t_max)
                            && hit.is_none_or(|h: f32| t0 < h)
                        {
                            hit = Some(t0);
                            best = Some((t0, i));
                        }
                    }
                    hit
                });
                best
            };
            let a = nearest(&eight, &mut stack);
            assert_eq!(a, nearest(&portable, &mut stack));
            let brute = b
                .iter()
                .filter_map(|bb| bb.intersect(&q, 0.0, f32::INFINITY).map(|(t, _)| t))
                .min_by(f32::total_cmp);
            assert_eq!(a.map(|h| h.0), brute, "ray {k}");
        }
    }

    #[test]
    fn rays_inside_a_slab_plane_do_not_lose_boxes() {
        let b: Vec<Aabb> = (0..20)
            .map(|i| {
                let y = 2.0 * i as f32;
                Aabb::new(Vec3::new(0.0, y, 0.0), Vec3::new(1.0, y + 1.0, 1.0))
            })
            .collect();
        let mut bvh = Bvh::build(&b, SplitMethod::Sah);
        bvh.make_items_contiguous();
        let eight = Bvh8::from_binary(&bvh);
        let portable = Bvh8 {
            avx2: false,
            ..eight.clone()
        };
        let mut stack = Stack::default();
        for tree in [&eight, &portable] {
            for dx in [0.0f32, -0.0] {
                let q = RayQuery::new(Ray::new(Vec3::new(0.0, 0.5, -1.0), Vec3::new(dx, 0.0, 1.0)));
                assert!(
                    !leaves::<Robust>(tree, &q, &mut stack).is_empty(),
                    "the box the ray runs along was culled (dx = {dx:?})"
                );
            }
        }
    }
}
