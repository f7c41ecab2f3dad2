//! A binned surface-area-heuristic BVH builder (Wald 2007; pbrt-v4's `BVHAggregate` with
//! `SplitMethod::SAH`), the default for rendering.
//!
//! Items are binned by their box centroids into 16 bins on all three axes in one pass; the
//! split with the lowest estimated cost `C_trav + sum(area(child) / area(node) * n(child))`
//! (in units of one item test) wins, unless a leaf is cheaper.
//!
//! The tree is written into an array of `2n - 1` slots, enough for any binary tree over
//! `n` items: a node over `m` items owns `2m - 1` slots, its first child the `2k - 1` after
//! it (for the `k` items that go left), its second child the rest. Subtrees therefore have
//! disjoint slot ranges and are built on all cores (rayon) without locks or copies; a final
//! pass gathers the nodes, keeping the depth-first order in which a node's first child
//! directly follows it. That pass finds every node from the one before it (an inner
//! node's first child is the next slot, a leaf of `m` items is followed by the first slot
//! after its `2m - 1`), so the slots no node takes are never read, and the array starts
//! as zeroed pages (as words, [`Node::to_words`]) that nothing has to write: the 1M-
//! triangle mesh's 64 MB of slots took a 30 ms pass on one core to mark them unused.

use super::bvh::{MAX_DEPTH, Node};
use crate::geom::Aabb;
use rayon::prelude::*;
use wide::f32x4;

/// The most items a leaf may hold (leaves may be larger only at the depth limit or when
/// all centroids coincide).
pub const MAX_LEAF: usize = 4;
/// The cost of visiting a node, relative to intersecting one item.
pub const TRAVERSAL_COST: f32 = 1.0;
/// Bins per axis for large nodes; small nodes use [`SMALL_BINS`] (a node of a few items
/// gains nothing from fine bins, and the bins' set-up and sweep are most of its cost).
const BINS: usize = 16;
const SMALL_BINS: usize = 4;
/// Nodes with fewer items than this use [`SMALL_BINS`].
const SMALL_NODE: usize = 128;
/// Binning of a node at least four times this large is shared among threads, in chunks of
/// this many items.
const PARALLEL_THRESHOLD: usize = 8192;
/// Subtrees at least this large are built by `rayon::join` (so on two threads when one is
/// free): a subtree of 1,024 triangles is about 1.4M instructions of work, against a few
/// microseconds for a join. The nodes and their slots are the same either way. (At 8,192,
/// the bench bunny's 3,674 triangles were built on one thread.)
const PARALLEL_SUBTREE: usize = 1024;
/// Per-item passes over fewer items than this stay on the calling thread, where a trip
/// through the pool would cost more than the pass.
pub(crate) const SERIAL_ITEMS: usize = 4096;

/// An item's box as two SIMD vectors, with its index in the spare lane of `lo` (as bits:
/// below 2^31 they never form a NaN, and that lane takes no part in any decision).
#[derive(Debug, Clone, Copy)]
struct Item {
    lo: f32x4,
    hi: f32x4,
}

impl Item {
    fn new(b: &Aabb, index: u32) -> Self {
        Self {
            lo: f32x4::from([b.min.x, b.min.y, b.min.z, f32::from_bits(index)]),
            hi: f32x4::from([b.max.x, b.max.y, b.max.z, 0.0]),
        }
    }

    #[inline]
    fn index(&self) -> u32 {
        self.lo.to_array()[3].to_bits()
    }

    /// Twice the centroid (the factor cancels in binning).
    #[inline]
    fn centroid2(&self) -> f32x4 {
        self.lo + self.hi
    }
}

/// Running bounds of boxes (`lo`, `hi`) and of doubled centroids (`clo`, `chi`).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    lo: f32x4,
    hi: f32x4,
    clo: f32x4,
    chi: f32x4,
}

impl Bounds {
    fn empty() -> Self {
        let inf = f32x4::splat(f32::INFINITY);
        Self {
            lo: inf,
            hi: -inf,
            clo: inf,
            chi: -inf,
        }
    }

    #[inline]
    fn grow(&mut self, item: &Item) {
        self.lo = self.lo.fast_min(item.lo);
        self.hi = self.hi.fast_max(item.hi);
        let c = item.centroid2();
        self.clo = self.clo.fast_min(c);
        self.chi = self.chi.fast_max(c);
    }

    fn of(items: &[Item]) -> Self {
        let mut b = Self::empty();
        for item in items {
            b.grow(item);
        }
        b
    }

    fn aabb(&self) -> Aabb {
        let (lo, hi) = (self.lo.to_array(), self.hi.to_array());
        Aabb::new(
            glam::Vec3::new(lo[0], lo[1], lo[2]),
            glam::Vec3::new(hi[0], hi[1], hi[2]),
        )
    }
}

fn area(lo: f32x4, hi: f32x4) -> f32 {
    let e = (hi - lo).to_array();
    if e[0] < 0.0 || e[1] < 0.0 || e[2] < 0.0 {
        return 0.0;
    }
    2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
}

/// Builds the flattened nodes and the item order for `n` items, item `i` having the box
/// `bounds(i)`.
///
/// With `packed`, items are tested four at a time (SIMD packs): a leaf of up to four costs
/// one test, and a child of `m` items costs `ceil(m / 4)`.
pub(crate) fn build(
    n: usize,
    bounds: impl Fn(usize) -> Aabb + Sync,
    packed: bool,
) -> (Vec<Node>, Vec<u32>) {
    assert!(n < (1 << 31), "too many items for one BVH");
    if n == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut items: Vec<Item> = (0..n)
        .into_par_iter()
        .with_min_len(SERIAL_ITEMS)
        .map(|i| Item::new(&bounds(i), i as u32))
        .collect();
    let all = Bounds::of(&items);
    // Zeroed words: the allocator hands over fresh zero pages, faulted in by the cores that
    // write their nodes.
    let mut slots = vec![[0u32; 8]; 2 * n - 1];
    let used = build_at(&mut items, 0, &all, 0, &mut slots, 0, packed);
    let mut order = Vec::with_capacity(n);
    items
        .par_iter()
        .with_min_len(SERIAL_ITEMS)
        .map(Item::index)
        .collect_into_vec(&mut order);
    drop(items);
    (gather(slots, used), order)
}

/// The `used` nodes written into `slots` by [`build_at`], in slot order (depth first),
/// second-child links renumbered, moved to the front of the same array (and then read as
/// nodes in place: the array and the nodes have one layout), so no second array of nodes
/// is ever held beside it. Each node is found from the one before it, and the second
/// child of a node is reached after the whole subtree of its first child, so the nodes
/// still waiting for theirs form a stack (at most the tree's depth).
fn gather(mut slots: Vec<[u32; 8]>, used: usize) -> Vec<Node> {
    // (index of an inner node among the gathered, slot of its second child)
    let mut waiting: Vec<(usize, usize)> = Vec::new();
    let (mut r, mut w) = (0, 0);
    while r < slots.len() {
        let node = Node::from_words(slots[r]);
        if let Some(&(parent, slot)) = waiting.last()
            && slot == r
        {
            // `parent < w <= r`: that slot was gathered already and is not read again.
            let mut p = Node::from_words(slots[parent]);
            p.offset = w as u32;
            slots[parent] = p.to_words();
            waiting.pop();
        }
        slots[w] = slots[r];
        if node.is_leaf() {
            r += 2 * usize::from(node.count) - 1;
        } else {
            waiting.push((w, node.offset as usize));
            r += 1;
        }
        w += 1;
    }
    debug_assert!(waiting.is_empty() && w == used);
    slots.truncate(w);
    slots.shrink_to_fit();
    slots.into_iter().map(Node::from_words).collect()
}

/// What testing `m` items costs, in item tests.
#[inline]
fn items_cost(m: u32, packed: bool) -> f32 {
    if packed {
        m.div_ceil(4) as f32
    } else {
        m as f32
    }
}

/// Writes the subtree over `items` (at position `first` of the final order) into `slots`,
/// its root at `slots[0]`; `slots` holds exactly `2 * items.len() - 1` nodes, the first at
/// absolute index `base`. Returns how many nodes the subtree has.
fn build_at(
    items: &mut [Item],
    first: usize,
    bounds: &Bounds,
    depth: usize,
    slots: &mut [[u32; 8]],
    base: usize,
    packed: bool,
) -> usize {
    let n = items.len();
    let node_box = bounds.aabb();
    let fits = n <= u16::MAX as usize;
    if fits && (n <= 1 || depth >= MAX_DEPTH) {
        slots[0] = Node::leaf(node_box, first as u32, n as u16).to_words();
        return 1;
    }
    let leaf_cost = items_cost(n as u32, packed);
    if n <= SORTED_NODE {
        // Few items: sort them along the widest centroid axis and try every cut.
        match sorted_split(items, bounds, packed) {
            Some((axis, mid, cost)) if !(n <= MAX_LEAF && leaf_cost <= cost) => {
                return split_at(
                    items, first, depth, slots, base, node_box, axis, mid, packed, None,
                );
            }
            _ if fits => {
                slots[0] = Node::leaf(node_box, first as u32, n as u16).to_words();
                return 1;
            }
            _ => {}
        }
    }
    let (axis, mid, children) = match best_split(items, bounds, packed) {
        Some(s) if !(n <= MAX_LEAF && leaf_cost <= s.cost) => {
            let (mid, left, right) = s.partition(items);
            (s.axis, mid, Some((left, right)))
        }
        // A leaf is cheaper, and may be one.
        Some(_) => {
            slots[0] = Node::leaf(node_box, first as u32, n as u16).to_words();
            return 1;
        }
        // All centroids coincide: nothing separates the items.
        None if fits && n <= 64 => {
            slots[0] = Node::leaf(node_box, first as u32, n as u16).to_words();
            return 1;
        }
        None => (0, n / 2, None),
    };
    split_at(
        items, first, depth, slots, base, node_box, axis, mid, packed, children,
    )
}

/// Writes an inner node whose children are `items[..mid]` and `items[mid..]`, and builds
/// them (in parallel when large); returns the subtree's node count.
#[allow(clippy::too_many_arguments)]
fn split_at(
    items: &mut [Item],
    first: usize,
    depth: usize,
    slots: &mut [[u32; 8]],
    base: usize,
    node_box: Aabb,
    axis: usize,
    mid: usize,
    packed: bool,
    children: Option<(Bounds, Bounds)>,
) -> usize {
    let n = items.len();
    let (lo_items, hi_items) = items.split_at_mut(mid);
    let (lo_bounds, hi_bounds) =
        children.unwrap_or_else(|| (Bounds::of(lo_items), Bounds::of(hi_items)));
    let (lo_slots, hi_slots) = slots[1..].split_at_mut(2 * mid - 1);
    let second = base + 2 * mid;
    let (lo_base, hi_base) = (base + 1, second);
    let go = |items: &mut [Item], first: usize, slots: &mut [[u32; 8]], base: usize, b: &Bounds| {
        build_at(items, first, b, depth + 1, slots, base, packed)
    };
    let (lo_used, hi_used) = if n >= PARALLEL_SUBTREE {
        rayon::join(
            || go(lo_items, first, lo_slots, lo_base, &lo_bounds),
            || go(hi_items, first + mid, hi_slots, hi_base, &hi_bounds),
        )
    } else {
        (
            go(lo_items, first, lo_slots, lo_base, &lo_bounds),
            go(hi_items, first + mid, hi_slots, hi_base, &hi_bounds),
        )
    };
    // The root's slot comes before both children's ranges.
    slots[0] = Node::inner(node_box, second as u32, axis as u8).to_words();
    1 + lo_used + hi_used
}

/// Nodes of at most this many items are split by sorting instead of binning.
const SORTED_NODE: usize = 8;

/// For a small node: sorts the items along the axis where their centroids spread most and
/// returns the cheapest cut `(axis, mid, cost)`, or `None` if the centroids coincide.
fn sorted_split(items: &mut [Item], bounds: &Bounds, packed: bool) -> Option<(usize, usize, f32)> {
    let e = (bounds.chi - bounds.clo).to_array();
    let axis = if e[0] >= e[1] && e[0] >= e[2] {
        0
    } else if e[1] >= e[2] {
        1
    } else {
        2
    };
    if e[axis].is_nan() || e[axis] <= 0.0 {
        return None;
    }
    let key = |i: &Item| i.centroid2().to_array()[axis];
    items.sort_unstable_by(|a, b| key(a).total_cmp(&key(b)));
    let n = items.len();
    let mut right = [0f32; SORTED_NODE];
    let inf = f32x4::splat(f32::INFINITY);
    let (mut lo, mut hi) = (inf, -inf);
    for k in (1..n).rev() {
        lo = lo.fast_min(items[k].lo);
        hi = hi.fast_max(items[k].hi);
        right[k] = area(lo, hi);
    }
    let node_area = area(bounds.lo, bounds.hi).max(f32::MIN_POSITIVE);
    let (mut lo, mut hi) = (inf, -inf);
    let mut best: Option<(usize, usize, f32)> = None;
    for k in 1..n {
        lo = lo.fast_min(items[k - 1].lo);
        hi = hi.fast_max(items[k - 1].hi);
        let (l, r) = (
            items_cost(k as u32, packed),
            items_cost((n - k) as u32, packed),
        );
        let cost = TRAVERSAL_COST + (area(lo, hi) * l + right[k] * r) / node_area;
        if best.is_none_or(|b| cost < b.2) {
            best = Some((axis, k, cost));
        }
    }
    best
}

/// A chosen split: items whose centroid falls in bins `<= bin` on `axis` go left.
struct Split {
    axis: usize,
    bin: i32,
    bins: usize,
    lo: f32x4,
    scale: f32x4,
    cost: f32,
}

/// The bins of the three axes for every item's centroid: `(c - lo) * scale`, clamped to
/// the bin range before the conversion (so NaN and out-of-range values are harmless).
#[inline(always)]
fn bins_of(c: f32x4, lo: f32x4, scale: f32x4, bins: usize) -> [i32; 4] {
    let last = f32x4::splat((bins - 1) as f32);
    ((c - lo) * scale)
        .fast_max(f32x4::ZERO)
        .fast_min(last)
        .fast_trunc_int()
        .to_array()
}

impl Split {
    /// The same binning as [`best_split`], so each item goes where it was counted.
    #[inline]
    fn goes_left(&self, item: &Item) -> bool {
        bins_of(item.centroid2(), self.lo, self.scale, self.bins)[self.axis] <= self.bin
    }

    /// Moves the left items to the front; returns how many there are, and the bounds of
    /// both sides (gathered on the way, which saves the children a pass over their items).
    fn partition(&self, items: &mut [Item]) -> (usize, Bounds, Bounds) {
        let (mut left, mut right) = (Bounds::empty(), Bounds::empty());
        let (mut i, mut j) = (0, items.len());
        while i < j {
            if self.goes_left(&items[i]) {
                left.grow(&items[i]);
                i += 1;
            } else {
                j -= 1;
                items.swap(i, j);
                right.grow(&items[j]);
            }
        }
        (i, left, right)
    }
}

/// Item counts and boxes of the `B` bins of the three axes.
#[derive(Clone, Copy)]
struct Bins<const B: usize> {
    lo: [[f32x4; B]; 3],
    hi: [[f32x4; B]; 3],
    count: [[u32; B]; 3],
}

impl<const B: usize> Bins<B> {
    fn new() -> Self {
        Self {
            lo: [[f32x4::splat(f32::INFINITY); B]; 3],
            hi: [[f32x4::splat(f32::NEG_INFINITY); B]; 3],
            count: [[0; B]; 3],
        }
    }

    fn fill(&mut self, items: &[Item], lo: f32x4, scale: f32x4) {
        for item in items {
            let b = bins_of(item.centroid2(), lo, scale, B);
            for (axis, &bin) in b.iter().take(3).enumerate() {
                let k = (bin as usize).min(B - 1);
                self.lo[axis][k] = self.lo[axis][k].fast_min(item.lo);
                self.hi[axis][k] = self.hi[axis][k].fast_max(item.hi);
                self.count[axis][k] += 1;
            }
        }
    }

    fn merge(mut self, o: &Self) -> Self {
        for axis in 0..3 {
            for k in 0..B {
                self.lo[axis][k] = self.lo[axis][k].fast_min(o.lo[axis][k]);
                self.hi[axis][k] = self.hi[axis][k].fast_max(o.hi[axis][k]);
                self.count[axis][k] += o.count[axis][k];
            }
        }
        self
    }
}

/// The cheapest split over the three axes, if the centroids spread on any axis.
fn best_split(items: &[Item], bounds: &Bounds, packed: bool) -> Option<Split> {
    if items.len() < SMALL_NODE {
        best_split_with::<SMALL_BINS>(items, bounds, packed)
    } else {
        best_split_with::<BINS>(items, bounds, packed)
    }
}

fn best_split_with<const B: usize>(items: &[Item], bounds: &Bounds, packed: bool) -> Option<Split> {
    let extent = (bounds.chi - bounds.clo).to_array();
    let lo = bounds.clo;
    // Axes without extent bin everything into bin 0 and are skipped below.
    let scale_of = |e: f32| {
        if e > 0.0 && e.is_finite() {
            B as f32 / e
        } else {
            0.0
        }
    };
    let scale = f32x4::from([
        scale_of(extent[0]),
        scale_of(extent[1]),
        scale_of(extent[2]),
        0.0,
    ]);
    let bins = if items.len() >= 4 * PARALLEL_THRESHOLD {
        items
            .par_chunks(PARALLEL_THRESHOLD)
            .map(|chunk| {
                let mut b = Bins::<B>::new();
                b.fill(chunk, lo, scale);
                b
            })
            .reduce(Bins::new, |a, b| a.merge(&b))
    } else {
        let mut b = Bins::<B>::new();
        b.fill(items, lo, scale);
        b
    };
    let scales = scale.to_array();
    let node_area = area(bounds.lo, bounds.hi).max(f32::MIN_POSITIVE);
    let mut best: Option<Split> = None;
    for (axis, &axis_scale) in scales.iter().take(3).enumerate() {
        if axis_scale == 0.0 || !axis_scale.is_finite() {
            continue;
        }
        let (blo, bhi, bcount) = (&bins.lo[axis], &bins.hi[axis], &bins.count[axis]);
        // Sweep from the right for the area and count of every right side.
        let mut right = [(0f32, 0u32); B];
        let inf = f32x4::splat(f32::INFINITY);
        let (mut rlo, mut rhi, mut rcount) = (inf, -inf, 0);
        for k in (1..B).rev() {
            rlo = rlo.fast_min(blo[k]);
            rhi = rhi.fast_max(bhi[k]);
            rcount += bcount[k];
            right[k] = (area(rlo, rhi), rcount);
        }
        let (mut llo, mut lhi, mut lcount) = (inf, -inf, 0);
        for k in 0..B - 1 {
            llo = llo.fast_min(blo[k]);
            lhi = lhi.fast_max(bhi[k]);
            lcount += bcount[k];
            let (r_area, r_count) = right[k + 1];
            if lcount == 0 || r_count == 0 {
                continue;
            }
            let (l, r) = (items_cost(lcount, packed), items_cost(r_count, packed));
            let cost = TRAVERSAL_COST + (area(llo, lhi) * l + r_area * r) / node_area;
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                best = Some(Split {
                    axis,
                    bin: k as i32,
                    bins: B,
                    lo,
                    scale,
                    cost,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn boxes(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let p = Vec3::new((i * 7 % 13) as f32, (i * 5 % 11) as f32, (i % 17) as f32);
                Aabb::new(p, p + Vec3::splat(0.5))
            })
            .collect()
    }

    fn build_boxes(b: &[Aabb]) -> (Vec<Node>, Vec<u32>) {
        build(b.len(), |i| b[i], false)
    }

    #[test]
    fn packed_items_fill_leaves_of_four() {
        let b = boxes(1000);
        let (nodes, _) = build(b.len(), |i| b[i], true);
        let leaves: Vec<u16> = nodes
            .iter()
            .filter(|n| n.is_leaf())
            .map(|n| n.count)
            .collect();
        assert!(leaves.iter().all(|&c| c <= 4));
        let mean = 1000.0 / leaves.len() as f32;
        assert!(mean > 2.5, "packed leaves hold {mean} items on average");
    }

    #[test]
    fn every_item_lands_in_exactly_one_leaf() {
        for n in [1, 2, 3, 9, 100, 5000, 40_000] {
            let b = boxes(n);
            let (nodes, items) = build_boxes(&b);
            let mut seen = items.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
            let leaf_items: usize = nodes
                .iter()
                .filter(|n| n.is_leaf())
                .map(|n| n.count as usize)
                .sum();
            assert_eq!(leaf_items, n);
            assert_eq!(
                nodes.len(),
                2 * nodes.iter().filter(|n| n.is_leaf()).count() - 1,
                "a binary tree without gaps"
            );
            for (i, node) in nodes.iter().enumerate() {
                let second = node.offset as usize;
                assert!(node.is_leaf() || (second > i + 1 && second < nodes.len()));
            }
        }
    }

    #[test]
    fn node_boxes_contain_their_children_and_items() {
        let b = boxes(40_000);
        let (nodes, items) = build_boxes(&b);
        for (i, n) in nodes.iter().enumerate() {
            if n.is_leaf() {
                for &k in &items[n.offset as usize..(n.offset + u32::from(n.count)) as usize] {
                    assert_eq!(n.bounds.union(b[k as usize]), n.bounds);
                }
            } else {
                assert!(n.offset as usize > i + 1 && (n.offset as usize) < nodes.len());
                let (a, c) = (nodes[i + 1].bounds, nodes[n.offset as usize].bounds);
                assert_eq!(a.union(c), n.bounds, "node {i}");
            }
        }
    }

    #[test]
    fn identical_boxes_do_not_recurse_forever() {
        let b = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 1000];
        let (nodes, items) = build_boxes(&b);
        assert_eq!(items.len(), 1000);
        assert!(nodes.iter().all(|n| !n.is_leaf() || n.count <= 64));
    }

    #[test]
    fn item_index_survives_the_spare_lane() {
        for i in [0u32, 1, 12345, (1 << 31) - 1] {
            assert_eq!(Item::new(&Aabb::new(Vec3::ZERO, Vec3::ONE), i).index(), i);
        }
    }
}
