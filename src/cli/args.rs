//! The command line, as typed values (clap derive). The first paragraph of each doc comment
//! is the flag's `-h` text; the rest extends it for `--help`.

use crate::accel::SplitMethod;
use crate::render::camera::RenderingSpace;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// ronray renders scenes described in RON files.
///
/// Exit codes: 0 on success (a valid scene, warnings allowed; matching images); 1 when a
/// scene is invalid or images differ; 2 on a usage error or when a file cannot be read or
/// written; 70 on an internal error (a bug in ronray: please report it); 130 when Ctrl-C
/// interrupts `render` or `watch`.
#[derive(Debug, Parser)]
#[command(name = "ronray", version, about, long_about)]
pub struct Args {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to an image (PNG, JPEG, BMP, TIFF or OpenEXR, by the extension).
    ///
    /// Every output path is checked before the render starts (its folder exists and can be
    /// written, the extension is known); then the scene is validated; if either fails,
    /// the problems are printed and nothing is written. The image is written atomically: a
    /// failed or interrupted render never leaves a partial file at the output path. On
    /// success one line on standard error says what was written (`--quiet` silences it).
    Render(RenderArgs),
    /// Render a scene, then render it again whenever it or a file it imports changes.
    ///
    /// A quick low-resolution pass comes first, then the full image. An edit that makes the
    /// scene invalid prints the diagnostics and keeps the last good image. With --serve, a
    /// page in the browser shows the newest image and the current diagnostics. Ctrl-C stops
    /// it and leaves no partial file.
    Watch(crate::cli::watch::WatchArgs),
    /// Check scenes and print every problem found, with its place.
    ///
    /// Exit code 0 when every scene is valid (warnings allowed), 1 when any has an error,
    /// 2 when a scene file cannot be read.
    Validate(ValidateArgs),
    /// Print the JSON Schema of the scene format.
    Schema(SchemaArgs),
    /// Print a scene's effect plan: the effects it calls for and what calls for each,
    /// upper bounds of the rays per pixel by kind, object and triangle counts, BVH memory.
    Inspect(InspectArgs),
    /// Time renders of the benchmark scenes, and cast rays at the bunny.
    ///
    /// Each scene is rendered by a child `ronray render` process (whole-process wall time,
    /// per-phase times, rays, peak memory; the median of --runs). Then one thread casts
    /// every camera ray of the bunny scene, and as many random rays, and reports rays per
    /// second. The benchmark scenes' big models come from `bench/setup.sh`. A scene that
    /// fails is reported and the others are still timed; the exit code is then 2.
    Bench(BenchArgs),
    /// Compare two images: print how they differ, and check limits.
    ///
    /// Prints the mean absolute difference, the RMSE, the PSNR, the largest channel
    /// difference (and where it is) and the pixels off by more than --threshold, all in
    /// 8-bit units. The metrics are symmetric; the difference image is drawn over A.
    ///
    /// Exit code 0 when the images are within every limit given (always, when none is
    /// given), 1 when they break a limit or differ in size, 2 on a usage error or when a
    /// file cannot be read or written.
    Compare(CompareArgs),
    /// What accuracy costs in time: render a scene under a sweep of settings, time each,
    /// and measure its error against a high-sample reference.
    ///
    /// The sweep (README, "What accuracy costs in time"): samples per axis 1, 2, 3, 4, 6
    /// and 8 in the Spec, Centered and Jittered patterns; adaptive supersampling at
    /// several thresholds and depths; every numerical method (with its acne and leak
    /// counts); both BVH builders (time only). Errors are RMSE, PSNR, mean absolute
    /// difference, pixels over 16 and SSIM against the scene at --reference-samples per
    /// axis; times are the median render CPU and wall seconds of --repeat renders.
    ///
    /// Exit code 0 when the report is done (and --budget or --target-psnr is met); 1 when
    /// the scene is invalid, or no setting meets --budget or --target-psnr (the report is
    /// still printed and written); 2 on a usage error (an unknown setting name) or when a
    /// file cannot be read or written.
    Cost(CostArgs),
    /// Put the parts of an image rendered with `render --tile` or `--region` together.
    ///
    /// Each part is a PNG with its sidecar (`PART.png.json`). The parts must come from the
    /// same scene (by content: the scene file and every file it imports) and settings,
    /// and cover the image exactly once; the result is the image a single `render` writes,
    /// byte for byte, written atomically. Exit code 0 on success, 1 when a part is foreign,
    /// missing, duplicated, overlapping or does not match its sidecar (each named), 2 when a
    /// file cannot be read or written.
    Assemble(AssembleArgs),
}

/// `ronray render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (.ron).
    pub scene: PathBuf,
    /// Where to write the image; the extension picks the format.
    ///
    /// `.png`, `.jpg`/`.jpeg` (quality 95), `.bmp`, `.tif`/`.tiff` (8 bits per channel) or
    /// `.exr` (OpenEXR: the linear colours as 32-bit floats, before quantising). Default:
    /// the scene's path with `.png` (`scenes/demo.ron` renders to `scenes/demo.png`).
    #[arg(short, long, value_name = "OUT.png")]
    pub output: Option<PathBuf>,
    /// Print nothing on success (no summary line; warnings and errors still show).
    #[arg(short, long)]
    pub quiet: bool,
    /// Number of render threads.
    ///
    /// Default: every core, or RAYON_NUM_THREADS when it is set. The image is the same
    /// byte for byte whatever the number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Print what the render did: rays by kind, BVH shape, time per phase.
    #[arg(long)]
    pub stats: bool,
    /// Write the same statistics as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// When to show progress on standard error.
    ///
    /// `auto` shows it when standard error is a terminal; `always` shows a bar on a
    /// terminal and otherwise a line at every tenth of the rows.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub progress: When,
    /// How diagnostics are coloured.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
    /// How the BVHs are built.
    ///
    /// `sah` (the default) uses the surface area heuristic; `spec` is the original
    /// assignment's midpoint rule. Both give the same image, but where two surfaces are hit
    /// at exactly the same f32 distance (coplanar faces, a ray through a shared edge):
    /// which of them a pixel shows then follows the tree's traversal order.
    #[arg(long, value_enum, default_value_t = SplitMethod::Sah, value_name = "BUILDER")]
    pub bvh: SplitMethod,
    /// Numerical methods, for measuring what robustness costs.
    ///
    /// `robust` (the default) uses every fix; `naive` none; `naive-triangles`,
    /// `naive-spheres`, `naive-offsets` and `naive-boxes` switch one fix off (README,
    /// "Numerical robustness"). Only `robust` is meant for real renders.
    #[arg(long, default_value = "robust", value_name = "METHODS", value_parser = parse_numerics)]
    pub numerics: crate::geom::numerics::Numerics,
    /// Where the render's coordinates have their origin.
    ///
    /// `camera` (the default) moves the scene, in double precision as it is read, so that
    /// the camera sits at the origin: a scene far from the origin renders as it would at the
    /// origin. `world` keeps the scene's own coordinates, to see what single precision does
    /// far from the origin (README, "Numerical robustness").
    #[arg(long, value_enum, default_value_t = RenderingSpace::Camera, value_name = "SPACE")]
    pub space: RenderingSpace,
    /// Print a `RESULT {json}` line with setup and render times and ray counts, for the
    /// peer benchmark harness (`../shared/bench/run_peers.sh --extra`).
    #[arg(long)]
    pub result_line: bool,
    /// Render only tile K of N (K from 0): the image split into N bands of whole rows.
    ///
    /// Writes the part to OUT.png and its sidecar to OUT.png.json; `ronray assemble` puts
    /// the parts together. Tile K holds rows floor(K*H/N) up to floor((K+1)*H/N). Pixels do
    /// not depend on the split: the assembled image equals a single render byte for byte.
    #[arg(long, value_name = "K/N", conflicts_with = "region")]
    pub tile: Option<crate::render::TileSpec>,
    /// Render only the pixels in columns x0..x1 and rows y0..y1 (ends exclusive).
    ///
    /// Writes the part and its sidecar as --tile does.
    #[arg(long, value_name = "x0,y0,x1,y1", allow_hyphen_values = true)]
    pub region: Option<crate::render::Region>,
    /// Let the scene read files only inside DIR (repeatable).
    ///
    /// Every file the scene names (OBJ meshes, sphere lists) must lie inside one of the
    /// folders after `..` and symbolic links are resolved; a file outside is an error at
    /// the line that names it, and then no imported file is read. Without the flag a scene
    /// may read any file. The scene file itself is not restricted.
    #[arg(long, value_name = "DIR")]
    pub allow_dir: Vec<PathBuf>,
    /// Refuse to render more than N pixels (of the tile or region, when one is given).
    #[arg(long, value_name = "N")]
    pub max_pixels: Option<u64>,
    /// Refuse to cast more than N camera rays (pixels rendered times samples per pixel).
    #[arg(long, value_name = "N")]
    pub max_rays: Option<u64>,
    /// Refuse a scene with more than N triangles (single ones and those of meshes).
    #[arg(long, value_name = "N")]
    pub max_triangles: Option<u64>,
}

/// `ronray assemble`.
#[derive(Debug, clap::Args)]
pub struct AssembleArgs {
    /// Where to write the whole image (.png).
    #[arg(value_name = "OUT.png")]
    pub output: PathBuf,
    /// The parts: the PNGs `render --tile` or `--region` wrote (or their `.json` sidecars).
    #[arg(value_name = "PARTS", required = true)]
    pub parts: Vec<PathBuf>,
}

pub(crate) fn parse_numerics(s: &str) -> Result<crate::geom::numerics::Numerics, String> {
    use crate::geom::numerics::Numerics;
    Numerics::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Numerics::SUPPORTED.iter().map(|(n, _)| *n).collect();
        format!(
            "unknown numerics `{s}`; expected one of {}",
            names.join(", ")
        )
    })
}

/// `ronray validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// The scene files to check.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Output format of the diagnostics.
    ///
    /// `human` prints rustc-style snippets, a blank line after each, and a last line per
    /// file counting the errors and warnings; `short` one line per diagnostic
    /// (`file:line:column: error[kind]: path: message`); `json` one JSON object per line
    /// (and nothing else) with severity, kind, message, file, line, column and path, then
    /// help, notes and related places.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// How diagnostics are coloured (human format only).
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
    /// Let the scenes read files only inside DIR (repeatable), as `render --allow-dir`.
    #[arg(long, value_name = "DIR")]
    pub allow_dir: Vec<PathBuf>,
}

/// `ronray bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Scenes to time (default: every scenes/bench/*.ron).
    #[arg(value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Render threads (default: every core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Runs per scene (1 to 1000); the median is shown.
    #[arg(long, default_value_t = 3, value_name = "N",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub runs: usize,
    /// How the renders build their BVHs (`ronray render --bvh`).
    #[arg(long, value_enum, default_value_t = SplitMethod::Sah, value_name = "BUILDER")]
    pub bvh: SplitMethod,
    /// Only the ray-casting benchmark.
    #[arg(long, conflicts_with = "no_rays")]
    pub rays_only: bool,
    /// Skip the ray-casting benchmark.
    #[arg(long)]
    pub no_rays: bool,
    /// The scene the ray-casting benchmark uses.
    #[arg(long, default_value = "scenes/bench/bunny.ron", value_name = "SCENE")]
    pub ray_scene: PathBuf,
    /// Also write the figures as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// `ronray inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The scene file.
    #[arg(value_name = "SCENE")]
    pub scene: PathBuf,
    /// Print the plan as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// How the BVHs are built (as `render --bvh`), for their memory.
    #[arg(long, value_enum, default_value_t = SplitMethod::Sah, value_name = "BUILDER")]
    pub bvh: SplitMethod,
    /// How diagnostics are coloured.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
    /// Let the scene read files only inside DIR (repeatable), as `render --allow-dir`.
    #[arg(long, value_name = "DIR")]
    pub allow_dir: Vec<PathBuf>,
}

/// `ronray schema`.
#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// Write the schema to FILE instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// `ronray compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// The image to check (for example a fresh render).
    #[arg(value_name = "A.png")]
    pub a: PathBuf,
    /// The image to compare it with (for example a golden image).
    #[arg(value_name = "B.png")]
    pub b: PathBuf,
    /// A pixel is "over" when some channel differs by more than T (0..255).
    #[arg(long, value_name = "T", default_value_t = crate::compare::DEFAULT_THRESHOLD)]
    pub threshold: u8,
    /// Fail when the mean absolute difference per channel is above X (0..255).
    #[arg(long, value_name = "X", value_parser = non_negative, allow_negative_numbers = true)]
    pub max_mean: Option<f64>,
    /// Fail when the root mean square difference is above X (0..255).
    #[arg(long, value_name = "X", value_parser = non_negative, allow_negative_numbers = true)]
    pub max_rmse: Option<f64>,
    /// Fail when the PSNR is below DB decibels.
    #[arg(long, value_name = "DB", value_parser = non_negative, allow_negative_numbers = true)]
    pub min_psnr: Option<f64>,
    /// Fail when any channel of any pixel differs by more than N (0..255).
    #[arg(long, value_name = "N")]
    pub max_diff: Option<u8>,
    /// Fail when more than N pixels are over the threshold.
    #[arg(long, value_name = "N")]
    pub max_pixels_over: Option<u64>,
    /// Fail when more than P percent of the pixels are over the threshold.
    #[arg(long, value_name = "P", value_parser = percent, allow_negative_numbers = true)]
    pub max_percent_over: Option<f64>,
    /// Leave out the pixels that are white in MASK.png (red channel above 127).
    ///
    /// The mask must have the images' size. Left-out pixels count in no metric and are
    /// drawn darker in the difference image.
    #[arg(long, value_name = "MASK.png")]
    pub mask: Option<PathBuf>,
    /// Write a difference image to OUT.png.
    ///
    /// Unchanged pixels are a dimmed grey copy of A; pixels off by at most the threshold
    /// are blue, brighter the larger the difference; pixels over it are red, turning yellow
    /// towards a difference of 255. When only a few pixels are over, each is circled in
    /// magenta.
    #[arg(long, value_name = "OUT.png")]
    pub diff: Option<PathBuf>,
    /// Print the metrics and the broken limits as one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a number >= 0, found `{s}`")),
    }
}

fn percent(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if (0.0..=100.0).contains(&x) => Ok(x),
        _ => Err(format!("expected a percentage from 0 to 100, found `{s}`")),
    }
}

/// Whether to do something.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum When {
    /// When the output is a terminal.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// Diagnostic output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// rustc-style snippets.
    Human,
    /// One line per diagnostic.
    Short,
    /// One JSON object per line.
    Json,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("ronray").chain(args.iter().copied()))
    }

    #[test]
    fn render_takes_scene_output_and_threads() {
        let a = parse(&[
            "render",
            "scenes/demo.ron",
            "-o",
            "demo.png",
            "--threads",
            "2",
            "--stats",
        ])
        .unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!(r.scene, PathBuf::from("scenes/demo.ron"));
        assert_eq!(r.output, Some(PathBuf::from("demo.png")));
        assert_eq!(r.threads, Some(2));
        assert!(r.stats);
        assert_eq!(r.progress, When::Auto);
    }

    #[test]
    fn render_takes_a_builder_and_numerics() {
        use crate::geom::numerics::Numerics;
        let a = parse(&[
            "render",
            "a.ron",
            "-o",
            "a.png",
            "--bvh",
            "spec",
            "--numerics",
            "naive-boxes",
        ])
        .unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!(r.bvh, SplitMethod::Spec);
        assert_eq!(r.numerics, Numerics::from_name("naive-boxes").unwrap());
        let a = parse(&["render", "a.ron", "-o", "a.png"]).unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!((r.bvh, r.numerics), (SplitMethod::Sah, Numerics::ROBUST));
        assert!(parse(&["render", "a.ron", "-o", "a.png", "--numerics", "fast"]).is_err());
    }

    #[test]
    fn render_output_is_optional_and_threads_positive() {
        let Command::Render(r) = parse(&["render", "scenes/demo.ron"]).unwrap().command else {
            panic!("not render")
        };
        assert_eq!((r.output, r.quiet), (None, false));
        assert!(parse(&["render", "a.ron", "-o", "a.png", "--threads", "0"]).is_err());
        assert!(parse(&["render", "a.ron", "-o", "a.png", "--threads", "x"]).is_err());
    }

    #[test]
    fn validate_takes_many_scenes_and_a_format() {
        let a = parse(&["validate", "a.ron", "b.ron", "--format", "json"]).unwrap();
        let Command::Validate(v) = a.command else {
            panic!("not validate")
        };
        assert_eq!(v.scenes.len(), 2);
        assert_eq!(v.format, Format::Json);
        assert!(parse(&["validate"]).is_err());
    }

    #[test]
    fn bench_takes_scenes_runs_and_threads() {
        let a = parse(&[
            "bench",
            "a.ron",
            "--runs",
            "5",
            "--threads",
            "2",
            "--no-rays",
        ])
        .unwrap();
        let Command::Bench(b) = a.command else {
            panic!("not bench")
        };
        assert_eq!(
            (b.scenes.len(), b.runs, b.threads, b.no_rays),
            (1, 5, Some(2), true)
        );
        assert!(parse(&["bench", "--rays-only", "--no-rays"]).is_err());
        let a = parse(&["bench"]).unwrap();
        let Command::Bench(b) = a.command else {
            panic!("not bench")
        };
        assert_eq!(
            (b.runs, b.ray_scene),
            (3, PathBuf::from("scenes/bench/bunny.ron"))
        );
    }

    #[test]
    fn schema_writes_to_stdout_or_a_file() {
        let a = parse(&["schema"]).unwrap();
        assert!(matches!(
            a.command,
            Command::Schema(SchemaArgs { output: None })
        ));
    }

    #[test]
    fn compare_takes_two_images_limits_a_mask_and_a_diff() {
        let a = parse(&[
            "compare",
            "a.png",
            "b.png",
            "--max-mean",
            "0.05",
            "--max-pixels-over",
            "0",
            "--max-percent-over",
            "0.5",
            "--threshold",
            "8",
            "--mask",
            "m.png",
            "--diff",
            "d.png",
        ])
        .unwrap();
        let Command::Compare(c) = a.command else {
            panic!("not compare")
        };
        assert_eq!((c.a, c.b), ("a.png".into(), "b.png".into()));
        assert_eq!(c.max_mean, Some(0.05));
        assert_eq!(c.max_pixels_over, Some(0));
        assert_eq!(c.max_percent_over, Some(0.5));
        assert_eq!(c.threshold, 8);
        assert_eq!(c.mask, Some(PathBuf::from("m.png")));
        assert_eq!(c.diff, Some(PathBuf::from("d.png")));
        assert!(!c.json);
        let Command::Compare(d) = parse(&["compare", "a.png", "b.png"]).unwrap().command else {
            panic!("not compare")
        };
        assert_eq!((d.threshold, d.max_mean, d.max_diff), (16, None, None));
    }

    #[test]
    fn compare_refuses_bad_limits() {
        assert!(parse(&["compare", "a.png"]).is_err());
        for bad in [
            ["--max-mean", "-1"],
            ["--max-mean", "nan"],
            ["--max-rmse", "inf"],
            ["--max-percent-over", "101"],
            ["--threshold", "256"],
            ["--max-diff", "-3"],
            ["--max-pixels-over", "1.5"],
        ] {
            let args = ["compare", "a.png", "b.png", bad[0], bad[1]];
            assert!(parse(&args).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn render_takes_a_tile_or_a_region_allowed_dirs_and_caps() {
        use crate::render::{Region, TileSpec};
        let a = parse(&[
            "render",
            "a.ron",
            "-o",
            "a.png",
            "--tile",
            "2/7",
            "--allow-dir",
            "x",
            "--allow-dir",
            "y",
            "--max-pixels",
            "10",
            "--max-rays",
            "20",
            "--max-triangles",
            "30",
        ])
        .unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!(r.tile, Some(TileSpec { index: 2, count: 7 }));
        assert_eq!(r.allow_dir, vec![PathBuf::from("x"), PathBuf::from("y")]);
        assert_eq!(
            (r.max_pixels, r.max_rays, r.max_triangles),
            (Some(10), Some(20), Some(30))
        );
        let a = parse(&["render", "a.ron", "-o", "a.png", "--region", "1,2,3,4"]).unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!(
            r.region,
            Some(Region {
                x0: 1,
                y0: 2,
                x1: 3,
                y1: 4
            })
        );
        assert!(
            parse(&[
                "render", "a", "-o", "a.png", "--tile", "0/1", "--region", "0,0,1,1"
            ])
            .is_err()
        );
        assert!(parse(&["render", "a", "-o", "a.png", "--region", "-1,0,1,1"]).is_err());
        assert!(parse(&["render", "a", "-o", "a.png", "--max-rays", "-1"]).is_err());
        let a = parse(&["assemble", "out.png", "a.png", "b.png.json"]).unwrap();
        let Command::Assemble(x) = a.command else {
            panic!("not assemble")
        };
        assert_eq!((x.output, x.parts.len()), (PathBuf::from("out.png"), 2));
        assert!(parse(&["assemble", "out.png"]).is_err());
    }

    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        Args::command().debug_assert();
    }
}

/// `ronray cost` (issue 13).
#[derive(Debug, clap::Args)]
pub struct CostArgs {
    /// The scene file (.ron).
    pub scene: PathBuf,
    /// Only these settings (comma-separated names, or groups: grid, adaptive, numerics,
    /// bvh).
    ///
    /// Names look like `grid-4-spec`, `grid-2-jittered`, `adaptive-1-d2-t0.1`,
    /// `numerics-naive-spheres`, `bvh-spec`; an unknown name is refused with the list.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub only: Vec<String>,
    /// Write the report as JSON to FILE: one record per setting with its settings, times
    /// and metrics.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw error against time to PATH.png and PATH.svg (960 x 640), the Pareto front
    /// marked and labelled.
    #[arg(long, value_name = "PATH")]
    pub plot: Option<PathBuf>,
    /// Name the most accurate setting that renders within SECONDS (median time on
    /// --clock), and print the `image` line to paste into the scene.
    #[arg(long, value_name = "SECONDS", value_parser = positive, allow_negative_numbers = true)]
    pub budget: Option<f64>,
    /// Name the cheapest setting whose PSNR reaches DB, and print the `image` line to
    /// paste into the scene.
    #[arg(long, value_name = "DB", value_parser = positive, allow_negative_numbers = true)]
    pub target_psnr: Option<f64>,
    /// Renders per setting; times are their median.
    #[arg(long, default_value_t = 3, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub repeat: u16,
    /// Samples per axis of the reference; its own error is measured against 3/4 of it.
    #[arg(long, default_value_t = 16, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=64))]
    pub reference_samples: u32,
    /// Render at this width instead of the scene's (the height keeps the aspect ratio);
    /// the pasted `image` line keeps the scene's own size.
    #[arg(long, value_name = "PIXELS", value_parser = clap::value_parser!(u32).range(1..=32768))]
    pub width: Option<u32>,
    /// Render threads (default: every core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// The time the Pareto front, the plot and --budget go by.
    ///
    /// `wall` (the default) is what you wait for; `cpu` is the process CPU time of every
    /// thread, steadier on a busy machine.
    #[arg(long, value_enum, default_value_t = Clock::Wall, value_name = "CLOCK")]
    pub clock: Clock,
    /// Where the renders' coordinates have their origin (`render --space`).
    ///
    /// `camera` (the default) renders the scene moved so that the camera is at the origin;
    /// `world` in its own coordinates, where the naive numerical methods show their acne
    /// and leaks far from the origin.
    #[arg(long, value_enum, default_value_t = RenderingSpace::Camera, value_name = "SPACE")]
    pub space: RenderingSpace,
    /// How diagnostics are coloured.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
}

/// The clocks of `ronray cost --clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Clock {
    /// Wall seconds.
    Wall,
    /// Process CPU seconds, every thread.
    Cpu,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("expected a positive number, found {v}")),
        Err(_) => Err(format!("expected a number, found `{s}`")),
    }
}
