//! The effects a tracer is compiled for: the effect plan's choice of kernel
//! ([`crate::scene::plan::TracerEffects`]), made a type.
//!
//! The tracer is generic over [`Effects`] as it is over the numerics [`Kernel`]: an effect
//! its type leaves out is not in its code at all, so a scene that does not call for it pays
//! no branch, no field and no bookkeeping for it.
//!
//! | effect left out | what the tracer has none of |
//! |---|---|
//! | `SECONDARY` (mirrors, glass) | generations, the medium a ray is inside, reflection and refraction rays |
//! | `AREA_LIGHTS` | the area-light sample loop and its sample keys; shadow rays go to point lights only |
//! | `Shading = Flat` (no smooth-shaded mesh) | shading normals and shadow lifts in hit records ([`Flat`] is zero-sized), their checks at every shadow ray |
//!
//! [`with_tracer!`](crate::with_tracer) picks the type from the plan at run time. The
//! robust kernel (every render but the cost sweep's) has a tracer for each of the eight
//! combinations; the naive kernels, which exist to measure what accuracy costs on the
//! original's scenes, have two: none of these effects, or all of them.

use crate::geom::numerics::Kernel;
use crate::geom::{Flat, Shading, Smooth};
use crate::scene::plan::TracerEffects;

/// What a tracer's code handles.
pub trait Effects: Copy + Default + Send + Sync + 'static {
    /// Reflection and refraction rays.
    const SECONDARY: bool;
    /// Area lights.
    const AREA_LIGHTS: bool;
    /// What hit records hold: [`Smooth`] for smooth-shaded meshes, else [`Flat`].
    type Shading: Shading;

    /// The plan's flags of this type.
    #[must_use]
    fn flags() -> TracerEffects {
        TracerEffects {
            secondary: Self::SECONDARY,
            area_lights: Self::AREA_LIGHTS,
            smooth: Self::Shading::SMOOTH,
        }
    }

    /// Whether this tracer can render a scene whose plan calls for `needed`: it has every
    /// effect the plan names.
    #[must_use]
    fn covers(needed: TracerEffects) -> bool {
        let have = Self::flags();
        (have.secondary || !needed.secondary)
            && (have.area_lights || !needed.area_lights)
            && (have.smooth || !needed.smooth)
    }
}

/// The effects of a tracer: secondary rays, area lights, smooth shading, each on or off.
#[derive(Debug, Clone, Copy, Default)]
pub struct Fx<const SECONDARY: bool, const AREA_LIGHTS: bool, const SMOOTH: bool>;

impl<const SECONDARY: bool, const AREA_LIGHTS: bool> Effects for Fx<SECONDARY, AREA_LIGHTS, false> {
    const SECONDARY: bool = SECONDARY;
    const AREA_LIGHTS: bool = AREA_LIGHTS;
    type Shading = Flat;
}

impl<const SECONDARY: bool, const AREA_LIGHTS: bool> Effects for Fx<SECONDARY, AREA_LIGHTS, true> {
    const SECONDARY: bool = SECONDARY;
    const AREA_LIGHTS: bool = AREA_LIGHTS;
    type Shading = Smooth;
}

/// The kernel a tracer of kernel `K` and effects `E` hands the accelerator: `K`'s
/// numerics, as a type of its own. Each tracer so gets its own copy of
/// [`crate::accel::Accel::intersect`] and [`crate::accel::Accel::occluded`], called from
/// one place and inlined there, as when there was one tracer per kernel; shared by all
/// eight, the traversal stayed out of line and every ray paid for the call.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlannedKernel<K: Kernel, E: Effects>(std::marker::PhantomData<(K, E)>);

impl<K: Kernel, E: Effects> Kernel for PlannedKernel<K, E> {
    const NUMERICS: crate::geom::numerics::Numerics = K::NUMERICS;
}

/// The original's effects only: point lights, flat shading, no secondary rays.
pub type Original = Fx<false, false, false>;

/// Every effect: the tracer that renders any scene.
pub type All = Fx<true, true, true>;

/// Whether kernel `K` has a tracer for each combination of effects (the robust one), or
/// only [`Original`] and [`All`].
#[must_use]
pub fn has_every_combination<K: Kernel>() -> bool {
    K::NUMERICS == crate::geom::numerics::Numerics::ROBUST
}

/// Runs `$body` with `$k` the kernel of `$numerics` and `$e` the [`Effects`] type the
/// plan's flags `$needed` ([`TracerEffects`]) call for: exactly those with the robust
/// kernel, [`Original`] or [`All`] with the others.
#[macro_export]
macro_rules! with_tracer {
    ($numerics:expr, $needed:expr, $k:ident, $e:ident => $body:expr) => {{
        use $crate::render::effects as __fx;
        let needed: $crate::scene::plan::TracerEffects = $needed;
        let numerics: $crate::geom::numerics::Numerics = $numerics;
        if numerics == $crate::geom::numerics::Numerics::ROBUST {
            type $k = $crate::geom::numerics::Robust;
            match (needed.secondary, needed.area_lights, needed.smooth) {
                (false, false, false) => { type $e = __fx::Fx<false, false, false>; $body }
                (false, false, true) => { type $e = __fx::Fx<false, false, true>; $body }
                (false, true, false) => { type $e = __fx::Fx<false, true, false>; $body }
                (false, true, true) => { type $e = __fx::Fx<false, true, true>; $body }
                (true, false, false) => { type $e = __fx::Fx<true, false, false>; $body }
                (true, false, true) => { type $e = __fx::Fx<true, false, true>; $body }
                (true, true, false) => { type $e = __fx::Fx<true, true, false>; $body }
                (true, true, true) => { type $e = __fx::Fx<true, true, true>; $body }
            }
        } else {
            $crate::with_kernel!(numerics, $k => if needed == Default::default() {
                type $e = __fx::Original;
                $body
            } else {
                type $e = __fx::All;
                $body
            })
        }
    }};
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::numerics::{Naive, Robust};

    #[test]
    fn flags_say_what_the_type_has() {
        assert_eq!(Original::flags(), TracerEffects::default());
        assert_eq!(
            All::flags(),
            TracerEffects {
                secondary: true,
                area_lights: true,
                smooth: true
            }
        );
        let area_only = TracerEffects {
            area_lights: true,
            ..TracerEffects::default()
        };
        assert_eq!(<Fx<false, true, false>>::flags(), area_only);
        assert!(<Fx<false, true, false>>::covers(area_only));
        assert!(!Original::covers(area_only));
        assert!(All::covers(area_only));
        assert!(has_every_combination::<Robust>());
        assert!(!has_every_combination::<Naive>());
    }

    #[test]
    fn the_macro_picks_exactly_the_plan_with_the_robust_kernel() {
        use crate::geom::numerics::Numerics;
        for bits in 0..8u8 {
            let needed = TracerEffects {
                secondary: bits & 1 != 0,
                area_lights: bits & 2 != 0,
                smooth: bits & 4 != 0,
            };
            let got = crate::with_tracer!(Numerics::ROBUST, needed, K, E => {
                assert!(has_every_combination::<K>());
                E::flags()
            });
            assert_eq!(got, needed);
            let naive = crate::with_tracer!(Numerics::NAIVE, needed, K, E => {
                assert!(!has_every_combination::<K>());
                E::flags()
            });
            let expect = if bits == 0 {
                TracerEffects::default()
            } else {
                All::flags()
            };
            assert_eq!(naive, expect);
        }
    }
}
