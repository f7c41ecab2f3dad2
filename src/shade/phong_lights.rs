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
