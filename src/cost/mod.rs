//! What accuracy costs in time (`ronray cost`): render a scene under a sweep of accuracy
//! settings, time each render, and measure how far each image is from a reference.
//!
//! * The settings ([`setting`]): samples per axis in each sample pattern, adaptive
//!   supersampling, the numerical methods (with the acne and leak counts of
//!   [`crate::render::acne`] and [`crate::geom::leaks`]) and the BVH builders (time only).
//! * The reference: the scene at [`Options::reference_samples`] per axis, stratified
//!   jitter over the pixel footprint the setting shares (the original's `Spec` pattern
//!   averages a pixel-sized box around the pixel's corner, `Centered` and `Jittered` one
//!   around its centre, so each is measured against its own limit: `JitteredCorner` and
//!   `Jittered`). How converged the reference is
//!   is its difference from the render at 3/4 of its samples per axis; a setting whose
//!   RMSE is at most that is *not resolved*: the reference cannot tell it from exact.
//! * The metrics are [`crate::compare`]'s (RMSE, PSNR, mean absolute difference,
//!   pixels over 16), and SSIM (mean over 8 x 8 windows of luma, `image-compare`).
//! * Times are the median over [`Options::repeat`] renders: process CPU seconds (every
//!   thread) and wall seconds of the render alone (the BVH build is timed apart).

pub mod plot;
pub mod setting;

use crate::accel::Accel;
use crate::compare::{self, Metrics};
use crate::render::{Adaptive, ImageSettings, RenderError, RenderOptions, RgbImage, SamplePattern};
use crate::scene::Scene;
use serde::Serialize;
pub use setting::{Setting, UnknownSetting, select};
use std::time::Instant;

/// Which time the Pareto front, the plot and `--budget` go by.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Clock {
    /// Wall seconds: what a user waits for (noisy on a busy machine).
    #[default]
    Wall,
    /// Process CPU seconds, every thread: the work done, whatever else runs.
    Cpu,
}

impl Clock {
    /// The time of `t` on this clock.
    #[must_use]
    pub fn of(self, t: &Times) -> f64 {
        match self {
            Clock::Wall => t.wall_s,
            Clock::Cpu => t.cpu_s,
        }
    }

    /// `wall` or `CPU`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Clock::Wall => "wall",
            Clock::Cpu => "CPU",
        }
    }
}

/// How to run a cost report.
#[derive(Debug, Clone)]
pub struct Options {
    /// The settings to measure, in order.
    pub settings: Vec<Setting>,
    /// Renders per setting; times are their median (at least 1).
    pub repeat: usize,
    /// Samples per axis of the reference (its convergence is measured at 3/4 of it).
    pub reference_samples: u32,
    /// Render at this width instead of the scene's (the height keeps the aspect ratio).
    pub width: Option<u32>,
    /// Render threads (`None`: every core).
    pub threads: Option<usize>,
    /// Called before each render with what is about to be rendered.
    pub progress: Option<fn(&str)>,
    /// The time the Pareto front, the plot and the budget go by.
    pub clock: Clock,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            settings: Setting::sweep(),
            repeat: 3,
            reference_samples: 16,
            width: None,
            threads: None,
            progress: None,
            clock: Clock::Wall,
        }
    }
}

/// The error metrics of one image against its reference.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Error {
    /// Root mean square difference, 8-bit units.
    pub rmse: f64,
    /// PSNR in dB (`null` in JSON when identical).
    pub psnr_db: f64,
    /// Mean absolute difference, 8-bit units.
    pub mean_abs: f64,
    /// Pixels with a channel off by more than 16.
    pub pixels_over: u64,
    /// Mean SSIM of the luma over 8 x 8 windows (1 when identical).
    pub ssim: f64,
}

impl Error {
    /// The metrics of `image` against `reference` (same size).
    ///
    /// # Panics
    /// If the sizes differ (the sweep renders every image at one size).
    #[must_use]
    pub fn of(reference: &RgbImage, image: &RgbImage) -> Error {
        let m: Metrics = compare::compare(reference, image, None, compare::DEFAULT_THRESHOLD)
            .expect("the sweep renders every image at one size");
        Error {
            rmse: m.rmse,
            psnr_db: m.psnr_db,
            mean_abs: m.mean_abs,
            pixels_over: m.pixels_over,
            ssim: ssim(reference, image),
        }
    }
}

/// Mean SSIM of the luma of two images of one size (`image-compare`'s `MSSIMSimple`:
/// 8 x 8 windows, K1 = 0.01, K2 = 0.03).
///
/// # Panics
/// If the sizes differ.
#[must_use]
pub fn ssim(a: &RgbImage, b: &RgbImage) -> f64 {
    let luma = |i: &RgbImage| {
        let rgb = image::RgbImage::from_raw(i.width, i.height, i.pixels.clone())
            .expect("the buffer fits the size");
        image::DynamicImage::ImageRgb8(rgb).to_luma8()
    };
    image_compare::gray_similarity_structure(
        &image_compare::Algorithm::MSSIMSimple,
        &luma(a),
        &luma(b),
    )
    .expect("the sizes match")
    .score
}

/// Median render times.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Times {
    /// Process CPU seconds of the render (every thread).
    pub cpu_s: f64,
    /// Wall seconds of the render.
    pub wall_s: f64,
    /// Wall seconds of the BVH build.
    pub build_s: f64,
    /// Renders timed.
    pub runs: usize,
}

/// What one setting cost and how far its image is from the reference.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// The setting's name (`grid-4-spec`).
    pub name: String,
    /// What it sets.
    pub settings: setting::SettingJson,
    /// Camera rays per pixel.
    pub rays_per_pixel: f64,
    /// Shadow rays per pixel.
    pub shadow_rays_per_pixel: f64,
    /// The times.
    pub time: Times,
    /// The error against the reference (`null` for BVH builders: the image is the same).
    pub error: Option<Error>,
    /// Which reference it was measured against (`grid-16-spec`).
    pub reference: Option<String>,
    /// Whether the error is larger than the reference's own (else the reference cannot
    /// tell this image from exact).
    pub resolved: bool,
    /// On the Pareto front of error against time (sampling settings only).
    pub pareto: bool,
    /// Camera samples that lose a light to their own surface (numerics settings).
    pub acne: Option<u64>,
    /// Rays that slip through a shared edge or vertex of the scene's meshes (numerics
    /// settings; `null` when the scene has no mesh).
    pub leaks: Option<u64>,
    /// Rays cast at shared mesh edges and vertices to count `leaks`.
    pub leak_rays: Option<u64>,
    #[serde(skip)]
    setting: Setting,
}

impl Record {
    /// The setting measured.
    #[must_use]
    pub fn setting(&self) -> Setting {
        self.setting
    }
}

/// A reference image and how converged it is.
#[derive(Debug, Clone, Serialize)]
pub struct Reference {
    /// Its name (`grid-16-spec`).
    pub name: String,
    /// The pattern.
    pub pattern: &'static str,
    /// Samples per axis.
    pub samples: u32,
    /// Samples per axis of the convergence check.
    pub lower_samples: u32,
    /// Its difference from the render at `lower_samples`: errors at most this are not
    /// resolved.
    pub convergence: Error,
    #[serde(skip)]
    image: RgbImage,
}

/// A whole cost report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Image width rendered.
    pub width: u32,
    /// Image height rendered.
    pub height: u32,
    /// Render threads.
    pub threads: usize,
    /// The time the Pareto front, the plot and the budget go by.
    pub clock: Clock,
    /// The references.
    pub references: Vec<Reference>,
    /// One record per setting, in order.
    pub records: Vec<Record>,
    /// The scene's own image settings, at the size rendered.
    #[serde(skip)]
    pub base: ImageSettings,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Process CPU seconds so far, every thread counted (at least the smallest positive
/// number, so that a difference of two is never negative on a coarse clock).
fn cpu_now() -> std::time::Duration {
    cpu_time::ProcessTime::now().as_duration()
}

/// One timed render.
struct Run {
    image: RgbImage,
    counts: crate::render::RayCounts,
    cpu_s: f64,
    wall_s: f64,
    build_s: f64,
}

fn render_once(
    scene: &Scene,
    image: ImageSettings,
    setting: &Setting,
    threads: Option<usize>,
) -> Result<Run, RenderError> {
    let mut scene = scene.clone();
    scene.image = image;
    let t = Instant::now();
    let accel = Accel::build(&mut scene.objects, setting.bvh());
    let build_s = t.elapsed().as_secs_f64();
    let options = RenderOptions {
        threads,
        progress: false,
        numerics: setting.numerics(),
        keep_linear: false,
        stream_png: false,
    };
    let (cpu0, wall0) = (cpu_now(), Instant::now());
    let r = crate::render::render(&scene, &accel, &options)?;
    let wall_s = wall0.elapsed().as_secs_f64();
    let cpu_s = cpu_now().saturating_sub(cpu0).as_secs_f64();
    Ok(Run {
        image: r.image,
        counts: r.counts,
        cpu_s,
        wall_s,
        build_s,
    })
}

/// The pattern of the reference a setting's image is measured against: stratified jitter
/// over the same pixel footprint (jitter converges on fine textures where a regular grid
/// keeps aliasing).
fn footprint(p: SamplePattern) -> SamplePattern {
    match p {
        SamplePattern::Spec | SamplePattern::JitteredCorner => SamplePattern::JitteredCorner,
        SamplePattern::Centered | SamplePattern::Jittered => SamplePattern::Jittered,
    }
}

/// The image settings of `scene` at `width` (the height scaled to keep the aspect ratio,
/// at least 1 pixel).
#[must_use]
pub fn resized(base: ImageSettings, width: Option<u32>) -> ImageSettings {
    match width {
        Some(w) if w != base.width => {
            let h = (u64::from(base.height) * u64::from(w) / u64::from(base.width)).max(1);
            ImageSettings {
                width: w,
                height: h as u32,
                ..base
            }
        }
        _ => base,
    }
}

/// Runs the sweep on `scene`.
///
/// # Errors
/// If a render cannot start its threads.
pub fn run(scene: &Scene, options: &Options) -> Result<Report, RenderError> {
    let base = resized(scene.image, options.width);
    let repeat = options.repeat.max(1);
    let say = |what: &str| {
        if let Some(p) = options.progress {
            p(what);
        }
    };
    // The references every setting with an image needs, in sweep order.
    let mut patterns: Vec<SamplePattern> = Vec::new();
    for s in options.settings.iter().filter(|s| s.has_image()) {
        let p = footprint(s.image(&base).pattern);
        if !patterns.contains(&p) {
            patterns.push(p);
        }
    }
    let r = options.reference_samples.max(2);
    let lower = (r * 3 / 4).max(1);
    let mut references = Vec::new();
    for pattern in patterns {
        let grid = |samples| Setting::Grid { samples, pattern };
        let (high, low) = (grid(r), grid(lower));
        say(&format!("reference {high}"));
        let image = render_once(scene, high.image(&base), &high, options.threads)?.image;
        say(&format!("convergence of the reference: {low}"));
        let low_image = render_once(scene, low.image(&base), &low, options.threads)?.image;
        references.push(Reference {
            name: high.to_string(),
            pattern: setting::pattern_name(pattern),
            samples: r,
            lower_samples: lower,
            convergence: Error::of(&image, &low_image),
            image,
        });
    }
    let pixels = f64::from(base.width) * f64::from(base.height);
    let mut records = Vec::new();
    for s in &options.settings {
        let img = s.image(&base);
        let mut runs = Vec::new();
        for k in 0..repeat {
            say(&format!("{s} ({}/{repeat})", k + 1));
            runs.push(render_once(scene, img, s, options.threads)?);
        }
        let first = &runs[0];
        let reference = s.has_image().then(|| {
            let p = setting::pattern_name(footprint(img.pattern));
            references
                .iter()
                .find(|r| r.pattern == p)
                .expect("a reference for every pattern")
        });
        let error = reference.map(|r| Error::of(&r.image, &first.image));
        let resolved = match (error, reference) {
            (Some(e), Some(r)) => e.rmse > r.convergence.rmse,
            _ => false,
        };
        let audit = if let Setting::Numerics { .. } = s {
            say(&format!("{s}: acne and leaks"));
            let mut scene = scene.clone();
            scene.image = img;
            Some(crate::render::acne::audit(&scene, s.numerics()))
        } else {
            None
        };
        records.push(Record {
            name: s.to_string(),
            settings: s.describe(&base),
            rays_per_pixel: first.counts.primary as f64 / pixels,
            shadow_rays_per_pixel: first.counts.shadow as f64 / pixels,
            time: Times {
                cpu_s: median(runs.iter().map(|r| r.cpu_s).collect()),
                wall_s: median(runs.iter().map(|r| r.wall_s).collect()),
                build_s: median(runs.iter().map(|r| r.build_s).collect()),
                runs: runs.len(),
            },
            error,
            reference: reference.map(|r| r.name.clone()),
            resolved,
            pareto: false,
            acne: audit.map(|a| a.acne),
            leaks: audit.and_then(|a| a.leaks),
            leak_rays: audit.and_then(|a| a.leak_rays),
            setting: *s,
        });
    }
    mark_pareto(&mut records, options.clock);
    Ok(Report {
        width: base.width,
        height: base.height,
        threads: options.threads.unwrap_or_else(rayon::current_num_threads),
        clock: options.clock,
        references,
        records,
        base,
    })
}

/// Marks the sampling settings no other sampling setting beats in both time (on `clock`)
/// and RMSE.
fn mark_pareto(records: &mut [Record], clock: Clock) {
    let points: Vec<(usize, f64, f64)> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.setting.is_sampling())
        .filter_map(|(i, r)| r.error.map(|e| (i, clock.of(&r.time), e.rmse)))
        .collect();
    for &(i, t, e) in &points {
        let beaten = points
            .iter()
            .any(|&(j, t2, e2)| j != i && t2 <= t && e2 <= e && (t2 < t || e2 < e));
        records[i].pareto = !beaten;
    }
}

/// Why no setting fits a request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Unmet {
    /// Every setting takes longer than the budget.
    #[error(
        "no setting renders within {budget_s} s ({clock} time); the cheapest is {cheapest} at {cheapest_s:.4} s"
    )]
    Budget {
        /// The budget, seconds.
        budget_s: f64,
        /// `wall` or `CPU`.
        clock: &'static str,
        /// The cheapest setting.
        cheapest: String,
        /// Its seconds.
        cheapest_s: f64,
    },
    /// No setting reaches the PSNR.
    #[error("no setting reaches {target_db} dB; the best is {best} at {best_db:.2} dB{note}")]
    Psnr {
        /// The target.
        target_db: f64,
        /// The most accurate setting.
        best: String,
        /// Its PSNR.
        best_db: f64,
        /// A remark on the reference's own convergence, if it limits what can be seen.
        note: String,
    },
    /// The report has no sampling setting to choose from.
    #[error("the report has no grid or adaptive setting to choose from")]
    Nothing,
}

/// A recommended setting.
#[derive(Debug, Clone, Serialize)]
pub struct Recommendation {
    /// What was asked: `within 0.5 s` or `at least 40 dB`.
    pub request: String,
    /// The setting's name.
    pub name: String,
    /// Its seconds on the report's clock.
    pub seconds: f64,
    /// `wall` or `CPU`.
    pub clock: &'static str,
    /// Its PSNR.
    pub psnr_db: f64,
    /// Whether its error is resolved by the reference.
    pub resolved: bool,
    /// The `image` line to paste into the scene (at the scene's own size).
    pub ron: String,
}

impl Report {
    fn candidates(&self) -> impl Iterator<Item = (&Record, Error)> {
        self.records
            .iter()
            .filter(|r| r.setting.is_sampling())
            .filter_map(|r| r.error.map(|e| (r, e)))
    }

    fn recommend(
        &self,
        r: &Record,
        e: Error,
        request: String,
        scene: &ImageSettings,
    ) -> Recommendation {
        Recommendation {
            request,
            name: r.name.clone(),
            seconds: self.clock.of(&r.time),
            clock: self.clock.name(),
            psnr_db: e.psnr_db,
            resolved: r.resolved,
            ron: r.setting.ron(scene).unwrap_or_default(),
        }
    }

    /// The most accurate sampling setting whose render takes at most `budget_s` seconds
    /// (on the report's clock); settings the reference does not resolve count as equally accurate, and
    /// the cheapest of them wins. `scene` gives the size of the RON line.
    ///
    /// # Errors
    /// If every setting takes longer (naming the cheapest).
    pub fn within_budget(
        &self,
        budget_s: f64,
        scene: &ImageSettings,
    ) -> Result<Recommendation, Unmet> {
        let c = self.clock;
        let cheapest = self
            .candidates()
            .min_by(|a, b| c.of(&a.0.time).total_cmp(&c.of(&b.0.time)))
            .ok_or(Unmet::Nothing)?;
        let best = self
            .candidates()
            .filter(|(r, _)| c.of(&r.time) <= budget_s)
            .max_by(|(ra, ea), (rb, eb)| {
                // Unresolved errors tie at the top; then the cheaper wins.
                let key =
                    |r: &Record, e: &Error| if r.resolved { e.psnr_db } else { f64::INFINITY };
                key(ra, ea)
                    .total_cmp(&key(rb, eb))
                    .then(c.of(&rb.time).total_cmp(&c.of(&ra.time)))
            });
        match best {
            Some((r, e)) => Ok(self.recommend(r, e, format!("within {budget_s} s"), scene)),
            None => Err(Unmet::Budget {
                budget_s,
                clock: c.name(),
                cheapest: cheapest.0.name.clone(),
                cheapest_s: c.of(&cheapest.0.time),
            }),
        }
    }

    /// The cheapest sampling setting whose PSNR is at least `target_db`.
    ///
    /// # Errors
    /// If none reaches it (naming the best).
    pub fn reaching_psnr(
        &self,
        target_db: f64,
        scene: &ImageSettings,
    ) -> Result<Recommendation, Unmet> {
        let c = self.clock;
        let found = self
            .candidates()
            .filter(|(_, e)| e.psnr_db >= target_db)
            .min_by(|a, b| c.of(&a.0.time).total_cmp(&c.of(&b.0.time)));
        if let Some((r, e)) = found {
            return Ok(self.recommend(r, e, format!("at least {target_db} dB"), scene));
        }
        let (best, e) = self
            .candidates()
            .max_by(|a, b| a.1.psnr_db.total_cmp(&b.1.psnr_db))
            .ok_or(Unmet::Nothing)?;
        let limit = self
            .references
            .iter()
            .map(|r| r.convergence.psnr_db)
            .fold(f64::INFINITY, f64::min);
        let note = if target_db > limit {
            format!(
                " (the reference itself is converged only to {limit:.2} dB: raise --reference-samples to measure more)"
            )
        } else {
            String::new()
        };
        Err(Unmet::Psnr {
            target_db,
            best: best.name.clone(),
            best_db: e.psnr_db,
            note,
        })
    }
}

/// An adaptive setting as `(samples, threshold, depth)`, for tests and callers that build
/// sweeps of their own.
#[must_use]
pub fn adaptive(samples: u32, threshold: f32, depth: u32) -> Setting {
    Setting::Adaptive {
        samples,
        adaptive: Adaptive { threshold, depth },
    }
}
