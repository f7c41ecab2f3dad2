//! Placing objects (README, "Transforms" and "Instances"): a sphere's or a triangle's
//! `transform` applied to its centre or corners, and meshes that become instances of a
//! mesh read once.
//!
//! A mesh is an instance when it has a transform other than the identity or when its file
//! (by canonical path) is placed more than once with the same winding, normals and UVs; a lone placement without a transform is
//! stored in world space as the original did, so the original's scenes render as before.
//! An instance's map is composed in f64, in this order: the original's `p * scale +
//! offset`, then the transform's steps in list order, then the move into the rendering
//! space (`- origin`); only the composed map is rounded to f32.

use super::{Builder, error_at};
use crate::accel::instance::{Instance, MeshPrototype};
use crate::diagnostic::Diagnostic;
use crate::error::ErrorKind;
use crate::factory;
use crate::geom::transform::{Step, Transform};
use crate::geom::winding::{self, Orientation};
use crate::geom::{Shape, Sphere, Triangle};
use crate::scene::format::{Maybe, ObjectDef, SceneDef, TransformDef, Vec3Def};
use crate::scene::{Object, ScenePath};
use glam::DVec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A mesh read for instances (with its skipped, total and "is empty" counts and its
/// orientation in object space, for the warnings), or why it could not be.
type Loaded = Result<(Arc<MeshPrototype>, super::MeshCounts, Orientation), Diagnostic>;

/// How often each OBJ file is placed with each settings, and the meshes read for
/// instances, by canonical path and settings (winding, normals and UVs change what is
/// read, so only placements that agree on all three can share one mesh).
#[derive(Debug, Default)]
pub(super) struct Places {
    count: HashMap<(PathBuf, String), usize>,
    loaded: HashMap<(PathBuf, String), Loaded>,
}

/// The key of a file: its canonical path, or the path as joined when it cannot be had.
fn key(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

impl Places {
    /// Counts the placements of each mesh file and settings of `def`.
    pub(super) fn count(def: &SceneDef, base_dir: &Path) -> Self {
        let mut count = HashMap::new();
        for o in &def.objects {
            if let ObjectDef::Mesh {
                file: Maybe::Present(f),
                winding,
                normals,
                uv,
                ..
            } = o
            {
                let settings = factory::obj_attrs::MeshSettings {
                    winding: *winding,
                    normals: *normals,
                    uv: *uv,
                };
                *count
                    .entry(shared_key(&base_dir.join(f), settings))
                    .or_insert(0) += 1;
            }
        }
        Self {
            count,
            loaded: HashMap::new(),
        }
    }
}

/// The key of a mesh that placements may share: its file's key and its settings.
fn shared_key(path: &Path, settings: factory::obj_attrs::MeshSettings) -> (PathBuf, String) {
    (key(path), format!("{settings:?}"))
}

fn steps(transform: &[TransformDef]) -> Vec<Step> {
    transform
        .iter()
        .map(|t| match *t {
            TransformDef::Scale(s) => Step::Scale(s.into()),
            TransformDef::Rotate { axis, degrees } => Step::Rotate {
                axis: axis.into(),
                degrees,
            },
            TransformDef::Translate(t) => Step::Translate(t.into()),
        })
        .collect()
}

/// The uniform factor of a sphere's steps (translations and scales whose components have
/// one magnitude), or the error at the first step a sphere cannot take.
fn sphere_scale(steps: &[Step]) -> Result<f64, Diagnostic> {
    let mut factor = 1.0;
    for (k, step) in steps.iter().enumerate() {
        let at = ScenePath::root().field("transform").index(k);
        match *step {
            Step::Translate(_) => {}
            Step::Scale(s) => {
                let a = s.abs();
                if a.x != a.y || a.y != a.z {
                    return Err(Diagnostic::error(
                        ErrorKind::Unsupported,
                        format!(
                            "a sphere can only be scaled uniformly, found Scale(({}, {}, {}))",
                            s.x, s.y, s.z
                        ),
                    )
                    .at_path(&at)
                    .with_label("components of different sizes")
                    .with_help(
                        "give all three components one value; ellipsoids are not supported",
                    ));
                }
                factor *= a.x;
            }
            Step::Rotate { .. } => {
                return Err(Diagnostic::error(
                    ErrorKind::Unsupported,
                    "a sphere accepts only `Translate` and uniform `Scale` steps, found `Rotate`",
                )
                .at_path(&at)
                .with_label("not supported for spheres")
                .with_help("move the sphere's centre instead; its texture keeps its orientation"));
            }
        }
    }
    Ok(factor)
}

impl Builder<'_> {
    /// The transform of `transform`, or `None` after reporting its error within `path`.
    fn steps_transform(&mut self, steps: &[Step], path: &ScenePath) -> Option<Transform> {
        Transform::try_from_steps(steps)
            .map_err(|e| self.report(e, path))
            .ok()
    }

    /// A sphere or triangle with a `transform`: its checks as without one, then the steps,
    /// then the shape placed (centre or corners mapped in f64, moved into the rendering
    /// space, rounded once). `None` for anything else, which the caller builds.
    pub(super) fn transformed(
        &mut self,
        o: &ObjectDef,
        path: &ScenePath,
    ) -> Option<(Option<Object>, Option<PathBuf>)> {
        let origin = self.origin;
        let built = match o {
            ObjectDef::Sphere {
                center,
                radius,
                transform,
                ..
            } if !transform.is_empty() => {
                let steps = steps(transform);
                let shape = self
                    .untransformed(path, |at| Sphere::try_new(at(*center), *radius).map(drop))
                    .and_then(|()| {
                        let t = self.steps_transform(&steps, path)?;
                        let s = sphere_scale(&steps)
                            .map_err(|e| self.report(e, path))
                            .ok()?;
                        let c = (t.point(DVec3::from(*center)) - origin).as_vec3();
                        let r = (f64::from(*radius) * s) as f32;
                        Sphere::try_new(c, r)
                            .map_err(|e| self.report(placed_error(e), path))
                            .ok()
                            .map(Shape::Sphere)
                    });
                Some(shape)
            }
            ObjectDef::Triangle {
                a, b, c, transform, ..
            } if !transform.is_empty() => {
                let shape = self
                    .untransformed(path, |at| {
                        Triangle::try_new(at(*a), at(*b), at(*c)).map(drop)
                    })
                    .and_then(|()| {
                        let t = self.steps_transform(&steps(transform), path)?;
                        let f = |v: Vec3Def| (t.point(v.into()) - origin).as_vec3();
                        Triangle::try_new(f(*a), f(*b), f(*c))
                            .map_err(|e| self.report(placed_error(e), path))
                            .ok()
                            .map(Shape::Triangle)
                    });
                Some(shape)
            }
            _ => None,
        }?;
        let shader = self.object_shader(o.shader(), path, o.kind_name());
        Some(match (built, shader) {
            (None, _) => (None, None),
            (Some(_), Err(f)) => {
                self.findings.push(*f);
                (None, None)
            }
            (Some(shape), Ok(shader)) => (Some(Object { shape, shader }), None),
        })
    }

    /// Today's checks of an object, as [`Builder::object`] makes them: in the rendering
    /// space, reported with the scene's own coordinates when those fail too.
    fn untransformed(
        &mut self,
        path: &ScenePath,
        make: impl Fn(&dyn Fn(Vec3Def) -> glam::Vec3) -> Result<(), Diagnostic>,
    ) -> Option<()> {
        let origin = self.origin;
        let checked = make(&|v| (DVec3::from(v) - origin).as_vec3()).map_err(|e| {
            if origin == DVec3::ZERO {
                return e;
            }
            make(&|v| v.into()).err().unwrap_or(e)
        });
        checked.map_err(|e| self.report(e, path)).ok()
    }

    /// Mesh `o` placed as an instance, or `None` when it is stored in world space as
    /// before (a lone placement whose transform is empty or exactly the identity) or is
    /// not a mesh.
    pub(super) fn instance(
        &mut self,
        o: &ObjectDef,
        path: &ScenePath,
    ) -> Option<(Option<Object>, Option<PathBuf>)> {
        let ObjectDef::Mesh {
            file,
            scale,
            offset,
            shader,
            transform,
            winding,
            normals,
            uv,
        } = o
        else {
            return None;
        };
        let scale = *scale;
        let settings = factory::obj_attrs::MeshSettings {
            winding: *winding,
            normals: *normals,
            uv: *uv,
        };
        let joined = file.as_option().map(|f| self.base_dir.join(f));
        let lone = joined.as_deref().is_none_or(|j| {
            let n = self.places.count.get(&shared_key(j, settings));
            n.copied().unwrap_or(0) <= 1
        });
        let user = Transform::try_from_steps(&steps(transform));
        if lone && user.as_ref().is_ok_and(Transform::is_identity) {
            return None;
        }
        // The checks of a mesh without a transform come first, in their order.
        let (shader_id, shader_problem) = self.shader_arg(shader, &path.field("shader"));
        let args = factory::obj::ObjArgs {
            file: joined,
            file_as_written: file.as_option().cloned(),
            shader: shader_id,
            scale,
            offset: offset.as_option().map(|o| self.at(*o)),
            settings,
        };
        if let Err(e) = factory::obj::check_args(&args) {
            // Reported with the scene's own offset when that fails too.
            let world = factory::obj::ObjArgs {
                offset: offset.as_option().map(|o| (*o).into()),
                ..args.clone()
            };
            let e = factory::obj::check_args(&world).err().unwrap_or(e);
            let f = if e.arg() == Some("shader") {
                shader_problem
            } else {
                None
            };
            let f = f.unwrap_or_else(|| e.within(path));
            self.findings.push(f);
            return Some((None, None));
        }
        let (Some(written), Some(shader_id), Some(offset)) =
            (file.as_option(), shader_id, offset.as_option())
        else {
            return Some((None, None));
        };
        let user = match user {
            Ok(t) => t,
            Err(e) => {
                self.report(e, path);
                return Some((None, None));
            }
        };
        let Some(resolved) = self.import_path(written, path) else {
            return Some((None, None));
        };
        // One mesh per file and settings (winding, normals and UVs change what is read).
        let key = shared_key(&resolved, settings);
        let loaded = self.places.loaded.entry(key).or_insert_with(|| {
            let args = factory::obj::ObjArgs {
                file: Some(resolved.clone()),
                scale: 1.0,
                offset: Some(glam::Vec3::ZERO),
                ..args
            };
            factory::obj::import(&args).map(|import| {
                let counts = super::MeshCounts::of(&import);
                // Once per file and settings, not per placement (a closed-mesh test
                // hashes every edge).
                let orientation = winding::orientation(&import.mesh.triangles);
                (
                    Arc::new(MeshPrototype::new(import.mesh)),
                    counts,
                    orientation,
                )
            })
        });
        let (proto, counts, orientation) = match loaded {
            Ok((p, c, o)) => (p.clone(), c.clone(), *o),
            Err(e) => {
                let e = e.clone().within(path);
                self.findings.push(e);
                return Some((None, Some(resolved)));
            }
        };
        self.mesh_warnings(scale, written, &counts, path);
        // `p * scale + offset`, then the steps, then into the rendering space.
        let legacy = Transform::translation(DVec3::from(*offset))
            .after(&Transform::uniform_scale(f64::from(scale)));
        let to_world = Transform::translation(-self.origin).after(&user.after(&legacy));
        self.warn_instance_faces_inward(orientation, shader_id, settings, scale, &user, path);
        let placed = match Instance::new(proto, to_world) {
            Some(i) => i,
            // A scale of 0 collapses the mesh to a point (the scale's warning says so).
            None if scale == 0.0 => return Some((None, Some(resolved))),
            None => {
                self.findings.push(
                    error_at(
                        ErrorKind::InvalidArgument,
                        path.field("transform"),
                        format!(
                            "the placed mesh `{written}` reaches beyond the range of single \
                             precision"
                        ),
                    )
                    .with_label("too large once placed")
                    .with_help("scale the mesh down"),
                );
                return Some((None, Some(resolved)));
            }
        };
        Some((
            Some(Object {
                shape: Shape::Instance(Box::new(placed)),
                shader: shader_id,
            }),
            Some(resolved),
        ))
    }
}

impl Builder<'_> {
    /// The faces-inward warning of [`Builder::mesh`] for an instance: its mesh's
    /// orientation in object space (`orientation`), turned inside out when the placement
    /// mirrors it (the determinant of `p * scale` followed by `user` is negative).
    fn warn_instance_faces_inward(
        &mut self,
        orientation: Orientation,
        shader: crate::shade::ShaderId,
        settings: factory::obj_attrs::MeshSettings,
        scale: f32,
        user: &Transform,
        path: &ScenePath,
    ) {
        // At scale 0 the mesh collapses to a point, which the scale's warning says.
        if scale == 0.0 || !winding::shader_tells_sides(&self.table, shader) {
            return;
        }
        let (by_scale, by_user) = (scale < 0.0, user.matrix().determinant() < 0.0);
        let note = match (by_scale, by_user) {
            (true, false) => Some(format!(
                "its scale {} mirrors the mesh, which turns its faces inside out",
                crate::diagnostic::num(scale)
            )),
            (false, true) => Some(
                "its transform mirrors the mesh (its determinant is negative), which turns its \
                 faces inside out"
                    .to_string(),
            ),
            _ => None,
        };
        let placed = orientation.placed(by_scale != by_user);
        if let Some(w) = winding::inward_warning_of(placed, settings.winding, note) {
            self.findings.push(w.within(path));
        }
    }
}

/// A shape's refusal once placed: about its `transform`.
fn placed_error(mut e: Diagnostic) -> Diagnostic {
    e.message = format!("once transformed, {}", e.message);
    e.path = ScenePath::root().field("transform");
    e
}
