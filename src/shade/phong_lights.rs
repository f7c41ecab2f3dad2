//! The per-scene table of Phong factors: for every Phong shader over a single colour and
//! every point light, the [`PhongLight`] factors its term at a shading point multiplies
//! by `N.L` and by the specular power. They depend on the shader and the light alone, so
//! the tracer makes them once ([`crate::render::Tracer`] holds the table and hands it to
//! the shaders through [`super::LightVisibility::phong_light`]) instead of at every lit
//! point: one product and two scalings of clamped colours fewer per point and light.
//!
//! The table holds the same values the shader would compute (the same operations on the
//! same colours), so the image is the same bits with or without it.

use super::{PhongLight, Shader, ShaderId, ShaderTable};
use crate::light::Light;

/// The most (shader, light) pairs a table holds (1.5 MiB of factors); a scene with more
/// gets no table and computes its factors at every point, as without one.
pub const MAX_PAIRS: usize = 1 << 16;

/// The factors of every (Phong shader over a single colour, point light) pair of a scene.
#[derive(Debug, Clone, Default)]
pub struct PhongLights {
    /// The number of lights: the row length.
    lights: usize,
    /// `terms[shader * lights + light]`: `None` for a shader that is not a Phong over a
    /// single colour, or a light that is not a point light.
    terms: Vec<Option<PhongLight>>,
}

impl PhongLights {
    /// The table of `shaders` and `lights`, or an empty one when there are more than
    /// [`MAX_PAIRS`] pairs or no Phong shader over a single colour.
    #[must_use]
    pub fn new(shaders: &ShaderTable, lights: &[Light]) -> Self {
        let pairs = shaders.len().saturating_mul(lights.len());
        if pairs == 0 || pairs > MAX_PAIRS {
            return Self::default();
        }
        let inner_color = |p: &super::Phong| match shaders.get(p.inner) {
            Shader::SingleColor(s) => Some(s.color),
            _ => None,
        };
        let phong_over_color = |shader: usize| {
            let id = ShaderId(u32::try_from(shader).expect("fewer than 2^32 shaders"));
            matches!(shaders.get(id), Shader::Phong(p) if inner_color(p).is_some())
        };
        // A scene without such a shader or without a point light pays for no table.
        if !(0..shaders.len()).any(phong_over_color)
            || !lights.iter().any(|l| matches!(l, Light::Point(_)))
        {
            return Self::default();
        }
        let mut any = false;
        let mut terms = Vec::with_capacity(pairs);
        for shader in 0..shaders.len() {
            let id = ShaderId(u32::try_from(shader).expect("fewer than 2^32 shaders"));
            let phong = match shaders.get(id) {
                Shader::Phong(p) => inner_color(p).map(|c| (p, c)),
                _ => None,
            };
            for light in lights {
                let term = match (phong, light) {
                    (Some((p, inner)), Light::Point(point)) => {
                        Some(PhongLight::new(p, inner, point.color))
                    }
                    _ => None,
                };
                any |= term.is_some();
                terms.push(term);
            }
        }
        if !any {
            return Self::default();
        }
        Self {
            lights: lights.len(),
            terms,
        }
    }

    /// The factors of shader `shader` for light `light` (its index in the scene's lights),
    /// if the table has them.
    #[inline(always)]
    #[must_use]
    pub fn get(&self, shader: ShaderId, light: usize) -> Option<&PhongLight> {
        self.terms
            .get(shader.0 as usize * self.lights + light)
            .and_then(Option::as_ref)
    }

    /// Whether the table holds no factors.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{PointLight, SphereLight};
    use crate::rng::Rng;
    use crate::shade::{Checkerboard, Color, Phong, SingleColor};
    use glam::Vec3;

    fn phong(inner: ShaderId, kd: f32, ks: f32, n: f32) -> Shader {
        Shader::Phong(Phong {
            inner,
            ambient: Color::new(0.05, 0.05, 0.05),
            diffuse: kd,
            specular: ks,
            shininess: n,
            two_sided: false,
        })
    }

    /// A table of single colours, Phongs over them (factors above 1 included, so that
    /// the clamps matter), a checkerboard and a Phong over it.
    fn shaders() -> ShaderTable {
        let mut t = ShaderTable::new();
        let red = t.push(Shader::SingleColor(SingleColor {
            color: Color::new(0.9, 0.2, 0.1),
        }));
        let grey = t.push(Shader::SingleColor(SingleColor {
            color: Color::new(0.5, 0.5, 0.5),
        }));
        t.push(phong(red, 0.75, 0.4, 30.0));
        t.push(phong(grey, 2.5, 0.0, 1.0));
        let board = t.push(Shader::Checkerboard(Checkerboard {
            even: red,
            odd: grey,
            scale: 1.0,
        }));
        t.push(phong(board, 0.8, 1.7, 0.0));
        t.push(phong(red, 0.0, 0.0, 0.0));
        t
    }

    fn lights() -> Vec<Light> {
        vec![
            Light::Point(PointLight::new(Vec3::new(1.0, 5.0, 2.0), Color::WHITE)),
            Light::Sphere(
                SphereLight::try_new(Vec3::new(0.0, 4.0, 0.0), 0.5, Vec3::splat(0.7), 4).unwrap(),
            ),
            Light::Point(PointLight::new(
                Vec3::new(-3.0, 2.0, 1.0),
                Color::new(0.8, 0.6, 0.3),
            )),
        ]
    }

    /// The table holds the factors of the Phongs over single colours and point lights,
    /// nothing else, and with them each term is the per-point term, bit for bit.
    #[test]
    fn the_table_gives_the_terms_of_the_point() {
        let (t, lights) = (shaders(), lights());
        let table = PhongLights::new(&t, &lights);
        assert!(!table.is_empty());
        let mut rng = Rng::seeded(0x1234_5678_9abc_def1);
        let mut unit =
            || Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, rng.f32() - 0.5).normalize_or(Vec3::Y);
        let bits = |c: Color| c.to_vec().to_array().map(f32::to_bits);
        for shader in 0..t.len() {
            let id = ShaderId(shader as u32);
            for (index, light) in lights.iter().enumerate() {
                let got = table.get(id, index);
                let (Shader::Phong(p), Light::Point(point)) = (t.get(id), light) else {
                    assert!(got.is_none(), "shader {shader}, light {index}");
                    continue;
                };
                let Shader::SingleColor(inner) = t.get(p.inner) else {
                    assert!(got.is_none(), "shader {shader}, light {index}");
                    continue;
                };
                let terms = got.expect("a Phong over a single colour and a point light");
                assert_eq!(*terms, PhongLight::new(p, inner.color, point.color));
                for _ in 0..200 {
                    let (n, l, view) = (unit(), unit(), unit());
                    let (d, s) = p.light_term_with(terms, n, l, view);
                    let (dw, sw) = p.light_term(inner.color, point.color, n, l, view);
                    assert_eq!((bits(d), bits(s)), (bits(dw), bits(sw)));
                }
            }
        }
        assert!(table.get(ShaderId(99), 0).is_none());
    }

    #[test]
    fn no_table_without_phongs_or_beyond_its_size() {
        let (t, lights) = (shaders(), lights());
        assert!(PhongLights::new(&t, &[]).is_empty());
        let mut singles = ShaderTable::new();
        singles.push(Shader::SingleColor(SingleColor {
            color: Color::WHITE,
        }));
        assert!(PhongLights::new(&singles, &lights).is_empty());
        let many: Vec<Light> = (0..MAX_PAIRS / t.len() + 1)
            .map(|i| Light::Point(PointLight::new(Vec3::splat(i as f32), Color::WHITE)))
            .collect();
        let table = PhongLights::new(&t, &many);
        assert!(table.is_empty());
        assert!(table.get(ShaderId(2), 0).is_none());
    }
}
