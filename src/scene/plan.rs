//! The effect plan: which effects a scene calls for, what calls for each, and upper bounds
//! of the rays a pixel may cast by kind (`ronray inspect`). Derived once when the scene is
//! built; the renderer picks its tracer from it ([`EffectPlan::secondary`]), so an effect
//! the plan lacks costs nothing.
//!
//! A light kind adds its line in one place: [`light_line`] (its name and the shadow rays it
//! casts per shading point).

use super::Object;
use super::format::{Maybe, ObjectDef, SceneDef, ShaderRef};
use super::path::ScenePath;
use crate::light::Light;
use crate::render::ImageSettings;
use crate::shade::{Needs, ShaderTable};
use serde::Serialize;

/// The kind of a light and the shadow rays it casts from one shading point that it lights.
#[must_use]
pub fn light_line(light: &Light) -> (&'static str, u64) {
    let kind = match light {
        Light::Point(_) => "Point",
        Light::Sphere(_) => "Sphere",
        Light::Rect(_) => "Rect",
    };
    (kind, u64::from(light.shadow_rays()))
}

/// An effect a scene may call for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EffectKind {
    /// Shadow rays towards lights, for shaders that read light (Phong).
    Shadows,
    /// Texture coordinates at hits, for shaders that read them (Checkerboard).
    Uv,
    /// Reflection rays (Mirror, Dielectric).
    Reflection,
    /// Refraction rays (Dielectric).
    Refraction,
    /// More than one camera ray per pixel (`samples` > 1, or adaptive).
    Supersampling,
}

impl EffectKind {
    /// The name `inspect` prints.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            EffectKind::Shadows => "shadows",
            EffectKind::Uv => "uv",
            EffectKind::Reflection => "reflection",
            EffectKind::Refraction => "refraction",
            EffectKind::Supersampling => "supersampling",
        }
    }
}

/// One effect the scene calls for, and what calls for it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Effect {
    /// The effect.
    pub effect: EffectKind,
    /// What calls for it: objects (with their shader), lights, settings; in file order.
    pub causes: Vec<String>,
}

/// Upper bounds of the rays one pixel casts, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RayBounds {
    /// Camera rays.
    pub primary: u64,
    /// Shadow rays.
    pub shadow: u64,
    /// Reflection rays.
    pub reflection: u64,
    /// Refraction rays.
    pub refraction: u64,
}

/// The effect plan of a scene.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EffectPlan {
    /// The effects called for, in a fixed order (shadows, uv, reflection, refraction,
    /// supersampling); an effect nothing calls for is absent.
    pub effects: Vec<Effect>,
    /// The deepest generation of secondary rays (`image.ray_depth`).
    pub ray_depth: u32,
    /// Upper bounds of the rays per pixel, by kind (saturating at 2^64 - 1).
    pub rays_per_pixel: RayBounds,
}

impl EffectPlan {
    /// Whether the scene spawns reflection or refraction rays (the tracer with secondary
    /// rays is needed).
    #[must_use]
    pub fn secondary(&self) -> bool {
        self.has(EffectKind::Reflection) || self.has(EffectKind::Refraction)
    }

    /// Whether the plan has `effect`.
    #[must_use]
    pub fn has(&self, effect: EffectKind) -> bool {
        self.effects.iter().any(|e| e.effect == effect)
    }
}

/// What the plan is derived from: the built parts of a scene, with the paths of its
/// objects and lights for the causes.
pub(crate) struct PlanInput<'a> {
    pub def: &'a SceneDef,
    pub image: &'a ImageSettings,
    pub ray_depth: u32,
    pub shaders: &'a ShaderTable,
    pub objects: &'a [(Object, ScenePath)],
    pub lights: &'a [(Light, ScenePath)],
}

/// How an object's shader is written, for a cause: `shader "chrome"` or `an inline shader`.
fn shader_words(def: &SceneDef, path: &ScenePath) -> String {
    let index = path.segments().iter().find_map(|s| match s {
        crate::diagnostic::path::Segment::Index(i) => Some(*i),
        _ => None,
    });
    let object = index.and_then(|i| def.objects.get(i));
    match object.map(ObjectDef::shader) {
        Some(Maybe::Present(ShaderRef::Name(n))) => format!("shader \"{n}\""),
        Some(Maybe::Present(ShaderRef::Inline(s))) => format!("an inline {}", s.kind_name()),
        _ => "a shader of its list".to_owned(),
    }
}

/// Derives the plan.
pub(crate) fn derive(input: &PlanInput) -> EffectPlan {
    let mut effects = Vec::new();
    let mut most = Needs::default();
    let mut by_kind: [Vec<String>; 4] = Default::default();
    // The last object each list considered: a cause is a function of the object's path
    // and kind, so the objects of one sphere list after the first add nothing (formatting
    // the cause of each of 100,000 spheres was 5 % of many-spheres' instructions).
    let mut last: [Option<(&ScenePath, &str)>; 4] = [None; 4];
    for (object, path) in input.objects {
        let needs = input.shaders.needs(object.shader);
        most = most.union(needs);
        let kind_name = match &object.shape {
            crate::geom::Shape::Plane(_) => "Plane",
            crate::geom::Shape::Sphere(_) => "Sphere",
            crate::geom::Shape::Triangle(_) => "Triangle",
            // An instance is a `Mesh` in the scene file (one with a transform, or a file
            // placed more than once).
            crate::geom::Shape::Mesh(_) | crate::geom::Shape::Instance(_) => "Mesh",
        };
        let flags = [
            needs.lights,
            needs.uv,
            needs.reflections > 0,
            needs.refractions > 0,
        ];
        for ((list, on), last) in by_kind.iter_mut().zip(flags).zip(&mut last) {
            if !on || *last == Some((path, kind_name)) {
                continue;
            }
            *last = Some((path, kind_name));
            let cause = format!("{path} ({kind_name}, {})", shader_words(input.def, path));
            // A sphere list gives many objects one path: name it once.
            if list.last() != Some(&cause) {
                list.push(cause);
            }
        }
    }
    let [shadow_objects, uv, reflection, refraction] = by_kind;
    // Shadows need both a shader that reads light and a light.
    let shadow_per_point: u64 = input
        .lights
        .iter()
        .map(|(l, _)| light_line(l).1)
        .fold(0u64, u64::saturating_add);
    let shadows = most.lights && !input.lights.is_empty();
    if shadows {
        let mut causes = shadow_objects;
        for (l, path) in input.lights {
            let (kind, rays) = light_line(l);
            let plural = if rays == 1 { "" } else { "s" };
            causes.push(format!(
                "{path} ({kind}: {rays} shadow ray{plural} per lit point)"
            ));
        }
        effects.push(Effect {
            effect: EffectKind::Shadows,
            causes,
        });
    }
    let depth = input.ray_depth;
    for (effect, causes) in [
        (EffectKind::Uv, uv),
        (EffectKind::Reflection, reflection),
        (EffectKind::Refraction, refraction),
    ] {
        if causes.is_empty() {
            continue;
        }
        if depth == 0 && effect != EffectKind::Uv {
            // No generation beyond the camera's: no such ray is cast.
            continue;
        }
        effects.push(Effect { effect, causes });
    }
    let img = input.image;
    let primary: u64 = match img.adaptive {
        // The corners of the finest grid, each traced at most once.
        Some(a) => (u64::from(a.finest(img.samples)) + 1).pow(2),
        None => u64::from(img.samples).pow(2),
    };
    if primary > 1 {
        let cause = match img.adaptive {
            Some(a) => format!(
                "image.samples {} with adaptive depth {} (at most {primary} rays)",
                img.samples, a.depth
            ),
            None => format!("image.samples {} ({primary} rays)", img.samples),
        };
        effects.push(Effect {
            effect: EffectKind::Supersampling,
            causes: vec![cause],
        });
    }
    // The tree of rays under one camera ray: at most `b^g` rays of generation g, where `b`
    // is the most rays one hit spawns.
    let secondary = depth > 0 && most.spawns();
    let b = u64::from(most.reflections + most.refractions);
    let (mut points, mut spawning_points, mut level) = (0u64, 0u64, 1u64);
    for g in 0..=if secondary { depth } else { 0 } {
        points = points.saturating_add(level);
        if g < depth {
            spawning_points = spawning_points.saturating_add(level);
        }
        level = level.saturating_mul(b);
    }
    let spawning_points = if secondary { spawning_points } else { 0 };
    let per_camera_ray = RayBounds {
        primary: 1,
        shadow: if shadows {
            points
                .saturating_mul(u64::from(most.light_passes))
                .saturating_mul(shadow_per_point)
        } else {
            0
        },
        reflection: spawning_points.saturating_mul(u64::from(most.reflections)),
        refraction: spawning_points.saturating_mul(u64::from(most.refractions)),
    };
    EffectPlan {
        effects,
        ray_depth: depth,
        rays_per_pixel: RayBounds {
            primary,
            shadow: per_camera_ray.shadow.saturating_mul(primary),
            reflection: per_camera_ray.reflection.saturating_mul(primary),
            refraction: per_camera_ray.refraction.saturating_mul(primary),
        },
    }
}
