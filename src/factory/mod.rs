//! The factory layer: the one place where scene values become geometry, shaders, lights,
//! the camera and image settings, and the one place that checks them.
//!
//! Each function takes the values as the scene gives them (`Option` where the original
//! could be handed a missing reference) and reports the *first* problem in the order
//! contracts.md gives ("the first specified error whose condition holds is the one
//! reported"). What the original left unchecked is refused too, so nothing that cannot
//! render gets past this layer: non-finite numbers, radii <= EPS, collinear plane points,
//! zero normals, degenerate triangles, images of zero size, zero samples.
//!
//! Errors name the argument at fault ([`FactoryError::arg`]); the scene loader turns that
//! into a path inside the scene file and a line and column.

pub mod camera;
pub mod geom;
pub mod light;
pub mod obj;
pub mod shader;
pub mod spheres;

use crate::error::ErrorKind;
use std::fmt;
use std::path::PathBuf;

/// A problem found while building one scene item.
#[derive(Debug, Clone, PartialEq)]
pub struct FactoryError {
    /// What kind of problem it is.
    pub kind: ErrorKind,
    /// The argument at fault, relative to the item (`"scale"`, `"offset"`), if one is.
    pub arg: Option<&'static str>,
    /// A sentence saying what was found and what is allowed.
    pub message: String,
    /// A short label for the value itself ("expected a finite number >= 0").
    pub label: Option<String>,
    /// How to fix it, when we know.
    pub help: Option<String>,
    /// Where in another file (an OBJ file) the problem is, if it is in one.
    pub file_location: Option<Box<FileLocation>>,
}

/// A place in a file other than the scene (an OBJ file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLocation {
    /// The file, as it was opened.
    pub path: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in chars) of the offending text.
    pub column: usize,
    /// Length in chars of the offending text (at least 1).
    pub len: usize,
    /// The text of the line.
    pub line_text: String,
}

impl FactoryError {
    /// An error of `kind` about argument `arg`.
    #[must_use]
    pub fn new(kind: ErrorKind, arg: Option<&'static str>, message: impl Into<String>) -> Self {
        Self {
            kind,
            arg,
            message: message.into(),
            label: None,
            help: None,
            file_location: None,
        }
    }

    /// An invalid-argument error about `arg`.
    #[must_use]
    pub fn invalid(arg: &'static str, message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidArgument, Some(arg), message)
    }

    /// The same error with a label for the value.
    #[must_use]
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// The same error with a help line.
    #[must_use]
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

impl fmt::Display for FactoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(loc) = &self.file_location {
            write!(f, "{}:{}:{}: ", loc.path.display(), loc.line, loc.column)?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for FactoryError {}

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
pub(crate) fn finite(arg: &'static str, what: &str, x: f32) -> Result<f32, FactoryError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(FactoryError::invalid(
            arg,
            format!("{what} must be a finite number, found {}", num(x)),
        )
        .with_label("expected a finite number"))
    }
}

/// Refuses a vector argument with a non-finite component.
pub(crate) fn finite_vec(
    arg: &'static str,
    what: &str,
    v: glam::Vec3,
) -> Result<glam::Vec3, FactoryError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FactoryError::invalid(
            arg,
            format!("{what} must have finite components, found {}", vec3(v)),
        )
        .with_label("expected three finite numbers"))
    }
}

/// Refuses a scalar that is NaN, infinite or negative (`-1e-6` is negative; `-0.0` is not).
pub(crate) fn finite_non_negative(
    arg: &'static str,
    what: &str,
    x: f32,
) -> Result<f32, FactoryError> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(FactoryError::invalid(
            arg,
            format!("{what} must be a finite number >= 0, found {}", num(x)),
        )
        .with_label("expected a finite number >= 0"))
    }
}
