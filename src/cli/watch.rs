//! `ronray watch`: render, then render again whenever the scene or a file it imports
//! changes; optionally serve a live page of the newest image and diagnostics.
//!
//! The folders of the watched files are watched (not the files), and events are matched
//! against the files' paths: editors that save by writing a new file and renaming it over
//! the old one replace the file's inode, which a watch on the file itself would lose.

use super::Outcome;
use super::args::When;
use super::render::{check_outputs, summary_line};
use super::report::{eprint_diagnostics, eprint_error};
use super::serve::{LiveServer, LiveState, Shared, parse_address};
use crate::accel::{Accel, SplitMethod};
use crate::render::camera::RenderingSpace;
use crate::render::output::{OutputFormat, Picture, default_output, encode};
use crate::render::{ImageSettings, RenderOptions, Rendered, RgbImage, render};
use crate::scene::load::load_in_with;
use crate::scene::{Diagnostic, ReadPolicy};
use notify_debouncer_mini::notify::{self, EventKindMask, RecommendedWatcher, RecursiveMode};
use notify_debouncer_mini::{Config, DebounceEventResult, DebouncedEventBatch, new_debouncer_opt};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// `ronray watch`.
#[derive(Debug, clap::Args)]
pub struct WatchArgs {
    /// The scene file (.ron).
    pub scene: PathBuf,
    /// Where to write the image; the extension picks the format, as for `render`.
    ///
    /// Default: the scene's path with `.png`.
    #[arg(short, long, value_name = "OUT.png")]
    pub output: Option<PathBuf>,
    /// Number of render threads (default: every core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Serve a live page of the newest image and the diagnostics at ADDR.
    ///
    /// ADDR is PORT (on 127.0.0.1) or HOST:PORT; port 0 picks a free one. The page's
    /// address is printed on standard error. Only loopback addresses are accepted unless
    /// --allow-remote is given.
    #[arg(long, value_name = "ADDR")]
    pub serve: Option<String>,
    /// Let --serve bind an address other machines can reach (the page has no password).
    #[arg(long, requires = "serve")]
    pub allow_remote: bool,
    /// Skip the quick low-resolution pass; render only the full image.
    #[arg(long)]
    pub no_preview: bool,
    /// How long the files must be quiet before a render starts, in milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 150)]
    pub debounce_ms: u64,
    /// How diagnostics are coloured.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
    /// How the BVHs are built: `sah` (the default) or `spec`, as for `render`.
    #[arg(long, value_enum, default_value_t = SplitMethod::Sah, value_name = "BUILDER")]
    pub bvh: SplitMethod,
    /// Numerical methods (`robust`, the default, `naive`, ...), as for `render`.
    #[arg(long, default_value = "robust", value_name = "METHODS",
          value_parser = super::args::parse_numerics)]
    pub numerics: crate::geom::numerics::Numerics,
    /// Where the render's coordinates have their origin (`camera` or `world`), as for
    /// `render`.
    #[arg(long, value_enum, default_value_t = RenderingSpace::Camera, value_name = "SPACE")]
    pub space: RenderingSpace,
    /// Let the scene read files only inside DIR (repeatable), as for `render`.
    #[arg(long, value_name = "DIR")]
    pub allow_dir: Vec<PathBuf>,
}

/// The largest preview, in pixels: the quick pass renders at most this many, one sample
/// each, then the full image follows.
pub const PREVIEW_PIXELS: u64 = 160 * 120;

/// The settings of the quick pass for `full`, or `None` when the full image is no more
/// work than a preview would be.
#[must_use]
pub fn preview_settings(full: ImageSettings) -> Option<ImageSettings> {
    let pixels = u64::from(full.width) * u64::from(full.height);
    let rays = pixels * u64::from(full.samples) * u64::from(full.samples);
    if rays <= PREVIEW_PIXELS {
        return None;
    }
    let mut k = 1u32;
    while pixels.div_ceil(u64::from(k) * u64::from(k)) > PREVIEW_PIXELS {
        k += 1;
    }
    Some(ImageSettings {
        width: full.width.div_ceil(k),
        height: full.height.div_ceil(k),
        samples: 1,
        adaptive: None,
        ..full
    })
}

/// Scales `small` up to `width` x `height` by nearest neighbour (so the preview has the
/// full image's size); `linear` likewise when kept.
fn upscale(r: &Rendered, width: u32, height: u32) -> (RgbImage, Option<Vec<f32>>) {
    let (sw, sh) = (r.image.width as usize, r.image.height as usize);
    let (w, h) = (width as usize, height as usize);
    let mut pixels = Vec::with_capacity(w * h * 3);
    let mut linear = r.linear.as_ref().map(|_| Vec::with_capacity(w * h * 3));
    for y in 0..h {
        let sy = y * sh / h;
        for x in 0..w {
            let sx = x * sw / w;
            let i = (sy * sw + sx) * 3;
            pixels.extend_from_slice(&r.image.pixels[i..i + 3]);
            if let (Some(out), Some(src)) = (linear.as_mut(), r.linear.as_ref()) {
                out.extend_from_slice(&src[i..i + 3]);
            }
        }
    }
    (
        RgbImage {
            width,
            height,
            pixels,
        },
        linear,
    )
}

/// The files named by `file: "..."` fields in a scene's text, resolved against its folder.
/// Read from the text itself so that a scene that does not parse still has its imports
/// watched (an edit that breaks an OBJ file, then the fix, say).
#[must_use]
pub fn file_fields(text: &str, base: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("file") {
        let before_ok = rest[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        rest = &rest[i + 4..];
        let after = rest.trim_start();
        let Some(after) = after.strip_prefix(':') else {
            continue;
        };
        let Some(after) = after.trim_start().strip_prefix('"') else {
            continue;
        };
        if let Some(end) = after.find('"')
            && before_ok
        {
            out.push(base.join(&after[..end]));
        }
    }
    out
}

/// `path` made absolute, its folder resolved through symbolic links (the file itself may
/// not exist at the moment: an editor may be between removing and renaming it).
fn normalise(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    match (abs.parent(), abs.file_name()) {
        (Some(dir), Some(name)) => std::fs::canonicalize(dir)
            .unwrap_or_else(|_| dir.to_path_buf())
            .join(name),
        _ => abs,
    }
}

/// What one load-and-render round found out.
struct Round {
    /// The files the scene depends on (the scene first).
    files: Vec<PathBuf>,
    /// Whether an edit came in during the quick pass and the full pass was skipped for it.
    superseded: bool,
}

struct Watch<'a> {
    args: &'a WatchArgs,
    policy: ReadPolicy,
    output: PathBuf,
    format: OutputFormat,
    state: Shared,
    events: Receiver<DebounceEventResult>,
    /// The normalised paths whose changes start a render, each with the path as the scene
    /// (or the command line) wrote it, for messages.
    targets: BTreeMap<PathBuf, PathBuf>,
}

/// Runs `ronray watch` until Ctrl-C.
#[must_use]
pub fn run(args: &WatchArgs) -> Outcome {
    super::interrupt::install();
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.scene));
    let format = match check_outputs(&output, None) {
        Ok(f) => f,
        Err(outcome) => return outcome,
    };
    if !args.scene.exists() {
        eprint_error(&format!("scene file not found: {}", args.scene.display()));
        return Outcome::Error;
    }
    let policy = match super::render::read_policy(&args.allow_dir) {
        Ok(p) => p,
        Err(message) => {
            eprint_error(&message);
            return Outcome::Error;
        }
    };
    let state: Shared = Arc::new(Mutex::new(LiveState {
        status: "starting".into(),
        scene: args.scene.display().to_string(),
        output: output.display().to_string(),
        ..LiveState::default()
    }));
    let _server = match &args.serve {
        Some(text) => {
            let started = parse_address(text, args.allow_remote)
                .and_then(|addr| LiveServer::start(addr, Arc::clone(&state)));
            match started {
                Ok(server) => {
                    eprintln!("live page at {}", server.url());
                    Some(server)
                }
                Err(message) => {
                    eprint_error(&message);
                    return Outcome::Error;
                }
            }
        }
        None => None,
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let config = Config::default()
        .with_timeout(Duration::from_millis(args.debounce_ms.max(1)))
        .with_notify_config(notify::Config::default().with_event_kinds(EventKindMask::CORE));
    let mut debouncer = match new_debouncer_opt::<_, RecommendedWatcher>(config, tx) {
        Ok(d) => d,
        Err(e) => {
            eprint_error(&format!("cannot watch files: {e}"));
            return Outcome::Error;
        }
    };
    let mut w = Watch {
        args,
        policy,
        output,
        format,
        state,
        events: rx,
        targets: BTreeMap::new(),
    };
    let mut watched_dirs: BTreeSet<PathBuf> = BTreeSet::new();
    let mut first = true;
    loop {
        // Watch what the scene's text names before loading it, so that an edit made while
        // this round loads or renders is seen (the first round included).
        let before = w.files_named();
        w.add_targets(&before);
        watch_dirs(&mut debouncer, &mut watched_dirs, &w.targets, false);
        let round = w.round();
        w.targets = round
            .files
            .iter()
            .rev()
            .map(|p| (normalise(p), p.clone()))
            .collect();
        watch_dirs(&mut debouncer, &mut watched_dirs, &w.targets, true);
        if first {
            let n = w.targets.len().saturating_sub(1);
            eprintln!(
                "watching {} and {n} imported file{}; Ctrl-C stops",
                w.args.scene.display(),
                if n == 1 { "" } else { "s" }
            );
            first = false;
        }
        // A round cut short by an edit has already drained that edit's events: render the
        // new version at once rather than wait for another change.
        if !round.superseded && !w.changed_during_render() {
            match w.wait_for_change() {
                Some(path) => eprintln!("changed: {}", path.display()),
                None => return Outcome::Error,
            }
        }
    }
}

/// Watches the folders of `targets`; with `prune`, stops watching folders no longer needed.
fn watch_dirs(
    debouncer: &mut notify_debouncer_mini::Debouncer<RecommendedWatcher>,
    watched: &mut BTreeSet<PathBuf>,
    targets: &BTreeMap<PathBuf, PathBuf>,
    prune: bool,
) {
    let dirs: BTreeSet<PathBuf> = targets
        .keys()
        .filter_map(|p| p.parent().map(Path::to_path_buf))
        .filter(|d| d.is_dir())
        .collect();
    if prune {
        for gone in watched.difference(&dirs) {
            let _ = debouncer.watcher().unwatch(gone);
        }
    }
    for new in dirs.difference(watched) {
        if let Err(e) = debouncer.watcher().watch(new, RecursiveMode::NonRecursive) {
            eprint_error(&format!("cannot watch {}: {e}", new.display()));
        }
    }
    if prune {
        *watched = dirs;
    } else {
        watched.extend(dirs);
    }
}

impl Watch<'_> {
    fn set_state(&self, f: impl FnOnce(&mut LiveState)) {
        f(&mut self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner));
    }

    /// Whether `batch` changed a file the scene depends on; returns that file.
    fn relevant(&self, batch: &DebounceEventResult) -> Option<PathBuf> {
        match batch {
            Ok(DebouncedEventBatch::Events(events)) => events
                .iter()
                .find_map(|e| self.targets.get(&normalise(&e.path)).cloned()),
            // Events were missed (`Rescan`, or a kind this version does not know): render.
            Ok(_) => Some(self.args.scene.clone()),
            Err(e) => {
                eprint_error(&format!("watching files: {e}"));
                None
            }
        }
    }

    /// Drains the events that came in while rendering; whether one of them matters.
    fn changed_during_render(&self) -> bool {
        let mut changed = false;
        loop {
            match self.events.try_recv() {
                Ok(batch) => {
                    if let Some(path) = self.relevant(&batch) {
                        if !changed {
                            eprintln!("changed while rendering: {}", path.display());
                        }
                        changed = true;
                    }
                }
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return changed,
            }
        }
    }

    /// Blocks until a file the scene depends on changes; `None` if the watcher stopped.
    fn wait_for_change(&self) -> Option<PathBuf> {
        loop {
            let batch = self.events.recv().ok()?;
            if let Some(path) = self.relevant(&batch) {
                return Some(path);
            }
        }
    }

    /// The scene and the files its text names (what can be watched before it loads).
    fn files_named(&self) -> Vec<PathBuf> {
        let scene_path = &self.args.scene;
        let base = scene_path.parent().unwrap_or(Path::new(""));
        let mut files = vec![scene_path.clone()];
        if let Ok(text) = std::fs::read_to_string(scene_path) {
            files.extend(file_fields(&text, base));
        }
        files
    }

    /// Adds `files` to the paths whose changes start a render.
    fn add_targets(&mut self, files: &[PathBuf]) {
        for f in files {
            self.targets
                .entry(normalise(f))
                .or_insert_with(|| f.clone());
        }
    }

    /// Loads the scene and, when it is valid, renders the preview and the full image.
    fn round(&self) -> Round {
        let scene_path = &self.args.scene;
        let mut files = self.files_named();
        self.set_state(|s| s.set_status("rendering"));
        let loaded = match load_in_with(scene_path, &self.policy, self.args.space) {
            Ok(l) => l,
            Err(e) => {
                self.report_invalid(&e.diagnostics, &mut files);
                return Round {
                    files,
                    superseded: false,
                };
            }
        };
        files.extend(loaded.imports.iter().cloned());
        eprint_diagnostics(&loaded.warnings, self.args.color);
        self.set_state(|s| s.set_diagnostics(&loaded.warnings));
        let start = Instant::now();
        let mut scene = loaded.scene;
        let accel = Accel::build(&mut scene.objects, self.args.bvh);
        let options = RenderOptions {
            threads: self.args.threads.map(usize::from),
            progress: false,
            numerics: self.args.numerics,
            keep_linear: self.format.is_linear(),
            stream_png: false,
        };
        let full = scene.image;
        if let Some(preview) = preview_settings(full).filter(|_| !self.args.no_preview) {
            scene.image = preview;
            let t = Instant::now();
            let Some(r) = self.render_or_report(&scene, &accel, &options) else {
                return Round {
                    files,
                    superseded: false,
                };
            };
            let (image, linear) = upscale(&r, full.width, full.height);
            let picture = Picture {
                image: &image,
                linear: linear.as_deref(),
                png: None,
            };
            if self.write(picture, "preview") {
                eprintln!(
                    "preview {}: {} x {} drawn at {} x {}, {:.2} s",
                    self.output.display(),
                    full.width,
                    full.height,
                    preview.width,
                    preview.height,
                    t.elapsed().as_secs_f64()
                );
            }
            if self.changed_during_render() {
                // Render the new version instead of finishing this one.
                return Round {
                    files,
                    superseded: true,
                };
            }
            scene.image = full;
        }
        // The full image's PNG, for the file or the live page, is encoded as it renders.
        let options = RenderOptions {
            stream_png: self.format == OutputFormat::Png || self.args.serve.is_some(),
            ..options
        };
        let Some(r) = self.render_or_report(&scene, &accel, &options) else {
            return Round {
                files,
                superseded: false,
            };
        };
        if self.write(r.picture(), "full") {
            let stats = super::render::RenderStats {
                scene: scene_path.display().to_string(),
                output: self.output.display().to_string(),
                width: full.width,
                height: full.height,
                samples: full.samples,
                adaptive_finest: full.adaptive.map(|a| a.finest(full.samples)),
                region: None,
                threads: options.threads.unwrap_or_else(rayon::current_num_threads),
                rays: r.counts,
                numerics: self.args.numerics.name().unwrap_or("robust"),
                bvh: accel.stats(),
                time: crate::render::PhaseTimes::default(),
                total_s: start.elapsed().as_secs_f64(),
                peak_rss_mb: None,
            };
            eprintln!("{}", summary_line(&stats));
            self.set_state(|s| s.set_status("ok"));
        }
        Round {
            files,
            superseded: false,
        }
    }

    fn report_invalid(&self, diagnostics: &[Diagnostic], files: &mut Vec<PathBuf>) {
        eprint_diagnostics(diagnostics, self.args.color);
        eprint_error(&format!(
            "{} is not a valid scene; {} keeps the last good image",
            self.args.scene.display(),
            self.output.display()
        ));
        // A broken imported file is watched too, so that fixing it renders again.
        for d in diagnostics {
            if let Some(l) = &d.location {
                files.push(PathBuf::from(&l.file));
            }
        }
        self.set_state(|s| {
            s.set_diagnostics(diagnostics);
            s.set_status("error");
        });
    }

    fn render_or_report(
        &self,
        scene: &crate::scene::Scene,
        accel: &Accel,
        options: &RenderOptions,
    ) -> Option<Rendered> {
        match render(scene, accel, options) {
            Ok(r) => Some(r),
            Err(e) => {
                eprint_error(&e.to_string());
                self.set_state(|s| s.set_status("error"));
                None
            }
        }
    }

    /// Writes `picture` to the output and hands it to the live page; whether that worked.
    fn write(&self, picture: Picture, pass: &str) -> bool {
        let bytes = match encode(picture, self.format, &self.output) {
            Ok(b) => b,
            Err(e) => {
                eprint_error(&e.to_string());
                return false;
            }
        };
        if let Err(e) = crate::render::image::write_atomically(&self.output, &bytes) {
            eprint_error(&e.to_string());
            self.set_state(|s| s.set_status("error"));
            return false;
        }
        if self.args.serve.is_some() {
            let png = match picture.png {
                _ if self.format == OutputFormat::Png => Ok(bytes),
                Some(png) => Ok(png.to_vec()),
                None => picture.image.to_png(&self.output),
            };
            if let Ok(png) = png {
                let (w, h) = (picture.image.width, picture.image.height);
                self.set_state(|s| s.set_image(png, w, h, pass));
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{SamplePattern, Transfer};

    fn settings(width: u32, height: u32, samples: u32) -> ImageSettings {
        ImageSettings {
            width,
            height,
            samples,
            pattern: SamplePattern::default(),
            transfer: Transfer::Linear,
            adaptive: None,
        }
    }

    #[test]
    fn previews_are_small_and_skipped_for_small_images() {
        let p = preview_settings(settings(640, 480, 2)).unwrap();
        assert_eq!((p.width, p.height, p.samples), (160, 120, 1));
        let p = preview_settings(settings(641, 481, 1)).unwrap();
        assert!(u64::from(p.width * p.height) <= PREVIEW_PIXELS, "{p:?}");
        assert_eq!(preview_settings(settings(160, 120, 1)), None);
        // Few pixels but many samples: one sample each is the quick pass.
        let p = preview_settings(settings(100, 100, 8)).unwrap();
        assert_eq!((p.width, p.height, p.samples), (100, 100, 1));
        let p = preview_settings(settings(32768, 1, 1)).unwrap();
        assert!(p.width >= 1 && p.height == 1);
    }

    #[test]
    fn file_fields_are_found_in_any_layout() {
        let text = r#"objects: [Mesh(file:"a.obj", offset: (0,0,0)), Spheres( file : "s/l.txt" ),
            Mesh(profile: "x"), // file: "c.obj"
        ]"#;
        let files = file_fields(text, Path::new("base"));
        assert_eq!(
            files,
            [
                PathBuf::from("base/a.obj"),
                PathBuf::from("base/s/l.txt"),
                PathBuf::from("base/c.obj")
            ]
        );
    }
}
