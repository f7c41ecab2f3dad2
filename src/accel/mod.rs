//! Acceleration: the structure rays are traced against.
//!
//! Two levels: every mesh gets a BVH over its own triangles, and a top-level BVH holds the
//! bounded objects (spheres, triangles, meshes). Unbounded planes have no box to put in a
//! tree, so they are kept aside and tested directly (pbrt-v4 does the same with infinite
//! lights and ronray's original tested its plane outside the bunny's BVH too).

pub mod bvh;
mod spec;

pub use bvh::{Bvh, BvhStats, SplitMethod};

use crate::geom::{Intersection, Ray, RayQuery, Shape};
use crate::scene::Object;
use glam::Vec2;

/// The scene's acceleration structure; the objects themselves stay in the scene.
#[derive(Debug, Clone, Default)]
pub struct Accel {
    top: Bvh,
    unbounded: Vec<u32>,
    mesh_bvhs: Vec<Option<Bvh>>,
}

/// The shape of the acceleration structure, for `--stats`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct AccelStats {
    /// The top-level BVH over the bounded objects.
    pub top: BvhStats,
    /// Each mesh's BVH, in object order: (object index, stats).
    pub meshes: Vec<(usize, BvhStats)>,
    /// Objects kept outside the trees (planes).
    pub unbounded: usize,
}

impl Accel {
    /// Builds the BVHs with `method`. Mesh triangles are reordered in place into leaf
    /// order, so leaves refer to contiguous runs of triangles.
    pub fn build(objects: &mut [Object], method: SplitMethod) -> Self {
        let mut bounded = Vec::new();
        let mut unbounded = Vec::new();
        let mut mesh_bvhs = vec![None; objects.len()];
        for (i, object) in objects.iter_mut().enumerate() {
            if !object.shape.is_bounded() {
                unbounded.push(i as u32);
                continue;
            }
            if let Shape::Mesh(mesh) = &mut object.shape {
                let boxes: Vec<_> = mesh.triangles.iter().map(|t| t.bounds()).collect();
                let mut bvh = Bvh::build(&boxes, method);
                let order = bvh.make_items_contiguous();
                mesh.triangles = order.iter().map(|&k| mesh.triangles[k as usize]).collect();
                mesh_bvhs[i] = Some(bvh);
            }
            bounded.push(i as u32);
        }
        let boxes: Vec<_> = bounded
            .iter()
            .map(|&i| objects[i as usize].shape.bounds())
            .collect();
        let mut top = Bvh::build(&boxes, method);
        // The top level's items index `bounded`; make them object indices.
        top.map_items(|k| bounded[k as usize]);
        Self {
            top,
            unbounded,
            mesh_bvhs,
        }
    }

    /// Node counts, depths and leaf sizes of every tree.
    #[must_use]
    pub fn stats(&self) -> AccelStats {
        AccelStats {
            top: self.top.stats(),
            meshes: self
                .mesh_bvhs
                .iter()
                .enumerate()
                .filter_map(|(i, b)| b.as_ref().map(|b| (i, b.stats())))
                .collect(),
            unbounded: self.unbounded.len(),
        }
    }

    /// The BVH of the mesh that is object `object`, if it is a mesh.
    #[must_use]
    pub fn mesh_bvh(&self, object: usize) -> Option<&Bvh> {
        self.mesh_bvhs.get(object).and_then(Option::as_ref)
    }

    /// The nearest hit of `ray` in `[t_min, t_max]`, exactly as testing every object (and
    /// every triangle) would find it.
    #[must_use]
    pub fn intersect(
        &self,
        objects: &[Object],
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Intersection> {
        let mut best: Option<Intersection> = None;
        let mut t_max = t_max;
        for &i in &self.unbounded {
            if let Shape::Plane(p) = &objects[i as usize].shape
                && let Some(t) = p.intersect(ray, t_min, t_max)
            {
                t_max = t;
                best = Some(Intersection {
                    t,
                    object: i,
                    triangle: 0,
                    bary: Vec2::ZERO,
                });
            }
        }
        let q = RayQuery::new(*ray);
        self.top.intersect(&q, t_min, t_max, |i, t_max| {
            let hit = match &objects[i as usize].shape {
                Shape::Sphere(s) => s.intersect(ray, t_min, t_max).map(|t| Intersection {
                    t,
                    object: i,
                    triangle: 0,
                    bary: Vec2::ZERO,
                }),
                Shape::Triangle(tri) => tri.intersect(ray, t_min, t_max).map(|h| Intersection {
                    t: h.t,
                    object: i,
                    triangle: 0,
                    bary: h.bary,
                }),
                Shape::Mesh(mesh) => {
                    let bvh = self.mesh_bvhs[i as usize]
                        .as_ref()
                        .expect("every mesh has a BVH");
                    let mut found = None;
                    bvh.intersect(&q, t_min, t_max, |k, t_max| {
                        let h = mesh.triangles[k as usize].intersect(ray, t_min, t_max)?;
                        found = Some(Intersection {
                            t: h.t,
                            object: i,
                            triangle: k,
                            bary: h.bary,
                        });
                        Some(h.t)
                    });
                    found
                }
                Shape::Plane(_) => None,
            };
            if let Some(h) = hit {
                best = Some(h);
            }
            hit.map(|h| h.t)
        });
        best
    }

    /// Whether anything is hit in `[t_min, t_max]` (shadow rays): stops at the first
    /// blocker found.
    #[must_use]
    pub fn occluded(&self, objects: &[Object], ray: &Ray, t_min: f32, t_max: f32) -> bool {
        for &i in &self.unbounded {
            if let Shape::Plane(p) = &objects[i as usize].shape
                && p.intersect(ray, t_min, t_max).is_some()
            {
                return true;
            }
        }
        let q = RayQuery::new(*ray);
        self.top
            .any_hit(&q, t_min, t_max, |i| match &objects[i as usize].shape {
                Shape::Sphere(s) => s.intersect(ray, t_min, t_max).is_some(),
                Shape::Triangle(tri) => tri.intersect(ray, t_min, t_max).is_some(),
                Shape::Mesh(mesh) => {
                    let bvh = self.mesh_bvhs[i as usize]
                        .as_ref()
                        .expect("every mesh has a BVH");
                    bvh.any_hit(&q, t_min, t_max, |k| {
                        mesh.triangles[k as usize]
                            .intersect(ray, t_min, t_max)
                            .is_some()
                    })
                }
                Shape::Plane(_) => false,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::factory::obj;
    use crate::geom::{Aabb, Mesh, Ray, Sphere, Triangle};
    use crate::shade::ShaderId;
    use glam::Vec3;
    use std::path::Path;

    fn bunny() -> Mesh {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bunny.obj");
        let bytes = std::fs::read(&path).unwrap();
        obj::parse(&path, &bytes, ShaderId(0), 25.0, Vec3::new(-3.0, 0.0, 0.0))
            .unwrap()
            .mesh
    }

    #[test]
    #[allow(clippy::excessive_precision)] // the spec's figures, as printed there
    fn bunny_bvh_has_the_figures_of_the_spec() {
        let mesh = bunny();
        assert_eq!(mesh.len(), 4968);
        let boxes: Vec<Aabb> = mesh.triangles.iter().map(Triangle::bounds).collect();
        let bvh = Bvh::build(&boxes, SplitMethod::Spec);
        let root = bvh.nodes()[0];
        let close = |a: Vec3, b: Vec3| a.abs_diff_eq(b, 1e-5);
        assert!(
            close(root.bounds.min, Vec3::new(-5.359510, 0.832747, -1.467866)),
            "{}",
            root.bounds.min
        );
        assert!(
            close(root.bounds.max, Vec3::new(-1.480530, 4.674901, 1.541979)),
            "{}",
            root.bounds.max
        );
        assert_eq!(root.axis, 0, "the root splits on x");
        // The split position: midpoint of box minimum and max-of-min point on x.
        let max_of_min = boxes.iter().fold(Vec3::NEG_INFINITY, |m, b| m.max(b.min));
        let split = (root.bounds.min.x + max_of_min.x) * 0.5;
        assert!((split - -3.4223185).abs() < 1e-6, "split at {split}");
        let first = &bvh.nodes()[1];
        let second = &bvh.nodes()[root.offset as usize];
        let subtree_items = |start: usize| {
            let mut stack = vec![start];
            let mut c = 0;
            while let Some(i) = stack.pop() {
                let n = bvh.nodes()[i];
                if n.is_leaf() {
                    c += n.count as usize;
                } else {
                    stack.push(i + 1);
                    stack.push(n.offset as usize);
                }
            }
            c
        };
        assert_eq!(subtree_items(1), 3148);
        assert_eq!(subtree_items(root.offset as usize), 1820);
        assert!(!first.is_leaf() && !second.is_leaf());
        let s = bvh.stats();
        assert_eq!((s.leaves, s.inner_nodes), (1715, 1714));
        assert_eq!(s.depth, 16, "depth with the root at 0");
        assert!(s.largest_leaf <= 4);
        assert_eq!(s.items, 4968);
    }

    #[test]
    fn every_node_has_two_children_or_at_most_four_items() {
        let mesh = bunny();
        let boxes: Vec<Aabb> = mesh.triangles.iter().map(Triangle::bounds).collect();
        let bvh = Bvh::build(&boxes, SplitMethod::Spec);
        for (i, n) in bvh.nodes().iter().enumerate() {
            if n.is_leaf() {
                assert!(n.count <= 4);
            } else {
                assert!(n.offset as usize > i + 1);
                let (a, b) = (
                    bvh.nodes()[i + 1].bounds,
                    bvh.nodes()[n.offset as usize].bounds,
                );
                assert_eq!(
                    a.union(b),
                    n.bounds,
                    "a node's box is the minimal box of its members"
                );
            }
        }
    }

    /// A small deterministic generator (xorshift), so the test needs no seed handling.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next()) * (hi - lo) + Vec3::splat(lo)
        }
    }

    fn brute_force(objects: &[Object], ray: &Ray) -> Option<f32> {
        let mut best: Option<f32> = None;
        let mut consider = |t: Option<f32>| {
            if let Some(t) = t
                && best.is_none_or(|b| t < b)
            {
                best = Some(t);
            }
        };
        for o in objects {
            match &o.shape {
                Shape::Plane(p) => consider(p.intersect(ray, 1e-5, f32::INFINITY)),
                Shape::Sphere(s) => consider(s.intersect(ray, 1e-5, f32::INFINITY)),
                Shape::Triangle(t) => consider(t.intersect(ray, 1e-5, f32::INFINITY).map(|h| h.t)),
                Shape::Mesh(m) => {
                    for t in &m.triangles {
                        consider(t.intersect(ray, 1e-5, f32::INFINITY).map(|h| h.t));
                    }
                }
            }
        }
        best
    }

    #[test]
    fn nearest_hit_agrees_with_brute_force_on_random_rays() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut objects = vec![Object {
            shape: Shape::Mesh(bunny()),
            shader: ShaderId(0),
        }];
        for _ in 0..40 {
            let c = rng.vec(-6.0, 6.0);
            objects.push(Object {
                shape: Shape::Sphere(Sphere::new(c, 0.1 + rng.next())),
                shader: ShaderId(0),
            });
        }
        for _ in 0..40 {
            let a = rng.vec(-6.0, 6.0);
            objects.push(Object {
                shape: Shape::Triangle(Triangle::new(
                    a,
                    a + rng.vec(-1.0, 1.0),
                    a + rng.vec(-1.0, 1.0),
                )),
                shader: ShaderId(0),
            });
        }
        objects.push(Object {
            shape: Shape::Plane(crate::geom::Plane::new(Vec3::Y, Vec3::new(0.0, -7.0, 0.0))),
            shader: ShaderId(0),
        });
        let reference = objects.clone();
        let accel = Accel::build(&mut objects, SplitMethod::Spec);
        let mut hits = 0;
        for i in 0..5000 {
            // Half the rays aim at the bunny, half anywhere.
            let origin = rng.vec(-10.0, 10.0);
            let target = if i % 2 == 0 {
                rng.vec(-5.0, -1.5) + Vec3::new(0.0, 3.5, 0.0)
            } else {
                rng.vec(-8.0, 8.0)
            };
            let Some(dir) = (target - origin).try_normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let expect = brute_force(&reference, &ray);
            let got = accel
                .intersect(&objects, &ray, 1e-5, f32::INFINITY)
                .map(|h| h.t);
            assert_eq!(got, expect, "ray {i}: {ray:?}");
            assert_eq!(
                accel.occluded(&objects, &ray, 1e-5, f32::INFINITY),
                expect.is_some()
            );
            hits += usize::from(expect.is_some());
        }
        assert!(
            hits > 2000,
            "the test rays must mostly hit something ({hits})"
        );
    }
}
