//! Triangle meshes: the triangles of one imported OBJ file, stored flat for the intersector.

use super::bbox::Aabb;
use super::triangle::Triangle;
use super::vertex_attrs::VertexAttrs;

/// The triangles of a mesh, already scaled and offset into world space.
///
/// The accelerator reorders `triangles` into the order of its BVH leaves; triangle indices
/// in hits refer to that order.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// The triangles, in world space.
    pub triangles: Vec<Triangle>,
    /// Corner normals and UVs, in the order of `triangles` (empty: flat, barycentric UV).
    pub attrs: VertexAttrs,
    bounds: Aabb,
}

impl Mesh {
    /// A mesh of `triangles` (none of them degenerate; the importer skips those).
    #[must_use]
    pub fn new(triangles: Vec<Triangle>) -> Self {
        let bounds = triangles
            .iter()
            .fold(Aabb::EMPTY, |b, t| b.union(t.bounds()));
        Self {
            triangles,
            attrs: VertexAttrs::default(),
            bounds,
        }
    }

    /// A mesh of `triangles` with their corner attributes (each empty or one per triangle).
    #[must_use]
    pub fn with_attrs(triangles: Vec<Triangle>, attrs: VertexAttrs) -> Self {
        debug_assert!(attrs.normals.is_empty() || attrs.normals.len() == triangles.len());
        debug_assert!(attrs.uvs.is_empty() || attrs.uvs.len() == triangles.len());
        Self {
            attrs,
            ..Self::new(triangles)
        }
    }

    /// The box of all triangles (empty for an empty mesh).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The number of triangles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether the mesh has no triangles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }
}

impl Mesh {
    /// Whether the mesh is closed: every edge (by exact corner positions) is shared by
    /// exactly two triangles.
    #[must_use]
    pub fn is_closed(&self) -> bool {
        use std::collections::HashMap;
        if self.triangles.is_empty() {
            return false;
        }
        let key = |p: glam::Vec3| super::canonical_vec(p);
        let mut edges: HashMap<([u32; 3], [u32; 3]), u32> =
            HashMap::with_capacity(self.triangles.len() * 3 / 2);
        for t in &self.triangles {
            for (a, b) in [(t.a, t.b), (t.b, t.c), (t.c, t.a)] {
                let (ka, kb) = (key(a), key(b));
                let k = if ka <= kb { (ka, kb) } else { (kb, ka) };
                *edges.entry(k).or_default() += 1;
            }
        }
        edges.values().all(|&n| n == 2)
    }

    /// Whether `p` lies inside the (closed) mesh: a ray from `p` crosses it an odd number
    /// of times. The ray's direction is fixed and deliberately not axis-aligned, and the
    /// watertight test cannot slip between neighbouring triangles.
    #[must_use]
    pub fn contains_point(&self, p: glam::Vec3) -> bool {
        let dir = glam::Vec3::new(0.437_263, 0.813_617, 0.383_112).normalize();
        let ray = super::Ray::new(p, dir);
        let crossings = self
            .triangles
            .iter()
            .filter(|t| t.intersect(&ray, 0.0, f32::INFINITY).is_some())
            .count();
        crossings % 2 == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn tetrahedron() -> Mesh {
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z);
        Mesh::new(vec![
            Triangle::new(a, c, b),
            Triangle::new(a, b, d),
            Triangle::new(a, d, c),
            Triangle::new(b, c, d),
        ])
    }

    #[test]
    fn closed_meshes_contain_their_inside() {
        let m = tetrahedron();
        assert!(m.is_closed());
        assert!(m.contains_point(Vec3::splat(0.1)));
        assert!(!m.contains_point(Vec3::splat(2.0)));
        assert!(!m.contains_point(Vec3::new(-0.1, 0.1, 0.1)));
    }

    #[test]
    fn open_meshes_are_not_closed() {
        let mut m = tetrahedron();
        m.triangles.pop();
        assert!(!m.is_closed());
        assert!(!Mesh::new(Vec::new()).is_closed());
    }
}
