//! The Phong shader: ambient plus diffuse and specular terms of every visible light
//! (contracts.md, "Phong").

use super::{Color, ShaderId};
use crate::diagnostic::Diagnostic;
use crate::diagnostic::finite_non_negative;
use glam::Vec3;

/// What the scene gives a Phong shader (`None`: left out).
#[derive(Debug, Clone, Copy)]
pub struct PhongArgs {
    /// The inner shader, if given.
    pub inner: Option<ShaderId>,
    /// The ambient colour, if given.
    pub ambient: Option<Vec3>,
    /// kd.
    pub diffuse: f32,
    /// ks.
    pub specular: f32,
    /// n.
    pub shininess: f32,
    /// Light both sides of the surface.
    pub two_sided: bool,
}

/// A Phong shader.
///
/// # Errors
/// Invalid argument, in the order of contracts.md: the inner shader missing; the ambient
/// colour missing (or, the product's own check, not finite); diffuse, specular or shininess
/// NaN, infinite or negative, in that order. Zero is legal for all three.
/// Phong's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phong {
    /// The shader giving the surface colour `c_inner` of the diffuse term.
    pub inner: ShaderId,
    /// Added as it is (not multiplied by the inner colour).
    pub ambient: Color,
    /// The diffuse factor `kd >= 0`.
    pub diffuse: f32,
    /// The specular factor `ks >= 0`.
    pub specular: f32,
    /// The shininess `n >= 0` (`0^0 = 1`).
    pub shininess: f32,
    /// Flip the normal towards the viewer before lighting, so both sides of a surface are
    /// lit alike (the benchmark scenes' convention). Off by default, as in the original.
    pub two_sided: bool,
}

impl Phong {
    /// A Phong shader, checked in the spec's order: `inner`, `ambient` (present, then
    /// finite), then `diffuse`, `specular` and `shininess` (each a finite number >= 0).
    ///
    /// # Errors
    /// The first problem, about the argument at fault.
    pub fn try_new(args: PhongArgs) -> Result<Self, Diagnostic> {
        let inner = args.inner.ok_or_else(|| {
            Diagnostic::invalid(
                "inner",
                "Phong needs an inner shader, but `inner` is missing",
            )
        })?;
        let ambient = args.ambient.ok_or_else(|| {
            Diagnostic::invalid(
                "ambient",
                "Phong needs an ambient colour, but `ambient` is missing",
            )
        })?;
        let ambient = Color::try_new("ambient", "Phong ambient colour", ambient)?;
        let diffuse = finite_non_negative("diffuse", "Phong diffuse factor", args.diffuse)?;
        let specular = finite_non_negative("specular", "Phong specular factor", args.specular)?;
        let shininess = finite_non_negative("shininess", "Phong shininess", args.shininess)?;
        Ok(Self {
            inner,
            ambient,
            diffuse,
            specular,
            shininess,
            two_sided: args.two_sided,
        })
    }

    /// The contribution of one light that reaches the point: `(c_light * c_inner) * kd *
    /// max(0, N.L) + c_light * ks * max(0, R.L)^n`, with `R = reflect(D, N)` and `D` the
    /// viewing ray's direction. Each colour operation clamps, as the original's did.
    ///
    /// Always inlined: once per lit shading point, it was left out of line by the shader
    /// around it, and its colours went through memory both ways.
    #[inline(always)]
    #[must_use]
    pub fn light_term(
        &self,
        inner: Color,
        light: Color,
        n: Vec3,
        l: Vec3,
        view_dir: Vec3,
    ) -> (Color, Color) {
        self.light_term_with(&PhongLight::new(self, inner, light), n, l, view_dir)
    }

    /// [`Self::light_term`] with the factors that depend only on the shader and the light
    /// made beforehand ([`PhongLight`]): the same operations in the same order, so the
    /// same bits.
    #[inline(always)]
    #[must_use]
    pub fn light_term_with(
        &self,
        terms: &PhongLight,
        n: Vec3,
        l: Vec3,
        view_dir: Vec3,
    ) -> (Color, Color) {
        let n_dot_l = n.dot(l).max(0.0);
        let diffuse = terms.diffuse.scale(n_dot_l);
        if self.specular.to_bits() == 0 {
            // ks = +0: `light.scale(0)` is +0 in every channel (lights are finite), and
            // `+0 * x^n` is +0 or NaN, which clamps to 0: the term below is exactly black,
            // so its `powf` is skipped (the benchmark floors are ks = 0).
            return (diffuse, Color::BLACK);
        }
        let r = view_dir.reflect(n);
        let r_dot_l = r.dot(l).max(0.0);
        if r_dot_l == 0.0 && self.shininess > 0.0 {
            // `0^n` is zero for n > 0 (+0, or -0 at an odd integer n from -0, which adds
            // as +0 does): the term is black, so its `powf` is skipped (the light is
            // behind the mirror direction at about half the lit points).
            return (diffuse, Color::BLACK);
        }
        let specular = terms.specular.scale(r_dot_l.powf(self.shininess));
        (diffuse, specular)
    }

    /// The normal used for lighting: the geometric one, flipped towards the viewer when the
    /// shader is two-sided.
    #[inline]
    #[must_use]
    pub fn shading_normal(&self, n: Vec3, view_dir: Vec3) -> Vec3 {
        if self.two_sided && n.dot(view_dir) > 0.0 {
            -n
        } else {
            n
        }
    }

    /// The normal used for lighting a hit: its shading normal (the geometric one unless the
    /// mesh is smooth-shaded), flipped when the shader is two-sided and the viewer sees
    /// the back (told by the geometric normal, which the smooth one may cross at a
    /// silhouette).
    #[inline]
    #[must_use]
    pub fn lighting_normal<S: crate::geom::Shading>(
        &self,
        hit: &crate::geom::SurfaceHit<S>,
        view_dir: Vec3,
    ) -> Vec3 {
        let n = hit.shading_normal();
        if self.two_sided && hit.normal.dot(view_dir) > 0.0 {
            -n
        } else {
            n
        }
    }
}

/// The factors of a Phong shader's term for one light that do not depend on the shading
/// point: `(c_light * c_inner) * kd` and `c_light * ks`, each clamped as
/// [`Phong::light_term`] clamps them. Made once per scene for every Phong shader over a
/// single colour and every point light ([`super::PhongLights`]), and at each point for the
/// others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhongLight {
    /// `(c_light * c_inner) * kd`.
    pub diffuse: Color,
    /// `c_light * ks`.
    pub specular: Color,
}

impl PhongLight {
    /// The factors of shader `p` with inner colour `inner` for a light of colour `light`.
    #[inline(always)]
    #[must_use]
    pub fn new(p: &Phong, inner: Color, light: Color) -> Self {
        Self {
            diffuse: (light * inner).scale(p.diffuse),
            specular: light.scale(p.specular),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    /// The error's kind and the argument at fault.
    fn kind_and_arg<T: std::fmt::Debug>(r: Result<T, Diagnostic>) -> (ErrorKind, Option<String>) {
        let e = r.unwrap_err();
        (e.kind().expect("an error"), e.arg().map(str::to_owned))
    }

    fn args(inner: Option<ShaderId>) -> PhongArgs {
        PhongArgs {
            inner,
            ambient: Some(Vec3::splat(0.05)),
            diffuse: 0.4,
            specular: 1.0,
            shininess: 15.0,
            two_sided: false,
        }
    }

    #[test]
    fn phong_error_order_of_the_spec() {
        let a = ShaderId(0);
        let all_bad = PhongArgs {
            inner: None,
            ambient: None,
            diffuse: -1.0,
            specular: f32::NAN,
            shininess: f32::INFINITY,
            two_sided: false,
        };
        assert_eq!(
            kind_and_arg(Phong::try_new(all_bad)),
            (ErrorKind::InvalidArgument, Some("inner".to_owned()))
        );
        assert_eq!(
            kind_and_arg(Phong::try_new(PhongArgs {
                inner: Some(a),
                ..all_bad
            })),
            (ErrorKind::InvalidArgument, Some("ambient".to_owned()))
        );
        let with_ambient = PhongArgs {
            inner: Some(a),
            ambient: Some(Vec3::ZERO),
            ..all_bad
        };
        assert_eq!(
            kind_and_arg(Phong::try_new(with_ambient)),
            (ErrorKind::InvalidArgument, Some("diffuse".to_owned()))
        );
        assert_eq!(
            kind_and_arg(Phong::try_new(PhongArgs {
                diffuse: 0.0,
                ..with_ambient
            })),
            (ErrorKind::InvalidArgument, Some("specular".to_owned()))
        );
        assert_eq!(
            kind_and_arg(Phong::try_new(PhongArgs {
                diffuse: 0.0,
                specular: 0.0,
                ..with_ambient
            })),
            (ErrorKind::InvalidArgument, Some("shininess".to_owned()))
        );
        let bad_ambient = PhongArgs {
            ambient: Some(Vec3::new(0.0, f32::NAN, 0.0)),
            ..args(Some(a))
        };
        assert_eq!(
            kind_and_arg(Phong::try_new(bad_ambient)),
            (ErrorKind::InvalidArgument, Some("ambient".to_owned()))
        );
    }

    #[test]
    fn phong_accepts_zero_and_refuses_tiny_negatives() {
        let a = ShaderId(0);
        assert!(
            Phong::try_new(PhongArgs {
                diffuse: 0.0,
                specular: 0.0,
                shininess: 0.0,
                ..args(Some(a))
            })
            .is_ok()
        );
        assert!(
            Phong::try_new(PhongArgs {
                diffuse: -0.0,
                specular: 0.0,
                shininess: 0.0,
                ..args(Some(a))
            })
            .is_ok()
        );
        for x in [-1e-6, f32::NAN, f32::INFINITY] {
            assert_eq!(
                kind_and_arg(Phong::try_new(PhongArgs {
                    shininess: x,
                    ..args(Some(a))
                })),
                (ErrorKind::InvalidArgument, Some("shininess".to_owned()))
            );
        }
        assert!(
            Phong::try_new(PhongArgs {
                shininess: 1e-6,
                ..args(Some(a))
            })
            .is_ok()
        );
    }

    #[test]
    fn a_light_behind_the_mirror_direction_adds_exactly_nothing() {
        // The term the skipped `powf` would have given, computed in full.
        let full = |p: &Phong, light: Color, r_dot_l: f32| {
            light
                .scale(p.specular)
                .scale(r_dot_l.max(0.0).powf(p.shininess))
        };
        let (n, view) = (Vec3::Y, Vec3::new(0.6, -0.8, 0.0));
        for shininess in [1e-6, 0.5, 1.0, 3.0, 30.0, 1e6] {
            let p = Phong {
                inner: ShaderId(0),
                ambient: Color::BLACK,
                diffuse: 0.7,
                specular: 0.9,
                shininess,
                two_sided: false,
            };
            let light = Color::new(1.0, 0.5, 0.25);
            // R = (0.6, 0.8, 0): lights at R.L < 0 and at R.L = 0, exactly.
            let lights = [
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(-0.6, -0.8, 0.0),
                Vec3::new(0.8, -0.6, 0.0),
                Vec3::Z,
            ];
            for l in lights {
                let (d, s) = p.light_term(Color::WHITE, light, n, l, view);
                let r_dot_l = view.reflect(n).dot(l);
                assert!(r_dot_l <= 0.0, "{r_dot_l}");
                assert_eq!(s, Color::BLACK, "n = {shininess}, l = {l}");
                assert_eq!(full(&p, light, r_dot_l), Color::BLACK);
                // The sum the shader forms is the same bits with either term.
                let sum = |s: Color| Color::BLACK + (p.ambient + d + s);
                assert_eq!(
                    sum(s).to_vec().to_array().map(f32::to_bits),
                    sum(full(&p, light, r_dot_l))
                        .to_vec()
                        .to_array()
                        .map(f32::to_bits)
                );
            }
        }
    }

    #[test]
    fn zero_to_the_zero_is_one() {
        assert_eq!(0.0f32.powf(0.0), 1.0);
        let p = Phong {
            inner: ShaderId(0),
            ambient: Color::BLACK,
            diffuse: 0.0,
            specular: 1.0,
            shininess: 0.0,
            two_sided: false,
        };
        // The light lies exactly opposite the reflection direction: R.L = -1, max(0, .) = 0.
        let (_, s) = p.light_term(
            Color::BLACK,
            Color::WHITE,
            Vec3::NEG_Z,
            Vec3::NEG_Z,
            Vec3::NEG_Z,
        );
        assert_eq!(s, Color::WHITE);
    }
}
