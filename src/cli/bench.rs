//! `ronray bench`: time whole renders of the benchmark scenes, and cast rays at the bunny.
//!
//! Each scene is rendered by a child `ronray render --stats-json` process, so the figures
//! are those of a whole process (start-up, load, build, render, write) and each gets its
//! own peak memory; the median of `--runs` runs is shown. The ray-casting benchmark runs in
//! this process on one thread: every camera ray of the bench bunny scene, intersected with
//! the scene and not shaded (primary), and random rays through the bunny's box
//! (incoherent).

use super::Outcome;
use super::args::BenchArgs;
use super::report::eprint_error;
use crate::accel::{Accel, Scratch, SplitMethod};
use crate::geom::numerics::Robust;
use crate::geom::{Ray, Shape};
use crate::render::sampler::Sampler;
use crate::scene::load;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The medians of one scene's runs.
#[derive(Debug, Clone, Serialize)]
pub struct SceneTiming {
    /// The scene file.
    pub scene: String,
    /// Whole process, start to exit.
    pub wall_s: f64,
    /// Reading and checking the scene and its models.
    pub load_s: f64,
    /// Building the BVHs.
    pub build_s: f64,
    /// Tracing.
    pub render_s: f64,
    /// Encoding and writing the PNG.
    pub write_s: f64,
    /// Camera rays.
    pub primary: u64,
    /// Shadow rays.
    pub shadow: u64,
    /// (primary + shadow) / render time, in millions per second.
    pub mrays_per_s: f64,
    /// Peak resident memory, in MB.
    pub peak_rss_mb: Option<f64>,
}

/// The ray-casting figures.
#[derive(Debug, Clone, Serialize)]
pub struct RayCasting {
    /// The scene cast against.
    pub scene: String,
    /// Camera rays per second on one thread, in millions (best of the runs).
    pub primary_mrays_per_s: f64,
    /// Share of camera rays that hit.
    pub primary_hit_share: f64,
    /// Random rays per second on one thread, in millions (best of the runs).
    pub incoherent_mrays_per_s: f64,
    /// Share of random rays that hit.
    pub incoherent_hit_share: f64,
}

/// Runs `ronray bench`.
#[must_use]
pub fn run(args: &BenchArgs) -> Outcome {
    let scenes = if args.scenes.is_empty() {
        default_scenes()
    } else {
        args.scenes.clone()
    };
    if scenes.is_empty() && !args.rays_only {
        eprint_error(
            "no scenes to benchmark: scenes/bench/*.ron not found; run from the repository root",
        );
        return Outcome::Error;
    }
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprint_error(&format!("cannot find the ronray executable: {e}"));
            return Outcome::Error;
        }
    };
    let dir = std::env::temp_dir().join(format!("ronray-bench-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprint_error(&format!("cannot create {}: {e}", dir.display()));
        return Outcome::Error;
    }
    let mut timings = Vec::new();
    let mut failed = false;
    if !args.rays_only {
        println!(
            "{:<28} {:>7} {:>7} {:>7} {:>8} {:>7} {:>9} {:>9} {:>8} {:>8}",
            "scene",
            "wall s",
            "load s",
            "build s",
            "render s",
            "write s",
            "primary",
            "shadow",
            "Mrays/s",
            "peak MB"
        );
        for scene in &scenes {
            match time_scene(&exe, scene, &dir, args) {
                Ok(t) => {
                    println!(
                        "{:<28} {:>7.3} {:>7.3} {:>7.3} {:>8.3} {:>7.3} {:>9} {:>9} {:>8.2} {:>8}",
                        t.scene,
                        t.wall_s,
                        t.load_s,
                        t.build_s,
                        t.render_s,
                        t.write_s,
                        t.primary,
                        t.shadow,
                        t.mrays_per_s,
                        t.peak_rss_mb.map_or("-".to_owned(), |m| format!("{m:.0}"))
                    );
                    timings.push(t);
                }
                Err(message) => {
                    eprint_error(&message);
                    failed = true;
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    let rays = if args.no_rays {
        None
    } else {
        match ray_casting(&args.ray_scene, args.runs.max(1)) {
            Ok(r) => {
                println!(
                    "ray casting on {} (1 thread): primary {:.2} Mrays/s ({:.0} % hit), incoherent {:.2} Mrays/s ({:.0} % hit)",
                    r.scene,
                    r.primary_mrays_per_s,
                    100.0 * r.primary_hit_share,
                    r.incoherent_mrays_per_s,
                    100.0 * r.incoherent_hit_share
                );
                Some(r)
            }
            Err(message) => {
                eprint_error(&message);
                failed = true;
                None
            }
        }
    };
    if let Some(path) = &args.json {
        let value = serde_json::json!({ "threads": args.threads, "runs": args.runs, "scenes": timings, "ray_casting": rays });
        let mut text = serde_json::to_string_pretty(&value).expect("timings serialise");
        text.push('\n');
        if let Err(e) = crate::render::image::write_atomically(path, text.as_bytes()) {
            eprint_error(&e.to_string());
            return Outcome::Error;
        }
    }
    if failed {
        Outcome::Error
    } else {
        Outcome::Success
    }
}

fn default_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("scenes/bench")
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_scene(
    exe: &Path,
    scene: &Path,
    dir: &Path,
    args: &BenchArgs,
) -> Result<SceneTiming, String> {
    let out = dir.join("out.png");
    let json = dir.join("stats.json");
    let mut runs = Vec::new();
    for _ in 0..args.runs.max(1) {
        let mut cmd = Command::new(exe);
        cmd.arg("render")
            .arg(scene)
            .arg("-o")
            .arg(&out)
            .arg("--stats-json")
            .arg(&json)
            .arg("--progress")
            .arg("never");
        if let Some(t) = args.threads {
            cmd.arg("--threads").arg(t.to_string());
        }
        cmd.arg("--bvh").arg(args.bvh.name());
        let start = Instant::now();
        let o = cmd
            .output()
            .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
        let wall = start.elapsed().as_secs_f64();
        if !o.status.success() {
            // The child's own report, indented, so that it reads as quoted and not as a
            // second error of this process.
            let quoted: String = String::from_utf8_lossy(&o.stderr)
                .trim_end()
                .lines()
                .map(|l| format!("    {l}\n"))
                .collect();
            return Err(format!(
                "rendering {} failed ({}); `ronray render` said:\n{quoted}{}",
                scene.display(),
                o.status,
                if scene.starts_with("scenes/bench") {
                    "(the generated models come from bench/setup.sh)\n"
                } else {
                    ""
                }
            ));
        }
        let text = std::fs::read_to_string(&json)
            .map_err(|e| format!("cannot read {}: {e}", json.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| format!("bad statistics from ronray render: {e}"))?;
        runs.push((wall, v));
    }
    let f =
        |k: &dyn Fn(&serde_json::Value) -> f64| median(runs.iter().map(|(_, v)| k(v)).collect());
    let time = |name: &'static str| {
        move |v: &serde_json::Value| v["time"][name].as_f64().unwrap_or(f64::NAN)
    };
    let last = &runs[runs.len() - 1].1;
    let primary = last["rays"]["primary"].as_u64().unwrap_or(0);
    let shadow = last["rays"]["shadow"].as_u64().unwrap_or(0);
    let render_s = f(&time("render_s"));
    Ok(SceneTiming {
        scene: scene.display().to_string(),
        wall_s: median(runs.iter().map(|(w, _)| *w).collect()),
        load_s: f(&time("load_s")),
        build_s: f(&time("build_s")),
        render_s,
        write_s: f(&time("write_s")),
        primary,
        shadow,
        mrays_per_s: (primary + shadow) as f64 / render_s / 1e6,
        peak_rss_mb: last["peak_rss_mb"].as_f64(),
    })
}

fn ray_casting(scene: &Path, runs: usize) -> Result<RayCasting, String> {
    let loaded = load(scene).map_err(|e| format!("cannot load {}: {e}", scene.display()))?;
    let mut scene_data = loaded.scene;
    let accel = Accel::build(&mut scene_data.objects, SplitMethod::Sah);
    let img = scene_data.image;
    let sampler = Sampler::new(img.width, img.height, img.samples, img.pattern);
    let mut primary = Vec::with_capacity(img.width as usize * img.height as usize);
    for py in 0..img.height {
        for px in 0..img.width {
            for (x, y) in sampler.points(px, py) {
                primary.push(scene_data.camera.ray(x, y));
            }
        }
    }
    // Random rays through the box of the bounded objects (the bunny), from anywhere in a
    // box twice its size, in uniformly random directions.
    let bounds = scene_data
        .objects
        .iter()
        .filter(|o| !matches!(o.shape, Shape::Plane(_)))
        .fold(crate::geom::Aabb::EMPTY, |b, o| b.union(o.shape.bounds()));
    if bounds.is_empty() {
        return Err(format!(
            "{} has no bounded objects to cast random rays at",
            scene.display()
        ));
    }
    let (c, e) = (bounds.centroid(), bounds.extent());
    let mut rng = crate::rng::Rng::seeded(0x853c_49e6_748f_ea9b);
    let incoherent: Vec<Ray> = (0..primary.len())
        .map(|_| {
            let o = c + (glam::Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * 2.0 * e;
            let z = 2.0 * rng.f32() - 1.0;
            let phi = std::f32::consts::TAU * rng.f32();
            let r = (1.0 - z * z).max(0.0).sqrt();
            Ray::new(
                o,
                glam::Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize(),
            )
        })
        .collect();
    let cast = |rays: &[Ray]| {
        let mut scratch = Scratch::default();
        let mut best = f64::INFINITY;
        let mut hits = 0;
        for _ in 0..runs {
            hits = 0;
            let t = Instant::now();
            for ray in rays {
                hits += usize::from(
                    accel
                        .intersect::<Robust>(
                            &scene_data.objects,
                            ray,
                            1e-5,
                            f32::INFINITY,
                            &mut scratch,
                        )
                        .is_some(),
                );
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        (
            rays.len() as f64 / best / 1e6,
            hits as f64 / rays.len() as f64,
        )
    };
    let (p, ph) = cast(&primary);
    let (i, ih) = cast(&incoherent);
    Ok(RayCasting {
        scene: scene.display().to_string(),
        primary_mrays_per_s: p,
        primary_hit_share: ph,
        incoherent_mrays_per_s: i,
        incoherent_hit_share: ih,
    })
}
