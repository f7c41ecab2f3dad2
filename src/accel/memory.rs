//! What the acceleration structure takes in memory (`ronray inspect`).

use super::Accel;
use super::bvh4::Node4;
use super::bvh8::Node8;
use super::tri_pack::TriPack;
use crate::geom::Triangle;
use crate::geom::sphere4::SpherePack;
use std::mem::size_of;

impl Accel {
    /// The bytes the trees take: their four- and eight-wide nodes, and what their leaves hold beside
    /// the scene's own objects (sphere packs, copies of single triangles, the packs of four
    /// mesh triangles the meshes' leaves lead into and each pack's first triangle, object
    /// indices). The mesh's own
    /// triangles belong to the mesh and are not counted.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        let index = size_of::<u32>();
        self.stats.wide_nodes * size_of::<Node4>()
            + self.stats.eight_wide_nodes * size_of::<Node8>()
            + self.stats.triangle_packs * (size_of::<TriPack>() + index)
            + self.spheres.pack_count() * size_of::<SpherePack>()
            + self.spheres.object_slots() * index
            + self.spheres.slot_count() * index
            + self.triangles.items.len() * size_of::<Triangle>()
            + self.triangles.objects.len() * index
            + (self.meshes.items.len() + self.meshes.objects.len()) * index
    }
}
