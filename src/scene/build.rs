//! From the parsed format types to a [`Scene`]: every value goes through the factory layer,
//! and every problem becomes a [`Diagnostic`] at its scene path.
//!
//! Each item (an object, a named or inline shader, a light, the camera, the image) reports
//! at most one error: the first in the spec's order, as the factory finds it. Across the
//! file every item is checked, so one run reports every broken item. Shader names are
//! resolved on demand, depth first, so a shader is built once however often it is used,
//! and a cycle of names is reported instead of recursing forever.

use super::access::ReadPolicy;
use super::diagnostic::{Diagnostic, Warning};
use super::format::{
    CameraDef, ImageDef, LightDef, Maybe, ObjectDef, SceneDef, ShaderDef, ShaderRef,
};
use super::path::ScenePath;
use super::suggest::nearest;
use super::{Object, Scene};
use crate::error::ErrorKind;
use crate::factory;
use crate::geom::{Aabb, Plane, Shape, Sphere, Triangle};
use crate::light::{Light, PointLight, RectLight, SphereLight};
use crate::render::ImageSettings;
use crate::render::camera::{Camera, RenderingSpace};
use crate::scene::format::Vec3Def;
use crate::shade::{Color, Shader, ShaderId, ShaderTable, SingleColor};
use glam::{DVec3, Vec3};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

mod place;

/// An error of `kind` at `path`.
fn error_at(kind: ErrorKind, path: ScenePath, message: impl Into<String>) -> Diagnostic {
    Diagnostic::error(kind, message).at_path(&path)
}

/// A warning at `path`.
fn warning_at(w: Warning, path: ScenePath, message: impl Into<String>) -> Diagnostic {
    Diagnostic::warning(w, message).at_path(&path)
}

/// What a scene definition lacks compared with its file, when items that failed to parse
/// were left out of it: the build must not report what follows only from their absence
/// (a shader unused because its only user is missing, an unknown name whose definition is
/// missing), and must name the items that remain by their places in the file.
#[derive(Debug, Clone, Default)]
pub(crate) struct Gaps {
    /// The file's index of each object of the definition (empty: the same index).
    pub object_index: Vec<usize>,
    /// The file's index of each light of the definition (empty: the same index).
    pub light_index: Vec<usize>,
    /// Shaders whose definitions failed to parse: references to them are not errors.
    pub broken_shaders: Vec<String>,
    /// The `shaders` map itself failed to parse: no shader name is known to be wrong.
    pub no_shaders: bool,
    /// Names referred to from items that failed to parse: those shaders count as used.
    pub referenced: Vec<String>,
    /// The objects could not be read at all: no shader counts as unused.
    pub no_objects: bool,
    /// The camera failed to parse and a stand-in took its place: no camera warnings.
    pub no_camera: bool,
}

impl Gaps {
    fn object(&self, i: usize) -> usize {
        self.object_index.get(i).copied().unwrap_or(i)
    }

    fn light(&self, i: usize) -> usize {
        self.light_index.get(i).copied().unwrap_or(i)
    }
}

/// The scene, if every item was valid, and everything found on the way.
#[derive(Debug)]
pub struct Built {
    /// The scene, when no finding is an error.
    pub scene: Option<Scene>,
    /// Errors and warnings, in the order they were found, not yet located.
    pub findings: Vec<Diagnostic>,
    /// The files imported (OBJ meshes and sphere lists), in object order.
    pub imports: Vec<Option<PathBuf>>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Named {
    Unvisited,
    InProgress,
    Done(ShaderId),
    Failed,
}

enum Resolved {
    Id(ShaderId),
    /// The definition had errors, already reported; a stand-in id lets checking go on.
    Invalid(ShaderId),
    /// The reference itself is the problem (unknown name, cycle).
    Broken(Box<Diagnostic>),
}

/// The deepest shaders may nest (a checkerboard of a Phong of a checkerboard ... is one
/// level each). Shading recurses through the levels, so without a limit a long chain of
/// shaders naming each other would overflow the stack, while checking or while rendering.
pub const MAX_SHADER_DEPTH: usize = 64;

struct Builder<'a> {
    def: &'a SceneDef,
    base_dir: &'a Path,
    /// The files the scene may read, and whether it names one it may not (then no file
    /// is read at all).
    policy: &'a ReadPolicy,
    refused: bool,
    gaps: &'a Gaps,
    /// The origin of the rendering space in scene coordinates (the camera's position, or
    /// zero): every position is moved by `-origin` in f64 before it becomes f32.
    origin: DVec3,
    /// Each shader name's index in `def.shaders`.
    index: HashMap<&'a str, usize>,
    /// `gaps.broken_shaders` and `gaps.referenced`, for quick lookups.
    broken: HashSet<&'a str>,
    referenced: HashSet<&'a str>,
    /// Per unknown name, the "did you mean" found for it (computed once).
    unknown: HashMap<String, Option<String>>,
    /// Names offered as "did you mean" for unknown shader names: not reported unused.
    suggested: HashSet<String>,
    /// How deeply shader definitions nest at the moment, and whether going too deep was
    /// reported (once is enough).
    depth: usize,
    too_deep: bool,
    /// The note listing the defined shaders, once made.
    defined: Option<String>,
    findings: Vec<Diagnostic>,
    /// How often each OBJ file is placed, and the meshes read for instances.
    places: place::Places,
    table: ShaderTable,
    named: Vec<Named>,
    used: Vec<bool>,
    stack: Vec<String>,
    stand_in: ShaderId,
}

/// Builds `def`, resolving OBJ paths against `base_dir` (the tests' shortcut).
#[cfg(test)]
#[must_use]
pub fn build(def: &SceneDef, base_dir: &Path) -> Built {
    build_in(def, base_dir, RenderingSpace::default())
}

/// Builds `def` in the rendering space `space` (the tests' shortcut).
#[cfg(test)]
#[must_use]
pub fn build_in(def: &SceneDef, base_dir: &Path, space: RenderingSpace) -> Built {
    build_full(
        def,
        base_dir,
        &ReadPolicy::anything(),
        &Gaps::default(),
        space,
    )
}

/// Builds `def`, the items of a file that did parse, with `gaps` saying what is missing;
/// imported files must pass `policy`.
pub(crate) fn build_with_gaps(
    def: &SceneDef,
    base_dir: &Path,
    policy: &ReadPolicy,
    gaps: &Gaps,
) -> Built {
    build_full(def, base_dir, policy, gaps, RenderingSpace::default())
}

/// Builds `def` as [`build_with_gaps`] does, in the rendering space `space`.
pub(crate) fn build_full(
    def: &SceneDef,
    base_dir: &Path,
    policy: &ReadPolicy,
    gaps: &Gaps,
    space: RenderingSpace,
) -> Built {
    let eye = DVec3::from(def.camera.position);
    let origin = match space {
        RenderingSpace::Camera if !gaps.no_camera && eye.as_vec3().is_finite() => eye,
        _ => DVec3::ZERO,
    };
    let mut table = ShaderTable::new();
    let stand_in = table.push(Shader::SingleColor(
        SingleColor::try_new(Vec3::ZERO).expect("black is a valid colour"),
    ));
    let refused = def.objects.iter().any(|o| match o {
        ObjectDef::Mesh { file, .. } | ObjectDef::Spheres { file, .. } => file
            .as_option()
            .is_some_and(|f| policy.check(&base_dir.join(f)).is_err()),
        _ => false,
    });
    let mut b = Builder {
        def,
        base_dir,
        policy,
        refused,
        gaps,
        origin,
        index: def
            .shaders
            .0
            .iter()
            .enumerate()
            .rev()
            .map(|(i, (n, _))| (n.as_str(), i))
            .collect(),
        broken: gaps.broken_shaders.iter().map(String::as_str).collect(),
        referenced: gaps.referenced.iter().map(String::as_str).collect(),
        unknown: HashMap::new(),
        suggested: HashSet::new(),
        depth: 0,
        too_deep: false,
        defined: None,
        findings: Vec::new(),
        places: place::Places::count(def, base_dir),
        table,
        named: vec![Named::Unvisited; def.shaders.0.len()],
        used: vec![false; def.shaders.0.len()],
        stack: Vec::new(),
        stand_in,
    };
    let root = ScenePath::root();
    let camera = b.camera(&def.camera, &root.field("camera"));
    let image = b.image(&def.image, &root.field("image"));
    let background = b.color(
        def.background.into(),
        &root.field("background"),
        "background colour",
    );
    let lights: Vec<_> = def
        .lights
        .iter()
        .enumerate()
        .filter_map(|(i, l)| b.light(l, &root.field("lights").index(gaps.light(i))))
        .collect();
    let mut objects = Vec::new();
    let mut imports = Vec::new();
    for (i, o) in def.objects.iter().enumerate() {
        let path = root.field("objects").index(gaps.object(i));
        if let ObjectDef::Spheres { file, shaders } = o {
            if let Some(import) = b.spheres(file, shaders, &path, &mut objects) {
                imports.push(Some(import));
            }
            continue;
        }
        let (object, import) = b.object(o, &path);
        if let Some(object) = object {
            objects.push((object, path));
            imports.push(import);
        }
    }
    // Shaders nothing refers to are still checked, then reported as unused.
    for (i, (name, _)) in def.shaders.0.iter().enumerate() {
        if b.named[i] == Named::Unvisited {
            let _ = b.resolve_name(name, &root.field("shaders").key(name), false);
        }
        let excused = gaps.no_objects
            || b.too_deep
            || b.referenced.contains(name.as_str())
            || b.suggested.contains(name.as_str());
        if !b.used[i] && !excused {
            let mut f = warning_at(
                Warning::UnusedShader,
                root.field("shaders").key(name),
                format!("shader `{name}` is defined but never used"),
            );
            f.at_key = true;
            b.findings.push(
                f.with_label("never used")
                    .with_help("remove it, or refer to it from an object's `shader`"),
            );
        }
    }
    if let Some(camera) = camera.as_ref().filter(|_| !gaps.no_camera) {
        b.warn_behind_camera(camera, &objects);
        b.warn_beyond_f32(camera, &objects);
        b.warn_camera_inside(camera, &objects);
    }
    b.warn_lights_inside(&lights, &objects);
    let failed = b.findings.iter().any(Diagnostic::is_error);
    let scene = match (camera, image, background, failed) {
        (Some(camera), Some(image), Some(background), false) => Some(Scene {
            plan: super::plan::derive(&super::plan::PlanInput {
                def,
                image: &image,
                ray_depth: def.image.ray_depth,
                shaders: &b.table,
                objects: &objects,
                lights: &lights,
            }),
            camera,
            image,
            ray_depth: def.image.ray_depth,
            background,
            lights: lights.into_iter().map(|(l, _)| l).collect(),
            shaders: b.table,
            objects: objects.into_iter().map(|(o, _)| o).collect(),
        }),
        _ => None,
    };
    Built {
        scene,
        findings: b.findings,
        imports,
    }
}

impl Builder<'_> {
    /// The path to read for a file the item at `item` names (`file`, as written), or
    /// `None` when nothing may be read: the file is outside the allowed folders (reported
    /// here, at the item's `file`), or another one is.
    fn import_path(&mut self, file: &str, item: &ScenePath) -> Option<PathBuf> {
        match self.policy.check(&self.base_dir.join(file)) {
            Ok(p) if !self.refused => Some(p),
            Ok(_) => None,
            Err(why) => {
                self.findings.push(
                    error_at(
                        ErrorKind::InvalidArgument,
                        item.field("file"),
                        format!("`{file}` {why}; nothing was read"),
                    )
                    .with_label("not allowed")
                    .with_help(
                        "keep the scene's files inside the allowed folders, or allow this \
                         one's folder with --allow-dir",
                    ),
                );
                None
            }
        }
    }

    fn report(&mut self, e: Diagnostic, item: &ScenePath) {
        self.findings.push(e.within(item));
    }

    fn camera(&mut self, c: &CameraDef, path: &ScenePath) -> Option<Camera> {
        factory::camera::camera(c, self.origin)
            .map_err(|e| self.report(e, path))
            .ok()
    }

    fn image(&mut self, i: &ImageDef, path: &ScenePath) -> Option<ImageSettings> {
        let mut image = factory::camera::image(i.width, i.height, i.samples, i.pattern, i.transfer)
            .map_err(|e| self.report(e, path))
            .ok()?;
        if let Some(a) = &i.adaptive {
            image.adaptive = Some(
                factory::camera::adaptive(i.samples, a.threshold, a.depth)
                    .map_err(|e| self.report(e, path))
                    .ok()?,
            );
        }
        crate::render::tracer::check_ray_depth(i.ray_depth)
            .map_err(|e| self.report(e, path))
            .ok()?;
        Some(image)
    }

    fn color(&mut self, rgb: Vec3, path: &ScenePath, what: &str) -> Option<Color> {
        Color::try_new("color", what, rgb)
            .map_err(|e| self.report(e.at_path(&ScenePath::root()), path))
            .ok()
    }

    fn light(
        &mut self,
        l: &LightDef,
        path: &ScenePath,
    ) -> Option<(crate::light::Light, ScenePath)> {
        match l {
            LightDef::Point { position, color } => {
                // A refusal is reported with the scene's own coordinates.
                PointLight::try_new(self.at(*position), (*color).into())
                    .map_err(|e| {
                        PointLight::try_new((*position).into(), (*color).into())
                            .err()
                            .unwrap_or(e)
                    })
                    .map(Light::Point)
                    .map_err(|e| self.report(e, path))
                    .ok()
                    .map(|l| (l, path.clone()))
            }
            LightDef::Sphere {
                center,
                radius,
                color,
                samples,
            } => {
                let make = |c: Vec3| SphereLight::try_new(c, *radius, (*color).into(), *samples);
                make(self.at(*center))
                    .map_err(|e| make((*center).into()).err().unwrap_or(e))
                    .map(Light::Sphere)
                    .map_err(|e| self.report(e, path))
                    .ok()
                    .map(|l| (l, path.clone()))
            }
            LightDef::Rect {
                corner,
                u,
                v,
                color,
                samples,
            } => {
                let make = |c: Vec3| {
                    let n = (samples.0, samples.1);
                    RectLight::try_new(c, (*u).into(), (*v).into(), (*color).into(), n)
                };
                make(self.at(*corner))
                    .map_err(|e| make((*corner).into()).err().unwrap_or(e))
                    .map(Light::Rect)
                    .map_err(|e| self.report(e, path))
                    .ok()
                    .map(|l| (l, path.clone()))
            }
        }
    }

    /// The shader a `shader`-like field refers to: `(id, problem with the reference)`.
    fn shader_arg(
        &mut self,
        field: &Maybe<ShaderRef>,
        path: &ScenePath,
    ) -> (Option<ShaderId>, Option<Diagnostic>) {
        match field {
            Maybe::Absent => (None, None),
            Maybe::Present(r) => match self.resolve(r, path) {
                Resolved::Id(id) | Resolved::Invalid(id) => (Some(id), None),
                Resolved::Broken(f) => (None, Some(*f)),
            },
        }
    }

    fn resolve(&mut self, r: &ShaderRef, path: &ScenePath) -> Resolved {
        match r {
            ShaderRef::Name(name) => self.resolve_name(name, path, true),
            ShaderRef::Inline(def) => match self.shader_def(def, path) {
                Some(id) => Resolved::Id(id),
                None => Resolved::Invalid(self.stand_in),
            },
        }
    }

    fn resolve_name(&mut self, name: &str, referrer: &ScenePath, mark_used: bool) -> Resolved {
        let def = self.def;
        let Some(&index) = self.index.get(name) else {
            if self.gaps.no_shaders || self.broken.contains(name) {
                // Its definition failed to parse and was reported already.
                return Resolved::Invalid(self.stand_in);
            }
            let mut f = error_at(
                ErrorKind::NotFound,
                referrer.clone(),
                format!("unknown shader `{name}`"),
            )
            .with_label("no shader has this name");
            let suggestion = match self.unknown.get(name) {
                Some(s) => s.clone(),
                None => {
                    let s = nearest(name, def.shaders.names()).map(str::to_owned);
                    self.unknown.insert(name.to_owned(), s.clone());
                    s
                }
            };
            if let Some(s) = suggestion {
                f = f.with_help(format!("did you mean `{s}`?"));
                self.suggested.insert(s);
            }
            f.notes.push(self.defined_note());
            return Resolved::Broken(Box::new(f));
        };
        if mark_used {
            self.used[index] = true;
        }
        match self.named[index] {
            Named::Done(id) => Resolved::Id(id),
            Named::Failed => Resolved::Invalid(self.stand_in),
            Named::InProgress => {
                let start = self.stack.iter().position(|n| n == name).unwrap_or(0);
                let mut cycle: Vec<String> = self.stack[start..]
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect();
                cycle.push(format!("`{name}`"));
                let f = error_at(
                    ErrorKind::InvalidArgument,
                    referrer.clone(),
                    format!("shader `{name}` refers to itself: {}", cycle.join(" -> ")),
                )
                .with_label("this reference closes the cycle")
                .with_help(
                    "a shader cannot contain itself; make one of these refer to another shader",
                );
                Resolved::Broken(Box::new(f))
            }
            Named::Unvisited => {
                self.named[index] = Named::InProgress;
                self.stack.push(name.to_owned());
                let path = ScenePath::root().field("shaders").key(name);
                let built = self.shader_def(&def.shaders.0[index].1, &path);
                self.stack.pop();
                self.named[index] = built.map_or(Named::Failed, Named::Done);
                match built {
                    Some(id) => Resolved::Id(id),
                    None => Resolved::Invalid(self.stand_in),
                }
            }
        }
    }

    /// The note listing the defined shaders (at most 30 of them), for unknown names.
    fn defined_note(&mut self) -> String {
        if let Some(note) = &self.defined {
            return note.clone();
        }
        const SHOWN: usize = 30;
        let names = &self.def.shaders.0;
        let note = if names.is_empty() {
            "the scene defines no shaders; add them under `shaders: { ... }` or write one in place"
                .to_owned()
        } else {
            let mut list: Vec<String> = names
                .iter()
                .take(SHOWN)
                .map(|(n, _)| format!("`{n}`"))
                .collect();
            if names.len() > SHOWN {
                list.push(format!("and {} more", names.len() - SHOWN));
            }
            format!("defined shaders: {}", list.join(", "))
        };
        self.defined = Some(note.clone());
        note
    }

    /// Builds one shader definition; reports its first problem and returns `None` on error.
    fn shader_def(&mut self, def: &ShaderDef, path: &ScenePath) -> Option<ShaderId> {
        if self.depth >= MAX_SHADER_DEPTH {
            if !std::mem::replace(&mut self.too_deep, true) {
                self.findings.push(
                    error_at(
                        ErrorKind::Unsupported,
                        path.clone(),
                        format!("shaders nest more than {MAX_SHADER_DEPTH} levels deep here"),
                    )
                    .with_label(format!("level {}", self.depth + 1))
                    .with_help("shaders are shaded recursively; make the chain of shaders inside shaders shorter"),
                );
            }
            return None;
        }
        self.depth += 1;
        let id = self.shader_def_at_depth(def, path);
        self.depth -= 1;
        id
    }

    fn shader_def_at_depth(&mut self, def: &ShaderDef, path: &ScenePath) -> Option<ShaderId> {
        // Its shader-valued fields first (each reference resolved, and a broken one's
        // problem kept to report in place of the factory's "missing").
        let mut fields: Vec<(&str, Option<ShaderId>, Option<Diagnostic>)> = def
            .shader_fields()
            .into_iter()
            .map(|(name, r)| {
                let (id, problem) = self.shader_arg(r, &path.field(name));
                (name, id, problem)
            })
            .collect();
        let made = def.make(&|name| {
            fields
                .iter()
                .find(|(n, ..)| *n == name)
                .and_then(|(_, id, _)| *id)
        });
        match made {
            Ok(shader) => Some(self.table.push(shader)),
            Err(e) => {
                let substitute = e
                    .arg()
                    .and_then(|a| fields.iter_mut().find(|(n, ..)| *n == a))
                    .and_then(|(_, _, problem)| problem.take());
                let f = substitute.unwrap_or_else(|| e.within(path));
                self.findings.push(f);
                None
            }
        }
    }

    /// The object's shader, or the finding that explains why there is none.
    fn object_shader(
        &mut self,
        field: &Maybe<ShaderRef>,
        item: &ScenePath,
        kind: &str,
    ) -> Result<ShaderId, Box<Diagnostic>> {
        match self.shader_arg(field, &item.field("shader")) {
            (Some(id), _) => Ok(id),
            (None, Some(problem)) => Err(Box::new(problem)),
            (None, None) => Err(Box::new(
                error_at(
                    ErrorKind::InvalidArgument,
                    item.field("shader"),
                    format!("{kind} needs a shader, but `shader` is missing"),
                )
                .with_label("add `shader: \"name\"` here"),
            )),
        }
    }

    /// A position of the scene in the rendering space: moved by `-origin` in f64, then
    /// rounded to f32 once.
    fn at(&self, v: Vec3Def) -> Vec3 {
        (DVec3::from(v) - self.origin).as_vec3()
    }

    fn object(&mut self, o: &ObjectDef, path: &ScenePath) -> (Option<Object>, Option<PathBuf>) {
        let kind = o.kind_name();
        if let ObjectDef::Mesh {
            file,
            scale,
            offset,
            shader,
            transform: _,
            winding,
            normals,
            uv,
        } = o
        {
            let settings = factory::obj_attrs::MeshSettings {
                winding: *winding,
                normals: *normals,
                uv: *uv,
            };
            if let Some(placed) = self.instance(o, path) {
                return placed;
            }
            return self.mesh(file, *scale, offset, shader, settings, path);
        }
        if let Some(placed) = self.transformed(o, path) {
            return placed;
        }
        let origin = self.origin;
        let make = |at: &dyn Fn(Vec3Def) -> Vec3| match o {
            ObjectDef::Sphere { center, radius, .. } => {
                Sphere::try_new(at(*center), *radius).map(Shape::Sphere)
            }
            ObjectDef::Plane { normal, point, .. } => {
                Plane::try_new((*normal).into(), at(*point)).map(Shape::Plane)
            }
            ObjectDef::PlaneThrough { a, b, c, .. } => {
                Plane::try_through(at(*a), at(*b), at(*c)).map(Shape::Plane)
            }
            ObjectDef::Triangle { a, b, c, .. } => {
                Triangle::try_new(at(*a), at(*b), at(*c)).map(Shape::Triangle)
            }
            ObjectDef::Mesh { .. } => unreachable!("meshes are built by `mesh`"),
            ObjectDef::Spheres { .. } => unreachable!("sphere lists are built by `spheres`"),
        };
        // Built in the rendering space; a refusal is reported with the scene's own
        // coordinates (built again from them) when those give one too.
        let shape = make(&|v| (DVec3::from(v) - origin).as_vec3()).map_err(|e| {
            if origin == DVec3::ZERO {
                return e;
            }
            make(&|v| v.into()).err().unwrap_or(e)
        });
        let shader = self.object_shader(o.shader(), path, kind);
        match (shape, shader) {
            (Err(e), _) => {
                self.report(e, path);
                (None, None)
            }
            (Ok(_), Err(f)) => {
                self.findings.push(*f);
                (None, None)
            }
            (Ok(shape), Ok(shader)) => (Some(Object { shape, shader }), None),
        }
    }

    fn mesh(
        &mut self,
        file: &Maybe<String>,
        scale: f32,
        offset: &Maybe<super::format::Vec3Def>,
        shader: &Maybe<ShaderRef>,
        settings: factory::obj_attrs::MeshSettings,
        path: &ScenePath,
    ) -> (Option<Object>, Option<PathBuf>) {
        let (shader_id, shader_problem) = self.shader_arg(shader, &path.field("shader"));
        let resolved = match file.as_option() {
            Some(f) => match self.import_path(f, path) {
                Some(p) => Some(p),
                None => return (None, None),
            },
            None => None,
        };
        let args = factory::obj::ObjArgs {
            file: resolved.clone(),
            file_as_written: file.as_option().cloned(),
            shader: shader_id,
            scale,
            // The mesh is placed in the rendering space: its offset moved by `-origin` in
            // f64.
            offset: offset.as_option().map(|o| self.at(*o)),
            settings,
        };
        // Imported into the rendering space; a refusal is reported with the scene's own
        // offset (imported again with it) when that gives one too.
        let imported = factory::obj::import(&args).map_err(|e| {
            if self.origin == DVec3::ZERO {
                return e;
            }
            let world = factory::obj::ObjArgs {
                offset: offset.as_option().map(|o| (*o).into()),
                ..args.clone()
            };
            factory::obj::import(&world).err().unwrap_or(e)
        });
        match imported {
            Ok(import) => {
                let file_name = file.as_option().cloned().unwrap_or_default();
                self.mesh_warnings(scale, &file_name, &MeshCounts::of(&import), path);
                // An empty mesh is never closed: the empty-mesh warning above is its only one.
                self.warn_faces_inward(&import, settings, scale, path);
                (
                    Some(Object {
                        shape: Shape::Mesh(import.mesh),
                        shader: import.shader,
                    }),
                    resolved,
                )
            }
            Err(e) => {
                let f = if e.arg() == Some("shader") {
                    shader_problem
                } else {
                    None
                };
                let f = f.unwrap_or_else(|| e.within(path));
                self.findings.push(f);
                (None, resolved)
            }
        }
    }

    /// The warnings of an imported mesh: a scale <= 0, triangles skipped for having no
    /// area, no triangles at all.
    fn mesh_warnings(
        &mut self,
        scale: f32,
        file_name: &str,
        counts: &MeshCounts,
        path: &ScenePath,
    ) {
        let MeshCounts {
            skipped,
            total,
            empty,
            ref first_degenerate,
        } = *counts;
        if scale <= 0.0 {
            let what = if scale == 0.0 {
                "collapses the mesh to a point"
            } else {
                "mirrors the mesh through the origin"
            };
            self.findings.push(
                        warning_at(Warning::NonpositiveScale, path.field("scale"), format!("mesh scale {} {what}", factory::num(scale)))
                            .with_label("scale <= 0")
                            .with_help("a scale <= 0 is legal, but usually a sign slip; use a positive scale to keep the mesh as modelled"),
                    );
        }
        // At scale 0 every triangle collapses, which the scale's warning says.
        if skipped > 0 && scale != 0.0 {
            let n = skipped;
            let (them, have, s) = if n == 1 {
                ("it", "has", "")
            } else {
                ("they", "have", "s")
            };
            self.findings.push(
                warning_at(
                    Warning::DegenerateTriangles,
                    path.field("file"),
                    format!(
                        "skipped {n} of {total} triangles in `{file_name}`: {them} {have} no area"
                    ),
                )
                .with_label(format!("{n} degenerate triangle{s} skipped"))
                .with_related_opt(first_degenerate.clone(), "the first of them"),
            );
        }
        if empty && skipped == 0 {
            self.findings.push(
                warning_at(
                    Warning::EmptyMesh,
                    path.field("file"),
                    format!("mesh has no triangles: `{file_name}` has no faces (`f` lines)"),
                )
                .with_label("no triangles in this file"),
            );
        }
    }

    /// Warns of a closed mesh whose faces point inward, when its shader lights the two
    /// sides differently (so the picture shows it); [`crate::geom::winding`] says when a
    /// mesh is closed.
    fn warn_faces_inward(
        &mut self,
        import: &factory::obj::ObjImport,
        settings: factory::obj_attrs::MeshSettings,
        scale: f32,
        path: &ScenePath,
    ) {
        use crate::geom::winding;
        if !winding::shader_tells_sides(&self.table, import.shader) {
            return;
        }
        if let Some(w) = winding::inward_warning(&import.mesh.triangles, settings.winding, scale) {
            self.findings.push(w.within(path));
        }
    }

    fn spheres(
        &mut self,
        file: &Maybe<String>,
        shaders: &[ShaderRef],
        path: &ScenePath,
        out: &mut Vec<(Object, ScenePath)>,
    ) -> Option<PathBuf> {
        let mut ids = Vec::with_capacity(shaders.len());
        for (k, r) in shaders.iter().enumerate() {
            match self.resolve(r, &path.field("shaders").index(k)) {
                Resolved::Id(id) | Resolved::Invalid(id) => ids.push(id),
                Resolved::Broken(f) => {
                    self.findings.push(*f);
                    return None;
                }
            }
        }
        let resolved = match file.as_option() {
            Some(f) => Some(self.import_path(f, path)?),
            None => None,
        };
        let args = factory::spheres::SpheresArgs {
            file: resolved.clone(),
            file_as_written: file.as_option().cloned(),
            shaders: ids,
            origin: self.origin,
        };
        match factory::spheres::import(&args) {
            Ok(spheres) => out.extend(spheres.into_iter().map(|(s, shader)| {
                (
                    Object {
                        shape: Shape::Sphere(s),
                        shader,
                    },
                    path.clone(),
                )
            })),
            Err(e) => {
                self.findings.push(e.within(path));
            }
        }
        resolved
    }

    /// Warns of objects with a part farther from the camera than f32 can square
    /// (`sqrt(f32::MAX)`, about 1.8e19): their intersection tests overflow, and they may
    /// render wrong or not at all. Once per scene item (a sphere list is one item).
    fn warn_beyond_f32(&mut self, camera: &Camera, objects: &[(Object, ScenePath)]) {
        let eye = camera.position().as_dvec3();
        let limit = f64::from(f32::MAX).sqrt();
        let far_of = |object: &Object| {
            if let Shape::Plane(p) = &object.shape {
                // A plane is infinite: what counts is how far it passes from the eye.
                Some((p.normal().as_dvec3().dot(eye) - f64::from(p.distance())).abs())
            } else {
                let b = object.shape.bounds();
                (!b.is_empty()).then(|| {
                    corners(&b)
                        .iter()
                        .map(|p| (p.as_dvec3() - eye).length())
                        .fold(0.0, f64::max)
                })
            }
        };
        // Without a square root first: a part within half the limit on every corner
        // (squared, in f64) is near, whatever the rounding of the roots.
        let surely_near = |object: &Object| {
            let b = object.shape.bounds();
            !matches!(object.shape, Shape::Plane(_))
                && !b.is_empty()
                && corners(&b)
                    .iter()
                    .all(|p| (p.as_dvec3() - eye).length_squared() <= 0.25 * limit * limit)
        };
        let mut warned: Option<&ScenePath> = None;
        let far = flagged(objects, |(o, _)| {
            !surely_near(o) && far_of(o).is_some_and(|far| far > limit)
        });
        for i in far {
            let (object, path) = &objects[i];
            if warned == Some(path) {
                continue;
            }
            let far = far_of(object).unwrap_or(0.0);
            warned = Some(path);
            self.findings.push(
                warning_at(
                    Warning::BeyondF32Range,
                    path.clone(),
                    format!(
                        "{} reaches {far:.1e} from the camera, beyond the {limit:.1e} up to \
                             which single precision can square distances: it may render wrong \
                             or not at all",
                        object.shape.kind_name()
                    ),
                )
                .with_label("too far from the camera for f32")
                .with_help("scale the scene down: ronray renders any scale up to that size alike"),
            );
        }
    }

    fn warn_behind_camera(&mut self, camera: &Camera, objects: &[(Object, ScenePath)]) {
        let eye = camera.position();
        let forward = camera.forward();
        let behind = flagged(objects, |(object, _)| {
            let b = object.shape.bounds();
            b.is_finite()
                && !b.is_empty()
                && corners(&b).iter().all(|&p| (p - eye).dot(forward) < 0.0)
        });
        for i in behind {
            let (object, path) = &objects[i];
            self.findings.push(
                warning_at(
                    Warning::BehindCamera,
                    path.clone(),
                    format!(
                        "{} lies entirely behind the camera and cannot be seen",
                        object.shape.kind_name()
                    ),
                )
                .with_label("behind the camera")
                .with_help("check its position, or the camera's position and look_at"),
            );
        }
    }

    /// A sphere around the camera is not drawn (contracts.md: a sphere is invisible from
    /// inside), unless its shader refracts: then the camera looks out through it.
    fn warn_camera_inside(&mut self, camera: &Camera, objects: &[(Object, ScenePath)]) {
        let eye = camera.position();
        let table = &self.table;
        let around = flagged(objects, |(object, _)| {
            let Shape::Sphere(s) = &object.shape else {
                return false;
            };
            // The tracer's own test (render/tracer.rs), so the warning and the picture agree.
            let inside = (eye - s.center()).length() < s.radius();
            inside && table.needs(object.shader).refractions == 0
        });
        for i in around {
            let path = &objects[i].1;
            let f = warning_at(
                    Warning::CameraInside,
                    ScenePath::root().field("camera").field("position"),
                    format!(
                        "the camera is inside the sphere `{path}`, and a sphere is invisible \
                         from inside: it is not drawn"
                    ),
                )
                .with_label(format!("inside `{path}`"))
                .with_related_path(path.clone(), "the sphere around the camera".to_string())
                .with_help("move the camera out of the sphere, or give the sphere a Dielectric shader to look out through it");
            self.findings.push(f);
        }
    }

    fn warn_lights_inside(
        &mut self,
        lights: &[(crate::light::Light, ScenePath)],
        objects: &[(Object, ScenePath)],
    ) {
        for (light, lpath) in lights {
            for i in flagged(objects, |(object, _)| light_inside(light, &object.shape)) {
                let (object, opath) = &objects[i];
                let kind = object.shape.kind_name();
                let mut f = warning_at(
                    Warning::LightInside,
                    lpath.field(match light {
                        Light::Point(_) => "position",
                        Light::Sphere(_) => "center",
                        Light::Rect(_) => "corner",
                    }),
                    format!(
                        "light is inside the closed {kind} `{opath}`: it lights nothing outside it"
                    ),
                )
                .with_label(format!("inside `{opath}`"));
                f = f.with_related_path(opath.clone(), format!("the {kind} around the light"));
                self.findings.push(f);
            }
        }
    }
}

/// Whether all of `light` is inside the closed object `shape`: a point light's position; a
/// sphere light's whole ball (in a mesh: its centre and six poles); a rectangle's corners
/// and centre. Exact for spheres and convex meshes, an estimate for other meshes.
fn light_inside(light: &Light, shape: &Shape) -> bool {
    // The common cases without gathering points (a list of spheres asks once per sphere).
    match (light, shape) {
        (_, Shape::Plane(_) | Shape::Triangle(_)) => return false,
        (Light::Point(p), Shape::Sphere(s)) => {
            return (p.position - s.center()).length() < s.radius();
        }
        _ => {}
    }
    let (points, margin): (Vec<Vec3>, f32) = match light {
        Light::Point(p) => (vec![p.position], 0.0),
        Light::Sphere(l) if matches!(shape, Shape::Sphere(_)) => (vec![l.center], l.radius),
        Light::Sphere(l) => {
            let poles = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
            let mut points = vec![l.center];
            points.extend(poles.map(|d| l.center + d * l.radius));
            (points, 0.0)
        }
        Light::Rect(r) => (
            vec![
                r.corner,
                r.corner + r.u,
                r.corner + r.v,
                r.corner + r.u + r.v,
                r.center(),
            ],
            0.0,
        ),
    };
    match shape {
        Shape::Sphere(s) => points
            .iter()
            .all(|&p| (p - s.center()).length() + margin < s.radius()),
        // The box first: the closedness test hashes every edge, and most lights are
        // outside most meshes' boxes.
        Shape::Mesh(m) => {
            points.iter().all(|&p| m.bounds().contains(p))
                && m.is_closed()
                && points.iter().all(|&p| m.contains_point(p))
        }
        // A placement of a shared mesh: the points taken into its object space.
        Shape::Instance(i) => {
            let mesh = &i.prototype.mesh;
            points.iter().all(|&p| i.bounds().contains(p))
                && mesh.is_closed()
                && points
                    .iter()
                    .all(|&p| mesh.contains_point(i.to_object_point(p)))
        }
        _ => false,
    }
}

/// What an imported mesh's warnings need to know of it.
#[derive(Debug, Clone)]
pub(super) struct MeshCounts {
    /// Triangles skipped for having no area.
    pub skipped: usize,
    /// Triangles in the file, the skipped ones included.
    pub total: usize,
    /// Whether no triangle is left.
    pub empty: bool,
    /// The OBJ line of the first triangle skipped.
    pub first_degenerate: Option<crate::diagnostic::Location>,
}

impl MeshCounts {
    pub(super) fn of(import: &factory::obj::ObjImport) -> Self {
        Self {
            skipped: import.skipped_degenerate,
            total: import.triangles,
            empty: import.mesh.is_empty(),
            first_degenerate: import.first_degenerate.clone(),
        }
    }
}

/// The indices of the objects for which `pred` holds, in order: looked for on every core
/// when there are many (a list of 100,000 spheres is 100,000 objects).
fn flagged(
    objects: &[(Object, ScenePath)],
    pred: impl Fn(&(Object, ScenePath)) -> bool + Sync,
) -> Vec<usize> {
    use rayon::prelude::*;
    const SERIAL: usize = 4096;
    if objects.len() <= SERIAL {
        return (0..objects.len()).filter(|&i| pred(&objects[i])).collect();
    }
    objects
        .par_iter()
        .with_min_len(SERIAL)
        .enumerate()
        .filter(|(_, o)| pred(o))
        .map(|(i, _)| i)
        .collect()
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    let (l, h) = (b.min, b.max);
    [
        Vec3::new(l.x, l.y, l.z),
        Vec3::new(h.x, l.y, l.z),
        Vec3::new(l.x, h.y, l.z),
        Vec3::new(h.x, h.y, l.z),
        Vec3::new(l.x, l.y, h.z),
        Vec3::new(h.x, l.y, h.z),
        Vec3::new(l.x, h.y, h.z),
        Vec3::new(h.x, h.y, h.z),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::format::{ImageDef, NamedMap, RgbDef, Vec3Def};

    fn scene(shaders: Vec<(String, ShaderDef)>, objects: Vec<ObjectDef>) -> SceneDef {
        SceneDef {
            camera: CameraDef {
                position: Vec3Def(0.0, 0.0, -10.0),
                look_at: Vec3Def(0.0, 0.0, 0.0),
                up: Vec3Def(0.0, 1.0, 0.0),
                distance: 1.0,
                width: 1.0,
                height: 1.0,
                handedness: Default::default(),
            },
            image: ImageDef {
                width: 4,
                height: 3,
                samples: 1,
                pattern: Default::default(),
                transfer: Default::default(),
                adaptive: None,
                ray_depth: 4,
            },
            background: RgbDef(0.0, 0.0, 0.0),
            lights: Vec::new(),
            shaders: NamedMap(shaders),
            objects,
        }
    }

    fn sphere(shader: &str) -> ObjectDef {
        ObjectDef::Sphere {
            center: Vec3Def(0.0, 0.0, 0.0),
            radius: 1.0,
            shader: Maybe::Present(ShaderRef::Name(shader.into())),
            transform: Vec::new(),
        }
    }

    fn phong_of(inner: &str) -> ShaderDef {
        ShaderDef::Phong {
            inner: Maybe::Present(ShaderRef::Name(inner.into())),
            ambient: Maybe::Present(RgbDef(0.0, 0.0, 0.0)),
            diffuse: 1.0,
            specular: 0.0,
            shininess: 1.0,
            two_sided: false,
        }
    }

    #[test]
    fn a_long_chain_of_shaders_is_one_error_not_a_stack_overflow() {
        let n = 100_000;
        let mut shaders: Vec<(String, ShaderDef)> = (0..n)
            .map(|i| (format!("s{i}"), phong_of(&format!("s{}", i + 1))))
            .collect();
        shaders.push((
            format!("s{n}"),
            ShaderDef::SingleColor(RgbDef(1.0, 1.0, 1.0)),
        ));
        let built = build(&scene(shaders, vec![sphere("s0")]), Path::new("."));
        assert!(built.scene.is_none());
        assert_eq!(built.findings.len(), 1, "{:?}", &built.findings[..3]);
        let f = &built.findings[0];
        assert_eq!(f.code.as_str(), "unsupported");
        assert_eq!(f.path.to_string(), format!("shaders.s{MAX_SHADER_DEPTH}"));
    }

    #[test]
    fn a_chain_as_deep_as_allowed_builds() {
        let n = MAX_SHADER_DEPTH - 1;
        let mut shaders: Vec<(String, ShaderDef)> = (0..n)
            .map(|i| (format!("s{i}"), phong_of(&format!("s{}", i + 1))))
            .collect();
        shaders.push((
            format!("s{n}"),
            ShaderDef::SingleColor(RgbDef(1.0, 1.0, 1.0)),
        ));
        let built = build(&scene(shaders, vec![sphere("s0")]), Path::new("."));
        assert!(built.findings.is_empty(), "{:?}", built.findings);
        assert!(built.scene.is_some());
    }

    #[test]
    fn cycles_are_errors_and_every_member_is_used() {
        let shaders = vec![
            ("a".to_owned(), phong_of("b")),
            ("b".to_owned(), phong_of("a")),
        ];
        let built = build(&scene(shaders, vec![sphere("a")]), Path::new("."));
        let codes: Vec<(&str, String)> = built
            .findings
            .iter()
            .map(|f| (f.code.as_str(), f.path.to_string()))
            .collect();
        assert_eq!(codes, [("invalid_argument", "shaders.b.inner".to_owned())]);
    }

    #[test]
    fn gaps_keep_file_indices_and_excuse_what_is_missing() {
        let shaders = vec![
            (
                "used-by-broken".to_owned(),
                ShaderDef::SingleColor(RgbDef(1.0, 1.0, 1.0)),
            ),
            (
                "spare".to_owned(),
                ShaderDef::SingleColor(RgbDef(1.0, 1.0, 1.0)),
            ),
        ];
        let gaps = Gaps {
            object_index: vec![3],
            broken_shaders: vec!["broken".into()],
            referenced: vec!["used-by-broken".into()],
            ..Gaps::default()
        };
        let objects = vec![ObjectDef::Sphere {
            center: Vec3Def(0.0, 0.0, 0.0),
            radius: -1.0,
            shader: Maybe::Present(ShaderRef::Name("broken".into())),
            transform: Vec::new(),
        }];
        let built = build_with_gaps(
            &scene(shaders, objects),
            Path::new("."),
            &ReadPolicy::anything(),
            &gaps,
        );
        let found: Vec<(&str, String)> = built
            .findings
            .iter()
            .map(|f| (f.code.as_str(), f.path.to_string()))
            .collect();
        assert_eq!(
            found,
            [
                ("invalid_argument", "objects[3].radius".to_owned()),
                ("unused_shader", "shaders.spare".to_owned()),
            ]
        );
    }
}
