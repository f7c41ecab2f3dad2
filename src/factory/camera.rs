//! Building the camera and the image settings, with the checks the original left out.

use super::{Diagnostic, finite_vec, num, vec3};
use crate::error::ErrorKind;
use crate::geom::robust::EPS;
use crate::render::ImageSettings;
use crate::render::adaptive::{self, Adaptive};
use crate::render::camera::Camera;
use crate::render::image::Transfer;
use crate::render::sampler::SamplePattern;
use crate::scene::format::CameraDef;
use glam::{DVec3, Vec3};

/// A film size: finite and positive, any scale (only its ratio to the distance matters),
/// but a normal f32: below about 1.2e-38 f32 keeps only a few bits of it, and the field of
/// view comes out wrong.
fn positive(arg: &'static str, what: &str, x: f32) -> Result<f32, Diagnostic> {
    if x.is_finite() && x > 0.0 && !x.is_normal() {
        Err(Diagnostic::invalid(
            arg,
            format!(
                "{what} {} is too small for single precision: it keeps only a few of its \
                 bits (film sizes from {:e} work)",
                num(x),
                f32::MIN_POSITIVE
            ),
        )
        .with_label("too small; scale the film and the distance up together"))
    } else if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!(
                "{what} must be a finite number greater than 0, found {}",
                num(x)
            ),
        )
        .with_label("expected a positive number"))
    }
}

/// Refuses a film side whose ratio to the distance f32 cannot hold (a field of view of
/// 1e-38 or 1e38 radians and the like): the film is stored divided by the distance.
fn film_ratio(arg: &'static str, what: &str, x: f32, distance: f32) -> Result<(), Diagnostic> {
    let ratio = (f64::from(x) / f64::from(distance)) as f32;
    if ratio.is_normal() {
        Ok(())
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!(
                "{what} {} at distance {} gives a field of view single precision cannot \
                 represent (the ratio {:e} is outside {:e} .. {:e})",
                num(x),
                num(distance),
                f64::from(x) / f64::from(distance),
                f32::MIN_POSITIVE,
                f32::MAX
            ),
        )
        .with_label("out of range against the distance"))
    }
}

/// The camera, in the rendering space whose origin is `origin`.
///
/// The checks are scale-free, in f64: a camera a millionth or a trillion units across is
/// judged like one a unit across.
///
/// # Errors
/// Invalid argument, in this order: `position`, `look_at`, `up` not finite in f32;
/// `look_at` equal to `position`; `up` zero or within EPS (as an angle) of parallel to
/// the view direction; `distance`, `width`, `height` not finite or not positive; `width`
/// or `height` in a ratio to `distance` that f32 cannot hold.
pub fn camera(c: &CameraDef, origin: DVec3) -> Result<Camera, Diagnostic> {
    let (position, look_at, up) = (
        DVec3::from(c.position),
        DVec3::from(c.look_at),
        DVec3::from(c.up),
    );
    finite_vec("position", "camera position", position.as_vec3())?;
    finite_vec("look_at", "camera look_at", look_at.as_vec3())?;
    finite_vec("up", "camera up", up.as_vec3())?;
    let view = position - look_at;
    if view == DVec3::ZERO {
        return Err(Diagnostic::invalid(
            "look_at",
            format!(
                "camera look_at must differ from its position, found {} for both",
                vec3(look_at.as_vec3())
            ),
        )
        .with_label("the camera would look nowhere"));
    }
    let dir = view.normalize();
    let up_len = up.length();
    // The sine of the angle between up and the view direction.
    let sin = (-up).cross(dir).length() / up_len;
    // (NaN, from a zero up, is refused too.)
    let across = up_len > 0.0 && sin > f64::from(EPS);
    if !across {
        return Err(Diagnostic::invalid(
            "up",
            format!(
                "camera up must not be zero or parallel to the view direction {}, found {}",
                // `+ 0.0` prints -0.0 as 0.0.
                vec3((-dir).as_vec3() + Vec3::ZERO),
                vec3(up.as_vec3())
            ),
        )
        .with_label("expected a direction across the view")
        .with_help(
            "use an up such as (0, 1, 0) that is not along the line from position to look_at",
        ));
    }
    let distance = positive("distance", "camera distance", c.distance)?;
    let width = positive("width", "camera film width", c.width)?;
    let height = positive("height", "camera film height", c.height)?;
    film_ratio("width", "camera film width", width, distance)?;
    film_ratio("height", "camera film height", height, distance)?;
    Ok(Camera::new_f64(
        position - origin,
        look_at - origin,
        up,
        [distance, width, height].map(f64::from),
        c.handedness,
    ))
}

/// The largest image side ronray renders (the factory refuses larger ones rather than
/// failing to allocate).
pub const MAX_IMAGE_SIDE: u32 = 1 << 15;

/// The largest number of samples per axis (`s^2` rays per pixel).
pub const MAX_SAMPLES: u32 = 64;

/// The image settings.
///
/// # Errors
/// Invalid argument if `width`, `height` or `samples` is 0; unsupported if a side exceeds
/// [`MAX_IMAGE_SIDE`] or `samples` exceeds [`MAX_SAMPLES`].
pub fn image(
    width: u32,
    height: u32,
    samples: u32,
    pattern: SamplePattern,
    transfer: Transfer,
) -> Result<ImageSettings, Diagnostic> {
    for (arg, what, v) in [
        ("width", "image width", width),
        ("height", "image height", height),
    ] {
        if v == 0 {
            return Err(Diagnostic::invalid(
                arg,
                format!("{what} must be at least 1 pixel, found 0"),
            )
            .with_label("an image of zero size"));
        }
        if v > MAX_IMAGE_SIDE {
            return Err(Diagnostic::about(
                ErrorKind::Unsupported,
                arg,
                format!("{what} must be at most {MAX_IMAGE_SIDE} pixels, found {v}"),
            )
            .with_label(format!("larger than {MAX_IMAGE_SIDE}")));
        }
    }
    if samples == 0 {
        return Err(
            Diagnostic::invalid("samples", "samples per axis must be at least 1, found 0")
                .with_label("expected 1 or more")
                .with_help(
                    "samples: 1 casts one ray per pixel, samples: 2 (the reference) casts 2 x 2",
                ),
        );
    }
    if samples > MAX_SAMPLES {
        return Err(Diagnostic::about(
            ErrorKind::Unsupported,
            "samples",
            format!("samples per axis must be at most {MAX_SAMPLES}, found {samples}"),
        )
        .with_label(format!("more than {MAX_SAMPLES}"))
        .with_help(format!(
            "{MAX_SAMPLES} samples per axis already casts {} rays per pixel",
            MAX_SAMPLES * MAX_SAMPLES
        )));
    }
    Ok(ImageSettings {
        width,
        height,
        samples,
        pattern,
        transfer,
        adaptive: None,
    })
}

/// Adaptive supersampling over `samples x samples` starting cells (README, "What
/// accuracy costs in time").
///
/// # Errors
/// Invalid argument if the threshold is negative, above 1 or not a number, or the depth
/// is 0; unsupported if the depth exceeds [`adaptive::MAX_DEPTH`] or the finest grid
/// (`samples * 2^depth` per axis) exceeds [`MAX_SAMPLES`].
pub fn adaptive(samples: u32, threshold: f32, depth: u32) -> Result<Adaptive, Diagnostic> {
    if !(0.0..=1.0).contains(&threshold) {
        return Err(Diagnostic::invalid(
            "adaptive",
            format!("the adaptive threshold must be from 0 to 1, found {threshold}"),
        )
        .with_label("expected 0 to 1")
        .with_help(
            "channels are compared in colour units (0..1): 0 splits every cell, \
             0.3 is POV-Ray's default",
        ));
    }
    if depth == 0 {
        return Err(Diagnostic::invalid(
            "adaptive",
            "the adaptive depth must be at least 1, found 0",
        )
        .with_label("expected 1 to 4")
        .with_help("depth 0 never splits a cell: leave `adaptive` out for the plain grid"));
    }
    if depth > adaptive::MAX_DEPTH {
        return Err(Diagnostic::about(
            ErrorKind::Unsupported,
            "adaptive",
            format!(
                "the adaptive depth must be at most {}, found {depth}",
                adaptive::MAX_DEPTH
            ),
        )
        .with_label(format!("more than {}", adaptive::MAX_DEPTH)));
    }
    let finest = u64::from(samples) << depth;
    if finest > u64::from(MAX_SAMPLES) {
        return Err(Diagnostic::about(
            ErrorKind::Unsupported,
            "adaptive",
            format!(
                "samples {samples} split {depth} times makes {finest} samples per axis, \
                 more than {MAX_SAMPLES}"
            ),
        )
        .with_label(format!("finest grid over {MAX_SAMPLES} per axis"))
        .with_help("lower `samples` or the adaptive depth"));
    }
    Ok(Adaptive { threshold, depth })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::Handedness;
    use crate::scene::format::Vec3Def;

    fn demo() -> CameraDef {
        CameraDef {
            position: Vec3Def(0.0, 4.0, -10.0),
            look_at: Vec3Def(0.0, 0.0, 0.0),
            up: Vec3Def(0.0, 5.0, 0.0),
            distance: 3.0,
            width: 4.0,
            height: 3.0,
            handedness: Handedness::Left,
        }
    }

    fn cam(c: CameraDef) -> Result<Camera, Diagnostic> {
        camera(&c, DVec3::ZERO)
    }

    fn v(d: DVec3) -> Vec3Def {
        Vec3Def(d.x, d.y, d.z)
    }

    #[test]
    fn demo_camera_is_accepted() {
        assert!(cam(demo()).is_ok());
    }

    #[test]
    fn degenerate_cameras_are_refused() {
        assert_eq!(
            cam(CameraDef {
                look_at: Vec3Def(0.0, 4.0, -10.0),
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("look_at")
        );
        assert_eq!(
            cam(CameraDef {
                up: Vec3Def(0.0, 4.0, -10.0),
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("up")
        );
        assert_eq!(
            cam(CameraDef {
                up: v(DVec3::ZERO),
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("up")
        );
        assert_eq!(
            cam(CameraDef {
                distance: 0.0,
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("distance")
        );
        // Subnormal film sizes lose their bits: refused, not rendered with a wrong view.
        let tiny = cam(CameraDef {
            distance: 2e-45,
            width: 1.6e-45,
            height: 1.2e-45,
            ..demo()
        })
        .unwrap_err();
        assert_eq!(tiny.arg(), Some("distance"));
        assert!(
            tiny.message.contains("too small for single precision"),
            "{}",
            tiny.message
        );
        assert!(
            cam(CameraDef {
                distance: 2e-38,
                width: 1.6e-38,
                height: 1.2e-38,
                ..demo()
            })
            .is_ok()
        );
        assert_eq!(
            cam(CameraDef {
                width: f32::NAN,
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("width")
        );
        assert_eq!(
            cam(CameraDef {
                height: -3.0,
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("height")
        );
        assert_eq!(
            cam(CameraDef {
                position: Vec3Def(f64::INFINITY, 0.0, 0.0),
                ..demo()
            })
            .unwrap_err()
            .arg(),
            Some("position")
        );
    }

    /// Issue 10: the checks assume no scale. A camera a millionth and 1e30 the size of
    /// the demo's is accepted; an up along the view is refused at 1e30 with the real view
    /// direction (the f32 view vector's length overflowed there, and the message showed
    /// `(0.0, 0.0, 0.0)`).
    #[test]
    fn camera_checks_are_scale_free() {
        for s in [1e-9, 1e-6, 1.0, 1e18, 1e30] {
            let a = CameraDef {
                position: v(DVec3::from(demo().position) * s),
                look_at: v(DVec3::from(demo().look_at) * s),
                up: v(DVec3::from(demo().up) * s),
                distance: (3.0 * s) as f32,
                width: (4.0 * s) as f32,
                height: (3.0 * s) as f32,
                ..demo()
            };
            let c = cam(a).unwrap_or_else(|e| panic!("scale {s}: {}", e.message));
            let reference = cam(demo()).unwrap();
            let (r, d) = (c.ray(0.25, 0.75).dir, reference.ray(0.25, 0.75).dir);
            assert!(r.abs_diff_eq(d, 1e-6), "scale {s}: {r} vs {d}");
        }
        let e = cam(CameraDef {
            position: Vec3Def(0.0, 3e30, -8e30),
            look_at: Vec3Def(0.0, 1e30, 0.0),
            up: Vec3Def(0.0, 2e30, -8e30),
            ..demo()
        })
        .unwrap_err();
        assert_eq!(e.arg(), Some("up"));
        assert!(
            e.message
                .contains("view direction (0.0, -0.24253562, 0.9701425)"),
            "{}",
            e.message
        );
        // Positions 1e-6 apart are different positions.
        assert!(
            cam(CameraDef {
                look_at: v(DVec3::from(demo().position) + DVec3::new(0.0, 0.0, 8e-6)),
                ..demo()
            })
            .is_ok()
        );
    }

    #[test]
    fn adaptive_settings_are_checked() {
        assert_eq!(
            adaptive(1, 0.3, 2).unwrap(),
            Adaptive {
                threshold: 0.3,
                depth: 2
            }
        );
        assert!(adaptive(16, 0.0, 2).is_ok(), "64 per axis is the limit");
        for (samples, threshold, depth, kind, words) in [
            (
                1,
                -0.1,
                2,
                ErrorKind::InvalidArgument,
                "from 0 to 1, found -0.1",
            ),
            (
                1,
                1.5,
                2,
                ErrorKind::InvalidArgument,
                "from 0 to 1, found 1.5",
            ),
            (1, f32::NAN, 2, ErrorKind::InvalidArgument, "found NaN"),
            (1, 0.3, 0, ErrorKind::InvalidArgument, "at least 1, found 0"),
            (1, 0.3, 5, ErrorKind::Unsupported, "at most 4, found 5"),
            (17, 0.3, 2, ErrorKind::Unsupported, "68 samples per axis"),
        ] {
            let e = adaptive(samples, threshold, depth).unwrap_err();
            assert_eq!(
                (e.kind(), e.arg()),
                (Some(kind), Some("adaptive")),
                "{}",
                e.message
            );
            assert!(e.message.contains(words), "{}", e.message);
        }
    }

    #[test]
    fn zero_size_and_zero_samples_are_refused() {
        let img = |w, h, s| image(w, h, s, SamplePattern::Spec, Transfer::Linear);
        assert_eq!(img(0, 480, 2).unwrap_err().arg(), Some("width"));
        assert_eq!(img(640, 0, 2).unwrap_err().arg(), Some("height"));
        assert_eq!(img(640, 480, 0).unwrap_err().arg(), Some("samples"));
        assert_eq!(
            img(640, 480, 65).unwrap_err().kind(),
            Some(ErrorKind::Unsupported)
        );
        assert!(img(640, 480, 2).is_ok());
    }
}
