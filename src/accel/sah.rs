//! A binned surface-area-heuristic BVH builder (Wald 2007; pbrt-v4's `BVHAggregate` with
//! `SplitMethod::SAH`), the default for rendering.
//!
//! Items are binned by their box centroids into 16 bins along each axis; the split with
//! the lowest estimated cost `C_trav + sum(area(child) / area(node) * n(child)) * C_isect`
//! wins, unless making a leaf is cheaper. Subtrees of more than a few thousand items are
//! built in parallel (rayon), and the result is flattened depth-first so that the first
//! child of a node directly follows it.

use super::bvh::{MAX_DEPTH, Node};
use crate::geom::Aabb;
use glam::Vec3;

/// The most items a leaf may hold (leaves may be larger only at the depth limit or when
/// all centroids coincide).
pub const MAX_LEAF: usize = 8;
/// The cost of visiting a node, relative to intersecting one item.
pub const TRAVERSAL_COST: f32 = 1.0;
const BINS: usize = 16;
/// Subtrees at least this large are built on another thread.
const PARALLEL_THRESHOLD: usize = 4096;

#[derive(Debug, Clone, Copy)]
struct Item {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

enum Tree {
    Leaf {
        bounds: Aabb,
        first: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        axis: u8,
        children: Box<(Tree, Tree)>,
    },
}

/// Builds the flattened nodes and the item order for items with boxes `bounds`.
pub(crate) fn build(bounds: &[Aabb]) -> (Vec<Node>, Vec<u32>) {
    let mut items: Vec<Item> = bounds
        .iter()
        .enumerate()
        .map(|(i, b)| Item {
            bounds: *b,
            centroid: b.centroid(),
            index: i as u32,
        })
        .collect();
    if items.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let tree = build_tree(&mut items, 0, 0);
    let mut nodes = Vec::with_capacity(2 * items.len() / 2 + 1);
    flatten(&tree, &mut nodes);
    (nodes, items.iter().map(|i| i.index).collect())
}

fn flatten(tree: &Tree, nodes: &mut Vec<Node>) -> usize {
    let index = nodes.len();
    match tree {
        Tree::Leaf {
            bounds,
            first,
            count,
        } => nodes.push(Node::leaf(*bounds, *first as u32, *count as u16)),
        Tree::Inner {
            bounds,
            axis,
            children,
        } => {
            nodes.push(Node::leaf(*bounds, 0, 0)); // placeholder
            flatten(&children.0, nodes);
            let second = flatten(&children.1, nodes);
            nodes[index] = Node::inner(*bounds, second as u32, *axis);
        }
    }
    index
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: usize,
}

fn build_tree(items: &mut [Item], first: usize, depth: usize) -> Tree {
    let bounds = items.iter().fold(Aabb::EMPTY, |b, i| b.union(i.bounds));
    let n = items.len();
    let leaf = Tree::Leaf {
        bounds,
        first,
        count: n,
    };
    let fits = n <= u16::MAX as usize;
    if fits && (n <= 2 || depth >= MAX_DEPTH) {
        return leaf;
    }
    let centroids = items
        .iter()
        .fold(Aabb::EMPTY, |b, i| b.union_point(i.centroid));
    let extent = centroids.extent();
    let axis = extent.max_position();
    let mid = if extent[axis] > 0.0 && extent[axis].is_finite() {
        match best_split(items, &centroids, &bounds) {
            Some((split_axis, bin, cost)) => {
                let leaf_cost = n as f32;
                if n <= MAX_LEAF && leaf_cost <= cost {
                    return leaf;
                }
                let lo = centroids.min[split_axis];
                let scale = BINS as f32 / centroids.extent()[split_axis];
                let mid = partition(items, |i| bin_of(i.centroid[split_axis], lo, scale) <= bin);
                if mid == 0 || mid == n {
                    n / 2
                } else {
                    return split(items, mid, first, depth, bounds, split_axis);
                }
            }
            None => n / 2,
        }
    } else {
        // All centroids coincide: no split can separate them.
        if n <= MAX_LEAF || fits && n <= 64 {
            return leaf;
        }
        n / 2
    };
    split(items, mid, first, depth, bounds, axis)
}

fn split(
    items: &mut [Item],
    mid: usize,
    first: usize,
    depth: usize,
    bounds: Aabb,
    axis: usize,
) -> Tree {
    let n = items.len();
    let (lo, hi) = items.split_at_mut(mid);
    let (a, b) = if n >= PARALLEL_THRESHOLD {
        rayon::join(
            || build_tree(lo, first, depth + 1),
            || build_tree(hi, first + mid, depth + 1),
        )
    } else {
        (
            build_tree(lo, first, depth + 1),
            build_tree(hi, first + mid, depth + 1),
        )
    };
    Tree::Inner {
        bounds,
        axis: axis as u8,
        children: Box::new((a, b)),
    }
}

#[inline]
fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// The axis and bin boundary (items in bins `<= bin` go left) of the cheapest split, and
/// its cost in units of one item intersection.
fn best_split(items: &[Item], centroids: &Aabb, bounds: &Aabb) -> Option<(usize, usize, f32)> {
    let area = bounds.surface_area();
    let mut best: Option<(usize, usize, f32)> = None;
    for axis in 0..3 {
        let extent = centroids.extent()[axis];
        if extent.is_nan() || extent <= 0.0 {
            continue;
        }
        let lo = centroids.min[axis];
        let scale = BINS as f32 / extent;
        let mut bins = [Bin {
            bounds: Aabb::EMPTY,
            count: 0,
        }; BINS];
        for i in items {
            let b = &mut bins[bin_of(i.centroid[axis], lo, scale)];
            b.count += 1;
            b.bounds = b.bounds.union(i.bounds);
        }
        // Sweep from the right to get the area and count of every right side.
        let mut right_area = [0f32; BINS];
        let mut right_count = [0usize; BINS];
        let mut acc = Aabb::EMPTY;
        let mut count = 0;
        for k in (1..BINS).rev() {
            acc = acc.union(bins[k].bounds);
            count += bins[k].count;
            right_area[k] = acc.surface_area();
            right_count[k] = count;
        }
        let mut acc = Aabb::EMPTY;
        let mut count = 0;
        for k in 0..BINS - 1 {
            acc = acc.union(bins[k].bounds);
            count += bins[k].count;
            if count == 0 || right_count[k + 1] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST
                + (acc.surface_area() * count as f32
                    + right_area[k + 1] * right_count[k + 1] as f32)
                    / area.max(f32::MIN_POSITIVE);
            if best.is_none_or(|(_, _, c)| cost < c) {
                best = Some((axis, k, cost));
            }
        }
    }
    best
}

/// Moves the items satisfying `left` to the front; returns how many there are.
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> usize {
    let mut i = 0;
    let mut j = items.len();
    while i < j {
        if left(&items[i]) {
            i += 1;
        } else {
            j -= 1;
            items.swap(i, j);
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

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
        for n in [1, 2, 3, 9, 100, 5000] {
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
    fn node_boxes_contain_their_items() {
        let b = boxes(3000);
        let (nodes, items) = build(&b);
        for n in nodes.iter().filter(|n| n.is_leaf()) {
            for &i in &items[n.offset as usize..(n.offset + u32::from(n.count)) as usize] {
                assert_eq!(n.bounds.union(b[i as usize]), n.bounds);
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
