//! The perspective camera of the original (contracts.md, "Camera").

use crate::geom::Ray;
use glam::{DVec3, Vec3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which way the image's x axis runs relative to the world.
///
/// The original uses a left-handed world (x right, y up, z into the screen). Scenes
/// written for right-handed renderers (the peer benchmark's) set `Right`, which mirrors the
/// film's horizontal axis so the picture is not flipped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(description = "The handedness of the world coordinates.")]
pub enum Handedness {
    /// x right, y up, z away from the viewer (the original's).
    #[default]
    Left,
    /// x right, y up, z towards the viewer.
    Right,
}

/// Where the renderer's coordinates have their origin (pbrt-v4's
/// `RenderingCoordinateSystem`).
///
/// ronray traces in f32. Far from the origin the spacing of f32 values grows (0.5 at 8e6),
/// and a scene there loses its shape however fine its numbers were written. With
/// [`RenderingSpace::Camera`] (the default) every position of the scene is translated, in
/// f64 as it is read and before it becomes f32, so that the camera sits at the origin:
/// what the camera sees is near it, where f32 is finest, and a scene 1e7 from the origin
/// renders as it does at the origin. [`RenderingSpace::World`] keeps the scene's own
/// coordinates (to measure what the translation buys, and to test the f32 methods far
/// from the origin).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RenderingSpace {
    /// The scene translated so that the camera is at the origin (axes kept).
    #[default]
    #[value(help = "The scene moved so that the camera is at the origin")]
    Camera,
    /// The scene's own coordinates.
    #[value(help = "The scene's own coordinates")]
    World,
}

/// A pinhole camera with a film of `width` x `height` at `distance` in front of it.
///
/// Rays are generated in the camera's frame: a ray's direction is the film offset
/// `corner + across x + down y`, stored divided by `distance` (so it does not depend on the
/// scene's scale), and never computed as `film point - position` in world space, where
/// the film's offsets are lost to rounding when the camera is far from the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    position: Vec3,
    corner: Vec3,
    across: Vec3,
    down: Vec3,
}

/// `v` normalised as the original does it, in f32, when its f32 squared length is a normal
/// number; else in f64 (no overflow, no underflow) and rounded.
fn finite_unit(v: DVec3) -> Vec3 {
    let v32 = v.as_vec3();
    let len2 = v32.length_squared();
    if len2.is_normal() && len2.is_finite() {
        v32.normalize()
    } else {
        v.normalize().as_vec3()
    }
}

impl Camera {
    /// The camera at `position` looking at `look_at` (in f32; see [`Camera::new_f64`]).
    #[must_use]
    pub fn new(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        distance: f32,
        width: f32,
        height: f32,
        handedness: Handedness,
    ) -> Self {
        Self::new_f64(
            position.as_dvec3(),
            look_at.as_dvec3(),
            up.as_dvec3(),
            [distance, width, height].map(f64::from),
            handedness,
        )
    }

    /// The camera at `position` looking at `look_at`, the view vector taken in f64.
    ///
    /// `w = normalize(position - look_at)`, `u = normalize((-up) x w)`, `v = w x u`, in f32
    /// as the original computes them; the film corner is `-u*width/2 - v*height/2 -
    /// w*distance` from the eye and the film spans `u*width` across and `v*height` down.
    /// `film` is `[distance, width, height]`, scaled by the power of two that brings the
    /// distance into `[1, 2)`: an exact scaling, so the directions are bit for bit the
    /// original's formula at the eye, while no film size under- or overflows f32. The
    /// factory has checked that the vectors are finite, `position != look_at`, `up` is not
    /// parallel to the view direction, and the sizes are positive.
    #[must_use]
    pub fn new_f64(
        position: DVec3,
        look_at: DVec3,
        up: DVec3,
        film: [f64; 3],
        handedness: Handedness,
    ) -> Self {
        let [distance, width, height] = film;
        // The view direction in f64 first: `position - look_at` overflows f32 beyond 1.7e38
        // and its squared length beyond 1.8e19.
        let w = finite_unit(position - look_at);
        // `up` as given when f32 holds its cross product with `w` (the original's
        // arithmetic), else normalised first.
        let up = {
            let up32 = up.as_vec3();
            let side = up32.cross(w).length_squared();
            if side.is_normal() && side.is_finite() {
                up32
            } else {
                finite_unit(up)
            }
        };
        let mut u = (-up).cross(w).normalize();
        if handedness == Handedness::Right {
            u = -u;
        }
        let v = match handedness {
            Handedness::Left => w.cross(u),
            Handedness::Right => u.cross(w),
        };
        let k = 2f64.powi(-(distance.log2().floor() as i32));
        let [distance, width, height] = [distance * k, width * k, height * k].map(|x| x as f32);
        let corner = -u * (width / 2.0) - v * (height / 2.0) - w * distance;
        Self {
            position: position.as_vec3(),
            corner,
            across: u * width,
            down: v * height,
        }
    }

    /// Where rays start.
    #[must_use]
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// The ray through the normalised film point `(x, y)` in `[0, 1]^2`, `y = 0` the top row.
    #[inline]
    #[must_use]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        self.ray_through(self.film_column(x), self.film_row(y))
    }

    /// The part of the film offset of [`Camera::ray`] that depends on `x` alone:
    /// `corner + across * x`, the first sum of the offset's left-to-right evaluation, so
    /// it can be computed once per column.
    #[inline]
    #[must_use]
    pub fn film_column(&self, x: f32) -> Vec3 {
        self.corner + self.across * x
    }

    /// The part of the film offset of [`Camera::ray`] that depends on `y` alone:
    /// `down * y`, computed once per row.
    #[inline]
    #[must_use]
    pub fn film_row(&self, y: f32) -> Vec3 {
        self.down * y
    }

    /// The ray through the film offset `column + row` ([`Camera::film_column`] of x,
    /// [`Camera::film_row`] of y): exactly [`Camera::ray`]`(x, y)`, bit for bit, since
    /// the offset is summed in the same order.
    #[inline]
    #[must_use]
    pub fn ray_through(&self, column: Vec3, row: Vec3) -> Ray {
        Ray::new(self.position, (column + row).normalize())
    }

    /// The ray through `(x, y)` as ronray generated it before issue 10: the film point in
    /// world coordinates (`position + offset`) minus the position, which loses the film's
    /// offsets to rounding far from the origin. Kept only to measure what the
    /// camera-relative generation costs (`tests/numerics_cost.rs`); never used to render.
    #[doc(hidden)]
    #[inline]
    #[must_use]
    pub fn ray_via_world_film_point(&self, x: f32, y: f32) -> Ray {
        let target = self.position + self.corner + self.across * x + self.down * y;
        Ray::new(self.position, (target - self.position).normalize())
    }

    /// The film's frame `(corner, across, down)`: a camera ray through `(x, y)` points
    /// along `corner + across * x + down * y` (for [`super::cull`], which maps boxes onto
    /// the film).
    #[must_use]
    pub fn film_frame(&self) -> (Vec3, Vec3, Vec3) {
        (self.corner, self.across, self.down)
    }

    /// The unit direction the camera looks along (towards the film centre).
    #[must_use]
    pub fn forward(&self) -> Vec3 {
        (self.corner + self.across * 0.5 + self.down * 0.5).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> Camera {
        Camera::new(
            Vec3::new(0.0, 4.0, -10.0),
            Vec3::ZERO,
            Vec3::new(0.0, 5.0, 0.0),
            3.0,
            4.0,
            3.0,
            Handedness::Left,
        )
    }

    #[test]
    fn spec_example_rays() {
        let c = demo();
        let r = c.ray(0.5, 0.5);
        assert!(
            r.dir.abs_diff_eq(Vec3::new(0.0, -0.371391, 0.928477), 1e-6),
            "{}",
            r.dir
        );
        let r = c.ray(0.0, 0.0);
        assert!(
            r.dir
                .abs_diff_eq(Vec3::new(-0.512148, 0.071328, 0.855931), 1e-6),
            "{}",
            r.dir
        );
        assert_eq!(r.origin, Vec3::new(0.0, 4.0, -10.0));
    }

    /// The film offset as `ray` computed it before it was split into column and row
    /// parts: the reference the split must match bit for bit.
    fn unsplit(c: &Camera, x: f32, y: f32) -> Ray {
        let offset = c.corner + c.across * x + c.down * y;
        Ray::new(c.position, offset.normalize())
    }

    #[test]
    fn split_rays_are_the_unsplit_formula_bit_for_bit() {
        let cams = [
            demo(),
            Camera::new(
                Vec3::new(3.0, 8.0, 24.0),
                Vec3::new(0.0, 4.3, 0.0),
                Vec3::Y,
                1.0,
                0.840_796_77,
                0.630_597_6,
                Handedness::Right,
            ),
            Camera::new(
                Vec3::new(1e7, -3e6, 2.5e6),
                Vec3::new(1e7 + 1.0, -3e6 + 0.3, 2.5e6 - 7.0),
                Vec3::new(0.1, 1.0, -0.2),
                1e-3,
                7e-4,
                3e-3,
                Handedness::Left,
            ),
        ];
        // Pixel centres and corners of odd-sized images, and points past the film.
        let mut points = Vec::new();
        for (w, h) in [(1u32, 1u32), (7, 5), (1023, 769)] {
            for px in (0..w).step_by(1 + w as usize / 97) {
                for py in (0..h).step_by(1 + h as usize / 89) {
                    points.push(((px as f32 + 0.5) / w as f32, (py as f32 + 0.5) / h as f32));
                    points.push(((px as f32 - 0.5) / w as f32, py as f32 / h as f32));
                }
            }
        }
        points.extend([(-1.0, 2.0), (1.5, -0.25), (0.0, 1.0), (1.0, 0.0)]);
        for c in &cams {
            for &(x, y) in &points {
                let (a, b) = (c.ray(x, y), unsplit(c, x, y));
                assert_eq!(
                    a.origin.to_array().map(f32::to_bits),
                    b.origin.to_array().map(f32::to_bits)
                );
                assert_eq!(
                    a.dir.to_array().map(f32::to_bits),
                    b.dir.to_array().map(f32::to_bits),
                    "at ({x}, {y})"
                );
                let parts = c.ray_through(c.film_column(x), c.film_row(y));
                assert_eq!(
                    parts.dir.to_array().map(f32::to_bits),
                    b.dir.to_array().map(f32::to_bits)
                );
            }
        }
    }

    #[test]
    fn right_handed_mirrors_only_the_horizontal_axis() {
        let l = demo();
        let r = Camera::new(
            Vec3::new(0.0, 4.0, -10.0),
            Vec3::ZERO,
            Vec3::new(0.0, 5.0, 0.0),
            3.0,
            4.0,
            3.0,
            Handedness::Right,
        );
        let (a, b) = (l.ray(0.0, 0.0).dir, r.ray(0.0, 0.0).dir);
        assert!((a.x + b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6 && (a.z - b.z).abs() < 1e-6);
    }
}
