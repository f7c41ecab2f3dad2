//! `ronray render`: load, build, trace, write; and say what it cost.

use super::Outcome;
use super::args::{RenderArgs, When};
use super::report::{eprint_diagnostics, eprint_error};
use crate::accel::{Accel, AccelStats, SplitMethod};
use crate::error::ErrorKind;
use crate::render::{PhaseTimes, RayCounts, RenderOptions, render};
use crate::scene::load;
use serde::Serialize;
use std::io::IsTerminal;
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
    /// Samples per axis.
    pub samples: u32,
    /// Render threads used.
    pub threads: usize,
    /// Rays by kind.
    pub rays: RayCounts,
    /// The acceleration structure.
    pub bvh: AccelStats,
    /// Seconds per phase.
    pub time: PhaseTimes,
    /// Seconds from start to finish.
    pub total_s: f64,
}

/// Runs `ronray render`.
#[must_use]
pub fn run(args: &RenderArgs) -> Outcome {
    let start = Instant::now();
    let loaded = match load(&args.scene) {
        Ok(l) => l,
        Err(e) => {
            eprint_diagnostics(&e.diagnostics, args.color);
            let unreadable = e.diagnostics.len() == 1
                && e.diagnostics[0].location.is_none()
                && matches!(e.kind(), Some(ErrorKind::NotFound | ErrorKind::Io));
            if !unreadable {
                eprint_error(&format!(
                    "{} is not a valid scene; nothing was rendered",
                    args.scene.display()
                ));
            }
            return if unreadable {
                Outcome::Error
            } else {
                Outcome::Failure
            };
        }
    };
    eprint_diagnostics(&loaded.warnings, args.color);
    let mut scene = loaded.scene;
    let load_s = start.elapsed().as_secs_f64();

    let t = Instant::now();
    let accel = Accel::build(&mut scene.objects, SplitMethod::Spec);
    let build_s = t.elapsed().as_secs_f64();

    let threads = args.threads.map(usize::from);
    let progress = match args.progress {
        When::Always => true,
        When::Never => false,
        When::Auto => std::io::stderr().is_terminal(),
    };
    let t = Instant::now();
    let rendered = match render(&scene, &accel, &RenderOptions { threads, progress }) {
        Ok(r) => r,
        Err(e) => {
            eprint_error(&e.to_string());
            return Outcome::Error;
        }
    };
    let render_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    if let Err(e) = rendered.image.write_png(&args.output) {
        eprint_error(&e.to_string());
        return Outcome::Error;
    }
    let write_s = t.elapsed().as_secs_f64();

    let stats = RenderStats {
        scene: args.scene.display().to_string(),
        output: args.output.display().to_string(),
        width: scene.image.width,
        height: scene.image.height,
        samples: scene.image.samples,
        threads: threads.unwrap_or_else(rayon::current_num_threads),
        rays: rendered.counts,
        bvh: accel.stats(),
        time: PhaseTimes {
            load_s,
            build_s,
            render_s,
            write_s,
        },
        total_s: start.elapsed().as_secs_f64(),
    };
    if args.stats {
        print_stats(&stats);
    }
    if let Some(path) = &args.stats_json {
        let mut json = serde_json::to_string_pretty(&stats).expect("stats serialise");
        json.push('\n');
        if let Err(e) = crate::render::image::write_atomically(path, json.as_bytes()) {
            eprint_error(&e.to_string());
            return Outcome::Error;
        }
    }
    Outcome::Success
}

fn print_stats(s: &RenderStats) {
    println!(
        "scene   {} -> {} ({} x {}, {} x {} samples, {} threads)",
        s.scene, s.output, s.width, s.height, s.samples, s.samples, s.threads
    );
    let r = &s.rays;
    println!(
        "rays    primary {} ({} hit), shadow {} ({} blocked), total {}",
        r.primary,
        r.primary_hits,
        r.shadow,
        r.shadow_blocked,
        r.primary + r.shadow
    );
    let b = &s.bvh;
    println!(
        "bvh     top level: {} inner nodes, {} leaves, depth {}, largest leaf {}; {} unbounded (planes)",
        b.top.inner_nodes, b.top.leaves, b.top.depth, b.top.largest_leaf, b.unbounded
    );
    for (object, m) in &b.meshes {
        println!(
            "        objects[{object}] mesh: {} triangles, {} inner nodes, {} leaves, depth {}, largest leaf {}",
            m.items, m.inner_nodes, m.leaves, m.depth, m.largest_leaf
        );
    }
    let t = &s.time;
    println!(
        "time    load {:.3} s, build {:.3} s, render {:.3} s, write {:.3} s, total {:.3} s",
        t.load_s, t.build_s, t.render_s, t.write_s, s.total_s
    );
}
