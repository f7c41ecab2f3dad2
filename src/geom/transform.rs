//! Placement transforms (README, "Transforms"): scale per axis, rotation about an axis by
//! degrees and translation, composed in f64 in the order the scene lists them.
//!
//! Each step is checked where it is made, in list order: a scale component that is zero or
//! not finite, a zero or non-finite rotation axis, a non-finite angle or translation is an
//! error at that step (`transform[k]`, or its `axis` / `degrees`). The composition stays in
//! f64; only the final placement (corner, centre or instance matrix) is rounded to f32, in
//! the rendering space, so a transformed object far from the scene's origin keeps the
//! precision an untransformed one has.

use crate::diagnostic::Diagnostic;
use crate::error::ErrorKind;
use crate::scene::ScenePath;
use glam::{DAffine3, DMat3, DVec3};

/// One step of a transform, as the scene gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Scale per axis about the origin.
    Scale(DVec3),
    /// Rotation by `degrees` about `axis` (right-hand rule).
    Rotate {
        /// The axis, any length but zero.
        axis: DVec3,
        /// The angle in degrees.
        degrees: f64,
    },
    /// Translation.
    Translate(DVec3),
}

/// An affine transform in f64: `p -> matrix * p + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform(pub DAffine3);

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

fn show(v: DVec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

/// An error at `transform[k]` (and `field` inside it, if any).
fn step_error(kind: ErrorKind, k: usize, field: Option<&str>, message: String) -> Diagnostic {
    let mut path = ScenePath::root().field("transform").index(k);
    if let Some(f) = field {
        path = path.field(f);
    }
    Diagnostic::error(kind, message).at_path(&path)
}

impl Transform {
    /// The transform that changes nothing.
    pub const IDENTITY: Transform = Transform(DAffine3::IDENTITY);

    /// The transform of `steps`, the first applied first.
    ///
    /// # Errors
    /// Invalid argument at the first bad step: a scale component zero or not finite, a
    /// rotation axis zero or not finite, an angle or translation not finite; or, at
    /// `transform`, a composition whose numbers overflow.
    pub fn try_from_steps(steps: &[Step]) -> Result<Transform, Diagnostic> {
        let mut m = DAffine3::IDENTITY;
        for (k, step) in steps.iter().enumerate() {
            let this = match *step {
                Step::Scale(s) => {
                    if !s.is_finite() || s.cmpeq(DVec3::ZERO).any() {
                        return Err(step_error(
                            ErrorKind::InvalidArgument,
                            k,
                            None,
                            format!(
                                "scale components must be finite and non-zero, found {}",
                                show(s)
                            ),
                        )
                        .with_label("expected three finite, non-zero numbers")
                        .with_help(
                            "a zero component flattens the object; 1 keeps an axis as it is",
                        ));
                    }
                    DAffine3::from_scale(s)
                }
                Step::Rotate { axis, degrees } => {
                    if !axis.is_finite() {
                        return Err(step_error(
                            ErrorKind::InvalidArgument,
                            k,
                            Some("axis"),
                            format!(
                                "rotation axis must have finite components, found {}",
                                show(axis)
                            ),
                        )
                        .with_label("expected three finite numbers"));
                    }
                    let Some(unit) = axis.try_normalize() else {
                        return Err(step_error(
                            ErrorKind::InvalidArgument,
                            k,
                            Some("axis"),
                            format!("rotation axis must not be zero, found {}", show(axis)),
                        )
                        .with_label("a zero axis has no direction")
                        .with_help("give the axis to turn about, such as (0, 1, 0) for y"));
                    };
                    if !degrees.is_finite() {
                        return Err(step_error(
                            ErrorKind::InvalidArgument,
                            k,
                            Some("degrees"),
                            format!(
                                "rotation angle must be a finite number of degrees, found {degrees}"
                            ),
                        )
                        .with_label("expected a finite number"));
                    }
                    rotation(unit, degrees)
                }
                Step::Translate(t) => {
                    if !t.is_finite() {
                        return Err(step_error(
                            ErrorKind::InvalidArgument,
                            k,
                            None,
                            format!("translation must have finite components, found {}", show(t)),
                        )
                        .with_label("expected three finite numbers"));
                    }
                    DAffine3::from_translation(t)
                }
            };
            m = this * m;
            if !m.is_finite() {
                return Err(Diagnostic::invalid(
                    "transform",
                    format!(
                        "the transform overflows at step {}: its numbers are not finite",
                        k + 1
                    ),
                )
                .with_label("not finite"));
            }
        }
        Ok(Transform(m))
    }

    /// Whether the transform is exactly the identity.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.0 == DAffine3::IDENTITY
    }

    /// `self` after `first`: `p -> self(first(p))`.
    #[must_use]
    pub fn after(&self, first: &Transform) -> Transform {
        Transform(self.0 * first.0)
    }

    /// A translation.
    #[must_use]
    pub fn translation(t: DVec3) -> Transform {
        Transform(DAffine3::from_translation(t))
    }

    /// A uniform scale about the origin.
    #[must_use]
    pub fn uniform_scale(s: f64) -> Transform {
        Transform(DAffine3::from_scale(DVec3::splat(s)))
    }

    /// The image of point `p`.
    #[inline]
    #[must_use]
    pub fn point(&self, p: DVec3) -> DVec3 {
        self.0.transform_point3(p)
    }

    /// The linear part.
    #[must_use]
    pub fn matrix(&self) -> DMat3 {
        self.0.matrix3
    }

    /// The translation part.
    #[must_use]
    pub fn offset(&self) -> DVec3 {
        self.0.translation
    }
}

/// The rotation by `degrees` about the unit vector `axis` (Rodrigues' formula). Multiples of
/// 90 degrees are exact: their sine and cosine are taken as 0 and +-1, so a quarter turn
/// moves a grid point to a grid point.
fn rotation(axis: DVec3, degrees: f64) -> DAffine3 {
    let turns = degrees.rem_euclid(360.0);
    let (sin, cos) = if turns == 0.0 {
        (0.0, 1.0)
    } else if turns == 90.0 {
        (1.0, 0.0)
    } else if turns == 180.0 {
        (0.0, -1.0)
    } else if turns == 270.0 {
        (-1.0, 0.0)
    } else {
        turns.to_radians().sin_cos()
    };
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let c1 = 1.0 - cos;
    // Columns of R v = v cos + (axis x v) sin + axis (axis . v)(1 - cos).
    let m = DMat3::from_cols(
        DVec3::new(cos + x * x * c1, y * x * c1 + z * sin, z * x * c1 - y * sin),
        DVec3::new(x * y * c1 - z * sin, cos + y * y * c1, z * y * c1 + x * sin),
        DVec3::new(x * z * c1 + y * sin, y * z * c1 - x * sin, cos + z * z * c1),
    );
    DAffine3::from_mat3(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_apply_in_list_order() {
        let t = Transform::try_from_steps(&[
            Step::Scale(DVec3::new(2.0, 1.0, 1.0)),
            Step::Rotate {
                axis: DVec3::Z,
                degrees: 90.0,
            },
            Step::Translate(DVec3::new(0.0, 0.0, 5.0)),
        ])
        .unwrap();
        // (1, 0, 0) -> (2, 0, 0) -> (0, 2, 0) -> (0, 2, 5).
        assert_eq!(t.point(DVec3::X), DVec3::new(0.0, 2.0, 5.0));
    }

    #[test]
    fn rotation_follows_the_right_hand_rule() {
        let about = |axis: DVec3, v: DVec3| {
            Transform::try_from_steps(&[Step::Rotate {
                axis,
                degrees: 90.0,
            }])
            .unwrap()
            .point(v)
        };
        assert_eq!(about(DVec3::Z, DVec3::X), DVec3::Y);
        assert_eq!(about(DVec3::X, DVec3::Y), DVec3::Z);
        assert_eq!(about(DVec3::Y, DVec3::Z), DVec3::X);
        // Any length of axis, any angle: 30 degrees about (0, 2, 0).
        let r = Transform::try_from_steps(&[Step::Rotate {
            axis: DVec3::new(0.0, 2.0, 0.0),
            degrees: 30.0,
        }])
        .unwrap();
        let (s, c) = 30f64.to_radians().sin_cos();
        assert!((r.point(DVec3::Z) - DVec3::new(s, 0.0, c)).length() < 1e-15);
        assert!(
            Transform::try_from_steps(&[Step::Rotate {
                axis: DVec3::X,
                degrees: -720.0
            }])
            .unwrap()
            .is_identity()
        );
    }

    #[test]
    fn bad_steps_name_their_place() {
        let err = |steps: &[Step]| {
            let e = Transform::try_from_steps(steps).unwrap_err();
            (e.path.to_string(), e.message)
        };
        let ok = Step::Translate(DVec3::ONE);
        assert_eq!(
            err(&[ok, Step::Scale(DVec3::new(1.0, 0.0, 1.0))]).0,
            "transform[1]"
        );
        assert_eq!(
            err(&[Step::Scale(DVec3::new(1.0, f64::NAN, 1.0))]).0,
            "transform[0]"
        );
        let (path, message) = err(&[Step::Rotate {
            axis: DVec3::ZERO,
            degrees: 10.0,
        }]);
        assert_eq!(path, "transform[0].axis");
        assert!(message.contains("must not be zero"), "{message}");
        assert_eq!(
            err(&[Step::Rotate {
                axis: DVec3::Y,
                degrees: f64::INFINITY
            }])
            .0,
            "transform[0].degrees"
        );
        assert_eq!(
            err(&[ok, ok, Step::Translate(DVec3::new(0.0, f64::INFINITY, 0.0))]).0,
            "transform[2]"
        );
        assert_eq!(
            err(&[
                Step::Scale(DVec3::splat(1e300)),
                Step::Scale(DVec3::splat(1e300))
            ])
            .0,
            "transform"
        );
    }
}
