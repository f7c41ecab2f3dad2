//! Instances: one mesh, read and built into a BVH once, placed many times.
//!
//! A [`MeshPrototype`] holds a mesh in its own (object) space and its BVH; an [`Instance`]
//! is one placement of it: an affine map into the rendering space, its inverse and its
//! world box. The instances of a scene sit in a top-level BVH of their own
//! ([`InstanceLayer`]); a ray that reaches an instance's box is carried into object space
//! (`o' = M^-1 o`, `d' = M^-1 d`, with `d'` left unnormalised so that distances along it
//! are the world's) and traced through the shared BVH. The hit comes back as the world
//! point `M p` with an error bound that covers the rounding of the object-space point, of
//! the map and of the map's inverse (pbrt-v4's `Transform` of a `Point3fi`, plus the
//! round trip, so a shadow ray pushed past the bound does not re-hit the instance), and
//! the normal through the inverse transpose, with the sign that keeps `(c - a) x (b - a)`
//! of the placed corners (a mirroring placement turns it).

use super::bvh::{Bvh, BvhStats, SplitMethod};
use super::bvh4::{self, Bvh4};
use super::{Layer, nearest_triangle, permute_in_place};
use crate::geom::numerics::{Kernel, TriangleRay};
use crate::geom::robust::gamma;
use crate::geom::transform::Transform;
use crate::geom::{Aabb, Intersection, Mesh, Ray, RayQuery, Shading, Shape, SurfaceHit, Triangle};
use crate::scene::Object;
use glam::{DMat3, DVec3, Mat3, Vec3};
use std::sync::Arc;

/// A mesh in object space and its BVH, shared by every placement.
#[derive(Debug, Clone)]
pub struct MeshPrototype {
    /// The triangles in object space, in BVH leaf order once built.
    pub mesh: Mesh,
    /// The distinct corners, which each placement maps to find its box.
    corners: Vec<Vec3>,
    bvh: Bvh4,
    built: Option<(SplitMethod, BvhStats)>,
}

impl Default for MeshPrototype {
    fn default() -> Self {
        Self::new(Mesh::new(Vec::new()))
    }
}

impl MeshPrototype {
    /// A prototype of `mesh`; its BVH is built with the scene's (`Accel::build`).
    #[must_use]
    pub fn new(mesh: Mesh) -> Self {
        let mut corners: Vec<Vec3> = mesh
            .triangles
            .iter()
            .flat_map(|t| [t.a, t.b, t.c])
            .collect();
        corners.sort_unstable_by_key(|&p| crate::geom::canonical_vec(p));
        corners.dedup_by_key(|p| crate::geom::canonical_vec(*p));
        Self {
            mesh,
            corners,
            bvh: Bvh4::default(),
            built: None,
        }
    }

    /// Builds the BVH (once per split method), putting the triangles in leaf order.
    fn build(&mut self, method: SplitMethod) -> BvhStats {
        if let Some((m, stats)) = &self.built
            && *m == method
        {
            return stats.clone();
        }
        let tris = &self.mesh.triangles;
        let mut bvh = Bvh::build_with(tris.len(), |k| tris[k].bounds(), method);
        let order = bvh.make_items_contiguous();
        self.mesh.attrs.permute(&order);
        permute_in_place(&mut self.mesh.triangles, order);
        let stats = bvh.stats();
        self.bvh = Bvh4::from_binary(&bvh);
        self.built = Some((method, stats.clone()));
        stats
    }
}

/// An affine map in f32: `p -> m * p + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Affine {
    m: Mat3,
    t: Vec3,
    /// `|m|` element-wise, for error bounds.
    abs_m: Mat3,
}

impl Affine {
    fn new(m: DMat3, t: DVec3) -> Self {
        let m = m.as_mat3();
        Self {
            m,
            t: t.as_vec3(),
            abs_m: Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs()),
        }
    }

    #[inline]
    fn point(&self, p: Vec3) -> Vec3 {
        self.m * p + self.t
    }

    /// A bound on the rounding of [`Affine::point`] of `p` (pbrt-v4: `gamma(3)` times the
    /// sum of the magnitudes of the terms).
    #[inline]
    fn point_error(&self, p: Vec3) -> Vec3 {
        (self.abs_m * p.abs() + self.t.abs()) * gamma(3)
    }
}

/// One placement of a [`MeshPrototype`].
#[derive(Debug, Clone)]
pub struct Instance {
    /// The shared mesh and BVH.
    pub prototype: Arc<MeshPrototype>,
    /// The placement in the rendering space, in f64 as composed.
    pub transform: Transform,
    to_world: Affine,
    to_object: Affine,
    /// The inverse transpose, signed so that it maps the object-space normal
    /// `(c - a) x (b - a)` to the placed corners' one.
    normals: Mat3,
    /// A relative bound on how far `to_world(to_object(p))` strays from `p` through the
    /// rounding of the two f32 matrices.
    round_trip: f32,
    bounds: Aabb,
}

impl Instance {
    /// A placement of `prototype` by `transform` (object space to the rendering space),
    /// or `None` when the transform cannot be inverted (a scale of 0 collapses the mesh)
    /// or its box is not finite in f32.
    #[must_use]
    pub fn new(prototype: Arc<MeshPrototype>, transform: Transform) -> Option<Self> {
        let m = transform.matrix();
        let det = m.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = m.inverse();
        let inv_t = -(inv * transform.offset());
        if !inv.is_finite() || !inv_t.is_finite() {
            return None;
        }
        let to_world = Affine::new(m, transform.offset());
        let to_object = Affine::new(inv, inv_t);
        let normals = (inv.transpose() * det.signum()).as_mat3();
        // The f32 matrices are not exact inverses: bound `|M_f32 Minv_f32 - I|` in f64.
        let residual = to_world.m.as_dmat3() * to_object.m.as_dmat3() - DMat3::IDENTITY;
        let round_trip = (residual.x_axis.abs().max_element()
            + residual.y_axis.abs().max_element()
            + residual.z_axis.abs().max_element()) as f32
            * 2.0
            + gamma(6);
        // The box of the placed vertices, in f64, widened by the rounding of the f32 map.
        let mut lo = DVec3::INFINITY;
        let mut hi = DVec3::NEG_INFINITY;
        for p in &prototype.corners {
            let q = transform.point(p.as_dvec3());
            lo = lo.min(q);
            hi = hi.max(q);
        }
        if prototype.mesh.is_empty() {
            return Some(Self {
                prototype,
                transform,
                to_world,
                to_object,
                normals,
                round_trip,
                bounds: Aabb::EMPTY,
            });
        }
        let slack = (lo.abs().max(hi.abs()) * f64::from(round_trip + gamma(3))).as_vec3();
        let bounds = Aabb::new(
            (lo.as_vec3() - slack).map(crate::geom::robust::next_float_down),
            (hi.as_vec3() + slack).map(crate::geom::robust::next_float_up),
        );
        if !bounds.is_finite() {
            return None;
        }
        Some(Self {
            prototype,
            transform,
            to_world,
            to_object,
            normals,
            round_trip,
            bounds,
        })
    }

    /// The world box of the placed mesh.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// `p` of the rendering space in the prototype's object space (f32, rounded; for
    /// estimates such as whether a light is inside the placed mesh).
    #[must_use]
    pub fn to_object_point(&self, p: Vec3) -> Vec3 {
        self.to_object.point(p)
    }

    /// The placed triangle `k` (of the prototype's order), its corners mapped in f64 and
    /// rounded once: what the mesh would be if it were copied into world space.
    #[must_use]
    pub fn world_triangle(&self, k: usize) -> Triangle {
        let t = &self.prototype.mesh.triangles[k];
        let f = |p: Vec3| self.transform.point(p.as_dvec3()).as_vec3();
        Triangle::new(f(t.a), f(t.b), f(t.c))
    }

    /// `ray` in object space: the same distances along it as in world space.
    #[inline]
    fn object_ray(&self, ray: &Ray) -> Ray {
        // Not `Ray::new`: the direction is deliberately not of unit length.
        Ray {
            origin: self.to_object.point(ray.origin),
            dir: self.to_object.m * ray.dir,
        }
    }

    /// The nearest hit of `ray` on this instance in `[t_min, t_max]`.
    #[inline]
    fn intersect<K: Kernel>(
        &self,
        object: u32,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stack: &mut bvh4::Stack,
    ) -> Option<Intersection> {
        let r = self.object_ray(ray);
        let q = RayQuery::new(r);
        let tri_ray = TriangleRay::new(&r);
        let tris = &self.prototype.mesh.triangles;
        let mut found = None;
        self.prototype
            .bvh
            .intersect::<K>(&q, stack, t_min, t_max, |first, count, t_max| {
                let (k, h) = nearest_triangle::<K>(tris, first, count, &tri_ray, t_min, t_max)?;
                found = Some(Intersection {
                    t: h.t,
                    object,
                    triangle: k,
                    bary: h.bary,
                });
                Some(h.t)
            });
        found
    }

    /// Whether anything of this instance blocks `ray` in `[t_min, t_max]`.
    #[inline]
    fn occluded<K: Kernel>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stack: &mut bvh4::Stack,
    ) -> bool {
        let r = self.object_ray(ray);
        let q = RayQuery::new(r);
        let tri_ray = TriangleRay::new(&r);
        let tris = &self.prototype.mesh.triangles;
        self.prototype
            .bvh
            .any_hit::<K>(&q, stack, t_min, t_max, |first, count| {
                tris[first as usize..(first + count) as usize]
                    .iter()
                    .any(|t| K::triangle_prepared(t.a, t.b, t.c, &tri_ray, t_min, t_max).is_some())
            })
    }

    /// The surface record of a hit found by the instance layer, in world space: the
    /// object-space record (with the mesh's corner normals and UVs, if it has them) mapped
    /// out.
    #[must_use]
    pub fn surface<S: Shading>(&self, isect: &Intersection, needs_uv: bool) -> SurfaceHit<S> {
        let k = isect.triangle as usize;
        let mesh = &self.prototype.mesh;
        let t = &mesh.triangles[k];
        let (p, p_err) = t.hit_point(isect.bary);
        let flat = SurfaceHit::new(p, p_err, t.normal(), isect.bary);
        let local = S::mesh(&mesh.attrs, t, k, isect.bary, flat, needs_uv);
        let w = &self.to_world;
        let point = w.point(local.point);
        // The object-space error carried through the map, the map's own rounding, and the
        // round trip back into object space (where a shadow ray is traced) and out again.
        let carried = (w.abs_m * local.point_error) * (1.0 + gamma(3));
        let own = w.point_error(local.point);
        let back = self.to_object.point_error(point) + local.point.abs() * self.round_trip;
        let point_error = carried + own + (w.abs_m * back) * (1.0 + gamma(3));
        let out = |n: Vec3| (self.normals * n).try_normalize().unwrap_or(Vec3::Y);
        let normal = out(local.normal);
        let hit = S::flat(SurfaceHit::new(point, point_error, normal, local.uv));
        if mesh.attrs.is_empty() {
            hit
        } else {
            SurfaceHit {
                shading: local.shading.map(out, |lift| w.m * lift),
                ..hit
            }
        }
    }
}

/// The instances of a scene in a BVH of their own.
#[derive(Debug, Clone, Default)]
pub(super) struct InstanceLayer {
    layer: Layer<u32>,
}

/// What `--stats` shows of the instances.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct InstanceStats {
    /// Placements (objects that are instances).
    pub instances: usize,
    /// Distinct meshes behind them, each read and built once.
    pub unique_meshes: usize,
    /// Each distinct mesh's BVH: (the first object placing it, stats).
    pub meshes: Vec<(usize, BvhStats)>,
    /// The top-level BVH over the instances.
    pub top: Option<BvhStats>,
}

fn instance_of(object: &mut Object) -> Option<&mut Instance> {
    match &mut object.shape {
        Shape::Instance(i) => Some(i.as_mut()),
        _ => None,
    }
}

impl InstanceLayer {
    /// Builds each distinct prototype's BVH once, then the tree over the instances.
    pub(super) fn build(objects: &mut [Object], method: SplitMethod) -> (Self, InstanceStats) {
        let mut stats = InstanceStats::default();
        // Instances by prototype, in order of first appearance.
        let mut groups: Vec<(*const MeshPrototype, Vec<usize>)> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for (i, o) in objects.iter_mut().enumerate() {
            if let Some(inst) = instance_of(o) {
                let key = Arc::as_ptr(&inst.prototype);
                let g = *index.entry(key).or_insert_with(|| {
                    groups.push((key, Vec::new()));
                    groups.len() - 1
                });
                groups[g].1.push(i);
            }
        }
        if groups.is_empty() {
            return (Self::default(), stats);
        }
        let placeholder = Arc::new(MeshPrototype::default());
        for (_, members) in &groups {
            // Take every handle out, so that the prototype is unshared and can be put in
            // leaf order where it is (`make_mut` copies it only if someone else holds it).
            let mut handles: Vec<Arc<MeshPrototype>> = Vec::with_capacity(members.len());
            for &i in members {
                if let Some(inst) = instance_of(&mut objects[i]) {
                    handles.push(std::mem::replace(&mut inst.prototype, placeholder.clone()));
                }
            }
            let mut proto = handles.swap_remove(0);
            drop(handles);
            let s = Arc::make_mut(&mut proto).build(method);
            stats.meshes.push((members[0], s));
            for &i in members {
                if let Some(inst) = instance_of(&mut objects[i]) {
                    inst.prototype = proto.clone();
                }
            }
        }
        let items: Vec<(u32, u32)> = groups
            .iter()
            .flat_map(|(_, m)| m.iter().map(|&i| (i as u32, i as u32)))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        stats.instances = items.len();
        stats.unique_meshes = groups.len();
        let (layer, top) = Layer::build(
            items,
            |&object| objects[object as usize].shape.bounds(),
            method,
        );
        stats.top = Some(top);
        (Self { layer }, stats)
    }

    /// Whether the scene has no instances.
    #[inline]
    pub(super) fn is_empty(&self) -> bool {
        self.layer.items.is_empty()
    }

    /// Four-wide nodes of the top-level tree.
    pub(super) fn wide_nodes(&self) -> usize {
        self.layer.bvh.len()
    }

    /// The nearest hit in `[t_min, t_max]` on any instance, if nearer than `t_max`. Out of
    /// line, so that scenes without instances keep the traversal code they had.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn intersect<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        q: &RayQuery,
        t_min: f32,
        t_max: f32,
        top: &mut bvh4::Stack,
        inner: &mut bvh4::Stack,
    ) -> Option<Intersection> {
        let mut best = None;
        let items = &self.layer.items;
        self.layer
            .bvh
            .intersect::<K>(q, top, t_min, t_max, |first, count, mut t_max| {
                let mut hit = None;
                for &object in &items[first as usize..(first + count) as usize] {
                    let Shape::Instance(inst) = &objects[object as usize].shape else {
                        continue;
                    };
                    if let Some(h) = inst.intersect::<K>(object, ray, t_min, t_max, inner) {
                        t_max = h.t;
                        hit = Some(h);
                    }
                }
                best = hit.or(best);
                hit.map(|h| h.t)
            });
        best
    }

    /// Whether any instance blocks `ray` in `[t_min, t_max]` (out of line, as above).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn occluded<K: Kernel>(
        &self,
        objects: &[Object],
        ray: &Ray,
        q: &RayQuery,
        t_min: f32,
        t_max: f32,
        top: &mut bvh4::Stack,
        inner: &mut bvh4::Stack,
    ) -> bool {
        let items = &self.layer.items;
        self.layer
            .bvh
            .any_hit::<K>(q, top, t_min, t_max, |first, count| {
                items[first as usize..(first + count) as usize]
                    .iter()
                    .any(|&object| match &objects[object as usize].shape {
                        Shape::Instance(inst) => inst.occluded::<K>(ray, t_min, t_max, inner),
                        _ => false,
                    })
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::Accel;
    use crate::factory::obj;
    use crate::geom::numerics::Robust;
    use crate::geom::robust::offset_ray_origin;
    use crate::geom::transform::Step;
    use crate::rng::Rng;
    use crate::shade::ShaderId;
    use std::path::Path;

    fn bunny() -> Mesh {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bunny.obj");
        let bytes = std::fs::read(&path).unwrap();
        obj::parse(&path, &bytes, ShaderId(0), 1.0, Vec3::ZERO)
            .unwrap()
            .mesh
    }

    /// Far from the origin, stretched, turned and mirrored: the hard placements.
    fn placements() -> Vec<Transform> {
        let steps = [
            vec![Step::Scale(DVec3::splat(25.0))],
            vec![
                Step::Scale(DVec3::new(30.0, 10.0, 20.0)),
                Step::Rotate {
                    axis: DVec3::new(1.0, 2.0, 3.0),
                    degrees: 37.0,
                },
                Step::Translate(DVec3::new(1e4, -3e3, 2e4)),
            ],
            vec![
                Step::Scale(DVec3::new(-25.0, 25.0, 25.0)),
                Step::Rotate {
                    axis: DVec3::Y,
                    degrees: 200.0,
                },
            ],
        ];
        steps
            .iter()
            .map(|s| Transform::try_from_steps(s).unwrap())
            .collect()
    }

    fn one_instance(t: Transform) -> Vec<Object> {
        let proto = Arc::new(MeshPrototype::new(bunny()));
        vec![Object {
            shape: Shape::Instance(Box::new(Instance::new(proto, t).unwrap())),
            shader: ShaderId(0),
        }]
    }

    /// The bunny placed by `t` with its corners mapped in f64, as a flat mesh would be.
    fn copied(objects: &[Object]) -> Vec<Triangle> {
        let Shape::Instance(i) = &objects[0].shape else {
            unreachable!()
        };
        (0..i.prototype.mesh.len())
            .map(|k| i.world_triangle(k))
            .collect()
    }

    #[test]
    fn hits_agree_with_the_mesh_copied_into_world_space() {
        let mut rng = Rng::seeded(7);
        for t in placements() {
            let mut objects = one_instance(t);
            let accel = Accel::build(&mut objects, SplitMethod::Sah);
            let flat = copied(&objects);
            let b = objects[0].shape.bounds();
            let mut scratch = super::super::Scratch::default();
            let (mut hits, mut misses, mut disagree) = (0, 0, 0);
            for _ in 0..3000 {
                let target = b.min + (b.max - b.min) * Vec3::new(rng.f32(), rng.f32(), rng.f32());
                let origin = b.centroid()
                    + Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, rng.f32() - 0.5).normalize()
                        * (b.max - b.min).length()
                        * 2.0;
                let ray = Ray::new(origin, (target - origin).normalize());
                let got =
                    accel.intersect::<Robust>(&objects, &ray, 0.0, f32::INFINITY, &mut scratch);
                let want = flat
                    .iter()
                    .filter_map(|t| t.intersect(&ray, 0.0, f32::INFINITY))
                    .map(|h| h.t)
                    .fold(f32::INFINITY, f32::min);
                match got {
                    Some(h) => {
                        hits += 1;
                        // The same surface, up to the rounding of the two placements.
                        let scale = origin.abs().max_element() + b.max.abs().max_element();
                        // Rays through a silhouette may hit one rounding and miss the other.
                        if want.is_finite() {
                            assert!(
                                (h.t - want).abs() <= 1e-4 * scale.max(1.0),
                                "instance {} vs copy {want}",
                                h.t
                            );
                        } else {
                            disagree += 1;
                        }
                        let s = objects[0]
                            .shape
                            .surface::<crate::geom::Flat>(&h, &ray, false);
                        let p = ray.at(h.t);
                        assert!(
                            ((s.point - p).abs())
                                .cmple(s.point_error * 4.0 + Vec3::splat(scale * 1e-5))
                                .all(),
                            "hit point {} far from the ray's {p}",
                            s.point
                        );
                        // The normal of the corners placed in f64 (the f32 copy's corners
                        // are rounded 1e-3 apart at 1e4 from the origin).
                        let Shape::Instance(inst) = &objects[0].shape else {
                            unreachable!()
                        };
                        let o = &inst.prototype.mesh.triangles[h.triangle as usize];
                        let [a, b, c] = [o.a, o.b, o.c].map(|p| inst.transform.point(p.as_dvec3()));
                        let want_n = (c - a).cross(b - a).normalize().as_vec3();
                        assert!(s.normal.dot(want_n) > 0.9999, "{} vs {want_n}", s.normal);
                        // A shadow ray leaving the surface does not hit its own triangle.
                        let w = if rng.f32() < 0.5 { s.normal } else { -s.normal };
                        let dir =
                            (w + Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 0.5).normalize();
                        let o = offset_ray_origin(s.point, s.point_error, s.normal, dir);
                        let again = accel.intersect::<Robust>(
                            &objects,
                            &Ray::new(o, dir),
                            f32::MIN_POSITIVE,
                            f32::INFINITY,
                            &mut scratch,
                        );
                        if let Some(a) = again {
                            assert!(
                                a.triangle != h.triangle || a.t > 1e-3 * scale,
                                "the shadow ray re-hit its triangle at {}",
                                a.t
                            );
                        }
                    }
                    None => {
                        misses += 1;
                        disagree += usize::from(want.is_finite());
                    }
                }
            }
            assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
            assert!(disagree * 100 < hits, "{disagree} of {hits} rays disagree");
        }
    }

    #[test]
    fn the_prototype_is_built_once_for_all_its_placements() {
        let proto = Arc::new(MeshPrototype::new(bunny()));
        let mut objects: Vec<Object> = placements()
            .into_iter()
            .map(|t| Object {
                shape: Shape::Instance(Box::new(Instance::new(proto.clone(), t).unwrap())),
                shader: ShaderId(0),
            })
            .collect();
        drop(proto);
        let accel = Accel::build(&mut objects, SplitMethod::Sah);
        let s = accel.stats().instances;
        assert_eq!((s.instances, s.unique_meshes, s.meshes.len()), (3, 1, 1));
        let first = match &objects[0].shape {
            Shape::Instance(i) => i.prototype.clone(),
            _ => unreachable!(),
        };
        for o in &objects {
            let Shape::Instance(i) = &o.shape else {
                unreachable!()
            };
            assert!(Arc::ptr_eq(&i.prototype, &first));
        }
        // The scene's handles plus this one: no copy was made.
        assert_eq!(Arc::strong_count(&first), 4);
    }
}
