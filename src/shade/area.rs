//! Phong under an area light: the mean, over the light's samples, of the point-light term
//! of a point light of the light's colour at the sample (contracts.md's Phong, each term
//! clamped as the original's are). A sample behind the surface or blocked adds nothing but
//! still counts in the mean, so a light half hidden gives half its light. With one sample
//! the sample is the light's centre and the term is exactly a point light's there.

use super::{Color, LightVisibility, Phong};
use crate::geom::robust::unit_or_zero;
use crate::geom::{Shading, SurfaceHit};
use crate::light::Light;
use glam::Vec3;

/// The diffuse and specular light that area light `light` (index `index` in the scene's
/// lights) gives the Phong shader `p` at `hit`, with `n` the lit side's normal.
// Kept out of line: the point lights' loop in `ShaderTable::shade` stays as small as it was
// (a scene with only point lights pays nothing for area lights).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn area_light_terms<S: Shading>(
    p: &Phong,
    inner: Color,
    light: &Light,
    index: usize,
    hit: &SurfaceHit<S>,
    n: Vec3,
    view_dir: Vec3,
    visibility: &mut impl LightVisibility<S>,
) -> (Color, Color) {
    let strata = light
        .strata()
        .unwrap_or(crate::light::Strata { nu: 1, nv: 1 });
    let color = light.color();
    let term = |position: Vec3, visibility: &mut _| {
        let l = unit_or_zero(position - hit.point);
        if n.dot(l) <= 0.0
            || !LightVisibility::is_visible(visibility, hit, hit.shadow_side(n, l), position)
        {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::{RectLight, SphereLight};
    use crate::rng::Rng;
    use crate::shade::ShaderId;
    use glam::Vec2;

    /// Answers from a rule on the sample's position, recording every question.
    struct Rule<F: Fn(Vec3) -> bool> {
        visible: F,
        asked: Vec<Vec3>,
        key: u64,
    }
    impl<F: Fn(Vec3) -> bool> LightVisibility for Rule<F> {
        fn is_visible(&mut self, _: &SurfaceHit, _: Vec3, p: Vec3) -> bool {
            self.asked.push(p);
            (self.visible)(p)
        }
        fn sample_key(&self) -> u64 {
            self.key
        }
    }

    fn phong(diffuse: f32, specular: f32, shininess: f32) -> Phong {
        Phong {
            inner: ShaderId(0),
            ambient: Color::BLACK,
            diffuse,
            specular,
            shininess,
            two_sided: false,
        }
    }

    fn hit(point: Vec3, normal: Vec3) -> SurfaceHit {
        SurfaceHit::new(point, Vec3::ZERO, normal, Vec2::ZERO)
    }

    #[test]
    fn the_term_is_the_mean_over_samples_of_the_point_light_term() {
        let p = phong(0.8, 0.5, 10.0);
        let inner = Color::new(0.9, 0.5, 0.2);
        let h = hit(Vec3::ZERO, Vec3::Y);
        let view = Vec3::new(0.3, -1.0, 0.2).normalize();
        let light = Light::Rect(
            RectLight::try_new(
                Vec3::new(-1.0, 3.0, -1.0),
                Vec3::X * 2.0,
                Vec3::Z * 2.0,
                Vec3::new(1.0, 0.9, 0.7),
                (4, 3),
            )
            .unwrap(),
        );
        // The samples with x < 0 are hidden.
        let mut rule = Rule {
            visible: |q: Vec3| q.x >= 0.0,
            asked: Vec::new(),
            key: 42,
        };
        let (d, s) = area_light_terms(&p, inner, &light, 0, &h, Vec3::Y, view, &mut rule);
        assert_eq!(rule.asked.len(), 12, "one shadow ray per sample");
        let (mut ed, mut es) = (Vec3::ZERO.as_dvec3(), Vec3::ZERO.as_dvec3());
        let mut visible = 0;
        for &q in &rule.asked {
            if q.x >= 0.0 {
                visible += 1;
                let (td, ts) = p.light_term(inner, light.color(), Vec3::Y, q.normalize(), view);
                ed += td.to_vec().as_dvec3();
                es += ts.to_vec().as_dvec3();
            }
        }
        assert!(visible > 0 && visible < 12, "{visible}");
        for (got, want) in [(d, ed / 12.0), (s, es / 12.0)] {
            assert!(
                (got.to_vec().as_dvec3() - want).abs().max_element() < 1e-6,
                "{got:?} {want}"
            );
        }
    }

    #[test]
    fn no_colour_above_what_the_same_total_light_gives() {
        // An unblocked area light of colour c gives at most what a point light of colour c
        // gives a point it faces squarely: kd * c * inner + ks * c (and never more than
        // 1), however many samples it has.
        let mut rng = Rng::seeded(12);
        for case in 0..2000 {
            let c = Vec3::new(rng.f32(), rng.f32(), rng.f32());
            let inner = Color::new(rng.f32(), rng.f32(), rng.f32());
            let p = phong(rng.f32() * 2.0, rng.f32() * 2.0, rng.f32() * 50.0);
            let n = rng.unit().as_vec3();
            let h = hit(Vec3::ZERO, n);
            let view = rng.unit().as_vec3();
            let at = (rng.unit() * rng.range(0.5, 50.0)).as_vec3();
            let samples = 1 + (rng.u64() % 8) as u32;
            let light = if case % 2 == 0 {
                Light::Sphere(
                    SphereLight::try_new(at, rng.range(0.01, 5.0) as f32, c, samples).unwrap(),
                )
            } else {
                Light::Rect(
                    RectLight::try_new(
                        at,
                        rng.unit().as_vec3(),
                        rng.unit().as_vec3(),
                        c,
                        (samples, 9 - samples),
                    )
                    .unwrap(),
                )
            };
            let mut all = Rule {
                visible: |_| true,
                asked: Vec::new(),
                key: rng.u64(),
            };
            let (d, s) = area_light_terms(&p, inner, &light, 0, &h, n, view, &mut all);
            let color = light.color().to_vec();
            let bound_d = (color * inner.to_vec() * p.diffuse).min(Vec3::ONE);
            let bound_s = (color * p.specular).min(Vec3::ONE);
            let slack = Vec3::splat(1e-6);
            assert!(
                d.to_vec().cmple(bound_d + slack).all(),
                "case {case}: {d:?} above {bound_d}"
            );
            assert!(
                s.to_vec().cmple(bound_s + slack).all(),
                "case {case}: {s:?} above {bound_s}"
            );
            assert!(all.asked.len() as u32 <= light.shadow_rays());
        }
    }
}
