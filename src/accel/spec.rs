//! The BVH builder of the original assignment (contracts.md, "The BVH of the original").
//!
//! A node's box is the minimal box of its members. Its split axis is the one on which the
//! max-of-min point (the per-axis maximum of the members' box minima) lies farthest from
//! the box minimum (ties: the lowest axis), and the split position is the midpoint between
//! the two on that axis. A member whose box minimum on that axis is strictly less than the
//! split goes to the first child, every other member to the second. Splitting stops at 4 or
//! fewer members, or when a split would leave one side empty.

use super::bvh::{MAX_DEPTH, MAX_LEAF, Node};
use crate::geom::Aabb;
use glam::Vec3;

/// Builds the flattened nodes and the item order for items with boxes `bounds`.
pub(crate) fn build(bounds: &[Aabb]) -> (Vec<Node>, Vec<u32>) {
    let mut items: Vec<u32> = (0..bounds.len() as u32).collect();
    let mut nodes = Vec::with_capacity(2 * bounds.len() / MAX_LEAF + 1);
    if !bounds.is_empty() {
        let mut scratch = Vec::with_capacity(bounds.len());
        build_node(bounds, &mut items, 0, 0, &mut nodes, &mut scratch);
    }
    (nodes, items)
}

/// The split axis of the rule: the largest component of `max_of_min - box_min`, the
/// lowest axis on ties.
pub(crate) fn split_axis(extent: Vec3) -> usize {
    let mut axis = 0;
    if extent.y > extent[axis] {
        axis = 1;
    }
    if extent.z > extent[axis] {
        axis = 2;
    }
    axis
}

fn build_node(
    bounds: &[Aabb],
    items: &mut [u32],
    first: usize,
    depth: usize,
    nodes: &mut Vec<Node>,
    scratch: &mut Vec<u32>,
) -> usize {
    let node_box = items
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(bounds[i as usize]));
    let index = nodes.len();
    let leaf = |nodes: &mut Vec<Node>, count: usize| {
        nodes.push(Node::leaf(node_box, first as u32, count as u16));
        index
    };
    let n = items.len();
    let fits_leaf = n <= u16::MAX as usize;
    if (n <= MAX_LEAF || depth >= MAX_DEPTH) && fits_leaf {
        return leaf(nodes, n);
    }
    let max_of_min = items
        .iter()
        .fold(Vec3::NEG_INFINITY, |m, &i| m.max(bounds[i as usize].min));
    let axis = split_axis(max_of_min - node_box.min);
    let split = (node_box.min[axis] + max_of_min[axis]) * 0.5;
    // Stable partition: members keep their order on each side.
    scratch.clear();
    let mut left = 0;
    for k in 0..n {
        let item = items[k];
        if bounds[item as usize].min[axis] < split {
            items[left] = item;
            left += 1;
        } else {
            scratch.push(item);
        }
    }
    items[left..].copy_from_slice(scratch);
    if left == 0 || left == n {
        if fits_leaf {
            return leaf(nodes, n);
        }
        // More members than a leaf can count, all with the same minimum: halve them.
        left = n / 2;
    }
    nodes.push(Node::leaf(node_box, 0, 0)); // placeholder, replaced below
    let (lo, hi) = items.split_at_mut(left);
    build_node(bounds, lo, first, depth + 1, nodes, scratch);
    let second = build_node(bounds, hi, first + left, depth + 1, nodes, scratch);
    nodes[index] = Node::inner(node_box, second as u32, axis as u8);
    index
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_axis_prefers_the_lowest_on_ties() {
        assert_eq!(split_axis(Vec3::new(1.0, 0.0, 0.0)), 0);
        assert_eq!(split_axis(Vec3::new(1.0, 1.0, 1.0)), 0);
        assert_eq!(split_axis(Vec3::new(0.0, 2.0, 2.0)), 1);
        assert_eq!(split_axis(Vec3::new(0.0, 1.0, 2.0)), 2);
    }

    #[test]
    fn identical_boxes_end_in_one_leaf() {
        let b = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 10];
        let (nodes, items) = build(&b);
        assert_eq!(nodes.len(), 1);
        assert_eq!(nodes[0].count, 10);
        assert_eq!(items.len(), 10);
    }

    #[test]
    fn small_sets_are_one_leaf() {
        let b: Vec<Aabb> = (0..4)
            .map(|i| Aabb::new(Vec3::splat(i as f32), Vec3::splat(i as f32 + 1.0)))
            .collect();
        let (nodes, _) = build(&b);
        assert_eq!(nodes.len(), 1);
    }

    #[test]
    fn five_spread_boxes_split_in_two() {
        let b: Vec<Aabb> = (0..5)
            .map(|i| {
                Aabb::new(
                    Vec3::new(i as f32, 0.0, 0.0),
                    Vec3::new(i as f32 + 0.5, 1.0, 1.0),
                )
            })
            .collect();
        let (nodes, items) = build(&b);
        // max-of-min x = 4, box min x = 0, split at 2: {0, 1} and {2, 3, 4}.
        assert_eq!(nodes.len(), 3);
        assert!(!nodes[0].is_leaf());
        assert_eq!(nodes[1].count, 2);
        assert_eq!(nodes[nodes[0].offset as usize].count, 3);
        assert_eq!(items, vec![0, 1, 2, 3, 4]);
    }
}
