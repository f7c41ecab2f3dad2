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
//! Errors are [`Diagnostic`]s whose path names the argument at fault relative to the item
//! ([`Diagnostic::arg`]); the scene builder puts them within the item's path, and the
//! loader gives them a line and column.

pub(crate) mod camera;
mod decimal;
pub mod obj;
pub mod obj_attrs;
pub(crate) mod spheres;

pub use crate::diagnostic::{
    Diagnostic, Location, finite, finite_non_negative, finite_vec, num, vec3,
};

/// The `file` of an import, refused when it is missing or written as an empty name (which
/// would resolve to the scene's own folder): "`needs`, but `file` is missing".
pub(crate) fn file_given<'a>(
    file: Option<&'a std::path::Path>,
    as_written: Option<&str>,
    needs: &str,
    what: &str,
) -> Result<&'a std::path::Path, Diagnostic> {
    let path =
        file.ok_or_else(|| Diagnostic::invalid("file", format!("{needs}, but `file` is missing")))?;
    if as_written.is_some_and(|w| w.trim().is_empty()) {
        return Err(
            Diagnostic::invalid("file", format!("{needs}, but `file` is an empty name"))
                .with_label(format!("expected the path of {what}")),
        );
    }
    Ok(path)
}
