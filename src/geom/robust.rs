//! Every epsilon of the renderer lives here: the spec's `EPS`, floating-point error bounds
//! and the offsetting of rays that leave a surface.
//!
//! The original moved triangle hit points 1e-4 along the normal before casting shadow rays.
//! A fixed offset fails at scales far from 1 (acne on big scenes, light leaks on tiny ones),
//! so ronray follows pbrt-v4 ("Managing Rounding Error"): each shape returns a conservative
//! bound on the rounding error of its hit point, and [`offset_ray_origin`] pushes a new ray's
//! origin just past that bound along the geometric normal, rounding away from the surface.

use glam::Vec3;

/// The spec's tolerance for comparisons with zero (contracts.md, "Numbers").
pub const EPS: f32 = 1e-5;

/// Whether `x` is zero within [`EPS`]: `-EPS <= x <= EPS` (false for NaN).
#[inline]
#[must_use]
pub fn is_zero(x: f32) -> bool {
    (-EPS..=EPS).contains(&x)
}

/// `v` normalised, or zero for a zero or non-finite `v`, also when its squared length
/// overflows or underflows f32 (vectors longer than about 1.8e19 or shorter than 1e-19,
/// which huge and tiny scenes produce): then it is scaled by its largest component first.
/// In the normal range the result is bit for bit `v.normalize_or_zero()`.
#[inline]
#[must_use]
pub fn unit_or_zero(v: Vec3) -> Vec3 {
    let len2 = v.length_squared();
    if len2.is_normal() && len2.is_finite() {
        return v * len2.sqrt().recip();
    }
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        (v / m).normalize_or_zero()
    } else {
        Vec3::ZERO
    }
}

/// The length of `v`, without the overflow (or underflow) of its squared length in f32.
#[inline]
#[must_use]
pub fn length(v: Vec3) -> f32 {
    let len2 = v.length_squared();
    if len2.is_normal() && len2.is_finite() {
        len2.sqrt()
    } else {
        v.as_dvec3().length() as f32
    }
}

/// Half the distance from 1.0 to the next float: the unit roundoff of f32.
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// pbrt's `gamma(n) = n u / (1 - n u)`: a bound on the relative error of `n` rounded
/// operations.
#[inline]
#[must_use]
pub const fn gamma(n: i32) -> f32 {
    let nu = n as f32 * MACHINE_EPSILON;
    nu / (1.0 - nu)
}

/// The smallest float greater than `x` (infinity stays, NaN stays NaN).
#[inline]
#[must_use]
pub fn next_float_up(x: f32) -> f32 {
    if x.is_infinite() && x > 0.0 || x.is_nan() {
        return x;
    }
    let x = if x == -0.0 { 0.0 } else { x };
    let bits = x.to_bits();
    let bits = if x >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The largest float less than `x` (negative infinity stays, NaN stays NaN).
#[inline]
#[must_use]
pub fn next_float_down(x: f32) -> f32 {
    if x.is_infinite() && x < 0.0 || x.is_nan() {
        return x;
    }
    let x = if x == 0.0 { -0.0 } else { x };
    let bits = x.to_bits();
    let bits = if x > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// The origin for a ray leaving the surface point `p` (with per-axis rounding error bound
/// `p_error` and geometric normal `n`) in direction `w`.
///
/// The point is moved along `n` (flipped to the side `w` leaves from) by the projection of
/// the error box onto the normal, then each coordinate is rounded one float further away, so
/// the new origin is guaranteed to lie on the side of the surface the ray travels into
/// (pbrt-v4 `OffsetRayOrigin`).
///
/// Always inlined: called out of line, its vector arguments went through memory, and
/// reading them back as pairs stalled on the caller's single-float stores (13 % of
/// spheres-planes' samples in `perf`, for 6 % of its instructions).
#[inline(always)]
#[must_use]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_error);
    let mut offset = n * d;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let po = p + offset;
    let round = |po: f32, off: f32| {
        if off > 0.0 {
            next_float_up(po)
        } else if off < 0.0 {
            next_float_down(po)
        } else {
            po
        }
    };
    Vec3::new(
        round(po.x, offset.x),
        round(po.y, offset.y),
        round(po.z, offset.z),
    )
}

/// Whether `u x v` is negligible against `|u| |v|`: the angle between them is zero within
/// EPS (scale-free, so tiny and huge geometry is judged alike), or an edge has no length.
pub(crate) fn nearly_parallel(u: Vec3, v: Vec3) -> bool {
    // In f64: the f32 cross product and lengths overflow beyond about 1e19 and underflow
    // below 1e-19, which would refuse well-shaped huge or tiny triangles as collinear.
    let (u, v) = (u.as_dvec3(), v.as_dvec3());
    let (lu, lv) = (u.length(), v.length());
    if !(lu.is_normal() && lv.is_normal()) {
        return true;
    }
    let sin = u.cross(v).length() / (lu * lv);
    sin.is_nan() || sin <= f64::from(EPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_zero_follows_the_spec_bounds() {
        assert!(is_zero(0.0));
        assert!(is_zero(-0.0));
        assert!(is_zero(1e-6));
        assert!(is_zero(-1e-6));
        assert!(is_zero(EPS));
        assert!(is_zero(-EPS));
        assert!(!is_zero(2e-5));
        assert!(!is_zero(f32::NAN));
        assert!(!is_zero(f32::INFINITY));
    }

    #[test]
    fn next_float_steps_one_ulp() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert!(next_float_down(1.0) < 1.0);
        assert_eq!(next_float_up(0.0), f32::from_bits(1));
        assert_eq!(next_float_up(-0.0), f32::from_bits(1));
        assert_eq!(next_float_down(0.0), -f32::from_bits(1));
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
        assert_eq!(next_float_down(f32::NEG_INFINITY), f32::NEG_INFINITY);
        assert!(next_float_up(f32::NAN).is_nan());
        assert_eq!(next_float_up(-1.0), -1.0 + f32::EPSILON / 2.0);
    }

    #[test]
    fn gamma_bounds_grow_with_n() {
        assert!(gamma(1) > MACHINE_EPSILON);
        assert!(gamma(7) > gamma(5));
        assert!(gamma(7) < 1e-6);
    }

    #[test]
    fn offset_moves_to_the_side_of_the_direction() {
        let p = Vec3::new(1e5, 0.0, 0.0);
        let err = Vec3::splat(gamma(7) * 1e5);
        let n = Vec3::Y;
        let up = offset_ray_origin(p, err, n, Vec3::Y);
        let down = offset_ray_origin(p, err, n, Vec3::NEG_Y);
        assert!(up.y > 0.0);
        assert!(down.y < 0.0);
        assert_eq!(up.x, p.x);
    }
}
