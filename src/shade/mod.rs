//! Shaders: what colour a surface has at a hit (contracts.md, "Shaders and light").
//!
//! Shaders refer to each other (a checkerboard of two shaders, Phong over an inner shader),
//! so they live in one [`ShaderTable`] and refer to each other by [`ShaderId`]. The factory
//! guarantees the references form no cycle. For each shader the table knows what it
//! [`Needs`]: a hit whose shader reads no UV gets none computed, and a shader that ignores
//! light casts no shadow ray.

pub(crate) mod area;
pub(crate) mod checkerboard;
pub(crate) mod color;
pub(crate) mod dielectric;
pub(crate) mod mirror;
pub(crate) mod phong;
pub(crate) mod phong_lights;
pub(crate) mod single;

pub use checkerboard::Checkerboard;
pub use color::Color;
pub use dielectric::Dielectric;
pub use mirror::Mirror;
pub use phong::{Phong, PhongLight};
pub use phong_lights::PhongLights;
pub use single::SingleColor;

use crate::geom::{Flat, Shading, SurfaceHit};
use crate::light::Light;
use glam::Vec3;

/// The index of a shader in its [`ShaderTable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ShaderId(pub u32);

/// A shader: the closed set the factory builds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shader {
    /// One colour everywhere.
    SingleColor(SingleColor),
    /// Two shaders on a grid.
    Checkerboard(Checkerboard),
    /// Phong lighting over an inner shader.
    Phong(Phong),
    /// An inner shader mixed with the colour seen in the mirror direction.
    Mirror(Mirror),
    /// Glass: Fresnel reflection and refraction.
    Dielectric(Dielectric),
}

/// What a shader reads from the hit and the scene, and the most rays it casts at one hit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Needs {
    /// It reads the hit's UV.
    pub uv: bool,
    /// It asks whether lights reach the hit (casts shadow rays).
    pub lights: bool,
    /// The most times one hit runs over the lights (a Phong inside a Phong: 2).
    pub light_passes: u32,
    /// The most reflection rays one hit spawns.
    pub reflections: u32,
    /// The most refraction rays one hit spawns.
    pub refractions: u32,
}

impl Needs {
    /// What either of two shaders needs (a checkerboard picks one of them at each hit).
    #[must_use]
    pub fn union(self, other: Needs) -> Needs {
        Needs {
            uv: self.uv || other.uv,
            lights: self.lights || other.lights,
            light_passes: self.light_passes.max(other.light_passes),
            reflections: self.reflections.max(other.reflections),
            refractions: self.refractions.max(other.refractions),
        }
    }

    /// Whether a hit may spawn reflection or refraction rays.
    #[must_use]
    pub fn spawns(self) -> bool {
        self.reflections + self.refractions > 0
    }
}

/// What kind of secondary ray a shader asks the tracer for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spawn {
    /// Along the mirror direction, on the side of the surface the viewing ray came from.
    Reflection,
    /// Through the surface; `entering` when it goes to the side the normal points away
    /// from (into a closed object).
    Refraction {
        /// Into the object (true) or out of it.
        entering: bool,
    },
}

/// Answers whether a light reaches a surface point: the tracer casts the shadow ray.
///
/// It also casts the secondary rays of mirrors and glass ([`Self::spawn`]). `S` is what
/// the surface records it is asked about hold ([`crate::geom::Shading`]).
pub trait LightVisibility<S: Shading = Flat> {
    /// Whether the scene may have area lights. A tracer whose effect plan has none says
    /// `false`, and Phong's loop over the lights then has no area-light code at all (a
    /// light that is not a point light is skipped; the plan makes sure there is none).
    const AREA_LIGHTS: bool = true;

    /// Whether nothing lies between `hit` and `light_position`. `normal` is the side of
    /// the surface the light is on.
    fn is_visible(&mut self, hit: &SurfaceHit<S>, normal: Vec3, light_position: Vec3) -> bool;

    /// [`Self::is_visible`] for point light `light` (its index in the scene's lights) at
    /// `light_position`: the same answer, with what the caller made per light found by
    /// the index (the default asks `is_visible`).
    #[inline(always)]
    fn is_point_light_visible(
        &mut self,
        hit: &SurfaceHit<S>,
        normal: Vec3,
        light: usize,
        light_position: Vec3,
    ) -> bool {
        let _ = light;
        self.is_visible(hit, normal, light_position)
    }

    /// The colour seen from `hit` along the unit direction `dir` (a ray of kind `kind`):
    /// black when the ray would be beyond the scene's ray depth. The default, for callers
    /// that trace no secondary rays, is black.
    fn spawn(&mut self, hit: &SurfaceHit<S>, dir: Vec3, kind: Spawn) -> Color {
        let _ = (hit, dir, kind);
        Color::BLACK
    }

    /// The factors of Phong shader `shader`'s term for light `light` (its index in the
    /// scene's lights), if the caller made them beforehand ([`PhongLights`]); `None` (the
    /// default) has the shader make them at the point, with the same bits.
    fn phong_light(&self, shader: ShaderId, light: usize) -> Option<&PhongLight> {
        let _ = (shader, light);
        None
    }

    /// The key of this shading point's area-light samples
    /// ([`crate::light::sampling::ray_key`] of the ray that reached it). Asked only for
    /// area lights with more than one sample.
    fn sample_key(&self) -> u64 {
        0
    }
}

/// All shaders of a scene, with what each needs.
#[derive(Debug, Clone, Default)]
pub struct ShaderTable {
    shaders: Vec<Shader>,
    needs: Vec<Needs>,
}

impl ShaderTable {
    /// An empty table.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `shader`, whose references must already be in the table, and returns its id.
    ///
    /// # Panics
    /// If `shader` refers to an id not yet in the table (the factory adds children first,
    /// which is also what rules out cycles).
    pub fn push(&mut self, shader: Shader) -> ShaderId {
        let needs = match shader {
            Shader::SingleColor(_) => Needs::default(),
            Shader::Checkerboard(c) => Needs {
                uv: true,
                ..Needs::default()
            }
            .union(self.needs(c.even))
            .union(self.needs(c.odd)),
            Shader::Phong(p) => {
                let inner = self.needs(p.inner);
                Needs {
                    lights: true,
                    light_passes: inner.light_passes + 1,
                    ..inner
                }
            }
            Shader::Mirror(m) => {
                let inner = self.needs(m.inner);
                Needs {
                    reflections: inner.reflections + 1,
                    ..inner
                }
            }
            Shader::Dielectric(_) => Needs {
                reflections: 1,
                refractions: 1,
                ..Needs::default()
            },
        };
        let id = ShaderId(u32::try_from(self.shaders.len()).expect("fewer than 2^32 shaders"));
        self.shaders.push(shader);
        self.needs.push(needs);
        id
    }

    /// The shader with id `id`.
    #[must_use]
    pub fn get(&self, id: ShaderId) -> &Shader {
        &self.shaders[id.0 as usize]
    }

    /// What shader `id` needs, its children included.
    #[must_use]
    pub fn needs(&self, id: ShaderId) -> Needs {
        self.needs[id.0 as usize]
    }

    /// The number of shaders.
    #[must_use]
    pub fn len(&self) -> usize {
        self.shaders.len()
    }

    /// Whether the table is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.shaders.is_empty()
    }

    /// The colour of shader `id` at `hit`, seen along `view_dir`.
    ///
    /// `hit.uv` is read only if [`Self::needs`] says so; `visibility` is asked only by Phong
    /// and only for lights in front of the surface (N.L > 0, the assignment's "relevant"
    /// lights).
    pub fn shade<S: Shading, V: LightVisibility<S>>(
        &self,
        id: ShaderId,
        hit: &SurfaceHit<S>,
        view_dir: Vec3,
        lights: &[Light],
        visibility: &mut V,
    ) -> Color {
        // A checkerboard hands the hit on to one of its shaders: followed by this loop,
        // not by a call per square (the benchmark floors are checkerboards of Phongs).
        let mut id = id;
        loop {
            match self.get(id) {
                Shader::SingleColor(s) => return s.color,
                Shader::Checkerboard(c) => id = c.pick(hit.uv),
                Shader::Phong(p) => return self.phong(id, p, hit, view_dir, lights, visibility),
                Shader::Mirror(m) => {
                    let inner = self.shade(m.inner, hit, view_dir, lights, visibility);
                    let dir = mirror::reflect(view_dir, hit.normal);
                    let reflected = visibility.spawn(hit, dir, Spawn::Reflection);
                    return m.mix(inner, reflected);
                }
                Shader::Dielectric(g) => {
                    let s = g.scatter(view_dir, hit.normal);
                    let f = s.reflectance;
                    let reflected = if f > 0.0 {
                        let dir = mirror::reflect(view_dir, hit.normal);
                        visibility.spawn(hit, dir, Spawn::Reflection)
                    } else {
                        Color::BLACK
                    };
                    let transmitted = match s.refracted {
                        Some(dir) => visibility.spawn(
                            hit,
                            dir,
                            Spawn::Refraction {
                                entering: s.entering,
                            },
                        ),
                        None => Color::BLACK,
                    };
                    return g.mix(f, reflected, transmitted);
                }
            }
        }
    }

    /// Phong shader `p` at `hit`: its ambient colour plus the terms of the lights in front
    /// of the surface that reach it.
    #[inline(always)]
    fn phong<S: Shading, V: LightVisibility<S>>(
        &self,
        id: ShaderId,
        p: &Phong,
        hit: &SurfaceHit<S>,
        view_dir: Vec3,
        lights: &[Light],
        visibility: &mut V,
    ) -> Color {
        // A single colour inside (the usual Phong) is read here, not shaded by a call.
        let inner = match self.get(p.inner) {
            Shader::SingleColor(s) => s.color,
            _ => self.shade(p.inner, hit, view_dir, lights, visibility),
        };
        let n = p.lighting_normal(hit, view_dir);
        let mut diffuse = Color::BLACK;
        let mut specular = Color::BLACK;
        for (index, light) in lights.iter().enumerate() {
            let Light::Point(point) = light else {
                if V::AREA_LIGHTS {
                    let (d, s) = area::area_light_terms(
                        p, inner, light, index, hit, n, view_dir, visibility,
                    );
                    diffuse = diffuse + d;
                    specular = specular + s;
                }
                continue;
            };
            let to_light = point.position - hit.point;
            let l = crate::geom::robust::unit_or_zero(to_light);
            if n.dot(l) <= 0.0 {
                continue;
            }
            // Shadow rays leave from the geometric surface's side the light is on (on a
            // flat surface, that is `n`).
            let side = hit.shadow_side(n, l);
            if !visibility.is_point_light_visible(hit, side, index, point.position) {
                continue;
            }
            let (d, s) = match visibility.phong_light(id, index) {
                Some(terms) => p.light_term_with(terms, n, l, view_dir),
                None => p.light_term(inner, point.color, n, l, view_dir),
            };
            diffuse = diffuse + d;
            specular = specular + s;
        }
        p.ambient + diffuse + specular
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Plane, Ray, Triangle};
    use crate::light::PointLight;
    use glam::{Vec2, Vec3};

    struct AlwaysVisible(usize);
    impl LightVisibility for AlwaysVisible {
        fn is_visible(&mut self, _: &SurfaceHit, _: Vec3, _: Vec3) -> bool {
            self.0 += 1;
            true
        }
    }

    fn surface(point: Vec3, normal: Vec3, uv: Vec2) -> SurfaceHit {
        SurfaceHit::new(point, Vec3::ZERO, normal, uv)
    }

    #[test]
    fn checkerboard_probes_of_the_spec() {
        let mut t = ShaderTable::new();
        let a = t.push(Shader::SingleColor(SingleColor {
            color: Color::WHITE,
        }));
        let b = t.push(Shader::SingleColor(SingleColor {
            color: Color::BLACK,
        }));
        let c = t.push(Shader::Checkerboard(Checkerboard {
            even: a,
            odd: b,
            scale: 1.0,
        }));
        let plane = Plane::new(Vec3::new(0.0, 0.0, -1.0), Vec3::ZERO);
        for (x, y, expect) in [
            (0.5, 0.5, Color::WHITE),
            (1.0, 1.0, Color::WHITE),
            (7.0, 7.0, Color::WHITE),
            (-42.0, 1.0, Color::BLACK),
        ] {
            let ray = Ray::new(Vec3::new(x, y, -10.0), Vec3::Z);
            let tt = plane.intersect(&ray, 1e-5, f32::INFINITY).unwrap();
            let (p, _) = plane.hit_point(&ray, tt);
            let hit = surface(p, plane.normal(), plane.uv(p));
            assert_eq!(
                t.shade(c, &hit, ray.dir, &[], &mut AlwaysVisible(0)),
                expect,
                "probe ({x}, {y})"
            );
        }
        assert_eq!(
            t.needs(c),
            Needs {
                uv: true,
                ..Needs::default()
            }
        );
    }

    fn phong_table(kd: f32, ks: f32, n: f32, inner: Color) -> (ShaderTable, ShaderId) {
        let mut t = ShaderTable::new();
        let i = t.push(Shader::SingleColor(SingleColor { color: inner }));
        let p = t.push(Shader::Phong(Phong {
            inner: i,
            ambient: Color::BLACK,
            diffuse: kd,
            specular: ks,
            shininess: n,
            two_sided: false,
        }));
        (t, p)
    }

    fn shade_triangle(table: &ShaderTable, id: ShaderId, x: f32) -> Color {
        // Triangle in z = 0 facing -z, white light at (0, 0, -10), ray from (x, 0, -10).
        let tri = Triangle::new(
            Vec3::new(-1000.0, -1000.0, 0.0),
            Vec3::new(1000.0, -1000.0, 0.0),
            Vec3::new(0.0, 1000.0, 0.0),
        );
        assert_eq!(tri.normal(), Vec3::NEG_Z);
        let ray = Ray::new(Vec3::new(x, 0.0, -10.0), Vec3::Z);
        let h = tri.intersect(&ray, 1e-5, f32::INFINITY).unwrap();
        let (p, _) = tri.hit_point(h.bary);
        let lights = [Light::Point(PointLight::new(
            Vec3::new(0.0, 0.0, -10.0),
            Color::WHITE,
        ))];
        table.shade(
            id,
            &surface(p, tri.normal(), h.bary),
            ray.dir,
            &lights,
            &mut AlwaysVisible(0),
        )
    }

    #[test]
    fn phong_diffuse_values_of_the_spec() {
        let magenta = Color::new(1.0, 0.0, 1.0);
        let (t, p) = phong_table(1.0, 0.0, 1.0, magenta);
        for (x, expect) in [(0.5, 0.998752), (10.0, 0.707103), (70.0, 0.141420)] {
            let c = shade_triangle(&t, p, x);
            assert!(
                (c.r() - expect).abs() < 1e-5,
                "x = {x}: {} vs {expect}",
                c.r()
            );
            assert!((c.b() - expect).abs() < 1e-5);
            assert_eq!(c.g(), 0.0);
        }
    }

    #[test]
    fn phong_specular_with_zero_shininess_is_white_whatever_the_inner_colour() {
        for inner in [
            Color::new(1.0, 0.0, 1.0),
            Color::BLACK,
            Color::new(0.2, 0.3, 0.4),
        ] {
            let (t, p) = phong_table(0.0, 1.0, 0.0, inner);
            for x in [0.5, 10.0, 70.0] {
                assert_eq!(shade_triangle(&t, p, x), Color::WHITE);
            }
        }
    }

    #[test]
    fn phong_without_visible_light_is_only_ambient() {
        struct Never;
        impl LightVisibility for Never {
            fn is_visible(&mut self, _: &SurfaceHit, _: Vec3, _: Vec3) -> bool {
                false
            }
        }
        let mut t = ShaderTable::new();
        let i = t.push(Shader::SingleColor(SingleColor {
            color: Color::WHITE,
        }));
        let ambient = Color::new(0.05, 0.05, 0.05);
        let p = t.push(Shader::Phong(Phong {
            inner: i,
            ambient,
            diffuse: 1.0,
            specular: 1.0,
            shininess: 1.0,
            two_sided: false,
        }));
        let hit = surface(Vec3::ZERO, Vec3::NEG_Z, Vec2::ZERO);
        let lights = [Light::Point(PointLight::new(
            Vec3::new(0.0, 0.0, -10.0),
            Color::WHITE,
        ))];
        assert_eq!(t.shade(p, &hit, Vec3::Z, &lights, &mut Never), ambient);
        // The ambient colour is added as it is, not multiplied by the inner colour.
        assert_eq!(t.shade(p, &hit, Vec3::Z, &[], &mut Never), ambient);
    }

    #[test]
    fn lights_behind_the_surface_cast_no_shadow_ray() {
        let (t, p) = phong_table(1.0, 1.0, 1.0, Color::WHITE);
        let hit = surface(Vec3::ZERO, Vec3::NEG_Z, Vec2::ZERO);
        let behind = [Light::Point(PointLight::new(
            Vec3::new(0.0, 0.0, 10.0),
            Color::WHITE,
        ))];
        let mut v = AlwaysVisible(0);
        t.shade(p, &hit, Vec3::Z, &behind, &mut v);
        assert_eq!(v.0, 0);
        let single = ShaderId(0);
        t.shade(single, &hit, Vec3::Z, &behind, &mut v);
        assert_eq!(v.0, 0);
        assert_eq!(t.needs(single), Needs::default());
        assert_eq!(
            t.needs(p),
            Needs {
                lights: true,
                light_passes: 1,
                ..Needs::default()
            }
        );
    }
}
