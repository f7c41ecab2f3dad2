//! Per-vertex attributes of a mesh: corner normals for smooth shading and corner texture
//! coordinates, both interpolated with a hit's barycentrics.
//!
//! They are stored per triangle corner (`[_; 3]` in the triangles' order), so a hit reads
//! one entry and the accelerator reorders them with the triangles
//! ([`VertexAttrs::permute`]). A mesh without them (the default: flat shading, the
//! barycentrics as UV) holds two empty vectors. A scene none of whose meshes has corner
//! normals is traced with flat hit records ([`crate::geom::Flat`]: no shading normal, no
//! lift, nothing checked per hit or shadow ray; `render::effects`).
//!
//! Smooth shading changes only the normal lighting uses ([`SurfaceHit::shading_normal`],
//! [`Smooth`]).
//! Shadow rays still leave through the robust offset along the geometric normal, but from
//! a point lifted towards the curved surface the corner normals describe (Hanika, "Hacking
//! the Shadow Terminator", Ray Tracing Gems II, 2021): without the lift, a facet lit by its
//! smooth normal but turned away from the light by its geometric one casts its shadow rays
//! into the mesh and comes out black (the "shadow terminator" problem).

use super::hit::{Shading, Smooth, SurfaceHit};
use super::robust::gamma;
use super::triangle::Triangle;
use glam::{Vec2, Vec3};

/// The corner normals and UVs of a mesh's triangles; each vector is empty or has one entry
/// per triangle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexAttrs {
    /// Unit normals at the corners `a`, `b`, `c` (smooth shading), or empty (flat).
    pub normals: Vec<[Vec3; 3]>,
    /// UVs at the corners `a`, `b`, `c`, or empty (the barycentrics are the UV).
    pub uvs: Vec<[Vec2; 3]>,
}

impl VertexAttrs {
    /// Whether there are neither normals nor UVs.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty() && self.uvs.is_empty()
    }

    /// Moves each triangle's entries to its new place: entry `k` becomes the old entry
    /// `order[k]` (the accelerator's leaf order).
    pub fn permute(&mut self, order: &[u32]) {
        fn gather<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            if !v.is_empty() {
                *v = order.iter().map(|&k| v[k as usize]).collect();
            }
        }
        gather(&mut self.normals, order);
        gather(&mut self.uvs, order);
    }

    /// The interpolated UV of triangle `k` hit at `bary`, if the mesh has corner UVs.
    #[inline]
    #[must_use]
    pub fn uv(&self, k: usize, bary: Vec2) -> Option<Vec2> {
        let uv = self.uvs.get(k)?;
        let w = Vec3::new(1.0 - bary.x - bary.y, bary.x, bary.y);
        Some(uv[0] * w.x + uv[1] * w.y + uv[2] * w.z)
    }

    /// The surface record `flat` (of triangle `k`, `t`, hit at `bary`) with this mesh's
    /// attributes: the interpolated UV and the smooth shading normal with its shadow lift.
    #[inline]
    #[must_use]
    pub fn surface(
        &self,
        t: &Triangle,
        k: usize,
        bary: Vec2,
        flat: SurfaceHit,
    ) -> SurfaceHit<Smooth> {
        let mut hit = Smooth::flat(flat);
        if let Some(uv) = self.uv(k, bary) {
            hit.uv = uv;
        }
        if let Some(n) = self.normals.get(k) {
            let w = Vec3::new(1.0 - bary.x - bary.y, bary.x, bary.y);
            smooth(&mut hit, t, n, w);
        }
        hit
    }
}

/// Sets the shading normal and the shadow lift of `hit` from the corner normals `n`
/// (weights `w` of the corners).
#[inline]
fn smooth(hit: &mut SurfaceHit<Smooth>, t: &Triangle, n: &[Vec3; 3], w: Vec3) {
    let ng = hit.normal;
    let interpolated = n[0] * w.x + n[1] * w.y + n[2] * w.z;
    // The corners' normals are turned to the geometric normal's side, which the mesh's
    // winding makes its front.
    let sign = if interpolated.dot(ng) < 0.0 {
        -1.0
    } else {
        1.0
    };
    let ns = (interpolated * sign).normalize_or_zero();
    if ns == Vec3::ZERO || !ns.is_finite() {
        return;
    }
    hit.shading.normal = ns;
    // Hanika's lift: the hit point projected onto each corner's tangent plane, where it
    // lies below it, and those projections blended with the barycentrics.
    let p = hit.point;
    let mut lift = Vec3::ZERO;
    for (corner, (&v, &nc)) in [t.a, t.b, t.c].iter().zip(n).enumerate() {
        let nc = nc * sign;
        let below = (p - v).dot(nc);
        if below < 0.0 {
            lift -= nc * (below * w[corner]);
        }
    }
    if lift.is_finite() && lift != Vec3::ZERO {
        hit.shading.lift = lift;
        // `p - v` and its dot product round at the scale of the corners.
        let scale = p.abs().max(t.a.abs().max(t.b.abs()).max(t.c.abs()));
        hit.point_error += scale * gamma(6) + lift.abs() * gamma(4);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(t: &Triangle, bary: Vec2) -> SurfaceHit {
        let (p, e) = t.hit_point(bary);
        SurfaceHit::new(p, e, t.normal(), bary)
    }

    #[test]
    fn corner_values_are_interpolated_with_the_barycentrics() {
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let attrs = VertexAttrs {
            normals: Vec::new(),
            uvs: vec![[
                Vec2::new(0.0, 0.0),
                Vec2::new(2.0, 0.0),
                Vec2::new(0.0, 4.0),
            ]],
        };
        let bary = Vec2::new(0.25, 0.5);
        let hit = attrs.surface(&t, 0, bary, flat(&t, bary));
        assert_eq!(hit.uv, Vec2::new(0.5, 2.0));
        assert_eq!(hit.shading.normal, hit.normal);
        assert_eq!(hit.shading.lift, Vec3::ZERO);
    }

    #[test]
    fn normals_agreeing_with_the_face_give_the_flat_record() {
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let n = t.normal();
        let attrs = VertexAttrs {
            normals: vec![[n; 3]],
            uvs: Vec::new(),
        };
        let bary = Vec2::new(0.3, 0.3);
        let f = flat(&t, bary);
        let hit = attrs.surface(&t, 0, bary, f);
        assert!(hit.shading.normal.abs_diff_eq(f.normal, 1e-7));
        assert!(hit.shading.lift.length() < 1e-6, "{}", hit.shading.lift);
        assert_eq!((hit.point, hit.uv), (f.point, f.uv));
    }

    #[test]
    fn bulging_normals_lift_the_shadow_origin_to_the_front() {
        // Corner normals spread outwards like a sphere's: the lift is towards the front and
        // zero at the corners.
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let ng = t.normal();
        let spread = |v: Vec3| (ng + (v - Vec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0)) * 0.5).normalize();
        let attrs = VertexAttrs {
            normals: vec![[spread(t.a), spread(t.b), spread(t.c)]],
            uvs: Vec::new(),
        };
        let centre = Vec2::splat(1.0 / 3.0);
        let hit = attrs.surface(&t, 0, centre, flat(&t, centre));
        assert!(hit.shading.lift.dot(ng) > 0.01, "{}", hit.shading.lift);
        let (o, _) = hit.shadow_origin(hit.point + ng);
        assert!((o - hit.point).dot(ng) > 0.0);
        // Towards the back, shadow rays leave from the hit point itself.
        assert_eq!(hit.shadow_origin(hit.point - ng).0, hit.point);
        let corner = Vec2::ZERO;
        let at_a = attrs.surface(&t, 0, corner, flat(&t, corner));
        assert_eq!(at_a.shading.lift, Vec3::ZERO);
    }

    #[test]
    fn normals_against_the_winding_are_turned_to_its_side() {
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let n = -t.normal();
        let attrs = VertexAttrs {
            normals: vec![[n; 3]],
            uvs: Vec::new(),
        };
        let bary = Vec2::new(0.2, 0.2);
        let hit = attrs.surface(&t, 0, bary, flat(&t, bary));
        assert_eq!(hit.shading.normal, t.normal());
    }

    #[test]
    fn permute_follows_the_triangles() {
        let n = |x: f32| [Vec3::splat(x); 3];
        let mut a = VertexAttrs {
            normals: vec![n(0.0), n(1.0), n(2.0)],
            uvs: Vec::new(),
        };
        a.permute(&[2, 0, 1]);
        assert_eq!(a.normals, vec![n(2.0), n(0.0), n(1.0)]);
        assert!(a.uvs.is_empty());
    }
}
