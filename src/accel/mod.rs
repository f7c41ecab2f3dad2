//! Acceleration: the structure rays are traced against.
//!
//! Two levels. Every mesh gets a BVH over its own triangles; above them, one BVH per kind
//! of bounded object: the spheres, the single triangles, and the meshes (whose leaves lead
//! into the meshes' own BVHs). Keeping kinds apart lets each layer store its primitives
//! compactly in leaf order (a sphere in 16 bytes), which is what scenes of a hundred
//! thousand spheres need. Unbounded planes have no box to put in a tree, so they are kept
//! aside and tested directly. Each tree is built as a binary BVH (the spec's rule or SAH)
//! and traced as its four-wide collapse ([`bvh4`]).

pub(crate) mod bvh;
pub(crate) mod bvh4;
pub(crate) mod bvh8;
pub mod instance;
mod memory;
mod mesh_tree;
mod sah;
mod simd8;
mod spec;
mod sphere_tree;
mod tri_pack;

pub use bvh::{Bvh, BvhStats, SplitMethod};
pub use bvh4::Bvh4;
pub use bvh8::Bvh8;

use crate::geom::numerics::{Kernel, TriangleRay};
use crate::geom::{Aabb, Intersection, Plane, Ray, RayQuery, Shape, Triangle};
use crate::scene::Object;
use glam::{Vec2, Vec3A};

/// Reorders `v` so that `v[k]` becomes the old `v[order[k]]`: a parallel gather into a
/// new array (following the permutation's cycles in place saves the copy but misses the
/// cache on every step: 75 ms instead of 15 for a million triangles).
fn permute_in_place<T: Copy + Send + Sync>(v: &mut Vec<T>, order: Vec<u32>) {
    use rayon::prelude::*;
    let gathered: Vec<T> = order
        .par_iter()
        .with_min_len(sah::SERIAL_ITEMS)
        .map(|&k| v[k as usize])
        .collect();
    *v = gathered;
}

/// One kind of bounded primitive, in a BVH: the primitives in leaf order and, for each, its
/// scene object.
#[derive(Debug, Clone)]
struct Layer<T> {
    bvh: Bvh4,
    items: Vec<T>,
    objects: Vec<u32>,
}

impl<T> Default for Layer<T> {
    fn default() -> Self {
        Self {
            bvh: Bvh4::default(),
            items: Vec::new(),
            objects: Vec::new(),
        }
    }
}

impl<T: Copy + Send + Sync> Layer<T> {
    fn build(
        mut items: Vec<(T, u32)>,
        bounds: impl Fn(&T) -> Aabb + Sync,
        method: SplitMethod,
    ) -> (Self, BvhStats)
    where
        T: Sync,
    {
        let mut bvh = Bvh::build_with(items.len(), |k| bounds(&items[k].0), method);
        let order = bvh.make_items_contiguous();
        let stats = bvh.stats();
        permute_in_place(&mut items, order);
        let (items, objects) = items.into_iter().unzip();
        (
            Self {
                bvh: Bvh4::from_binary(&bvh),
                items,
                objects,
            },
            stats,
        )
    }
}

/// The `source` of [`Accel::occluded_from`] for a ray that leaves no surface, or one it
/// may meet again: every plane is tested.
pub const NO_SOURCE: u32 = u32::MAX;

/// The scene's acceleration structure; the objects themselves stay in the scene.
#[derive(Debug, Clone, Default)]
pub struct Accel {
    planes: Vec<(Plane, u32)>,
    spheres: sphere_tree::SphereTree,
    triangles: Layer<Triangle>,
    meshes: Layer<u32>,
    /// Each object's mesh tree, if it is a mesh: boxed, so that a scene of 100,000
    /// spheres holds 8 bytes per object here, not a tree's 112.
    mesh_bvhs: Vec<Option<Box<mesh_tree::MeshBvh>>>,
    /// When the meshes' layer is one leaf (no four-wide node): each mesh's box in SSE
    /// form, in the leaf's order, with its object ([`RootMesh`]).
    root_meshes: Vec<RootMesh>,
    /// Whether the bounded objects are all meshes (with at least one): no spheres, no
    /// single triangles, no instances.
    meshes_only: bool,
    instances: instance::InstanceLayer,
    stats: AccelStats,
}

/// A mesh of a meshes' layer that is one leaf: its tree's box in SSE registers' form and
/// its object, side by side, so that a ray that misses every mesh box (most rays of a
/// scene of one model on a floor) reads one array and no tree. The same box as the
/// tree's ([`mesh_tree::MeshBvh::bounds`]), so the same test.
#[derive(Debug, Clone, Copy)]
struct RootMesh {
    lo: Vec3A,
    hi: Vec3A,
    object: u32,
}

/// Per-thread traversal stacks, reused from ray to ray.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    top: bvh4::Stack,
    mesh: bvh4::Stack,
    mesh8: bvh8::Stack,
    spheres: sphere_tree::Stack,
}

/// The shape of the acceleration structure, for `--stats`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct AccelStats {
    /// How the trees were built.
    pub method: &'static str,
    /// The BVHs over the bounded objects, by kind (`spheres`, `triangles`, `meshes`), for
    /// the kinds the scene has (binary, as built).
    pub layers: Vec<(&'static str, BvhStats)>,
    /// Each mesh's BVH, in object order: (object index, stats).
    pub meshes: Vec<(usize, BvhStats)>,
    /// Objects kept outside the trees (planes).
    pub unbounded: usize,
    /// Four-wide nodes traced, over all trees but the meshes'.
    pub wide_nodes: usize,
    /// Eight-wide nodes traced: the meshes' trees ([`bvh8`]) and the spheres' nearest-hit tree.
    pub eight_wide_nodes: usize,
    /// Packs of four triangles the meshes' leaves lead into ([`tri_pack`]).
    #[serde(skip)]
    pub triangle_packs: usize,
    /// Instances and the distinct meshes behind them (README, "Instances").
    pub instances: instance::InstanceStats,
}

impl Accel {
    /// Builds the BVHs with `method`. Mesh triangles are reordered in place into leaf
    /// order, so leaves refer to contiguous runs of triangles.
    pub fn build(objects: &mut [Object], method: SplitMethod) -> Self {
        let mut planes = Vec::new();
        let mut spheres = Vec::new();
        let mut triangles = Vec::new();
        let mut meshes = Vec::new();
        let mut mesh_bvhs = vec![None; objects.len()];
        let mut stats = AccelStats {
            method: method.name(),
            ..AccelStats::default()
        };
        for (i, object) in objects.iter_mut().enumerate() {
            let index = i as u32;
            match &mut object.shape {
                Shape::Plane(p) => planes.push((*p, index)),
                Shape::Sphere(s) => spheres.push((*s, index)),
                Shape::Triangle(t) => triangles.push((*t, index)),
                Shape::Mesh(mesh) => {
                    let tris = &mesh.triangles;
                    // Costed for the walk's pack test (a leaf of up to four triangles is
                    // one test, [`mesh_tree`]): fuller leaves, half the nodes.
                    let mut bvh = Bvh::build_packed(tris.len(), |k| tris[k].bounds(), method);
                    let order = bvh.make_items_contiguous();
                    // Three passes that only read the tree, side by side: the reorder of
                    // the triangles (and their per-corner attributes), the statistics and
                    // the collapse (each on one core took 20-25 ms of the 1M-triangle
                    // mesh's build).
                    let triangles = &mut mesh.triangles;
                    let attrs = &mut mesh.attrs;
                    let ((), (s, wide)) = rayon::join(
                        || {
                            attrs.permute(&order);
                            permute_in_place(triangles, order);
                        },
                        || rayon::join(|| bvh.stats(), || Bvh8::from_binary_filled(&bvh)),
                    );
                    stats.meshes.push((i, s));
                    stats.eight_wide_nodes += wide.len();
                    // The binary tree's memory is given back before the packs take theirs.
                    drop(bvh);
                    let wide = mesh_tree::MeshBvh::new(wide, &mesh.triangles);
                    stats.triangle_packs += wide.pack_count();
                    mesh_bvhs[i] = Some(Box::new(wide));
                    meshes.push((index, index));
                }
                Shape::Instance(_) => {}
            }
        }
        let (instances, instance_stats) = instance::InstanceLayer::build(objects, method);
        stats.wide_nodes += instances.wide_nodes();
        stats.instances = instance_stats;
        let mut layer = |name: &'static str, n: usize, s: BvhStats, wide: usize| {
            if n > 0 {
                stats.layers.push((name, s));
                stats.wide_nodes += wide;
            }
        };
        let sphere_count = spheres.len();
        let (spheres, s) = sphere_tree::SphereTree::build(spheres, method);
        layer("spheres", sphere_count, s, 0);
        stats.eight_wide_nodes += spheres.eight_wide_len();
        let (triangles, s) = Layer::build(triangles, Triangle::bounds, method);
        layer("triangles", triangles.items.len(), s, triangles.bvh.len());
        let (meshes, s) = Layer::build(meshes, |&object| objects_bounds(objects, object), method);
        layer("meshes", meshes.items.len(), s, meshes.bvh.len());
        stats.unbounded = planes.len();
        let root_meshes = if meshes.bvh.is_empty() {
            meshes
                .items
                .iter()
                .filter_map(|&object| {
                    let b = mesh_bvhs[object as usize].as_ref()?.bounds();
                    Some(RootMesh {
                        lo: b.min.into(),
                        hi: b.max.into(),
                        object,
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let meshes_only = spheres.is_empty()
            && instances.is_empty()
            && triangles.items.is_empty()
            && !meshes.items.is_empty();
        Self {
            planes,
            spheres,
            triangles,
            meshes,
            mesh_bvhs,
            root_meshes,
            meshes_only,
            instances,
            stats,
        }
    }

    /// Node counts, depths, leaf sizes and SAH costs of every tree.
    #[must_use]
    pub fn stats(&self) -> AccelStats {
        self.stats.clone()
    }

    /// For object `object`, if it is a mesh with a tree: boxes whose union holds every one
    /// of its triangles, at most `max` of them, from the top levels of its tree
    /// ([`bvh8::Bvh8::cut`]); `None` for any other object.
    #[must_use]
    pub fn pieces(&self, object: usize, max: usize) -> Option<Vec<Aabb>> {
        self.mesh_bvhs.get(object)?.as_ref().map(|t| t.cut(max))
    }

    /// The nearest hit of `ray` in `[t_min, t_max]`, exactly as testing every object (and
    /// every triangle) would find it.
    ///
    /// Always inlined: it is called once per camera ray, and as a call its ray, query and
    /// running best went through memory (the bench's loop paid about 13 instructions a
    /// ray for the call alone).
    #[inline(always)]
    #[must_use]
    pub fn intersect<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        scratch: &mut Scratch,
    ) -> Option<Intersection> {
        let mut best = self.intersect_planes::<K>(ray, t_min, t_max);
        let mut t_max = best.map_or(t_max, |b| b.t);
        let q = RayQuery::new(*ray);
        let Scratch {
            top,
            mesh,
            mesh8,
            spheres,
        } = scratch;
        // Prepared at the first triangle leaf the ray reaches: most rays that miss every
        // mesh box never pay for it.
        let mut tri_ray = LazyTriangleRay::new(ray);
        // A scene whose bounded objects are all meshes (a model or a few on a floor) skips
        // the other kinds' checks at once: the layers it skips are empty.
        if !self.meshes_only {
            if !self.spheres.is_empty()
                && let Some((t, object)) = self.spheres.intersect::<K>(&q, spheres, t_min, t_max)
            {
                t_max = t;
                best = Some(Intersection {
                    t,
                    object,
                    triangle: 0,
                    bary: Vec2::ZERO,
                });
            }
            if !self.instances.is_empty()
                && let Some(h) = self
                    .instances
                    .intersect::<K>(objects, ray, &q, t_min, t_max, top, mesh)
            {
                t_max = h.t;
                best = Some(h);
            }
            if self.triangles.items.is_empty() && self.meshes.items.is_empty() {
                return best;
            }
            let triangles = &self.triangles;
            if !triangles.items.is_empty() {
                t_max =
                    triangles
                        .bvh
                        .intersect::<K>(&q, top, t_min, t_max, |first, count, t_max| {
                            let (k, h) = nearest_triangle::<K>(
                                &triangles.items,
                                first,
                                count,
                                tri_ray.get_for(&q),
                                t_min,
                                t_max,
                            )?;
                            let object = triangles.objects[k as usize];
                            best = Some(Intersection {
                                t: h.t,
                                object,
                                triangle: 0,
                                bary: h.bary,
                            });
                            Some(h.t)
                        });
            }
        }
        let meshes = &self.meshes;
        if K::NUMERICS.safe_boxes && meshes.bvh.is_empty() {
            // No four-wide node: the meshes are one leaf, the root, whose box is the union
            // of theirs. Each mesh's own box is tested instead, in SSE
            // ([`crate::geom::SseRay::enters`], the same robust test), before anything is prepared:
            // a ray that misses every mesh costs little more than that. The same meshes
            // in the same order with the same `t_max`: the same hit.
            // The boxes are read side by side from `root_meshes` (the same boxes, in the
            // same order, of the meshes that have trees), the tree only once entered.
            let sse = q.sse();
            for m in &self.root_meshes {
                if !sse.enters_between(m.lo, m.hi, t_min, t_max) {
                    continue;
                }
                let object = m.object;
                let Some(bvh) = self.mesh_bvhs[object as usize].as_ref() else {
                    continue;
                };
                if let Some(h) = Self::intersect_mesh_tree::<K>(
                    objects,
                    object,
                    bvh,
                    &q,
                    &mut tri_ray,
                    t_min,
                    t_max,
                    mesh8,
                ) {
                    t_max = h.t;
                    best = Some(h);
                }
            }
            return best;
        }
        meshes
            .bvh
            .intersect::<K>(&q, top, t_min, t_max, |first, count, mut t_max| {
                let mut hit = None;
                for &object in &meshes.items[first as usize..(first + count) as usize] {
                    if let Some(h) = self.intersect_mesh::<K>(
                        objects,
                        object,
                        &q,
                        &mut tri_ray,
                        t_min,
                        t_max,
                        mesh8,
                    ) {
                        t_max = h.t;
                        hit = Some(h);
                    }
                }
                best = hit.or(best);
                hit.map(|h| h.t)
            });
        best
    }

    /// The nearest hit of `ray` in `[t_min, t_max]` among the planes alone: what
    /// [`Self::intersect`] finds for a ray that can reach no bounded object (the camera
    /// rays [`crate::render::cull`] culls). The planes in order, each hit shortening
    /// `t_max`: the loop [`Self::intersect`] starts with.
    #[inline(always)]
    #[must_use]
    pub fn intersect_planes<K: Kernel>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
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
        best
    }

    /// Whether a plane other than object `source` blocks `ray` in `[t_min, t_max]`:
    /// [`Self::occluded_from`] for a shadow ray that can reach no bounded object
    /// ([`crate::render::cull`]), and its first test. Plane `source` (the surface the ray
    /// leaves, from an origin that cannot meet it again) is not tested. A plane cannot shadow its own points, and a ray from a robust origin (pushed past
    /// the hit point's error bound to the side it leaves for,
    /// [`crate::geom::robust::offset_ray_origin`]) does not meet its plane at a positive
    /// distance, which `tests/numerics.rs` (`spawned_rays_never_rehit_their_surface`)
    /// checks for planes 1e-8 to 1e8 from the origin: the answer is the same without the
    /// plane's test, except in a scene only a few ulps of its coordinates across, where
    /// that test's rounding could let the plane shadow itself
    /// (`tests::shadow_rays_leaving_a_plane_need_not_test_it`). [`NO_SOURCE`] leaves
    /// nothing out (the textbook offsets do meet their plane again).
    #[inline(always)]
    #[must_use]
    pub fn occluded_planes_from<K: Kernel>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        source: u32,
    ) -> bool {
        self.planes
            .iter()
            .any(|&(ref p, object)| object != source && K::plane(p, ray, t_min, t_max).is_some())
    }

    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn intersect_mesh<K: Kernel>(
        &self,
        objects: &[Object],
        object: u32,
        q: &RayQuery,
        tri_ray: &mut LazyTriangleRay,
        t_min: f32,
        t_max: f32,
        stack: &mut bvh8::Stack,
    ) -> Option<Intersection> {
        let bvh = self.mesh_bvhs[object as usize].as_ref()?;
        Self::intersect_mesh_tree::<K>(objects, object, bvh, q, tri_ray, t_min, t_max, stack)
    }

    /// [`Self::intersect_mesh`] with the mesh's tree `bvh` already looked up. Always
    /// inlined: what is left of it once the walk is out of line (its object's hit record)
    /// costs less than a call's passing of the ray and the range through memory.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn intersect_mesh_tree<K: Kernel>(
        objects: &[Object],
        object: u32,
        bvh: &mesh_tree::MeshBvh,
        q: &RayQuery,
        tri_ray: &mut LazyTriangleRay,
        t_min: f32,
        t_max: f32,
        stack: &mut bvh8::Stack,
    ) -> Option<Intersection> {
        let Shape::Mesh(mesh) = &objects[object as usize].shape else {
            return None;
        };
        let (k, h) = bvh.intersect::<K>(&mesh.triangles, q, tri_ray, stack, t_min, t_max)?;
        Some(Intersection {
            t: h.t,
            object,
            triangle: k,
            bary: h.bary,
        })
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
        self.occluded_from::<K>(objects, ray, t_min, t_max, NO_SOURCE, scratch)
    }

    /// [`Self::occluded`] for a ray that leaves the surface of object `source` from an
    /// origin that cannot meet it again: if `source` is a plane, that plane is not tested
    /// ([`Self::occluded_planes_from`]).
    #[inline]
    #[must_use]
    pub fn occluded_from<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        source: u32,
        scratch: &mut Scratch,
    ) -> bool {
        if self.occluded_planes_from::<K>(ray, t_min, t_max, source) {
            return true;
        }
        let q = RayQuery::new(*ray);
        let Scratch {
            top,
            mesh,
            mesh8,
            spheres,
        } = scratch;
        let mut tri_ray = LazyTriangleRay::new(ray);
        // A scene whose bounded objects are all meshes skips the other kinds' checks at
        // once, as in `intersect`: the layers it skips are empty.
        if !self.meshes_only {
            if !self.spheres.is_empty() && self.spheres.occluded::<K>(&q, spheres, t_min, t_max) {
                return true;
            }
            if !self.instances.is_empty()
                && self
                    .instances
                    .occluded::<K>(objects, ray, &q, t_min, t_max, top, mesh)
            {
                return true;
            }
            if self.triangles.items.is_empty() && self.meshes.items.is_empty() {
                return false;
            }
            let triangles = &self.triangles.items;
            if self
                .triangles
                .bvh
                .any_hit::<K>(&q, top, t_min, t_max, |first, count| {
                    any_triangle::<K>(triangles, first, count, tri_ray.get_for(&q), t_min, t_max)
                })
            {
                return true;
            }
        }
        let meshes = &self.meshes.items;
        if K::NUMERICS.safe_boxes && self.meshes.bvh.is_empty() {
            // No four-wide node: the meshes are one leaf, the root (as in `intersect`).
            // Each mesh's own box is tested in SSE ([`crate::geom::SseRay::enters`], the
            // robust test) before anything of the walk is prepared: most shadow rays
            // miss every mesh (on the bench bunny 348k of 582k) and pay little more than
            // that. A box inside the root's union only prunes rays no triangle of the
            // mesh could block, so the answer is the same. The boxes are read side by
            // side from `root_meshes` (the same boxes, in the same order, of the meshes
            // that have trees: the others block nothing), the tree only once entered.
            let sse = q.sse();
            return self.root_meshes.iter().any(|m| {
                if !sse.enters_between(m.lo, m.hi, t_min, t_max) {
                    return false;
                }
                let object = m.object as usize;
                let (Shape::Mesh(mesh), Some(bvh)) =
                    (&objects[object].shape, self.mesh_bvhs[object].as_ref())
                else {
                    return false;
                };
                bvh.any_hit::<K>(&mesh.triangles, &q, &mut tri_ray, mesh8, t_min, t_max)
            });
        }
        self.meshes
            .bvh
            .any_hit::<K>(&q, top, t_min, t_max, |first, count| {
                meshes[first as usize..(first + count) as usize]
                    .iter()
                    .any(|&object| {
                        let (Shape::Mesh(m), Some(bvh)) = (
                            &objects[object as usize].shape,
                            self.mesh_bvhs[object as usize].as_ref(),
                        ) else {
                            return false;
                        };
                        bvh.any_hit::<K>(&m.triangles, &q, &mut tri_ray, mesh8, t_min, t_max)
                    })
            })
    }
}

/// A ray's preparation for triangle tests, made when first needed.
struct LazyTriangleRay<'r> {
    ray: &'r Ray,
    prepared: Option<TriangleRay>,
}

impl<'r> LazyTriangleRay<'r> {
    #[inline(always)]
    fn new(ray: &'r Ray) -> Self {
        Self {
            ray,
            prepared: None,
        }
    }

    /// The ray's preparation for triangle tests, made at the first call, from its query
    /// `q` (`q.ray` is this ray): the reciprocal `q` already holds serves instead of a
    /// second division ([`TriangleRay::from_query`], the same bits as
    /// [`TriangleRay::new`]).
    #[inline(always)]
    fn get_for(&mut self, q: &RayQuery) -> &TriangleRay {
        debug_assert!(q.ray == *self.ray);
        self.prepared
            .get_or_insert_with(|| TriangleRay::from_query(q))
    }
}

/// The nearest hit among `tris[first..first + count]` within `[t_min, t_max]`, as testing
/// them in order finds it: its index and hit.
#[inline(always)]
pub(super) fn nearest_triangle<K: Kernel>(
    tris: &[Triangle],
    first: u32,
    count: u32,
    ray: &TriangleRay,
    t_min: f32,
    mut t_max: f32,
) -> Option<(u32, crate::geom::TriangleHit)> {
    let mut hit = None;
    for k in first..first + count {
        let t = &tris[k as usize];
        if let Some(h) = K::triangle_prepared(t.a, t.b, t.c, ray, t_min, t_max) {
            t_max = h.t;
            hit = Some((k, h));
        }
    }
    hit
}

/// Whether any of `tris[first..first + count]` blocks the ray within `[t_min, t_max]`.
#[inline(always)]
fn any_triangle<K: Kernel>(
    tris: &[Triangle],
    first: u32,
    count: u32,
    ray: &TriangleRay,
    t_min: f32,
    t_max: f32,
) -> bool {
    tris[first as usize..(first + count) as usize]
        .iter()
        .any(|t| K::triangle_prepared(t.a, t.b, t.c, ray, t_min, t_max).is_some())
}

fn objects_bounds(objects: &[Object], object: u32) -> Aabb {
    objects[object as usize].shape.bounds()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::factory::obj;
    use crate::geom::numerics::Robust;
    use crate::geom::{Aabb, Mesh, Ray, Sphere, Triangle};
    use crate::rng::Rng;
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
    fn permute_in_place_moves_each_item_to_its_new_place() {
        let mut v: Vec<u32> = (0..10).map(|i| i * 10).collect();
        let order = vec![3, 0, 9, 1, 2, 8, 4, 5, 7, 6];
        let expect: Vec<u32> = order.iter().map(|&k| k * 10).collect();
        permute_in_place(&mut v, order);
        assert_eq!(v, expect);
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

    /// A random point in the cube `[lo, hi)^3`.
    fn random_point(rng: &mut Rng, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(rng.f32(), rng.f32(), rng.f32()) * (hi - lo) + Vec3::splat(lo)
    }

    /// A shadow ray that leaves a plane from a robust origin, made as the tracer makes it
    /// (the hit point projected onto the plane, pushed past its error bound to the light's
    /// side), gets the same answer from `occluded_from` with that plane left out as from
    /// `occluded`, unless the plane's own test meets the ray, which happens only in scenes
    /// a few ulps across far from the origin (then the plane no longer shadows itself):
    /// tilted floors at scales 1e-4 to 1e4, at the origin and 1e5 away, lights on both
    /// sides, under a second plane and a sphere that do block some of the rays.
    #[test]
    fn shadow_rays_leaving_a_plane_need_not_test_it() {
        use crate::geom::robust::{length, offset_ray_origin};
        let mut rng = Rng::seeded(0x9e37_79b9_7f4a_7c15);
        let (mut blocked, mut free, mut under, mut rounded) = (0, 0, 0, 0);
        for scale in [1e-4f32, 1e-2, 1.0, 1e2, 1e4] {
            for far in [0.0f32, 1e5] {
                let shift = Vec3::new(far, -0.5 * far, 0.25 * far);
                let normal = (Vec3::Y + (random_point(&mut rng, -0.3, 0.3))).normalize();
                let floor = crate::geom::Plane::new(normal, shift);
                let wall = crate::geom::Plane::new(
                    Vec3::new(1.0, 0.2, 0.1).normalize(),
                    shift + Vec3::new(3.0, 0.0, 0.0) * scale,
                );
                let mut objects = vec![
                    Object {
                        shape: Shape::Sphere(Sphere::new(
                            shift + Vec3::new(-1.0, 2.0, 0.5) * scale,
                            1.2 * scale,
                        )),
                        shader: ShaderId(0),
                    },
                    Object {
                        shape: Shape::Plane(floor),
                        shader: ShaderId(0),
                    },
                    Object {
                        shape: Shape::Plane(wall),
                        shader: ShaderId(0),
                    },
                ];
                let accel = Accel::build(&mut objects, SplitMethod::Sah);
                let mut scratch = Scratch::default();
                for _ in 0..2000 {
                    let eye = shift + random_point(&mut rng, -6.0, 6.0) * scale;
                    let target = shift + random_point(&mut rng, -6.0, 6.0) * scale;
                    let Some(dir) = (target - eye).try_normalize() else {
                        continue;
                    };
                    let ray = Ray::new(eye, dir);
                    let Some(t) = floor.intersect(&ray, 0.0, f32::INFINITY) else {
                        continue;
                    };
                    let (point, error) = floor.hit_point(&ray, t);
                    let light = shift + random_point(&mut rng, -8.0, 8.0) * scale;
                    let w = light - point;
                    let side = if w.dot(normal) >= 0.0 {
                        normal
                    } else {
                        -normal
                    };
                    under += usize::from(w.dot(normal) < 0.0);
                    let origin = offset_ray_origin(point, error, side, w);
                    let to_light = light - origin;
                    let distance = length(to_light);
                    if distance.is_nan() || distance <= 0.0 {
                        continue;
                    }
                    let shadow = Ray::new(origin, to_light / distance);
                    let t_min = f32::MIN_POSITIVE;
                    let own = floor.intersect(&shadow, t_min, distance).is_some();
                    let all =
                        accel.occluded::<Robust>(&objects, &shadow, t_min, distance, &mut scratch);
                    let left_out = accel.occluded_from::<Robust>(
                        &objects,
                        &shadow,
                        t_min,
                        distance,
                        1,
                        &mut scratch,
                    );
                    // The answers differ only where the floor itself would block the ray,
                    // which a plane cannot do to a light on the side the ray leaves for.
                    assert!(all || !left_out, "scale {scale}, far {far}: {shadow:?}");
                    assert!(
                        all == left_out || own,
                        "scale {scale}, far {far}: {shadow:?}"
                    );
                    if !own {
                        assert_eq!(
                            accel.occluded_planes_from::<Robust>(
                                &shadow, t_min, distance, NO_SOURCE
                            ),
                            accel.occluded_planes_from::<Robust>(&shadow, t_min, distance, 1),
                            "scale {scale}, far {far}: {shadow:?}"
                        );
                    } else {
                        // Only in a scene a few ulps of its coordinates across (at scale
                        // 1e-2, 1e5 from the origin, about fifteen), where the floor's own
                        // test rounds.
                        assert!(
                            far > 0.0 && scale < 1.0,
                            "scale {scale}, far {far}: {shadow:?}"
                        );
                        rounded += 1;
                    }
                    if all {
                        blocked += 1;
                    } else {
                        free += 1;
                    }
                }
            }
        }
        assert!(
            blocked > 1000 && free > 1000 && under > 1000,
            "{blocked} {free} {under}"
        );
        eprintln!(
            "{blocked} blocked, {free} free, {under} from below, {rounded} met their own floor"
        );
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
                Shape::Instance(_) => unreachable!("instance.rs tests instances"),
            }
        }
        best
    }

    #[test]
    fn nearest_hit_agrees_with_brute_force_on_random_rays() {
        let mut rng = Rng::seeded(0x9e37_79b9_7f4a_7c15);
        let mut objects = vec![Object {
            shape: Shape::Mesh(bunny()),
            shader: ShaderId(0),
        }];
        for _ in 0..40 {
            let c = random_point(&mut rng, -6.0, 6.0);
            objects.push(Object {
                shape: Shape::Sphere(Sphere::new(c, 0.1 + rng.f32())),
                shader: ShaderId(0),
            });
        }
        for _ in 0..40 {
            let a = random_point(&mut rng, -6.0, 6.0);
            objects.push(Object {
                shape: Shape::Triangle(Triangle::new(
                    a,
                    a + random_point(&mut rng, -1.0, 1.0),
                    a + random_point(&mut rng, -1.0, 1.0),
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

    /// Shadow rays (segments ending short of the far point) are blocked exactly when the
    /// nearest hit lies within them, with one mesh and with several (each mesh's own box
    /// tested before its tree), from points on and off the meshes, in both numerics.
    #[test]
    fn occluded_agrees_with_the_nearest_hit_on_segments() {
        let mut rng = Rng::seeded(0x2f6b_1d3c_8e4a_9b71);
        // One mesh, a few in one place (the meshes' layer is one leaf: each mesh's box
        // from `root_meshes`), a few apart (a tree over the meshes), alone with the plane
        // (`meshes_only`) and with a sphere and a single triangle beside them.
        let mut layer_trees = Vec::new();
        for (copies, spacing, others) in [
            (1usize, 4.0, false),
            (3, 0.0, false),
            (3, 4.0, false),
            (1, 4.0, true),
            (3, 0.0, true),
        ] {
            let mut objects: Vec<Object> = (0..copies)
                .map(|i| {
                    // Made anew from the moved triangles, so that its box is theirs.
                    let d = Vec3::new(spacing * i as f32, 0.0, -0.5 * spacing * i as f32);
                    let moved = bunny()
                        .triangles
                        .iter()
                        .map(|t| Triangle::new(t.a + d, t.b + d, t.c + d))
                        .collect();
                    Object {
                        shape: Shape::Mesh(Mesh::new(moved)),
                        shader: ShaderId(0),
                    }
                })
                .collect();
            objects.push(Object {
                shape: Shape::Plane(crate::geom::Plane::new(Vec3::Y, Vec3::new(0.0, -0.5, 0.0))),
                shader: ShaderId(0),
            });
            if others {
                objects.push(Object {
                    shape: Shape::Sphere(crate::geom::Sphere::new(Vec3::new(2.0, 3.0, 1.0), 1.5)),
                    shader: ShaderId(0),
                });
                objects.push(Object {
                    shape: Shape::Triangle(Triangle::new(
                        Vec3::new(-6.0, 1.0, -3.0),
                        Vec3::new(-2.0, 5.0, -3.5),
                        Vec3::new(-3.0, 1.5, 4.0),
                    )),
                    shader: ShaderId(0),
                });
            }
            let accel = Accel::build(&mut objects, SplitMethod::Sah);
            assert_eq!(accel.meshes_only, !others);
            layer_trees.push(!accel.meshes.bvh.is_empty());
            let mut scratch = Scratch::default();
            let (mut blocked, mut free) = (0, 0);
            for i in 0..4000 {
                let from = if i % 2 == 0 {
                    // A point of a triangle, as shadow rays start.
                    let Shape::Mesh(m) = &objects[i % copies].shape else {
                        unreachable!()
                    };
                    let t = &m.triangles[(i * 7919) % m.triangles.len()];
                    (t.a + t.b + t.c) / 3.0
                } else {
                    random_point(&mut rng, -8.0, 12.0)
                };
                let to = random_point(&mut rng, -8.0, 12.0) + Vec3::new(0.0, 6.0, 0.0);
                let Some(dir) = (to - from).try_normalize() else {
                    continue;
                };
                let ray = Ray::new(from, dir);
                let t_max = (to - from).length();
                for t_min in [1e-4, f32::MIN_POSITIVE] {
                    let near =
                        accel.intersect::<Robust>(&objects, &ray, t_min, t_max, &mut scratch);
                    let any = accel.occluded::<Robust>(&objects, &ray, t_min, t_max, &mut scratch);
                    assert_eq!(any, near.is_some(), "{copies} meshes, ray {i}: {ray:?}");
                    let near = accel.intersect::<crate::geom::numerics::Naive>(
                        &objects,
                        &ray,
                        t_min,
                        t_max,
                        &mut scratch,
                    );
                    let any = accel.occluded::<crate::geom::numerics::Naive>(
                        &objects,
                        &ray,
                        t_min,
                        t_max,
                        &mut scratch,
                    );
                    assert_eq!(
                        any,
                        near.is_some(),
                        "naive, {copies} meshes, ray {i}: {ray:?}"
                    );
                    if any {
                        blocked += 1;
                    } else {
                        free += 1;
                    }
                }
            }
            assert!(blocked > 1000 && free > 1000, "{blocked} {free}");
        }
        // Both forms of the meshes' layer were walked: one leaf, and a tree.
        assert_eq!(layer_trees, [false, false, true, false, false]);
    }

    /// Scenes whose bounded objects are all meshes (the layout `Accel::intersect` checks
    /// with the meshes' boxes side by side when the meshes' layer is one leaf, and whose
    /// other layers it skips): one to seven bunnies, of two sizes, around the origin and
    /// far from it, with two planes, and the same with one sphere besides (the other
    /// layers then checked again). The nearest hit is the brute force's.
    #[test]
    fn scenes_of_meshes_alone_agree_with_brute_force() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bunny.obj");
        let bytes = std::fs::read(&path).unwrap();
        let mut rng = Rng::seeded(0x2545_f491_4f6c_dd1d);
        for (count, far) in [(1, 0.0), (3, 0.0), (7, 0.0), (2, 3e4)] {
            let mut objects = Vec::new();
            for k in 0..count {
                let offset = if k == 0 {
                    Vec3::new(-3.0, 0.0, 0.0)
                } else {
                    random_point(&mut rng, -6.0, 6.0)
                } + Vec3::splat(far);
                let scale = if k % 2 == 0 { 25.0 } else { 12.0 };
                let mesh = obj::parse(&path, &bytes, ShaderId(0), scale, offset)
                    .unwrap()
                    .mesh;
                objects.push(Object {
                    shape: Shape::Mesh(mesh),
                    shader: ShaderId(0),
                });
            }
            for (n, p) in [(Vec3::Y, -7.0), (Vec3::X, 9.0)] {
                objects.push(Object {
                    shape: Shape::Plane(crate::geom::Plane::new(n, n * p + Vec3::splat(far))),
                    shader: ShaderId(0),
                });
            }
            for with_sphere in [false, true] {
                let mut objects = objects.clone();
                if with_sphere {
                    objects.push(Object {
                        shape: Shape::Sphere(Sphere::new(Vec3::splat(far + 1.0), 0.7)),
                        shader: ShaderId(0),
                    });
                }
                let reference = objects.clone();
                let accel = Accel::build(&mut objects, SplitMethod::Sah);
                assert_eq!(accel.meshes_only, !with_sphere);
                if far == 0.0 {
                    check_against_brute_force(&accel, &objects, &reference, &mut rng);
                } else {
                    check_far_against_brute_force(&accel, &objects, &reference, &mut rng, far);
                }
            }
        }
    }

    /// Asserts that `accel`'s nearest hit of `ray` (test ray number `i`) is at the
    /// distance the brute-force test of `reference` finds, and returns that distance.
    fn nearest_agrees(
        accel: &Accel,
        objects: &[Object],
        reference: &[Object],
        ray: &Ray,
        scratch: &mut Scratch,
        i: usize,
    ) -> Option<f32> {
        let expect = brute_force(reference, ray);
        let got = accel
            .intersect::<Robust>(objects, ray, 1e-5, f32::INFINITY, scratch)
            .map(|h| h.t);
        assert_eq!(got, expect, "ray {i}: {ray:?}");
        expect
    }

    /// [`check_against_brute_force`] for a scene moved by `far` on every axis.
    fn check_far_against_brute_force(
        accel: &Accel,
        objects: &[Object],
        reference: &[Object],
        rng: &mut Rng,
        far: f32,
    ) {
        let mut scratch = Scratch::default();
        let mut hits = 0;
        for i in 0..3000 {
            let origin = random_point(rng, -10.0, 10.0) + Vec3::splat(far);
            let target = random_point(rng, -6.0, 6.0) + Vec3::splat(far);
            let Some(dir) = (target - origin).try_normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let expect = nearest_agrees(accel, objects, reference, &ray, &mut scratch, i);
            hits += usize::from(expect.is_some());
        }
        assert!(
            hits > 1000,
            "the test rays must mostly hit something ({hits})"
        );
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
            let origin = random_point(rng, -10.0, 10.0);
            let target = if i % 2 == 0 {
                random_point(rng, -5.0, -1.5) + Vec3::new(0.0, 3.5, 0.0)
            } else {
                random_point(rng, -8.0, 8.0)
            };
            let Some(dir) = (target - origin).try_normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let expect = nearest_agrees(accel, objects, reference, &ray, &mut scratch, i);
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
