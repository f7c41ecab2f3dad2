//! `ronray validate`: check scenes, print every problem.

use super::Outcome;
use super::args::{Format, ValidateArgs};
use super::report::{style, write_diagnostics, write_summary};
use crate::geom::Shape;
use crate::scene::{Diagnostic, Loaded, load_with};
use std::io::{IsTerminal, Write};

/// Runs `ronray validate`.
#[must_use]
pub fn run(args: &ValidateArgs) -> Outcome {
    let policy = match super::render::read_policy(&args.allow_dir) {
        Ok(p) => p,
        Err(e) => {
            super::report::eprint_error(&e);
            return Outcome::Error;
        }
    };
    let mut outcome = Outcome::Success;
    let stdout = std::io::stdout();
    let style = style(args.color, stdout.is_terminal());
    let mut out = stdout.lock();
    // Whether the last file's report ended in its summary line, which a blank line then
    // separates from the next report (diagnostics end in a blank line of their own).
    let mut summarised = false;
    for path in &args.scenes {
        let mut contents = None;
        let (diagnostics, failed): (Vec<Diagnostic>, _) = match load_with(path, &policy) {
            Ok(loaded) => {
                contents = Some(contents_summary(&loaded));
                (loaded.warnings, None)
            }
            Err(e) => {
                // A scene file that cannot be read at all is an I/O error (2); anything
                // wrong inside it makes it invalid (1).
                let unreadable = e.is_unreadable();
                (e.diagnostics, Some(unreadable))
            }
        };
        if summarised && !diagnostics.is_empty() {
            let _ = writeln!(out);
        }
        write_diagnostics(&mut out, &diagnostics, args.format, style);
        if !diagnostics.is_empty() {
            summarised = args.format == Format::Human
                && write_summary(&mut out, &path.display().to_string(), &diagnostics, style);
        } else if let Some(contents) = contents.filter(|_| args.format == Format::Human) {
            let _ = writeln!(out, "ok: {}: {contents}", path.display());
            summarised = false;
        }
        outcome = match (outcome, failed) {
            (_, None) => outcome,
            (Outcome::Error, _) | (_, Some(true)) => Outcome::Error,
            (_, Some(false)) => Outcome::Failure,
        };
    }
    let _ = out.flush();
    outcome
}

/// What a valid scene holds, such as `640 x 480, 2 x 2 samples; 1 light; 5 objects (1 plane,
/// 2 spheres, 1 triangle, 1 mesh of 4968 triangles); 1 imported file`.
#[must_use]
pub fn contents_summary(loaded: &Loaded) -> String {
    let scene = &loaded.scene;
    let plural = |n: usize, one: &str, many: &str| {
        if n == 1 {
            format!("{n} {one}")
        } else {
            format!("{n} {many}")
        }
    };
    let (mut planes, mut spheres, mut triangles, mut meshes, mut mesh_triangles) = (0, 0, 0, 0, 0);
    for o in &scene.objects {
        match &o.shape {
            Shape::Plane(_) => planes += 1,
            Shape::Sphere(_) => spheres += 1,
            Shape::Triangle(_) => triangles += 1,
            Shape::Mesh(m) => {
                meshes += 1;
                mesh_triangles += m.len();
            }
        }
    }
    let mut kinds = Vec::new();
    if planes > 0 {
        kinds.push(plural(planes, "plane", "planes"));
    }
    if spheres > 0 {
        kinds.push(plural(spheres, "sphere", "spheres"));
    }
    if triangles > 0 {
        kinds.push(plural(triangles, "triangle", "triangles"));
    }
    if meshes > 0 {
        kinds.push(format!(
            "{} of {}",
            plural(meshes, "mesh", "meshes"),
            plural(mesh_triangles, "triangle", "triangles")
        ));
    }
    let objects = plural(scene.objects.len(), "object", "objects");
    let objects = if kinds.is_empty() {
        objects
    } else {
        format!("{objects} ({})", kinds.join(", "))
    };
    let lights = plural(scene.lights.len(), "light", "lights");
    let lights = match crate::light::describe_area_lights(&scene.lights) {
        Some(area) => format!("{lights} ({area})"),
        None => lights,
    };
    let i = &scene.image;
    format!(
        "{} x {}, {} x {} samples; {lights}; {objects}; {}",
        i.width,
        i.height,
        i.samples,
        i.samples,
        plural(loaded.imports.len(), "imported file", "imported files"),
    )
}
