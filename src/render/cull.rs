//! Culling: camera and shadow rays that cannot reach any bounded object test the planes
//! only.
//!
//! Everything but a plane has a box; the union of those boxes is the *bounded box* `B`.
//! Once per render, two conservative maps are made of it:
//!
//! - [`CameraCull`]: a bit per pixel. `B`, inflated, is projected onto the film; so is
//!   each of the *pieces* of `B`, boxes whose union holds every bounded primitive (each
//!   mesh's top tree boxes, [`Accel::pieces`], and every other object's box), inflated
//!   alike, each as the rectangle around its projection. The camera rays of a pixel whose
//!   sample footprint lies outside the projection of `B`, or outside every piece's
//!   rectangle (by a pixel and more), cannot reach a bounded primitive, and test the
//!   planes alone ([`Accel::intersect_planes`]). The pieces take the pixels between a
//!   model's outline and its box's (on the bench bunny, 139,000 of the 163,000 camera
//!   rays that entered its tree and missed).
//! - [`ShadowCull`]: for each point light, a circular cone with its apex at the light that
//!   holds `B`, inflated. A shadow ray runs from a surface point to the light; if the
//!   direction from the light to the point lies outside the cone, the segment cannot meet
//!   `B`, and the ray tests the planes alone ([`Accel::occluded_planes_from`]).
//!
//! # Why the cull is conservative
//!
//! The full test ([`Accel::intersect`], [`Accel::occluded`]) reports a bounded hit only
//! where a primitive test does; box tests only prune. With the robust primitive tests (the
//! watertight triangle test, the stable sphere quadratic; the only kernels culled: any
//! other kernel culls nothing) a reported hit of an f32 ray lies within a few f32 epsilons
//! (`eps = 2^-24`) of the exact primitive, relative to the magnitudes involved: the ray's
//! origin, the primitive's coordinates and the distance along the ray (the translation
//! `a - o` and the shear of the watertight test, the perpendicular distance of the stable
//! quadratic). Instances add the rounding of the ray's map into object space and of the
//! object-space test, both scaled back by the map's norm ([`Bounded::slop`]). [`SLOP`],
//! `2^-16` or 256 epsilons, covers each such term many times over. The f32 ray itself
//! strays from the exact ray it stands for (the eye through the film point; the segment
//! from the surface point to the light) by a few epsilons of its direction times the
//! distance travelled, again covered by [`SLOP`]. So `B` inflated by the sum of those
//! terms holds a point of the *exact* ray or segment whenever the full test could report
//! a bounded hit. Such a hit is that close to a primitive, and every primitive lies in a
//! piece, so the piece that holds it, inflated by the same sum (made of `B`'s magnitudes,
//! which bound each piece's), holds that point too. The maps are made for the exact rays
//! of those inflated boxes: in f64, with a pixel (camera) or `2^-16` of the cosine (cones)
//! more for the rounding of the map itself and of the per-ray test in f32. A map that
//! cannot be bounded this way (a box corner not strictly in front of the eye, a light
//! inside or beside the box, a film too wide, a non-finite box, an instance whose map is
//! badly conditioned) culls nothing.

use super::Camera;
use crate::accel::Accel;
use crate::geom::Shape;
use crate::geom::numerics::Kernel;
use crate::geom::robust::next_float_down;
use crate::light::Light;
use crate::scene::Object;
use glam::{DMat3, DVec3, Vec3};

/// The relative margin of every bound here: `2^-16`, 256 times the f32 epsilon, well past
/// the few epsilons each rounding it covers contributes.
const SLOP: f64 = 1.0 / 65536.0;

/// Instances whose map's condition number (infinity norm) exceeds this are not bounded:
/// nothing is culled.
const MAX_INSTANCE_CONDITION: f64 = 64.0;

/// A mesh's pieces ([`Accel::pieces`]): at most this many boxes from its tree.
const MESH_PIECES: usize = 4096;

/// With more pieces than this in all (many objects), the bounded box is the one piece.
const MAX_PIECES: usize = 16_384;

/// At most this many point lights get a cone (the ray finds its light's cone by a linear
/// search on the light's position); shadow rays to the others are not culled.
const MAX_CONES: usize = 8;

/// The box of every bounded object, in f64, with what is needed to bound how far outside
/// it a full test may report a hit.
#[derive(Debug, Clone)]
struct Bounded {
    lo: DVec3,
    hi: DVec3,
    /// The largest length of a point of the box (a bound on its coordinates' magnitude).
    magnitude: f64,
    /// The instances' scales: (`|M|`, `|M^-1|`, the largest object-space coordinate
    /// magnitude, `|offset|`), infinity norms.
    instances: Vec<[f64; 4]>,
    /// Boxes inside `lo..hi` whose union holds every bounded primitive: each mesh's
    /// top-level tree boxes ([`Accel::pieces`]), every other object's box.
    pieces: Vec<(DVec3, DVec3)>,
}

/// What the scene's bounded objects are, for culling.
#[derive(Debug, Clone)]
enum Extent {
    /// There are none: every ray is culled.
    Nothing,
    /// Their box.
    Box(Bounded),
    /// They cannot be bounded (a non-finite box, an ill-conditioned instance): nothing is
    /// culled.
    Unbounded,
}

fn norm_inf(m: DMat3) -> f64 {
    (0..3)
        .map(|i| m.row(i).abs().element_sum())
        .fold(0.0, f64::max)
}

impl Extent {
    /// The extent of `objects`, with each mesh's pieces from `accel` (its trees), if given.
    fn of(objects: &[Object], accel: Option<&Accel>) -> Self {
        let mut lo = DVec3::INFINITY;
        let mut hi = DVec3::NEG_INFINITY;
        let mut instances = Vec::new();
        let (mut pieces, mut too_many) = (Vec::new(), false);
        for (i, o) in objects.iter().enumerate() {
            if !o.shape.is_bounded() {
                continue;
            }
            let b = o.shape.bounds();
            if b.is_empty() {
                continue;
            }
            if !b.is_finite() {
                return Extent::Unbounded;
            }
            lo = lo.min(b.min.as_dvec3());
            hi = hi.max(b.max.as_dvec3());
            if !too_many {
                pieces_of(o, i, b, accel, &mut pieces);
                // Past `MAX_PIECES`, no more are gathered: the bounded box is the one piece.
                if pieces.len() > MAX_PIECES {
                    too_many = true;
                    pieces = Vec::new();
                }
            }
            if let Shape::Instance(inst) = &o.shape {
                let m = inst.transform.matrix();
                let m_inv = m.inverse();
                let (n, n_inv) = (norm_inf(m), norm_inf(m_inv));
                let pb = inst.prototype.mesh.bounds();
                let object = pb.min.abs().max(pb.max.abs()).as_dvec3().length();
                let offset = inst.transform.offset().length();
                let condition = n * n_inv;
                if condition.is_nan() || condition > MAX_INSTANCE_CONDITION || !object.is_finite() {
                    return Extent::Unbounded;
                }
                instances.push([n, n_inv, object, offset]);
            }
        }
        if lo.x > hi.x {
            return Extent::Nothing;
        }
        if too_many {
            pieces = vec![(lo, hi)];
        }
        Extent::Box(Bounded {
            lo,
            hi,
            magnitude: lo.abs().max(hi.abs()).length(),
            instances,
            pieces,
        })
    }
}

/// Pushes the pieces of object `o` (index `i`, box `b`) onto `pieces`: a mesh's tree's
/// boxes, each inside the mesh's box (the trees are built from these objects; a tree that
/// is not the object's gives none), else the object's box.
fn pieces_of(
    o: &Object,
    i: usize,
    b: crate::geom::Aabb,
    accel: Option<&Accel>,
    pieces: &mut Vec<(DVec3, DVec3)>,
) {
    let tree = match (&o.shape, accel) {
        (Shape::Mesh(_), Some(a)) => a
            .pieces(i, MESH_PIECES)
            .map(|p| p.into_iter().filter(|p| !p.is_empty()).collect::<Vec<_>>())
            .filter(|p| !p.is_empty() && p.iter().all(|p| b.contains_box(p))),
        _ => None,
    };
    match tree {
        Some(p) => pieces.extend(p.iter().map(|p| (p.min.as_dvec3(), p.max.as_dvec3()))),
        None => pieces.push((b.min.as_dvec3(), b.max.as_dvec3())),
    }
}

impl Bounded {
    /// How far from the box a full test may report a bounded hit of an f32 ray whose origin
    /// is at most `origin` from the coordinates' origin, at most `reach` along the ray.
    fn slop(&self, origin: f64, reach: f64) -> f64 {
        let mut d = SLOP * (self.magnitude + origin + reach);
        for &[n, n_inv, object, offset] in &self.instances {
            // The object-space ray's origin and the object-space point, as large as
            // `|M^-1| (|o| + t + |offset|)` and `object`; their rounding mapped back by M.
            d = d.max(4.0 * SLOP * n * (object + n_inv * (origin + reach + offset)));
        }
        d
    }

    fn corners(&self, r: f64) -> [DVec3; 8] {
        box_corners(self.lo, self.hi, r)
    }

    /// The farthest corner's distance from `p`.
    fn farthest(&self, p: DVec3) -> f64 {
        self.corners(0.0)
            .iter()
            .map(|c| (*c - p).length())
            .fold(0.0, f64::max)
    }
}

/// The corners of the box `lo..hi` inflated by `r` (bit 0 of the index: x from `hi`, bit
/// 1: y, bit 2: z).
fn box_corners(lo: DVec3, hi: DVec3, r: f64) -> [DVec3; 8] {
    let (lo, hi) = (lo - DVec3::splat(r), hi + DVec3::splat(r));
    std::array::from_fn(|k| {
        DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// Whether kernel `K`'s primitive tests are the robust ones the bounds here are made for.
fn kernel_is_bounded<K: Kernel>() -> bool {
    K::NUMERICS.watertight_triangles && K::NUMERICS.stable_spheres
}

/// The culls of one render.
#[derive(Debug, Clone, Default)]
pub struct Cull {
    /// Camera rays.
    pub camera: CameraCull,
    /// Shadow rays to point lights.
    pub shadow: ShadowCull,
}

impl Cull {
    /// The culls of a render of `objects` seen by `camera` with kernel `K`: `columns[px]`
    /// and `rows[py]` are the least and greatest normalised film x (y) of any camera ray of
    /// that column (row) of the image of `width` x `height` pixels. `camera_rays: false`
    /// (the eye inside a refractive sphere: its rays are traced from inside) culls no
    /// camera ray.
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn new<K: Kernel>(
        objects: &[Object],
        accel: Option<&Accel>,
        lights: &[Light],
        camera: &Camera,
        columns: &[(f64, f64)],
        rows: &[(f64, f64)],
        camera_rays: bool,
    ) -> Self {
        if !kernel_is_bounded::<K>() {
            return Self::default();
        }
        let extent = Extent::of(objects, accel);
        Self {
            camera: if camera_rays {
                CameraCull::new(&extent, camera, columns, rows)
            } else {
                CameraCull::default()
            },
            shadow: ShadowCull::new(&extent, lights),
        }
    }
}

/// Which pixels' camera rays may reach a bounded object: a bit per pixel.
#[derive(Debug, Clone, Default)]
pub struct CameraCull {
    /// Row `py`'s bits are words `py * words..(py + 1) * words`; bit `px % 64` of word
    /// `px / 64` is set when pixel `px`'s camera rays may reach one. Empty: no culling.
    bits: Vec<u64>,
    words: usize,
}

impl CameraCull {
    fn new(extent: &Extent, camera: &Camera, columns: &[(f64, f64)], rows: &[(f64, f64)]) -> Self {
        let words = columns.len().div_ceil(64);
        let bounded = match extent {
            Extent::Nothing => {
                return Self {
                    bits: vec![0; words * rows.len()],
                    words,
                };
            }
            Extent::Unbounded => return Self::default(),
            Extent::Box(b) => b,
        };
        let Some(film) = FilmMap::new(bounded, camera, columns, rows) else {
            return Self::default();
        };
        let Some(hull) = film.project(bounded.corners(film.r)) else {
            return Self::default();
        };
        let (width, height) = (columns.len() as f64, rows.len() as f64);
        // A pixel, and room for the f64 rounding of the projection.
        let margin = |points: &[[f64; 2]]| {
            let extreme = points
                .iter()
                .map(|p| p[0].abs().max(p[1].abs()))
                .fold(0.0, f64::max);
            (
                1.0 / width + 1e-9 * (1.0 + extreme),
                1.0 / height + 1e-9 * (1.0 + extreme),
            )
        };
        let (mx, my) = margin(&hull);
        let columns_in = |x0: f64, x1: f64| {
            let lo = columns.partition_point(|c| c.1 < x0);
            let hi = columns.partition_point(|c| c.0 <= x1).max(lo);
            (lo, hi)
        };
        // Per row, the columns of the projection of the whole bounded box.
        let spans: Vec<(usize, usize)> = rows
            .iter()
            .map(|&(y0, y1)| {
                band_range(&hull, y0 - my, y1 + my)
                    .map_or((0, 0), |(x0, x1)| columns_in(x0 - mx, x1 + mx))
            })
            .collect();
        let mut cull = Self {
            bits: vec![0; words * rows.len()],
            words,
        };
        // Each piece's projection, a rectangle on the film, within the box's spans; if a
        // piece cannot be projected, the box's spans alone.
        let ordered = |v: &[(f64, f64)]| v.windows(2).all(|p| p[0].0 <= p[1].0 && p[0].1 <= p[1].1);
        let rectangles: Option<Vec<_>> =
            if bounded.pieces.len() > 1 && ordered(rows) && ordered(columns) {
                bounded
                    .pieces
                    .iter()
                    .map(|&(lo, hi)| {
                        let points = film.project(box_corners(lo, hi, film.r))?;
                        let (mx, my) = margin(&points);
                        let (mut x0, mut x1, mut y0, mut y1) = (
                            f64::INFINITY,
                            f64::NEG_INFINITY,
                            f64::INFINITY,
                            f64::NEG_INFINITY,
                        );
                        for p in points {
                            (x0, x1) = (x0.min(p[0]), x1.max(p[0]));
                            (y0, y1) = (y0.min(p[1]), y1.max(p[1]));
                        }
                        let (c0, c1) = columns_in(x0 - mx, x1 + mx);
                        let r0 = rows.partition_point(|r| r.1 < y0 - my);
                        let r1 = rows.partition_point(|r| r.0 <= y1 + my).max(r0);
                        Some((c0, c1, r0, r1))
                    })
                    .collect()
            } else {
                None
            };
        match rectangles {
            Some(rectangles) => {
                for (c0, c1, r0, r1) in rectangles {
                    for (py, &(lo, hi)) in spans.iter().enumerate().take(r1).skip(r0) {
                        cull.set(py, c0.max(lo), c1.min(hi));
                    }
                }
            }
            None => {
                for (py, &(lo, hi)) in spans.iter().enumerate() {
                    cull.set(py, lo, hi);
                }
            }
        }
        cull
    }

    /// Sets the bits of columns `lo..hi` of row `py`.
    fn set(&mut self, py: usize, lo: usize, hi: usize) {
        let row = &mut self.bits[py * self.words..(py + 1) * self.words];
        let mut px = lo;
        while px < hi {
            let (word, bit) = (px / 64, px % 64);
            let n = (hi - px).min(64 - bit);
            let ones = if n == 64 {
                u64::MAX
            } else {
                ((1u64 << n) - 1) << bit
            };
            row[word] |= ones;
            px += n;
        }
    }

    /// The bits of row `py` (bit `px % 64` of word `px / 64` set when pixel `px`'s camera
    /// rays may reach a bounded object), or `None` when every pixel's may (nothing is
    /// culled): pixel `px` of the row may when [`in_row`] says so.
    #[inline(always)]
    #[must_use]
    pub fn row(&self, py: u32) -> Option<&[u64]> {
        if self.bits.is_empty() {
            return None;
        }
        // A row outside the image (never asked for) is not culled.
        let start = py as usize * self.words;
        self.bits.get(start..start + self.words)
    }

    /// Whether a camera ray of pixel `(px, py)` may reach a bounded object (always, when
    /// nothing is culled).
    #[inline(always)]
    #[must_use]
    pub fn reaches(&self, px: u32, py: u32) -> bool {
        in_row(self.row(py), px)
    }

    /// How many pixels of an image `width` wide are culled.
    #[must_use]
    pub fn culled_pixels(&self, width: usize) -> usize {
        let rows = self.bits.len().checked_div(self.words).unwrap_or(0);
        let set: usize = self.bits.iter().map(|w| w.count_ones() as usize).sum();
        width * rows - set
    }

    /// Whether any pixel is culled (for tests and statistics).
    #[must_use]
    pub fn culls(&self) -> bool {
        !self.bits.is_empty()
    }
}

/// Whether column `px` is set in a row's bits ([`CameraCull::row`]), or any column when
/// the row is not culled.
#[inline(always)]
#[must_use]
pub fn in_row(row: Option<&[u64]>, px: u32) -> bool {
    row.is_none_or(|words| {
        words
            .get(px as usize / 64)
            .is_some_and(|w| (w >> (px % 64)) & 1 != 0)
    })
}

/// [`in_row`] of each column of a row in turn, from a first column on: the row's words
/// read once each and shifted a pixel at a time, instead of a word looked up per pixel
/// ([`super::Tracer::row`]'s loop). Past the row's words every column is culled, as
/// [`in_row`] says; a row that is not culled gives `true` forever.
#[derive(Debug, Clone)]
pub struct RowBits<'a> {
    words: std::slice::Iter<'a, u64>,
    /// The current word, shifted so that its lowest bit is the next column's.
    word: u64,
    /// The current word's bits not yet given.
    left: u32,
    /// The row is not culled.
    all: bool,
}

impl<'a> RowBits<'a> {
    /// The bits of `row` ([`CameraCull::row`]) from column `x0` on.
    #[must_use]
    pub fn new(row: Option<&'a [u64]>, x0: u32) -> Self {
        let Some(row) = row else {
            return Self {
                words: [].iter(),
                word: 0,
                left: 0,
                all: true,
            };
        };
        let mut words = row.get(x0 as usize / 64..).unwrap_or_default().iter();
        let skip = x0 % 64;
        let word = words.next().map_or(0, |&w| w >> skip);
        Self {
            words,
            word,
            left: 64 - skip,
            all: false,
        }
    }
}

impl Iterator for RowBits<'_> {
    type Item = bool;

    #[inline(always)]
    fn next(&mut self) -> Option<bool> {
        if self.all {
            return Some(true);
        }
        if self.left == 0 {
            self.word = self.words.next().copied().unwrap_or(0);
            self.left = 64;
        }
        let bit = self.word & 1 != 0;
        self.word >>= 1;
        self.left -= 1;
        Some(bit)
    }
}

/// The map from the scene to the film of the exact camera rays, and how far to inflate a
/// box so that it holds every exact camera ray the full test could see a bounded hit on.
struct FilmMap {
    to_film: DMat3,
    eye: DVec3,
    /// The inflation.
    r: f64,
}

impl FilmMap {
    /// `None` if the film cannot be bounded.
    fn new(
        bounded: &Bounded,
        camera: &Camera,
        columns: &[(f64, f64)],
        rows: &[(f64, f64)],
    ) -> Option<Self> {
        let (corner, across, down) = camera.film_frame();
        let (corner, across, down) = (corner.as_dvec3(), across.as_dvec3(), down.as_dvec3());
        let frame = DMat3::from_cols(corner, across, down);
        let det = frame.determinant();
        if !(det.is_finite() && det != 0.0) {
            return None;
        }
        let to_film = frame.inverse();
        // The f32 ray through film point (x, y) is `normalize(corner + across x + down y)`,
        // three roundings and a normalisation off the exact direction: relative to the
        // offset's length, at least the film's distance (`across` and `down` are orthogonal
        // to the view axis), a few epsilons of `|corner| + |across x| + |down y|`.
        let axis = across.cross(down).normalize();
        let distance = corner.dot(axis).abs();
        let span = |v: &[(f64, f64)]| {
            v.iter()
                .map(|c| c.0.abs().max(c.1.abs()))
                .fold(0.0, f64::max)
        };
        let (xs, ys) = (span(columns), span(rows));
        let offset = corner.length() + across.length() * xs + down.length() * ys;
        let angle = SLOP * (offset / distance + 1.0);
        if angle.is_nan() || angle > 1.0 / 256.0 {
            return None;
        }
        let eye = camera.position().as_dvec3();
        // The bounded box's farthest point bounds every piece's.
        let reach = bounded.farthest(eye);
        let slop = bounded.slop(eye.length(), reach);
        let r = slop + 2.0 * angle * (reach + slop);
        r.is_finite().then_some(Self { to_film, eye, r })
    }

    /// The film points `(x, y)` of `corners`; `None` if one is not strictly in front of
    /// the eye.
    fn project(&self, corners: [DVec3; 8]) -> Option<[[f64; 2]; 8]> {
        let mut points = [[0.0; 2]; 8];
        for (p, c) in points.iter_mut().zip(corners) {
            let q = self.to_film * (c - self.eye);
            // `q.x` is the distance along the ray's offset: strictly in front, with room.
            if !q.is_finite() || q.x <= q.length() * (1.0 / 1_048_576.0) {
                return None;
            }
            *p = [q.y / q.x, q.z / q.x];
        }
        Some(points)
    }
}

/// The least and greatest x of the convex hull of `points` within `y0 <= y <= y1`, if it
/// meets the band. The hull cut by the band is a convex polygon whose corners are hull
/// points inside the band or where hull edges cross its lines; every segment between two
/// points lies in the hull, so the points and the crossings of all segments give the same
/// range.
fn band_range(points: &[[f64; 2]], y0: f64, y1: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for (i, a) in points.iter().enumerate() {
        if a[1] >= y0 && a[1] <= y1 {
            take(a[0]);
        }
        for b in &points[i + 1..] {
            for y in [y0, y1] {
                if (a[1] - y) * (b[1] - y) < 0.0 {
                    take(a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
                }
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// A cone with its apex at a point light that holds the bounded box (inflated).
#[derive(Debug, Clone, Copy)]
struct LightCone {
    apex: Vec3,
    /// The unit axis from the box towards the apex (a shadow ray's `to_light` from a point
    /// behind the box points along it).
    back: Vec3,
    /// The cosine of the half-angle, lowered for the per-ray test's rounding.
    cos: f32,
    /// Shadow rays longer than this are not culled (the bounds above hold up to it).
    reach: f32,
}

/// The cones of the scene's point lights.
#[derive(Debug, Clone, Default)]
pub struct ShadowCull {
    cones: Vec<LightCone>,
    /// For each of the scene's lights, by index, the cone [`Self::reaches`] finds for its
    /// position (the first with that apex), or [`NO_CONE`]: what the search would find,
    /// found once ([`Self::reaches_light`]).
    by_light: Vec<u8>,
}

/// [`ShadowCull::by_light`] of a light without a cone.
const NO_CONE: u8 = u8::MAX;

impl ShadowCull {
    fn new(extent: &Extent, lights: &[Light]) -> Self {
        let points = lights.iter().filter_map(|l| match l {
            Light::Point(p) => Some(p.position),
            _ => None,
        });
        let cones = match extent {
            Extent::Unbounded => Vec::new(),
            Extent::Nothing => points
                .map(|apex| LightCone {
                    apex,
                    back: Vec3::ZERO,
                    cos: f32::INFINITY,
                    reach: f32::INFINITY,
                })
                .take(MAX_CONES)
                .collect(),
            Extent::Box(b) => points
                .filter_map(|apex| LightCone::new(b, apex))
                .take(MAX_CONES)
                .collect(),
        };
        let by_light = lights
            .iter()
            .map(|l| match l {
                Light::Point(p) => cones
                    .iter()
                    .position(|c| c.apex == p.position)
                    .map_or(NO_CONE, |i| i as u8),
                _ => NO_CONE,
            })
            .collect();
        Self { cones, by_light }
    }

    /// Whether the shadow ray from a point to `light`, along `to_light` (`light - origin`
    /// in f32) of length `distance`, may reach a bounded object.
    #[inline(always)]
    #[must_use]
    pub fn reaches(&self, light: Vec3, to_light: Vec3, distance: f32) -> bool {
        for c in &self.cones {
            if c.apex == light {
                return c.reaches(to_light, distance);
            }
        }
        true
    }

    /// [`Self::reaches`] for a shadow ray to light `light` of the scene (its index in the
    /// lights the cull was made for): the same cone, looked up instead of searched for by
    /// the light's position, so the same answer.
    #[inline(always)]
    #[must_use]
    pub fn reaches_light(&self, light: usize, to_light: Vec3, distance: f32) -> bool {
        match self.by_light.get(light) {
            Some(&c) if c != NO_CONE => self.cones[usize::from(c)].reaches(to_light, distance),
            _ => true,
        }
    }

    /// How many point lights have a cone (for tests).
    #[must_use]
    pub fn cones(&self) -> usize {
        self.cones.len()
    }
}

impl LightCone {
    /// Whether a shadow ray to the apex along `to_light`, of length `distance`, may reach
    /// a bounded object: it is longer than the cone's reach, or inside the cone.
    #[inline(always)]
    fn reaches(&self, to_light: Vec3, distance: f32) -> bool {
        !(distance <= self.reach && self.back.dot(to_light) < distance * self.cos)
    }

    fn new(bounded: &Bounded, apex: Vec3) -> Option<Self> {
        let l = apex.as_dvec3();
        // Shadow rays up to 64 times the farthest corner's distance are culled; the
        // segment's f32 ray strays from it by a few epsilons of that length.
        let reach = 64.0 * bounded.farthest(l);
        let r = bounded.slop(l.length() + reach, reach) + 2.0 * SLOP * reach;
        let corners = bounded.corners(r);
        let (lo, hi) = (corners[0], corners[7]);
        if !(r.is_finite() && reach.is_finite()) || (l.cmpge(lo).all() && l.cmple(hi).all()) {
            return None;
        }
        let axis = ((lo + hi) * 0.5 - l).normalize();
        let cos = corners
            .iter()
            .map(|c| axis.dot(*c - l) / (*c - l).length())
            .fold(f64::INFINITY, f64::min);
        // Half-angles near 90 degrees (a light beside the box): no cone.
        if cos.is_nan() || cos <= 1.0 / 256.0 {
            return None;
        }
        // The per-ray test in f32 rounds `to_light`, its length, the axis and the dot
        // product: a few epsilons of `distance`, far inside `SLOP`.
        Some(Self {
            apex,
            back: (-axis).as_vec3(),
            cos: next_float_down((cos - SLOP) as f32),
            reach: next_float_down(reach as f32),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{Accel, Scratch, SplitMethod};
    use crate::geom::numerics::{Naive, Robust};
    use crate::geom::{Mesh, Ray, Sphere, Triangle};
    use crate::light::PointLight;
    use crate::render::{Camera, Handedness};
    use crate::rng::Rng;
    use crate::shade::{Color, ShaderId};

    #[test]
    fn row_bits_are_in_row_of_each_column() {
        let mut rng = Rng::seeded(17);
        for words in 0..5usize {
            for _ in 0..40 {
                // Sparse, dense, all-set and random words.
                let row: Vec<u64> = (0..words)
                    .map(|_| match rng.u64() % 4 {
                        0 => 0,
                        1 => u64::MAX,
                        2 => rng.u64() & rng.u64() & rng.u64(),
                        _ => rng.u64(),
                    })
                    .collect();
                for x0 in [0, 1, 5, 63, 64, 65, 127, 128, 200, 300, 400] {
                    // Past the words too, where every column is culled.
                    let n = 64 * words + 70;
                    let bits: Vec<bool> = RowBits::new(Some(&row), x0 as u32).take(n).collect();
                    let expect: Vec<bool> = (x0..x0 + n)
                        .map(|px| in_row(Some(&row), px as u32))
                        .collect();
                    assert_eq!(bits, expect, "{words} words from column {x0}");
                }
            }
        }
        assert!(RowBits::new(None, 7).take(1000).all(|b| b));
    }

    /// The corner `k` of the box `lo..hi` (bit 0: x, bit 1: y, bit 2: z from `hi`).
    fn corner(lo: Vec3, hi: Vec3, k: usize) -> Vec3 {
        Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    }

    /// The twelve triangles of the surface of the box `lo..hi`: whatever reaches the box
    /// hits them, so the box's outline is the geometry's.
    fn box_mesh(lo: Vec3, hi: Vec3) -> Mesh {
        let mut tris = Vec::new();
        for axis in 0..3 {
            let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
            for side in [0, 1] {
                let k = |i: usize, j: usize| (side << axis) | (i << b) | (j << c);
                let p = |i, j| corner(lo, hi, k(i, j));
                tris.push(Triangle::new(p(0, 0), p(1, 0), p(1, 1)));
                tris.push(Triangle::new(p(0, 0), p(1, 1), p(0, 1)));
            }
        }
        Mesh::new(tris)
    }

    /// Log-uniform in `[lo, hi]`.
    fn logu(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
        10f64.powf(rng.range(lo.log10(), hi.log10()))
    }

    fn object(shape: Shape) -> Object {
        Object {
            shape,
            shader: ShaderId(0),
        }
    }

    /// A random scene of bounded objects about `center` of size about `size`: a box's
    /// surface as a mesh, spheres and single triangles, some touching the box's faces.
    fn random_objects(rng: &mut Rng, center: Vec3, size: f32) -> (Vec<Object>, Accel) {
        let half = Vec3::new(
            rng.range(0.05, 1.0) as f32,
            rng.range(0.05, 1.0) as f32,
            rng.range(0.05, 1.0) as f32,
        ) * size;
        let (lo, hi) = (center - half, center + half);
        let mut objects = vec![object(Shape::Mesh(box_mesh(lo, hi)))];
        for _ in 0..3 {
            let r = rng.range(0.01, 0.5) as f32 * size;
            let c = center + (rng.unit().as_vec3() * (half.max_element() + r));
            objects.push(object(Shape::Sphere(Sphere::new(c, r))));
        }
        let a = corner(lo, hi, (rng.u64() % 8) as usize);
        let d = |rng: &mut Rng| rng.unit().as_vec3() * size;
        objects.push(object(Shape::Triangle(Triangle::new(
            a,
            a + d(rng),
            a + d(rng),
        ))));
        let accel = Accel::build(&mut objects, SplitMethod::Sah);
        (objects, accel)
    }

    fn bounds(objects: &[Object]) -> (Vec3, Vec3) {
        let b = objects
            .iter()
            .fold(crate::geom::Aabb::EMPTY, |b, o| b.union(o.shape.bounds()));
        (b.min, b.max)
    }

    /// The sample x of each column (or y of each row) of `n` pixels, centred.
    fn centres(n: u32) -> Vec<f32> {
        (0..n).map(|p| (p as f32 + 0.5) / n as f32).collect()
    }

    /// The full test's nearest bounded hit of camera ray `ray`.
    fn camera_hit(
        objects: &[Object],
        accel: &Accel,
        ray: &Ray,
        scratch: &mut Scratch,
    ) -> Option<crate::geom::Intersection> {
        let t_min = super::super::tracer::T_MIN_PRIMARY;
        accel.intersect::<Robust>(objects, ray, t_min, f32::INFINITY, scratch)
    }

    fn exact(v: &[f32]) -> Vec<(f64, f64)> {
        v.iter().map(|&x| (f64::from(x), f64::from(x))).collect()
    }

    /// Culled camera rays find no hit in the full test (the scenes have no planes): random
    /// boxes, cameras near and far (some inside the box), narrow and wide films, scales
    /// from 1e-4 to 1e4, the scene at the origin or 1e5 away. The cull is not vacuous:
    /// many pixels are culled, and many rays hit.
    #[test]
    fn culled_camera_rays_find_no_bounded_hit() {
        let mut rng = Rng::seeded(0x5eed_c011);
        let (w, h) = (48u32, 36u32);
        let (xs, ys) = (centres(w), centres(h));
        let (mut culled, mut hits, mut cameras_culling) = (0usize, 0usize, 0usize);
        let mut scratch = Scratch::default();
        for case in 0..240 {
            let scale = [1e-4f32, 1.0, 1e4][case % 3];
            let center = if case % 5 == 4 {
                Vec3::new(1e5, -3e4, 2e4)
            } else {
                rng.unit().as_vec3() * scale
            };
            let (objects, accel) = random_objects(&mut rng, center, scale);
            let eye = center + rng.unit().as_vec3() * (logu(&mut rng, 0.3, 30.0) as f32 * scale);
            let look_at = center + rng.unit().as_vec3() * (rng.range(0.0, 1.5) as f32 * scale);
            if (look_at - eye).length() <= 1e-3 * scale {
                continue;
            }
            // Films from 1/10 to 4 times as wide as they are distant, at any distance.
            let distance = logu(&mut rng, 1e-3, 1e3) as f32;
            let film = logu(&mut rng, 0.1, 4.0) as f32 * distance;
            let camera = Camera::new(
                eye,
                look_at,
                rng.unit().as_vec3(),
                distance,
                film,
                film * rng.range(0.3, 1.5) as f32,
                if case % 2 == 0 {
                    Handedness::Left
                } else {
                    Handedness::Right
                },
            );
            let cull = Cull::new::<Robust>(
                &objects,
                Some(&accel),
                &[],
                &camera,
                &exact(&xs),
                &exact(&ys),
                true,
            );
            cameras_culling += usize::from(cull.camera.culls());
            for (py, &y) in ys.iter().enumerate() {
                for (px, &x) in xs.iter().enumerate() {
                    let ray = camera.ray(x, y);
                    let hit = camera_hit(&objects, &accel, &ray, &mut scratch);
                    hits += usize::from(hit.is_some());
                    if !cull.camera.reaches(px as u32, py as u32) {
                        culled += 1;
                        assert!(hit.is_none(), "case {case}, pixel ({px}, {py}): {hit:?}");
                    }
                }
            }
        }
        let all = 240 * (w * h) as usize;
        assert!(cameras_culling > 100, "{cameras_culling}");
        assert!(
            culled > all / 4 && hits > all / 10,
            "{culled} culled, {hits} hits of {all}"
        );
    }

    /// A torus about `center` (major radius `size`, minor `size / 4`, its axis `axis`) of
    /// `2 * n * n` triangles: a mesh of several tree levels with a hole in its outline.
    fn torus(center: Vec3, axis: Vec3, size: f32, n: usize) -> Mesh {
        let axis = axis.normalize();
        let (u, v) = axis.any_orthonormal_pair();
        let point = |i: usize, j: usize| {
            let (a, b) = (
                std::f32::consts::TAU * (i % n) as f32 / n as f32,
                std::f32::consts::TAU * (j % n) as f32 / n as f32,
            );
            let ring = u * a.cos() + v * a.sin();
            center + ring * size * (1.0 + 0.25 * b.cos()) + axis * size * 0.25 * b.sin()
        };
        let mut tris = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (p, q, r, s) = (
                    point(i, j),
                    point(i + 1, j),
                    point(i + 1, j + 1),
                    point(i, j + 1),
                );
                tris.push(Triangle::new(p, q, r));
                tris.push(Triangle::new(p, r, s));
            }
        }
        Mesh::new(tris)
    }

    /// With a mesh's pieces (its tree's top boxes), culled camera rays still find no hit,
    /// and more pixels are culled than with the mesh's box alone: tori of 1,800 and
    /// 20,000 triangles at scales from 1e-4 to 1e4, near the origin and 1e5 away, seen
    /// from near and far, face on (the hole culled) and at random angles.
    #[test]
    fn pieces_cull_inside_the_box_and_stay_conservative() {
        let mut rng = Rng::seeded(0x7025);
        let (w, h) = (64u32, 48u32);
        let (xs, ys) = (exact(&centres(w)), exact(&centres(h)));
        let mut scratch = Scratch::default();
        let (mut with_pieces, mut box_only, mut hits, mut culling) = (0, 0, 0usize, 0);
        for case in 0..36 {
            let scale = [1e-4f32, 1.0, 1e4][case % 3];
            let center = if case % 4 == 3 {
                Vec3::new(1e5, -3e4, 2e4)
            } else {
                rng.unit().as_vec3() * scale
            };
            let axis = if case % 2 == 0 {
                Vec3::Z
            } else {
                rng.unit().as_vec3()
            };
            let n = if case % 6 < 3 { 30 } else { 100 };
            let mut objects = vec![object(Shape::Mesh(torus(center, axis, scale, n)))];
            let accel = Accel::build(&mut objects, SplitMethod::Sah);
            let eye = if case % 2 == 0 {
                center + Vec3::Z * (logu(&mut rng, 2.5, 40.0) as f32 * scale)
            } else {
                center + rng.unit().as_vec3() * (logu(&mut rng, 2.5, 40.0) as f32 * scale)
            };
            let film = logu(&mut rng, 0.5, 1.5) as f32;
            let camera = Camera::new(
                eye,
                center,
                Vec3::Y,
                1.0,
                film,
                film * 0.75,
                Handedness::Left,
            );
            let cull = Cull::new::<Robust>(&objects, Some(&accel), &[], &camera, &xs, &ys, true);
            let coarse = Cull::new::<Robust>(&objects, None, &[], &camera, &xs, &ys, true);
            // Far from the origin at small scales the margins may swallow the view.
            culling += usize::from(cull.camera.culls());
            assert_eq!(cull.camera.culls(), coarse.camera.culls(), "case {case}");
            for py in 0..h {
                for px in 0..w {
                    let reaches = cull.camera.reaches(px, py);
                    // The pieces only take pixels away from the box's projection.
                    assert!(!reaches || coarse.camera.reaches(px, py), "case {case}");
                    let ray = camera.ray(xs[px as usize].0 as f32, ys[py as usize].0 as f32);
                    let hit = camera_hit(&objects, &accel, &ray, &mut scratch);
                    hits += usize::from(hit.is_some());
                    assert!(
                        reaches || hit.is_none(),
                        "case {case}, pixel ({px}, {py}): {hit:?}"
                    );
                }
            }
            with_pieces += cull.camera.culled_pixels(w as usize);
            box_only += coarse.camera.culled_pixels(w as usize);
        }
        let all = 36 * (w * h) as usize;
        assert!(culling > 24, "{culling} of 36 cameras cull");
        assert!(hits > all / 20, "{hits} hits of {all}");
        // Face on, the hole alone is about a tenth of the box's outline.
        assert!(
            with_pieces > box_only + all / 20,
            "{with_pieces} culled with pieces, {box_only} with the box"
        );
    }

    /// With a sampling footprint (jittered or several samples per pixel): every point of
    /// a culled pixel's footprint misses.
    #[test]
    fn culled_footprints_find_no_bounded_hit() {
        let mut rng = Rng::seeded(0xf007);
        let (w, h) = (24u32, 18u32);
        let foot = |n: u32| -> Vec<(f64, f64)> {
            (0..n)
                .map(|p| {
                    (
                        (f64::from(p) - 2.0) / f64::from(n),
                        (f64::from(p) + 3.0) / f64::from(n),
                    )
                })
                .collect()
        };
        let mut scratch = Scratch::default();
        let mut culled = 0;
        for case in 0..60 {
            let (objects, accel) = random_objects(&mut rng, Vec3::ZERO, 1.0);
            let eye = rng.unit().as_vec3() * rng.range(2.0, 8.0) as f32;
            let camera = Camera::new(eye, Vec3::ZERO, Vec3::Y, 1.0, 1.2, 0.9, Handedness::Left);
            let cull = Cull::new::<Robust>(
                &objects,
                Some(&accel),
                &[],
                &camera,
                &foot(w),
                &foot(h),
                true,
            );
            for py in 0..h {
                for px in 0..w {
                    if cull.camera.reaches(px, py) {
                        continue;
                    }
                    culled += 1;
                    for _ in 0..8 {
                        let x = (px as f32 + rng.range(-0.5, 1.0) as f32) / w as f32;
                        let y = (py as f32 + rng.range(-0.5, 1.0) as f32) / h as f32;
                        let ray = camera.ray(x, y);
                        let hit = camera_hit(&objects, &accel, &ray, &mut scratch);
                        assert!(hit.is_none(), "case {case} ({px}, {py})");
                    }
                }
            }
        }
        assert!(culled > 2000, "{culled}");
    }

    /// Shadow rays culled by a light's cone are not blocked by any bounded object, for
    /// lights near and far, from points behind the box's outline as the light sees it,
    /// random points and points far away, at scales from 1e-4 to 1e4.
    #[test]
    fn culled_shadow_rays_are_not_blocked() {
        let mut rng = Rng::seeded(0x5ad0_c0de);
        let (mut culled, mut blocked, mut cones) = (0usize, 0usize, 0usize);
        let mut scratch = Scratch::default();
        for case in 0..200 {
            let scale = [1e-4f32, 1.0, 1e4][case % 3];
            let center = if case % 7 == 6 {
                Vec3::new(-2e5, 1e5, 3e4)
            } else {
                Vec3::ZERO
            };
            let (objects, accel) = random_objects(&mut rng, center, scale);
            let (lo, hi) = bounds(&objects);
            let size = (hi - lo).length();
            let light = center + rng.unit().as_vec3() * (logu(&mut rng, 0.6, 40.0) as f32 * size);
            let lights = [Light::Point(PointLight {
                position: light,
                color: Color::WHITE,
            })];
            let camera = Camera::new(
                Vec3::Z * 10.0,
                Vec3::ZERO,
                Vec3::Y,
                1.0,
                1.0,
                1.0,
                Handedness::Left,
            );
            let cull =
                Cull::new::<Robust>(&objects, Some(&accel), &lights, &camera, &[], &[], true);
            cones += cull.shadow.cones();
            for i in 0..300 {
                let origin = match i % 3 {
                    // Beyond a point of the box's surface, seen from the light.
                    0 => {
                        let p = lo + (hi - lo) * Vec3::new(rng.f32(), rng.f32(), rng.f32());
                        let axis = (rng.u64() % 3) as usize;
                        let mut p = p.to_array();
                        p[axis] = if rng.f32() < 0.5 { lo[axis] } else { hi[axis] };
                        let p = Vec3::from_array(p);
                        light
                            + (p - light) * (1.0 + logu(&mut rng, 1e-3, 5.0) as f32)
                            + rng.unit().as_vec3() * (size * 1e-3)
                    }
                    1 => center + rng.unit().as_vec3() * (rng.range(0.0, 20.0) as f32 * size),
                    _ => center + rng.unit().as_vec3() * (logu(&mut rng, 50.0, 1e4) as f32 * size),
                };
                let to_light = light - origin;
                let distance = crate::geom::robust::length(to_light);
                if distance.is_nan() || distance <= 0.0 {
                    continue;
                }
                let ray = Ray::new(origin, to_light / distance);
                let t_min = f32::MIN_POSITIVE;
                let any = accel.occluded::<Robust>(&objects, &ray, t_min, distance, &mut scratch);
                blocked += usize::from(any);
                if !cull.shadow.reaches(light, to_light, distance) {
                    culled += 1;
                    let near =
                        accel.intersect::<Robust>(&objects, &ray, t_min, distance, &mut scratch);
                    assert!(!any && near.is_none(), "case {case}, ray {i}: {ray:?}");
                }
            }
        }
        assert!(cones > 100, "{cones}");
        assert!(
            culled > 10_000 && blocked > 5_000,
            "{culled} culled, {blocked} blocked"
        );
    }

    fn unit_box() -> Vec<Object> {
        vec![object(Shape::Mesh(box_mesh(
            Vec3::splat(-1.0),
            Vec3::splat(1.0),
        )))]
    }

    fn point(position: Vec3) -> Light {
        Light::Point(PointLight {
            position,
            color: Color::WHITE,
        })
    }

    /// A light inside the box, on its surface or beside it gets no cone; a camera inside
    /// the box or with a corner behind it culls nothing.
    #[test]
    fn no_cull_where_it_cannot_be_bounded() {
        let objects = unit_box();
        for p in [
            Vec3::ZERO,
            Vec3::new(1.0, 0.3, 0.2),
            Vec3::splat(1.0),
            Vec3::new(1.0 + 1e-6, 0.0, 0.0),
            Vec3::new(0.999_999, -1.0, 1.0),
        ] {
            let cull = Cull::new::<Robust>(
                &objects,
                None,
                &[point(p)],
                &cam(Vec3::Z * 9.0),
                &[],
                &[],
                true,
            );
            assert_eq!(cull.shadow.cones(), 0, "{p}");
        }
        let (xs, ys) = (exact(&centres(8)), exact(&centres(6)));
        for eye in [
            Vec3::ZERO,
            Vec3::new(0.9, -0.9, 0.5),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0 + 1e-6),
        ] {
            let cull = Cull::new::<Robust>(&objects, None, &[], &cam(eye), &xs, &ys, true);
            assert!(!cull.camera.culls(), "{eye}");
        }
        // Beside the box, looking past it: corners behind the eye.
        let beside = Camera::new(
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 1.0),
            Vec3::Y,
            1.0,
            1.0,
            0.75,
            Handedness::Left,
        );
        let cull = Cull::new::<Robust>(&objects, None, &[], &beside, &xs, &ys, true);
        assert!(!cull.camera.culls());
        // From outside, with every corner in front: culled.
        let (lit, outside) = ([point(Vec3::splat(9.0))], cam(Vec3::Z * 9.0));
        let cull = Cull::new::<Robust>(&objects, None, &lit, &outside, &xs, &ys, true);
        assert!(cull.camera.culls() && cull.shadow.cones() == 1);
        // Kernels with textbook primitive tests are not bounded here.
        let cull = Cull::new::<Naive>(&objects, None, &lit, &outside, &xs, &ys, true);
        assert!(!cull.camera.culls() && cull.shadow.cones() == 0);
        // The eye inside a refractive sphere: no camera culling.
        let cull = Cull::new::<Robust>(&objects, None, &[], &cam(Vec3::Z * 9.0), &xs, &ys, false);
        assert!(!cull.camera.culls());
    }

    fn cam(eye: Vec3) -> Camera {
        let look = if eye.length() > 0.0 {
            Vec3::ZERO
        } else {
            Vec3::Z
        };
        Camera::new(eye, look, Vec3::Y, 1.0, 1.0, 0.75, Handedness::Left)
    }

    /// No bounded object: every camera and shadow ray tests the planes alone.
    #[test]
    fn nothing_bounded_culls_everything() {
        let plane = object(Shape::Plane(crate::geom::Plane::new(Vec3::Y, Vec3::ZERO)));
        let (xs, ys) = (exact(&centres(5)), exact(&centres(3)));
        let cull = Cull::new::<Robust>(
            &[plane],
            None,
            &[point(Vec3::Y)],
            &cam(Vec3::Z * 4.0),
            &xs,
            &ys,
            true,
        );
        assert_eq!(cull.camera.culled_pixels(5), 15);
        assert!(!cull.shadow.reaches(Vec3::Y, Vec3::new(0.3, 1.0, 0.0), 1.04));
    }

    /// The cone looked up by the light's index answers as the search by its position,
    /// for scenes of many point lights (more than get cones), lights at the same place,
    /// area lights among them, lights inside or beside the box (no cone), and scenes with
    /// nothing bounded or nothing that can be bounded; indices past the lights reach.
    #[test]
    fn cones_by_index_are_the_cones_by_position() {
        let mut rng = Rng::seeded(0x01dc_04e5);
        let mut cased = [0usize; 3];
        for case in 0..60 {
            let (objects, _) = random_objects(&mut rng, Vec3::ZERO, 1.0);
            let objects = match case % 6 {
                4 => Vec::new(),
                5 => vec![object(Shape::Sphere(Sphere::new(
                    Vec3::ZERO,
                    f32::INFINITY,
                )))],
                _ => objects,
            };
            let mut lights = Vec::new();
            for k in 0..(1 + case % 13) {
                let p = match k % 5 {
                    // Inside the box: no cone.
                    0 => rng.unit().as_vec3() * 0.01,
                    // The same place as the light before.
                    1 if !lights.is_empty() => match lights.last() {
                        Some(Light::Point(l)) => l.position,
                        _ => Vec3::splat(7.0),
                    },
                    _ => rng.unit().as_vec3() * logu(&mut rng, 1.5, 40.0) as f32,
                };
                lights.push(if k % 4 == 3 {
                    Light::Sphere(crate::light::SphereLight::try_new(p, 0.5, Vec3::ONE, 2).unwrap())
                } else {
                    point(p)
                });
            }
            let extent = Extent::of(&objects, None);
            let shadow = ShadowCull::new(&extent, &lights);
            cased[usize::from(shadow.cones() > 0) + usize::from(shadow.cones() >= MAX_CONES)] += 1;
            for (index, light) in lights.iter().enumerate() {
                let position = match light {
                    Light::Point(l) => l.position,
                    _ => continue,
                };
                for _ in 0..50 {
                    let origin = rng.unit().as_vec3() * logu(&mut rng, 0.01, 100.0) as f32;
                    let to_light = position - origin;
                    let distance = crate::geom::robust::length(to_light);
                    assert_eq!(
                        shadow.reaches_light(index, to_light, distance),
                        shadow.reaches(position, to_light, distance),
                        "case {case}, light {index}"
                    );
                }
            }
            assert!(shadow.reaches_light(lights.len(), Vec3::X, 1.0));
        }
        // No cone, some, and as many as there may be.
        assert!(cased.iter().all(|&n| n > 0), "{cased:?}");
    }

    #[test]
    fn band_range_of_a_square() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(band_range(&sq, 0.2, 0.3), Some((0.0, 1.0)));
        assert_eq!(band_range(&sq, 1.5, 2.0), None);
        let diamond = [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]];
        assert_eq!(band_range(&diamond, 0.5, 2.0), Some((-0.5, 0.5)));
        assert_eq!(band_range(&diamond, -0.25, 0.25), Some((-1.0, 1.0)));
    }
}
