//! `ronray render`: load, build, trace, write; and say what it cost.

use super::Outcome;
use super::args::{RenderArgs, When};
use super::report::{eprint_diagnostics, eprint_error, refuse_scene};
use crate::accel::{Accel, AccelStats};
use crate::render::limits::{Cost, Limits};
use crate::render::output::{
    OutputFormat, check_image_output, check_writable, default_output, write_picture,
};
use crate::render::tile::{PixelSettings, Sidecar, write_part};
use crate::render::{PhaseTimes, RayCounts, Region, RenderOptions, render_region};
use crate::scene::ReadPolicy;
use crate::scene::load::load_in_with;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Everything `--stats` reports.
#[derive(Debug, Clone, Serialize)]
pub struct RenderStats {
    /// The scene file.
    pub scene: String,
    /// The image written.
    pub output: String,
    /// Image size and samples per axis.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per axis (the starting grid's, under adaptive sampling).
    pub samples: u32,
    /// Under adaptive sampling, the finest grid's samples per axis.
    pub adaptive_finest: Option<u32>,
    /// The part rendered (`--tile`, `--region`); `None` for the whole image.
    pub region: Option<Region>,
    /// Render threads used.
    pub threads: usize,
    /// Rays by kind.
    pub rays: RayCounts,
    /// The numerical methods used.
    pub numerics: &'static str,
    /// The acceleration structure.
    pub bvh: AccelStats,
    /// Seconds per phase.
    pub time: PhaseTimes,
    /// Seconds from start to finish.
    pub total_s: f64,
    /// Peak resident memory of the process, in MB (where the system tells).
    pub peak_rss_mb: Option<f64>,
}

/// Checks the outputs of a render before any work: the image's extension and folder, the
/// `--stats-json` file's folder, and that they are not one file. Prints the first problem.
///
/// # Errors
/// The outcome to exit with (a usage or I/O error).
pub fn check_outputs(image: &Path, stats_json: Option<&Path>) -> Result<OutputFormat, Outcome> {
    let report = |e: crate::render::RenderError| {
        eprint_error(&e.to_string());
        Outcome::Error
    };
    let format = check_image_output(image).map_err(report)?;
    if let Some(json) = stats_json {
        check_writable(json).map_err(report)?;
        if same_file(image, json) {
            eprint_error(&format!(
                "the image and --stats-json are one file, {}; name two",
                image.display()
            ));
            return Err(Outcome::Error);
        }
    }
    Ok(format)
}

/// Whether two paths name the same file (the same folder and name).
fn same_file(a: &Path, b: &Path) -> bool {
    let folder = |p: &Path| {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::canonicalize(&dir).unwrap_or(dir)
    };
    a.file_name() == b.file_name() && folder(a) == folder(b)
}

/// The read policy of `--allow-dir` (none given: anything may be read).
///
/// # Errors
/// If a folder does not exist.
pub fn read_policy(dirs: &[std::path::PathBuf]) -> Result<ReadPolicy, String> {
    if dirs.is_empty() {
        Ok(ReadPolicy::anything())
    } else {
        ReadPolicy::only_in(dirs)
    }
}

/// Runs `ronray render`.
#[must_use]
pub fn run(args: &RenderArgs) -> Outcome {
    let start = Instant::now();
    super::interrupt::install();
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.scene));
    let format = match check_outputs(&output, args.stats_json.as_deref()) {
        Ok(f) => f,
        Err(outcome) => return outcome,
    };
    if (args.tile.is_some() || args.region.is_some()) && format != OutputFormat::Png {
        eprint_error(&format!(
            "cannot write {}: a tile or region is written as PNG, with its sidecar, for \
             `ronray assemble`; name it *.png",
            output.display()
        ));
        return Outcome::Error;
    }
    let policy = match read_policy(&args.allow_dir) {
        Ok(p) => p,
        Err(e) => {
            eprint_error(&e);
            return Outcome::Error;
        }
    };
    let loaded = match load_in_with(&args.scene, &policy, args.space) {
        Ok(l) => l,
        Err(e) => return refuse_scene(&e, &args.scene, "rendered", args.color),
    };
    eprint_diagnostics(&loaded.warnings, args.color);
    let mut scene = loaded.scene;
    let load_s = start.elapsed().as_secs_f64();

    // The part of the image to render, and whether the farm allows it.
    let (width, height) = (scene.image.width, scene.image.height);
    let region = match Region::of_part(args.tile, args.region, width, height) {
        Ok(r) => r,
        Err(e) => {
            eprint_error(&format!("{e}; nothing was rendered"));
            return Outcome::Error;
        }
    };
    let limits = Limits {
        max_pixels: args.max_pixels,
        max_rays: args.max_rays,
        max_triangles: args.max_triangles,
    };
    if let Err(broken) = limits.check(&Cost::of(&scene, region), scene.image.samples) {
        for b in &broken {
            eprint_error(b);
        }
        eprint_error(&format!(
            "{} is refused by the limits given; nothing was rendered",
            args.scene.display()
        ));
        return Outcome::Failure;
    }
    let method = args.bvh;
    let part = args.tile.is_some() || args.region.is_some();
    let numerics = args.numerics.name().unwrap_or("robust");
    let sidecar = if part {
        let settings = PixelSettings::new(&scene.image, numerics, args.space, method);
        match Sidecar::new(&args.scene, &loaded.imports, settings, region, args.tile) {
            Ok(s) => Some(s),
            Err(e) => {
                eprint_error(&e.to_string());
                return Outcome::Error;
            }
        }
    } else {
        None
    };

    let t = Instant::now();
    let accel = match super::guard::catch(|| Accel::build(&mut scene.objects, method)) {
        Ok(accel) => accel,
        Err(panic) => {
            eprint_error(&super::guard::report(&args.scene, &panic));
            return Outcome::Internal;
        }
    };
    let build_s = t.elapsed().as_secs_f64();

    let threads = args.threads.map(usize::from);
    let progress = match args.progress {
        When::Always => true,
        When::Never => false,
        When::Auto => std::io::stderr().is_terminal(),
    };
    let t = Instant::now();
    let options = RenderOptions {
        threads,
        progress,
        numerics: args.numerics,
        keep_linear: format.is_linear(),
        stream_png: format == OutputFormat::Png,
    };
    let rendered = match super::guard::catch(|| render_region(&scene, &accel, &options, region)) {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            eprint_error(&e.to_string());
            return Outcome::Error;
        }
        Err(panic) => {
            eprint_error(&super::guard::report(&args.scene, &panic));
            return Outcome::Internal;
        }
    };
    let render_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let written = match sidecar {
        Some(sidecar) => write_part(rendered.picture(), &output, sidecar),
        None => write_picture(rendered.picture(), &output)
            .inspect(|()| crate::render::tile::remove_stale_sidecar(&output)),
    };
    if let Err(e) = written {
        eprint_error(&e.to_string());
        return Outcome::Error;
    }
    let write_s = t.elapsed().as_secs_f64();
    let rays = rendered.counts;
    let bvh = accel.stats();
    let (width, height) = (scene.image.width, scene.image.height);
    let (samples, adaptive) = (scene.image.samples, scene.image.adaptive);
    release_in_background((scene, accel, rendered));

    let stats = RenderStats {
        scene: args.scene.display().to_string(),
        output: output.display().to_string(),
        width,
        height,
        samples,
        adaptive_finest: adaptive.map(|a| a.finest(samples)),
        region: part.then_some(region),
        threads: threads.unwrap_or_else(rayon::current_num_threads),
        rays,
        numerics,
        bvh,
        time: PhaseTimes {
            load_s,
            build_s,
            render_s,
            write_s,
        },
        total_s: start.elapsed().as_secs_f64(),
        peak_rss_mb: crate::render::stats::peak_rss_bytes().map(|b| b as f64 / 1e6),
    };
    if args.stats {
        print_stats(&stats);
    }
    if args.result_line {
        // The peer benchmark harness reads this line (../shared/bench/README.md).
        let result = serde_json::json!({
            "load_s": stats.time.load_s,
            "build_s": stats.time.build_s,
            "render_s": stats.time.render_s,
            "n_primary": stats.rays.primary,
            "hits": stats.rays.primary_hits,
            "n_shadow": stats.rays.shadow,
        });
        println!("RESULT {result}");
    }
    if let Some(path) = &args.stats_json {
        let mut json = serde_json::to_string_pretty(&stats).expect("stats serialise");
        json.push('\n');
        if let Err(e) = crate::render::image::write_atomically(path, json.as_bytes()) {
            eprint_error(&e.to_string());
            return Outcome::Error;
        }
    }
    if !args.quiet {
        eprintln!("{}", summary_line(&stats));
    }
    Outcome::Success
}

/// Gives the scene, its trees and the image back to the allocator on a thread of their
/// own: a big mesh's hundred-odd megabytes took 5-8 ms to unmap at the end of `run`, on
/// the path to the process's exit, which does not wait for that thread (the memory is the
/// system's again either way). In a long-lived caller the thread simply frees them.
fn release_in_background<T: Send + 'static>(value: T) {
    let spawned = std::thread::Builder::new()
        .name("ronray-release".into())
        .spawn(move || drop(value));
    // Without a thread (resources exhausted) the value was dropped here by the failed
    // spawn's closure, which is correct, only slower.
    drop(spawned);
}

/// The line a successful render prints on standard error, such as
/// `wrote demo.png: 640 x 480, 2 x 2 samples, 1345239 rays (1228800 primary), 0.17 s`.
#[must_use]
pub fn summary_line(s: &RenderStats) -> String {
    format!(
        "wrote {}: {}, {}, {} rays ({} primary), {:.2} s",
        s.output,
        size(s),
        sampling(s),
        s.rays.total(),
        s.rays.primary,
        s.total_s
    )
}

/// `640 x 480`, or for a part `640 x 120 part of 640 x 480, columns 0..640, rows 120..240`.
fn size(s: &RenderStats) -> String {
    match s.region {
        Some(r) => format!(
            "{} x {} part of {} x {}, columns {}..{}, rows {}..{}",
            r.x1 - r.x0,
            r.y1 - r.y0,
            s.width,
            s.height,
            r.x0,
            r.x1,
            r.y0,
            r.y1
        ),
        None => format!("{} x {}", s.width, s.height),
    }
}

/// `2 x 2 samples`, or under adaptive sampling `1 x 1 samples, adaptive up to 4 x 4`.
fn sampling(s: &RenderStats) -> String {
    match s.adaptive_finest {
        Some(f) => format!("{0} x {0} samples, adaptive up to {1} x {1}", s.samples, f),
        None => format!("{0} x {0} samples", s.samples),
    }
}

fn leaf_spread(b: &crate::accel::BvhStats) -> String {
    let sizes: Vec<String> = b
        .leaf_sizes
        .iter()
        .map(|(size, n)| format!("{size}:{n}"))
        .collect();
    sizes.join(" ")
}

fn print_stats(s: &RenderStats) {
    println!(
        "scene   {} -> {} ({}, {}, {} threads, {} numerics)",
        s.scene,
        s.output,
        size(s),
        sampling(s),
        s.threads,
        s.numerics
    );
    let r = &s.rays;
    println!(
        "rays    primary {} ({} hit), shadow {} ({} blocked), reflection {}, refraction {}, \
         total {}",
        r.primary,
        r.primary_hits,
        r.shadow,
        r.shadow_blocked,
        r.reflection,
        r.refraction,
        r.total()
    );
    let b = &s.bvh;
    let tree = |name: &str, t: &crate::accel::BvhStats| {
        println!(
            "{name}: {} items, {} inner nodes, {} leaves, depth {}, largest leaf {}, SAH cost {:.1}",
            t.items, t.inner_nodes, t.leaves, t.depth, t.largest_leaf, t.sah_cost
        );
        println!("        leaf sizes (items:leaves) {}", leaf_spread(t));
    };
    println!(
        "bvh     {} builder; {} unbounded objects (planes) kept outside the trees",
        b.method, b.unbounded
    );
    for (kind, layer) in &b.layers {
        tree(&format!("        {kind}"), layer);
    }
    for (object, m) in &b.meshes {
        tree(&format!("        objects[{object}] mesh"), m);
    }
    let inst = &b.instances;
    if inst.instances > 0 {
        println!(
            "        instances: {} placements of {} unique {}, each mesh read and built once",
            inst.instances,
            inst.unique_meshes,
            if inst.unique_meshes == 1 {
                "mesh"
            } else {
                "meshes"
            }
        );
        if let Some(top) = &inst.top {
            tree("        instances (top level)", top);
        }
        for (object, m) in &inst.meshes {
            tree(&format!("        objects[{object}] shared mesh"), m);
        }
    }
    let t = &s.time;
    println!(
        "time    load {:.3} s, build {:.3} s, render {:.3} s, write {:.3} s, total {:.3} s",
        t.load_s, t.build_s, t.render_s, t.write_s, s.total_s
    );
    if let Some(mb) = s.peak_rss_mb {
        println!("memory  peak {mb:.1} MB");
    }
    let secs = t.render_s.max(1e-9);
    println!(
        "speed   {:.2} Mrays/s ({:.2} M primary/s)",
        (r.primary + r.shadow) as f64 / secs / 1e6,
        r.primary as f64 / secs / 1e6
    );
}
