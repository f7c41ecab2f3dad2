//! A binned surface-area-heuristic BVH builder (Wald 2007; pbrt-v4's `BVHAggregate` with
//! `SplitMethod::SAH`), the default for rendering.
//!
//! Items are binned by their box centroids into 16 bins on all three axes in one pass; the
//! split with the lowest estimated cost `C_trav + sum(area(child) / area(node) * n(child))`
//! (in units of one item test) wins, unless a leaf is cheaper. The partition computes the
//! children's boxes as it goes, so no pass over the items is spent on bounds. Subtrees of
//! more than a few thousand items are built on both cores (rayon), each into its own node
//! array, joined depth-first so that the first child of a node directly follows it.

use super::bvh::{MAX_DEPTH, Node};
use crate::geom::Aabb;
use glam::{UVec4, Vec4};

/// The most items a leaf may hold (leaves may be larger only at the depth limit or when
/// all centroids coincide).
pub const MAX_LEAF: usize = 4;
/// The cost of visiting a node, relative to intersecting one item.
pub const TRAVERSAL_COST: f32 = 1.0;
const BINS: usize = 16;
/// Subtrees at least this large are built on another thread.
const PARALLEL_THRESHOLD: usize = 8192;

/// An item's box, with its index in the `w` lane of `lo` (as bits: below 2^31 they never
/// form a NaN, and `w` takes no part in any comparison).
#[derive(Debug, Clone, Copy)]
struct Item {
    lo: Vec4,
    hi: Vec4,
}

impl Item {
    #[inline]
    fn index(&self) -> u32 {
        self.lo.w.to_bits()
    }

    /// Twice the centroid (the factor cancels in binning).
    #[inline]
    fn centroid2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// Running bounds: of boxes (`lo`, `hi`) and of doubled centroids (`clo`, `chi`).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    lo: Vec4,
    hi: Vec4,
    clo: Vec4,
    chi: Vec4,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        lo: Vec4::INFINITY,
        hi: Vec4::NEG_INFINITY,
        clo: Vec4::INFINITY,
        chi: Vec4::NEG_INFINITY,
    };

    #[inline]
    fn grow(&mut self, item: &Item) {
        self.lo = self.lo.min(item.lo);
        self.hi = self.hi.max(item.hi);
        let c = item.centroid2();
        self.clo = self.clo.min(c);
        self.chi = self.chi.max(c);
    }

    fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.truncate(), self.hi.truncate())
    }
}

fn area(lo: Vec4, hi: Vec4) -> f32 {
    let e = (hi - lo).truncate();
    if e.min_element() < 0.0 {
        return 0.0;
    }
    2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
}

/// Builds the flattened nodes and the item order for items with boxes `bounds`.
pub(crate) fn build(boxes: &[Aabb]) -> (Vec<Node>, Vec<u32>) {
    assert!(boxes.len() < (1 << 31), "too many items for one BVH");
    let mut items: Vec<Item> = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| Item {
            lo: b.min.extend(f32::from_bits(i as u32)),
            hi: b.max.extend(0.0),
        })
        .collect();
    if items.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let mut all = Bounds::EMPTY;
    for item in &items {
        all.grow(item);
    }
    let nodes = build_subtree(&mut items, 0, &all, 0);
    let order = items.iter().map(Item::index).collect();
    (nodes, order)
}

/// Builds the subtree over `items` (which start at position `first` of the final order)
/// into a node array of its own, root first.
fn build_subtree(items: &mut [Item], first: usize, bounds: &Bounds, depth: usize) -> Vec<Node> {
    let mut nodes = Vec::with_capacity(items.len() / 2 + 1);
    build_into(items, first, bounds, depth, &mut nodes);
    nodes
}

fn build_into(
    items: &mut [Item],
    first: usize,
    bounds: &Bounds,
    depth: usize,
    nodes: &mut Vec<Node>,
) {
    let n = items.len();
    let node_box = bounds.aabb();
    let leaf = |nodes: &mut Vec<Node>| nodes.push(Node::leaf(node_box, first as u32, n as u16));
    let fits = n <= u16::MAX as usize;
    if fits && (n <= 1 || depth >= MAX_DEPTH) {
        return leaf(nodes);
    }
    let split = best_split(items, bounds);
    let (axis, mid) = match split {
        Some(s) if !(n <= MAX_LEAF && n as f32 <= s.cost) => (s.axis, s.partition(items)),
        // A leaf is cheaper, if it may be one.
        Some(_) => return leaf(nodes),
        // All centroids coincide: nothing separates the items.
        None if fits && n <= 64 => return leaf(nodes),
        None => ((bounds.chi - bounds.clo).truncate().max_position(), n / 2),
    };
    let (lo_items, hi_items) = items.split_at_mut(mid);
    let (mut left, mut right) = (Bounds::EMPTY, Bounds::EMPTY);
    for item in lo_items.iter() {
        left.grow(item);
    }
    for item in hi_items.iter() {
        right.grow(item);
    }
    let index = nodes.len();
    nodes.push(Node::leaf(node_box, 0, 0)); // placeholder, replaced below
    if n >= PARALLEL_THRESHOLD {
        let (a, b) = rayon::join(
            || build_subtree(lo_items, first, &left, depth + 1),
            || build_subtree(hi_items, first + mid, &right, depth + 1),
        );
        let base = nodes.len();
        append_shifted(nodes, a, base);
        let second = nodes.len();
        append_shifted(nodes, b, second);
        nodes[index] = Node::inner(node_box, second as u32, axis as u8);
    } else {
        build_into(lo_items, first, &left, depth + 1, nodes);
        let second = nodes.len();
        build_into(hi_items, first + mid, &right, depth + 1, nodes);
        nodes[index] = Node::inner(node_box, second as u32, axis as u8);
    }
}

/// Appends a subtree built on its own, renumbering its child links by `base`.
fn append_shifted(nodes: &mut Vec<Node>, subtree: Vec<Node>, base: usize) {
    nodes.extend(subtree.into_iter().map(|mut n| {
        if !n.is_leaf() {
            n.offset += base as u32;
        }
        n
    }));
}

/// A chosen split: items whose centroid falls in bins `<= bin` on `axis` go left.
struct Split {
    axis: usize,
    bin: u32,
    lo: Vec4,
    scale: Vec4,
    cost: f32,
}

impl Split {
    /// The same binning as [`best_split`], so each item goes where it was counted.
    #[inline]
    fn goes_left(&self, item: &Item) -> bool {
        let b = ((item.centroid2() - self.lo) * self.scale)
            .as_uvec4()
            .min(UVec4::splat(BINS as u32 - 1));
        b[self.axis] <= self.bin
    }

    /// Moves the left items to the front; returns how many there are.
    fn partition(&self, items: &mut [Item]) -> usize {
        let (mut i, mut j) = (0, items.len());
        while i < j {
            if self.goes_left(&items[i]) {
                i += 1;
            } else {
                j -= 1;
                items.swap(i, j);
            }
        }
        i
    }
}

/// The cheapest split over the three axes, if the centroids spread on any axis.
fn best_split(items: &[Item], bounds: &Bounds) -> Option<Split> {
    let extent = bounds.chi - bounds.clo;
    let lo = bounds.clo;
    // Axes without extent bin everything into bin 0 and are skipped below.
    let scale = Vec4::select(
        extent.cmpgt(Vec4::ZERO),
        Vec4::splat(BINS as f32) / extent,
        Vec4::ZERO,
    );
    let last = UVec4::splat(BINS as u32 - 1);
    let mut bin_lo = [[Vec4::INFINITY; BINS]; 3];
    let mut bin_hi = [[Vec4::NEG_INFINITY; BINS]; 3];
    let mut bin_count = [[0u32; BINS]; 3];
    for item in items {
        // One conversion for all three axes; `as` saturates (NaN and negatives give 0).
        let b = ((item.centroid2() - lo) * scale).as_uvec4().min(last);
        for axis in 0..3 {
            let k = b[axis] as usize;
            bin_lo[axis][k] = bin_lo[axis][k].min(item.lo);
            bin_hi[axis][k] = bin_hi[axis][k].max(item.hi);
            bin_count[axis][k] += 1;
        }
    }
    let node_area = area(bounds.lo, bounds.hi).max(f32::MIN_POSITIVE);
    let mut best: Option<Split> = None;
    for axis in 0..3 {
        if scale[axis] == 0.0 || !scale[axis].is_finite() {
            continue;
        }
        let (blo, bhi, bcount) = (&bin_lo[axis], &bin_hi[axis], &bin_count[axis]);
        // Sweep from the right for the area and count of every right side.
        let mut right = [(0f32, 0u32); BINS];
        let (mut rlo, mut rhi, mut rcount) = (Vec4::INFINITY, Vec4::NEG_INFINITY, 0);
        for k in (1..BINS).rev() {
            rlo = rlo.min(blo[k]);
            rhi = rhi.max(bhi[k]);
            rcount += bcount[k];
            right[k] = (area(rlo, rhi), rcount);
        }
        let (mut llo, mut lhi, mut lcount) = (Vec4::INFINITY, Vec4::NEG_INFINITY, 0);
        for k in 0..BINS - 1 {
            llo = llo.min(blo[k]);
            lhi = lhi.max(bhi[k]);
            lcount += bcount[k];
            let (r_area, r_count) = right[k + 1];
            if lcount == 0 || r_count == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST
                + (area(llo, lhi) * lcount as f32 + r_area * r_count as f32) / node_area;
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                best = Some(Split {
                    axis,
                    bin: k as u32,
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

    #[test]
    fn every_item_lands_in_exactly_one_leaf() {
        for n in [1, 2, 3, 9, 100, 5000, 20_000] {
            let b = boxes(n);
            let (nodes, items) = build(&b);
            let mut seen = items.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
            let leaf_items: usize = nodes
                .iter()
                .filter(|n| n.is_leaf())
                .map(|n| n.count as usize)
                .sum();
            assert_eq!(leaf_items, n);
        }
    }

    #[test]
    fn node_boxes_contain_their_children_and_items() {
        let b = boxes(20_000);
        let (nodes, items) = build(&b);
        for (i, n) in nodes.iter().enumerate() {
            if n.is_leaf() {
                for &k in &items[n.offset as usize..(n.offset + u32::from(n.count)) as usize] {
                    assert_eq!(n.bounds.union(b[k as usize]), n.bounds);
                }
            } else {
                let (a, c) = (nodes[i + 1].bounds, nodes[n.offset as usize].bounds);
                assert_eq!(a.union(c), n.bounds, "node {i}");
            }
        }
    }

    #[test]
    fn identical_boxes_do_not_recurse_forever() {
        let b = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 1000];
        let (nodes, items) = build(&b);
        assert_eq!(items.len(), 1000);
        assert!(nodes.iter().all(|n| !n.is_leaf() || n.count <= 64));
    }
}
