//! The Phong shader: ambient plus diffuse and specular terms of every visible light
//! (contracts.md, "Phong").

use super::{Color, ShaderId};
use glam::Vec3;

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
    /// The contribution of one light that reaches the point: `(c_light * c_inner) * kd *
    /// max(0, N.L) + c_light * ks * max(0, R.L)^n`, with `R = reflect(D, N)` and `D` the
    /// viewing ray's direction. Each colour operation clamps, as the original's did.
    #[inline]
    #[must_use]
    pub fn light_term(
        &self,
        inner: Color,
        light: Color,
        n: Vec3,
        l: Vec3,
        view_dir: Vec3,
    ) -> (Color, Color) {
        let n_dot_l = n.dot(l).max(0.0);
        let diffuse = (light * inner).scale(self.diffuse).scale(n_dot_l);
        let r = view_dir.reflect(n);
        let r_dot_l = r.dot(l).max(0.0);
        let specular = light
            .scale(self.specular)
            .scale(r_dot_l.powf(self.shininess));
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
}

#[cfg(test)]
mod tests {
    use super::*;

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
