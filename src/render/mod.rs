//! Rendering: camera, sampling, tracing and image output.
//!
//! Every pixel is a pure function of the scene and its coordinates, so rows can be traced
//! on any number of threads in any order and the bytes come out the same.

pub mod acne;
pub mod adaptive;
pub(crate) mod camera;
pub mod cull;
pub mod effects;
pub(crate) mod error;
pub(crate) mod image;
pub mod limits;
pub mod output;
pub mod png_stream;
pub mod progress;
pub mod region;
pub mod sampler;
pub mod schedule;
pub(crate) mod stats;
pub mod tile;
pub(crate) mod tracer;

pub use adaptive::Adaptive;
pub use camera::{Camera, Handedness, RenderingSpace};
pub use error::RenderError;
pub use image::{RgbImage, Transfer};
pub use region::{Region, TileSpec};
pub use sampler::SamplePattern;
pub use stats::{PhaseTimes, RayCounts};
pub use tracer::{Tracer, secondary_origin};

use crate::accel::{Accel, Scratch};
use crate::geom::numerics::{Kernel, Numerics};
use crate::scene::Scene;

/// The image a scene asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels (>= 1).
    pub width: u32,
    /// Height in pixels (>= 1).
    pub height: u32,
    /// Samples per axis (>= 1): `samples^2` camera rays per pixel.
    pub samples: u32,
    /// Where the samples go inside a pixel.
    pub pattern: SamplePattern,
    /// How colours become 8-bit values.
    pub transfer: Transfer,
    /// Adaptive supersampling: `samples x samples` cells per pixel, each split where its
    /// corners differ ([`adaptive`]); `None` traces the full grid.
    pub adaptive: Option<Adaptive>,
}

/// How to run a render (not part of the scene: the same scene gives the same bytes
/// whatever these are).
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Worker threads; `None` uses rayon's default (every core, or `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// Show a progress bar on standard error.
    pub progress: bool,
    /// The numerical methods (robust by default; the naive ones exist to be measured).
    pub numerics: Numerics,
    /// Keep the linear colours before quantising (for OpenEXR output).
    pub keep_linear: bool,
    /// Encode the image as PNG while it renders ([`png_stream`]), for a PNG file: the
    /// same bytes as encoding it after, ready when the last row is traced.
    pub stream_png: bool,
}

/// A finished render.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The pixels.
    pub image: RgbImage,
    /// The rays it cast.
    pub counts: RayCounts,
    /// The linear colours, `width * height * 3` channels in [0, 1], when
    /// [`RenderOptions::keep_linear`] asked for them.
    pub linear: Option<Vec<f32>>,
    /// The image's PNG file, when [`RenderOptions::stream_png`] asked for it (the bytes
    /// [`RgbImage::to_png`] gives).
    pub png: Option<Vec<u8>>,
}

impl Rendered {
    /// The picture, for [`output::write_picture`].
    #[must_use]
    pub fn picture(&self) -> output::Picture<'_> {
        output::Picture {
            image: &self.image,
            linear: self.linear.as_deref(),
            png: self.png.as_deref(),
        }
    }
}

/// Renders `scene` with its acceleration structure.
///
/// # Errors
/// If the thread pool cannot be started.
pub fn render(
    scene: &Scene,
    accel: &Accel,
    options: &RenderOptions,
) -> Result<Rendered, RenderError> {
    let full = Region::full(scene.image.width, scene.image.height);
    render_region(scene, accel, options, full)
}

/// Renders the pixels of `region` of the scene's image: an image of the region's size
/// whose pixels are exactly those the whole image has there.
///
/// # Errors
/// If the region reaches outside the image, or the thread pool cannot be started.
pub fn render_region(
    scene: &Scene,
    accel: &Accel,
    options: &RenderOptions,
    region: Region,
) -> Result<Rendered, RenderError> {
    region
        .check_within(scene.image.width, scene.image.height)
        .map_err(|message| RenderError::Region { message })?;
    crate::with_tracer!(options.numerics, scene.plan.tracer(), K, E => {
        render_with::<K, E>(scene, accel, options, region)
    })
}

fn render_with<K: Kernel, E: effects::Effects>(
    scene: &Scene,
    accel: &Accel,
    options: &RenderOptions,
    region: Region,
) -> Result<Rendered, RenderError> {
    let workers = schedule::Workers::new(options.threads).map_err(|e| RenderError::Threads {
        threads: options.threads.unwrap_or(0),
        message: e.to_string(),
    })?;
    let (width, height) = (region.width(), region.height());
    let (x0, y0) = (region.x0, region.y0);
    let encoder = image::Encoder::new(scene.image.transfer);
    let tracer = Tracer::<K, E>::new(scene, accel);
    let progress = progress::Progress::new(options.progress, height);
    let row_bytes = width as usize * 3;
    let mut pixels = vec![0u8; row_bytes * height as usize];
    let mut linear = if options.keep_linear {
        vec![0f32; row_bytes * height as usize]
    } else {
        Vec::new()
    };
    // One row: its pixels, and its linear colours beside them (an empty slice when not
    // kept), counted into the thread's `counts` with the thread's traversal stacks.
    let trace_row = |py: usize,
                     row: &mut [u8],
                     linear_row: &mut [f32],
                     counts: &mut RayCounts,
                     scratch: &mut Scratch| {
        let py = y0 + py as u32;
        tracer.row(py, x0, &encoder, row, linear_row, counts, scratch);
        progress.row_done();
    };
    // Blocks of whole rows, top to bottom, with their linear colours when kept.
    let rows = schedule::Rows::new(
        &mut pixels,
        &mut linear,
        row_bytes,
        schedule::block_rows(width),
        workers.count(),
    );
    // The PNG, fed each block's rows in order as they are finished.
    let stream = options
        .stream_png
        .then(|| schedule::InOrder::new(row_bytes, png_stream::PngStream::new(width, height)));
    // Each thread's stacks (two of them boxed) are made once, not once a row: what a walk
    // leaves in them never changes what the next finds (accel::Scratch).
    let per_thread = workers.run(|| {
        let mut counts = RayCounts::default();
        let mut scratch = Scratch::default();
        while let Some(block) = rows.next() {
            for (j, row) in block.pixels.chunks_mut(row_bytes).enumerate() {
                let linear_row = block
                    .linear
                    .get_mut(j * row_bytes..(j + 1) * row_bytes)
                    .unwrap_or_default();
                trace_row(
                    block.first_row + j,
                    row,
                    linear_row,
                    &mut counts,
                    &mut scratch,
                );
            }
            if let Some(stream) = &stream {
                stream.finished(block.first_row, block.pixels);
            }
        }
        counts
    });
    let counts = per_thread
        .into_iter()
        .fold(RayCounts::default(), |mut a, b| {
            a += b;
            a
        });
    progress.finish();
    let stream = stream.map(schedule::InOrder::into_sink);
    let image = RgbImage {
        width,
        height,
        pixels,
    };
    let png = stream.and_then(|s| s.finish(&image));
    Ok(Rendered {
        image,
        counts,
        linear: options.keep_linear.then_some(linear),
        png,
    })
}
