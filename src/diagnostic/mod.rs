//! The one diagnostic type of ronray: every error and warning, from the factory layer's
//! value checks to RON syntax errors and OBJ lines, is a [`Diagnostic`] with a [`Code`]
//! (an [`ErrorKind`] or a [`Warning`]), a [`ScenePath`] and, once located, one
//! [`Location`].
//!
//! The value checks every layer shares are here too ([`finite`], [`finite_vec`],
//! [`finite_non_negative`], and [`num`] / [`vec3`], numbers as messages print them).
//! At the edge, [`render()`], [`render_short`] and [`render_json`] print a diagnostic the
//! way rustc does (through annotate-snippets, kept behind [`mod@render`]), in one line, or
//! as JSON.

pub mod path;
pub mod render;

pub use path::ScenePath;
pub use render::{Style, render, render_json, render_short, render_title};

use crate::error::ErrorKind;
use serde::{Serialize, Serializer};
use std::fmt;

/// How serious a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The scene cannot be rendered.
    Error,
    /// Legal, but likely not what the author meant; never blocks a render.
    Warning,
}

/// What a warning is about. Warnings never block a render.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Warning {
    /// A named shader nothing refers to.
    UnusedShader,
    /// A mesh scale of zero or below.
    NonpositiveScale,
    /// Triangles of an OBJ file without area, skipped.
    DegenerateTriangles,
    /// An OBJ file without faces.
    EmptyMesh,
    /// An object entirely behind the camera.
    BehindCamera,
    /// A light inside a closed object.
    LightInside,
    /// An object farther from the camera than f32 can square distances.
    BeyondF32Range,
    /// A colour channel outside 0..1 (clamped).
    ColorOutOfRange,
    /// A closed mesh whose faces point inward (its winding is the other way round).
    FacesInward,
    /// The camera inside a sphere that is invisible from inside (one not refractive).
    CameraInside,
}

impl Warning {
    /// Every warning, for tests and documentation.
    pub const ALL: &[Warning] = &[
        Warning::UnusedShader,
        Warning::NonpositiveScale,
        Warning::DegenerateTriangles,
        Warning::EmptyMesh,
        Warning::BehindCamera,
        Warning::LightInside,
        Warning::BeyondF32Range,
        Warning::ColorOutOfRange,
        Warning::FacesInward,
        Warning::CameraInside,
    ];

    /// The code as `--format json` prints it: `unused_shader`, ...
    #[must_use]
    pub fn code(self) -> &'static str {
        match self {
            Warning::UnusedShader => "unused_shader",
            Warning::NonpositiveScale => "nonpositive_scale",
            Warning::DegenerateTriangles => "degenerate_triangles",
            Warning::EmptyMesh => "empty_mesh",
            Warning::BehindCamera => "behind_camera",
            Warning::LightInside => "light_inside",
            Warning::BeyondF32Range => "beyond_f32_range",
            Warning::ColorOutOfRange => "color_out_of_range",
            Warning::FacesInward => "faces_inward",
            Warning::CameraInside => "camera_inside",
        }
    }
}

/// What a diagnostic is: an error of some kind, or a warning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Code {
    /// An error: the scene cannot be rendered.
    Error(ErrorKind),
    /// A warning.
    Warning(Warning),
}

impl Code {
    /// The snake-case code, as `--format json` prints it (`invalid_argument`,
    /// `unused_shader`).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Code::Error(k) => k.code(),
            Code::Warning(w) => w.code(),
        }
    }

    /// Error or warning.
    #[must_use]
    pub fn severity(self) -> Severity {
        match self {
            Code::Error(_) => Severity::Error,
            Code::Warning(_) => Severity::Warning,
        }
    }
}

impl From<ErrorKind> for Code {
    fn from(k: ErrorKind) -> Self {
        Code::Error(k)
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Code {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// A place in a file: the scene, or a file it imports (OBJ, sphere list).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Location {
    /// The file as the user named it.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in chars.
    pub column: usize,
    /// Length of the marked text in chars (at least 1).
    #[serde(skip)]
    pub len: usize,
    /// The text of the line, for the snippet.
    #[serde(skip)]
    pub line_text: String,
}

/// A second place a diagnostic points at: where a bracket was opened, the scene object that
/// imported a broken OBJ file, the first definition of a name given twice.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Related {
    /// The place, once located.
    #[serde(flatten)]
    pub location: Option<Location>,
    /// The value in the scene, until it is located.
    #[serde(skip)]
    pub path: ScenePath,
    /// What is there, in a few words ("this `(` is not closed").
    pub label: String,
}

/// One problem (or warning): what, where and why.
///
/// The factory layer makes them with a path relative to the item it checks (`radius`);
/// the scene builder puts them [`within`](Diagnostic::within) the item (`objects[3]`),
/// and the loader gives them a [`Location`] from the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Which error kind, or which warning.
    pub code: Code,
    /// A sentence saying what was found and what was expected.
    pub message: String,
    /// The value's path inside the scene (`objects[3].radius`); the root when there is none.
    pub path: ScenePath,
    /// Mark the map key at `path` rather than its value (a shader's name).
    pub at_key: bool,
    /// Where the value is: in the scene file, or in a file it imports.
    pub location: Option<Location>,
    /// A short label under the marked text.
    pub label: Option<String>,
    /// How to fix it.
    pub help: Option<String>,
    /// Further context (which object imported an OBJ file, ...).
    pub notes: Vec<String>,
    /// Other places worth showing, each with a label.
    pub related: Vec<Related>,
    /// Byte offset in the scene file, for sorting in file order.
    pub order: usize,
}

impl Diagnostic {
    /// A diagnostic with `code`, not yet placed.
    #[must_use]
    pub fn new(code: impl Into<Code>, message: impl Into<String>) -> Self {
        Self {
            code: code.into(),
            message: message.into(),
            path: ScenePath::root(),
            at_key: false,
            location: None,
            label: None,
            help: None,
            notes: Vec::new(),
            related: Vec::new(),
            order: usize::MAX,
        }
    }

    /// An error of `kind`.
    #[must_use]
    pub fn error(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self::new(kind, message)
    }

    /// An error of `kind` about field `arg` of the item being checked.
    #[must_use]
    pub fn about(kind: ErrorKind, arg: &str, message: impl Into<String>) -> Self {
        Self::error(kind, message).field(arg)
    }

    /// An invalid-argument error about field `arg` of the item being checked.
    #[must_use]
    pub fn invalid(arg: &str, message: impl Into<String>) -> Self {
        Self::about(ErrorKind::InvalidArgument, arg, message)
    }

    /// A warning.
    #[must_use]
    pub fn warning(warning: Warning, message: impl Into<String>) -> Self {
        Self::new(Code::Warning(warning), message)
    }

    /// The same diagnostic at scene path `path`.
    #[must_use]
    pub fn at_path(mut self, path: &ScenePath) -> Self {
        self.path = path.clone();
        self
    }

    /// The same diagnostic about field `name` of its path.
    #[must_use]
    pub fn field(mut self, name: &str) -> Self {
        self.path = self.path.field(name);
        self
    }

    /// The same diagnostic with its path (relative to an item) put inside `item`.
    #[must_use]
    pub fn within(mut self, item: &ScenePath) -> Self {
        self.path = item.join(&self.path);
        for r in &mut self.related {
            r.path = item.join(&r.path);
        }
        self
    }

    /// The argument at fault, relative to the item: the last field of the path.
    #[must_use]
    pub fn arg(&self) -> Option<&str> {
        match self.path.segments().last() {
            Some(path::Segment::Field(f)) => Some(f),
            _ => None,
        }
    }

    /// The error kind, if this is an error.
    #[must_use]
    pub fn kind(&self) -> Option<ErrorKind> {
        match self.code {
            Code::Error(k) => Some(k),
            Code::Warning(_) => None,
        }
    }

    /// Error or warning.
    #[must_use]
    pub fn severity(&self) -> Severity {
        self.code.severity()
    }

    /// With a label.
    #[must_use]
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// With a help line.
    #[must_use]
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// With a note.
    #[must_use]
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }

    /// With the help that explains an `inf` the file did not write: a number beyond f32's
    /// range (`1e39`), when `infinite`.
    #[must_use]
    pub fn with_f32_range_help(self, infinite: bool) -> Self {
        if infinite && self.help.is_none() {
            self.with_help(F32_RANGE_HELP)
        } else {
            self
        }
    }

    /// [`Self::with_related`] when there is a place.
    #[must_use]
    pub fn with_related_opt(self, location: Option<Location>, label: impl Into<String>) -> Self {
        match location {
            Some(l) => self.with_related(l, label),
            None => self,
        }
    }

    /// With a second place to show.
    #[must_use]
    pub fn with_related(mut self, location: Location, label: impl Into<String>) -> Self {
        self.related.push(Related {
            location: Some(location),
            path: ScenePath::root(),
            label: label.into(),
        });
        self
    }

    /// With a second value of the scene to show, located with the diagnostic.
    #[must_use]
    pub fn with_related_path(mut self, path: ScenePath, label: impl Into<String>) -> Self {
        self.related.push(Related {
            location: None,
            path,
            label: label.into(),
        });
        self
    }

    /// With a place in another file (an OBJ file) where the problem is.
    #[must_use]
    pub fn in_file(mut self, location: Location) -> Self {
        self.location = Some(location);
        self
    }

    /// Whether this is an error.
    #[must_use]
    pub fn is_error(&self) -> bool {
        self.severity() == Severity::Error
    }

    /// The path as printed, or `None` at the root.
    pub(crate) fn shown_path(&self) -> Option<String> {
        (!self.path.is_root()).then(|| self.path.to_string())
    }
}

impl fmt::Display for Diagnostic {
    /// The one-line form: `file:line:col: error: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(l) = &self.location {
            write!(f, "{}:{}:{}: ", l.file, l.line, l.column)?;
        }
        let sev = match self.severity() {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{sev}: ")?;
        f.write_str(&render::title(self))
    }
}

impl std::error::Error for Diagnostic {}

/// A scene that cannot be loaded: every error found (in file order), and the warnings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", summary(.diagnostics))]
pub struct SceneError {
    /// Errors and warnings, errors first within equal positions, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

fn summary(d: &[Diagnostic]) -> String {
    let errors: Vec<_> = d.iter().filter(|d| d.is_error()).collect();
    match errors.as_slice() {
        [] => "scene has no errors".into(),
        [one] => one.to_string(),
        [first, ..] => format!("{first} (and {} more errors)", errors.len() - 1),
    }
}

impl SceneError {
    /// The kind of the first error.
    #[must_use]
    pub fn kind(&self) -> Option<ErrorKind> {
        self.errors().next()?.kind()
    }

    /// The errors only.
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }

    /// Whether the scene file could not be read at all (missing, or an I/O error), as
    /// opposed to read and found wrong: the commands exit 2 for the one, 1 for the other.
    #[must_use]
    pub fn is_unreadable(&self) -> bool {
        self.diagnostics.len() == 1
            && self.diagnostics[0].location.is_none()
            && matches!(self.kind(), Some(ErrorKind::NotFound | ErrorKind::Io))
    }
}

/// The help of [`Diagnostic::with_f32_range_help`]; dropped once located if the file
/// itself writes `inf` there.
pub const F32_RANGE_HELP: &str =
    "ronray computes in single precision (f32): a number beyond about ±3.4e38 becomes infinite";

/// A number as messages print it: `-1e-6`, `0.5`, `NaN`, `inf` (Rust's shortest
/// round-trip form).
#[must_use]
pub fn num(x: f32) -> String {
    format!("{x:?}")
}

/// A vector as messages print it: `(0.0, NaN, 1.0)`.
#[must_use]
pub fn vec3(v: glam::Vec3) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// Refuses a non-finite scalar argument.
pub fn finite(arg: &'static str, what: &str, x: f32) -> Result<f32, Diagnostic> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!("{what} must be a finite number, found {}", num(x)),
        )
        .with_label("expected a finite number")
        .with_f32_range_help(x.is_infinite()))
    }
}

/// Refuses a vector argument with a non-finite component.
pub fn finite_vec(arg: &'static str, what: &str, v: glam::Vec3) -> Result<glam::Vec3, Diagnostic> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!("{what} must have finite components, found {}", vec3(v)),
        )
        .with_label("expected three finite numbers")
        .with_f32_range_help(v.to_array().iter().any(|c| c.is_infinite())))
    }
}

/// Refuses a scalar that is NaN, infinite or negative (`-1e-6` is negative; `-0.0` is not).
pub fn finite_non_negative(arg: &'static str, what: &str, x: f32) -> Result<f32, Diagnostic> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!("{what} must be a finite number >= 0, found {}", num(x)),
        )
        .with_label("expected a finite number >= 0")
        .with_f32_range_help(x.is_infinite()))
    }
}
