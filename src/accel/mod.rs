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
