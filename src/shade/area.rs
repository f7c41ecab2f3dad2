//! Phong under an area light: the mean, over the light's samples, of the point-light term
//! of a point light of the light's colour at the sample (contracts.md's Phong, each term
//! clamped as the original's are). A sample behind the surface or blocked adds nothing but
//! still counts in the mean, so a light half hidden gives half its light. With one sample
//! the sample is the light's centre and the term is exactly a point light's there.

use super::{Color, LightVisibility, Phong};
use crate::geom::SurfaceHit;
use crate::geom::robust::unit_or_zero;
use crate::light::Light;
use glam::Vec3;

/// The diffuse and specular light that area light `light` (index `index` in the scene's
/// lights) gives the Phong shader `p` at `hit`, with `n` the lit side's normal.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn area_light_terms(
    p: &Phong,
    inner: Color,
    light: &Light,
    index: usize,
    hit: &SurfaceHit,
    n: Vec3,
    view_dir: Vec3,
    visibility: &mut impl LightVisibility,
) -> (Color, Color) {
    let strata = light.strata().unwrap_or(crate::light::Strata { nu: 1, nv: 1 });
    let color = light.color();
    let term = |position: Vec3, visibility: &mut _| {
        let l = unit_or_zero(position - hit.point);
        if n.dot(l) <= 0.0 || !LightVisibility::is_visible(visibility, hit, n, position) {
            return None;
        }
        Some(p.light_term(inner, color, n, l, view_dir))
    };
    if strata.count() == 1 {
        return term(light.position(), visibility).unwrap_or((Color::BLACK, Color::BLACK));
    }
    let key = visibility.sample_key();
    let index = u32::try_from(index).unwrap_or(u32::MAX);
    let (mut diffuse, mut specular) = (Vec3::ZERO, Vec3::ZERO);
    for j in 0..strata.nv {
        for i in 0..strata.nu {
            let position = light.sample(hit.point, strata.point(key, index, i, j));
            if let Some((d, s)) = term(position, visibility) {
                diffuse += d.to_vec();
                specular += s.to_vec();
            }
        }
    }
    let count = strata.count() as f32;
    (
        Color::from_vec(diffuse / count),
        Color::from_vec(specular / count),
    )
}
