//! The scene layer's error type: diagnostics with a kind, a place and a sentence.

use crate::error::ErrorKind;
use crate::scene::path::ScenePath;
use serde::Serialize;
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

/// A place in a file: the scene, or an OBJ file it imports.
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
    /// The place.
    #[serde(flatten)]
    pub location: Location,
    /// What is there, in a few words ("this `(` is never closed").
    pub label: String,
}

/// One problem (or warning) found in a scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// What kind: `parse`, `invalid_argument`, `unsupported`, `not_found`, `io` for errors;
    /// a warning's own code (`unused_shader`, ...) for warnings.
    pub kind: String,
    /// A sentence saying what was found and what was expected.
    pub message: String,
    /// The value's path inside the scene (`objects[3].radius`), when there is one.
    pub path: Option<String>,
    /// Where the value is.
    pub location: Option<Location>,
    /// A short label under the marked text.
    #[serde(skip)]
    pub label: Option<String>,
    /// How to fix it.
    pub help: Option<String>,
    /// Further context (which object imported an OBJ file, ...).
    pub notes: Vec<String>,
    /// Other places worth showing, each with a label.
    pub related: Vec<Related>,
    /// Byte offset in the scene file, for sorting in file order.
    #[serde(skip)]
    pub order: usize,
}

impl Diagnostic {
    /// An error of `kind`.
    #[must_use]
    pub fn error(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Error,
            kind: kind_code(kind).to_owned(),
            message: message.into(),
            path: None,
            location: None,
            label: None,
            help: None,
            notes: Vec::new(),
            related: Vec::new(),
            order: usize::MAX,
        }
    }

    /// A warning with code `code`.
    #[must_use]
    pub fn warning(code: &str, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Warning,
            kind: code.to_owned(),
            ..Self::error(ErrorKind::Parse, message)
        }
    }

    /// The same diagnostic at scene path `path`.
    #[must_use]
    pub fn at_path(mut self, path: &ScenePath) -> Self {
        if !path.is_root() {
            self.path = Some(path.to_string());
        }
        self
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

    /// With a second place to show.
    #[must_use]
    pub fn with_related(mut self, location: Location, label: impl Into<String>) -> Self {
        self.related.push(Related {
            location,
            label: label.into(),
        });
        self
    }

    /// Whether this is an error.
    #[must_use]
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// The snake-case code of an error kind, as `--format json` prints it.
#[must_use]
pub fn kind_code(kind: ErrorKind) -> &'static str {
    match kind {
        ErrorKind::Parse => "parse",
        ErrorKind::InvalidArgument => "invalid_argument",
        ErrorKind::Unsupported => "unsupported",
        ErrorKind::NotFound => "not_found",
        ErrorKind::Io => "io",
    }
}

impl fmt::Display for Diagnostic {
    /// The one-line form: `file:line:col: error: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(l) = &self.location {
            write!(f, "{}:{}:{}: ", l.file, l.line, l.column)?;
        }
        let sev = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{sev}: ")?;
        if let Some(p) = &self.path
            && !self.message.contains(p.as_str())
        {
            write!(f, "{p}: ")?;
        }
        f.write_str(&self.message)
    }
}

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
    /// The kind of the first error, if it is one of the shared kinds.
    #[must_use]
    pub fn kind(&self) -> Option<ErrorKind> {
        let first = self.diagnostics.iter().find(|d| d.is_error())?;
        [
            ErrorKind::Parse,
            ErrorKind::InvalidArgument,
            ErrorKind::Unsupported,
            ErrorKind::NotFound,
            ErrorKind::Io,
        ]
        .into_iter()
        .find(|k| kind_code(*k) == first.kind)
    }

    /// The errors only.
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }
}
