//! Acceleration: the structure rays are traced against.
//!
//! Two levels: every mesh gets a BVH over its own triangles, and a top-level BVH holds the
//! bounded objects (spheres, triangles, meshes). Unbounded planes have no box to put in a
//! tree, so they are kept aside and tested directly. Each tree is built as a binary BVH
//! (the spec's rule or SAH) and traced as its four-wide collapse ([`bvh4`]). The top level
//! keeps its own compact copy of each sphere and triangle in leaf order, so a leaf's items
//! sit side by side in memory; mesh triangles are reordered in place into leaf order.

pub mod bvh;
pub mod bvh4;
mod sah;
mod spec;

pub use bvh::{Bvh, BvhStats, SplitMethod};
pub use bvh4::Bvh4;

use crate::geom::numerics::{Kernel, TriangleRay};
use crate::geom::{Intersection, Plane, Ray, RayQuery, Shape, Sphere, Triangle};
use crate::scene::Object;
use glam::Vec2;

/// A bounded primitive of the top level, with the index of its scene object.
#[derive(Debug, Clone, Copy)]
enum TopPrim {
    Sphere(Sphere, u32),
    Triangle(Triangle, u32),
    Mesh(u32),
}

/// The scene's acceleration structure; the objects themselves stay in the scene.
#[derive(Debug, Clone, Default)]
pub struct Accel {
    top: Bvh4,
    prims: Vec<TopPrim>,
    planes: Vec<(Plane, u32)>,
    mesh_bvhs: Vec<Option<Bvh4>>,
    stats: AccelStats,
}

/// Per-thread traversal stacks, reused from ray to ray.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    top: bvh4::Stack,
    mesh: bvh4::Stack,
}

/// The shape of the acceleration structure, for `--stats`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct AccelStats {
    /// How the trees were built.
    pub method: &'static str,
    /// The top-level BVH over the bounded objects (binary, as built).
    pub top: BvhStats,
    /// Each mesh's BVH, in object order: (object index, stats).
    pub meshes: Vec<(usize, BvhStats)>,
    /// Objects kept outside the trees (planes).
    pub unbounded: usize,
    /// Four-wide nodes traced, over all trees.
    pub wide_nodes: usize,
}

impl Accel {
    /// Builds the BVHs with `method`. Mesh triangles are reordered in place into leaf
    /// order, so leaves refer to contiguous runs of triangles.
    pub fn build(objects: &mut [Object], method: SplitMethod) -> Self {
        let mut bounded = Vec::new();
        let mut planes = Vec::new();
        let mut mesh_bvhs = vec![None; objects.len()];
        let mut stats = AccelStats {
            method: method.name(),
            ..AccelStats::default()
        };
        for (i, object) in objects.iter_mut().enumerate() {
            match &mut object.shape {
                Shape::Plane(p) => {
                    planes.push((*p, i as u32));
                    continue;
                }
                Shape::Mesh(mesh) => {
                    let boxes: Vec<_> = mesh.triangles.iter().map(Triangle::bounds).collect();
                    let mut bvh = Bvh::build(&boxes, method);
                    drop(boxes);
                    let order = bvh.make_items_contiguous();
                    mesh.triangles = order.iter().map(|&k| mesh.triangles[k as usize]).collect();
                    stats.meshes.push((i, bvh.stats()));
                    let wide = Bvh4::from_binary(&bvh);
                    stats.wide_nodes += wide.len();
                    mesh_bvhs[i] = Some(wide);
                }
                Shape::Sphere(_) | Shape::Triangle(_) => {}
            }
            bounded.push(i as u32);
        }
        let boxes: Vec<_> = bounded
            .iter()
            .map(|&i| objects[i as usize].shape.bounds())
            .collect();
        let mut bvh = Bvh::build(&boxes, method);
        let order = bvh.make_items_contiguous();
        stats.top = bvh.stats();
        stats.unbounded = planes.len();
        let top = Bvh4::from_binary(&bvh);
        stats.wide_nodes += top.len();
        let prims = order
            .iter()
            .map(|&k| {
                let object = bounded[k as usize];
                match &objects[object as usize].shape {
                    Shape::Sphere(s) => TopPrim::Sphere(*s, object),
                    Shape::Triangle(t) => TopPrim::Triangle(*t, object),
                    Shape::Mesh(_) => TopPrim::Mesh(object),
                    Shape::Plane(_) => unreachable!("planes are kept out of the tree"),
                }
            })
            .collect();
        Self {
            top,
            prims,
            planes,
            mesh_bvhs,
            stats,
        }
    }

    /// Node counts, depths, leaf sizes and SAH costs of every tree.
    #[must_use]
    pub fn stats(&self) -> AccelStats {
        self.stats.clone()
    }

    /// The nearest hit of `ray` in `[t_min, t_max]`, exactly as testing every object (and
    /// every triangle) would find it.
    #[inline]
    #[must_use]
    pub fn intersect<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        scratch: &mut Scratch,
    ) -> Option<Intersection> {
        let mut best: Option<Intersection> = None;
        let mut t_max = t_max;
        for (p, object) in &self.planes {
            if let Some(t) = K::plane(p, ray, t_min, t_max) {
                t_max = t;
                best = Some(Intersection {
                    t,
                    object: *object,
                    triangle: 0,
                    bary: Vec2::ZERO,
                });
            }
        }
        let q = RayQuery::new(*ray);
        let Scratch { top, mesh } = scratch;
        self.top
            .intersect::<K>(&q, top, t_min, t_max, |first, count, mut t_max| {
                let mut hit = None;
                for prim in &self.prims[first as usize..(first + count) as usize] {
                    let h = match *prim {
                        TopPrim::Sphere(s, object) => {
                            K::sphere(&s, ray, t_min, t_max).map(|t| Intersection {
                                t,
                                object,
                                triangle: 0,
                                bary: Vec2::ZERO,
                            })
                        }
                        TopPrim::Triangle(tri, object) => {
                            K::triangle(tri.a, tri.b, tri.c, ray, t_min, t_max).map(|h| {
                                Intersection {
                                    t: h.t,
                                    object,
                                    triangle: 0,
                                    bary: h.bary,
                                }
                            })
                        }
                        TopPrim::Mesh(object) => {
                            self.intersect_mesh::<K>(objects, object, &q, t_min, t_max, mesh)
                        }
                    };
                    if let Some(h) = h {
                        t_max = h.t;
                        hit = Some(h);
                    }
                }
                if hit.is_some() {
                    best = hit;
                }
                hit.map(|h| h.t)
            });
        best
    }

    #[inline]
    fn intersect_mesh<K: Kernel>(
        &self,
        objects: &[Object],
        object: u32,
        q: &RayQuery,
        t_min: f32,
        t_max: f32,
        stack: &mut bvh4::Stack,
    ) -> Option<Intersection> {
        let Shape::Mesh(mesh) = &objects[object as usize].shape else {
            return None;
        };
        let bvh = self.mesh_bvhs[object as usize].as_ref()?;
        let triangles = &mesh.triangles;
        let tri_ray = TriangleRay::new(&q.ray);
        let mut found = None;
        bvh.intersect::<K>(q, stack, t_min, t_max, |first, count, mut t_max| {
            let mut hit = None;
            for k in first..first + count {
                let t = &triangles[k as usize];
                if let Some(h) = K::triangle_prepared(t.a, t.b, t.c, &tri_ray, t_min, t_max) {
                    t_max = h.t;
                    hit = Some(Intersection {
                        t: h.t,
                        object,
                        triangle: k,
                        bary: h.bary,
                    });
                }
            }
            if hit.is_some() {
                found = hit;
            }
            hit.map(|h| h.t)
        });
        found
    }

    /// Whether anything is hit in `[t_min, t_max]` (shadow rays): stops at the first
    /// blocker found.
    #[inline]
    #[must_use]
    pub fn occluded<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        scratch: &mut Scratch,
    ) -> bool {
        if self
            .planes
            .iter()
            .any(|(p, _)| K::plane(p, ray, t_min, t_max).is_some())
        {
            return true;
        }
        let q = RayQuery::new(*ray);
        let Scratch { top, mesh } = scratch;
        self.top
            .any_hit::<K>(&q, top, t_min, t_max, |first, count| {
                self.prims[first as usize..(first + count) as usize]
                    .iter()
                    .any(|prim| match *prim {
                        TopPrim::Sphere(s, _) => K::sphere(&s, ray, t_min, t_max).is_some(),
                        TopPrim::Triangle(t, _) => {
                            K::triangle(t.a, t.b, t.c, ray, t_min, t_max).is_some()
                        }
                        TopPrim::Mesh(object) => {
                            let (Shape::Mesh(m), Some(bvh)) = (
                                &objects[object as usize].shape,
                                self.mesh_bvhs[object as usize].as_ref(),
                            ) else {
                                return false;
                            };
                            let tri_ray = TriangleRay::new(ray);
                            bvh.any_hit::<K>(&q, mesh, t_min, t_max, |first, count| {
                                let tris = &m.triangles[first as usize..(first + count) as usize];
                                tris.iter().any(|t| {
                                    K::triangle_prepared(t.a, t.b, t.c, &tri_ray, t_min, t_max)
                                        .is_some()
                                })
                            })
                        }
                    })
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::factory::obj;
    use crate::geom::numerics::Robust;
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
        for method in [SplitMethod::Spec, SplitMethod::Sah] {
            let mut objects = objects.clone();
            let accel = Accel::build(&mut objects, method);
            check_against_brute_force(&accel, &objects, &reference, &mut rng);
        }
    }

    fn check_against_brute_force(
        accel: &Accel,
        objects: &[Object],
        reference: &[Object],
        rng: &mut Rng,
    ) {
        let mut hits = 0;
        let mut scratch = Scratch::default();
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
            let expect = brute_force(reference, &ray);
            let got = accel
                .intersect::<Robust>(objects, &ray, 1e-5, f32::INFINITY, &mut scratch)
                .map(|h| h.t);
            assert_eq!(got, expect, "ray {i}: {ray:?}");
            assert_eq!(
                accel.occluded::<Robust>(objects, &ray, 1e-5, f32::INFINITY, &mut scratch),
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
