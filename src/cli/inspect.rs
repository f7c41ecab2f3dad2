//! `ronray inspect`: a scene's effect plan, its size and its BVH memory, without rendering.

use super::Outcome;
use super::args::InspectArgs;
use super::render::read_policy;
use super::report::{eprint_diagnostics, eprint_error, refuse_scene};
use crate::accel::Accel;
use crate::geom::Shape;
use crate::render::RenderingSpace;
use crate::scene::Scene;
use crate::scene::load::load_in_with;
use crate::scene::plan::EffectPlan;
use serde::Serialize;

/// How many objects of each kind a scene has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ObjectCounts {
    /// Every object (each sphere of a sphere list counts).
    pub total: usize,
    /// Planes.
    pub planes: usize,
    /// Spheres.
    pub spheres: usize,
    /// Single triangles.
    pub triangles: usize,
    /// Meshes, instances among them.
    pub meshes: usize,
    /// Of the meshes, the instances (a mesh with a transform, or whose file is placed more
    /// than once: its triangles are stored once, however often it is placed).
    pub instances: usize,
    /// Triangles in all, single ones and those of meshes, each instance's counted once per
    /// placement.
    pub all_triangles: usize,
}

/// What `ronray inspect --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Inspection {
    /// The scene file, as given.
    pub scene: String,
    /// Image size and samples per axis.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per axis.
    pub samples: u32,
    /// The objects by kind.
    pub objects: ObjectCounts,
    /// The lights.
    pub lights: usize,
    /// Bytes the BVHs take (`Accel::memory_bytes`).
    pub bvh_bytes: usize,
    /// The effect plan.
    pub plan: EffectPlan,
}

/// Counts the objects of `scene` by kind.
#[must_use]
pub fn object_counts(scene: &Scene) -> ObjectCounts {
    let mut c = ObjectCounts {
        total: scene.objects.len(),
        ..ObjectCounts::default()
    };
    for o in &scene.objects {
        match &o.shape {
            Shape::Plane(_) => c.planes += 1,
            Shape::Sphere(_) => c.spheres += 1,
            Shape::Triangle(_) => {
                c.triangles += 1;
                c.all_triangles += 1;
            }
            Shape::Mesh(m) => {
                c.meshes += 1;
                c.all_triangles += m.triangles.len();
            }
            Shape::Instance(i) => {
                c.meshes += 1;
                c.instances += 1;
                c.all_triangles += i.prototype.mesh.len();
            }
        }
    }
    c
}

/// The text `ronray inspect` prints.
#[must_use]
pub fn text(i: &Inspection) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let o = &i.objects;
    let _ = writeln!(
        s,
        "scene    {} ({} x {}, {} x {} samples)",
        i.scene, i.width, i.height, i.samples, i.samples
    );
    let instances = if o.instances > 0 {
        format!(" ({} of them instances)", o.instances)
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "objects  {} ({} planes, {} spheres, {} triangles, {} meshes{instances}); {} triangles in all; {} lights",
        o.total, o.planes, o.spheres, o.triangles, o.meshes, o.all_triangles, i.lights
    );
    let _ = writeln!(s, "bvh      {} bytes", i.bvh_bytes);
    let _ = writeln!(s, "depth    {} (image.ray_depth)", i.plan.ray_depth);
    if i.plan.effects.is_empty() {
        let _ = writeln!(s, "effects  none: one flat-coloured camera ray per sample");
    } else {
        let _ = writeln!(s, "effects");
        for e in &i.plan.effects {
            let _ = writeln!(s, "  {:<14} {}", e.effect.name(), e.causes.join("; "));
        }
    }
    let r = &i.plan.rays_per_pixel;
    let _ = writeln!(
        s,
        "rays per pixel, at most: primary {}, shadow {}, reflection {}, refraction {}",
        r.primary, r.shadow, r.reflection, r.refraction
    );
    s
}

/// Runs `ronray inspect`.
#[must_use]
pub fn run(args: &InspectArgs) -> Outcome {
    let policy = match read_policy(&args.allow_dir) {
        Ok(p) => p,
        Err(e) => {
            eprint_error(&e);
            return Outcome::Error;
        }
    };
    let loaded = match load_in_with(&args.scene, &policy, RenderingSpace::default()) {
        Ok(l) => l,
        Err(e) => return refuse_scene(&e, &args.scene, "inspected", args.color),
    };
    eprint_diagnostics(&loaded.warnings, args.color);
    let mut scene = loaded.scene;
    let objects = object_counts(&scene);
    let accel = Accel::build(&mut scene.objects, args.bvh);
    let inspection = Inspection {
        scene: args.scene.display().to_string(),
        width: scene.image.width,
        height: scene.image.height,
        samples: scene.image.samples,
        objects,
        lights: scene.lights.len(),
        bvh_bytes: accel.memory_bytes(),
        plan: scene.plan.clone(),
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&inspection).expect("an inspection serialises")
        );
    } else {
        print!("{}", text(&inspection));
    }
    Outcome::Success
}
