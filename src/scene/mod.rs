//! Scenes: the RON format, loading, validation and diagnostics.
//!
//! The path of a scene file: [`load()`] reads the text and parses it into the [`mod@format`]
//! types; [`build`] hands every value to the [`crate::factory`] layer, which checks it and
//! makes geometry, shaders and lights; problems come back as [`Diagnostic`]s located at
//! the value's line and column ([`outline`]) and rendered like rustc's ([`diagnostic`]).

pub(crate) mod access;
pub(crate) mod build;
pub(crate) mod color_range;
pub mod format;
pub(crate) mod load;
pub(crate) mod outline;
pub mod plan;
mod ron_error;
pub(crate) mod schema;
pub(crate) mod shader_names;
pub mod source;
pub(crate) mod suggest;

pub use crate::diagnostic::{
    self, Code, Diagnostic, Location, Related, SceneError, Severity, Warning, path,
};
pub use access::ReadPolicy;
pub use load::{Loaded, load, load_in, load_str, load_str_in, load_str_with, load_with};
pub use path::ScenePath;

use crate::geom::Shape;
use crate::light::Light;
use crate::render::ImageSettings;
use crate::render::camera::Camera;
use crate::shade::{Color, ShaderId, ShaderTable};

/// An object of a built scene: a shape and its shader.
#[derive(Debug, Clone)]
pub struct Object {
    /// The geometry.
    pub shape: Shape,
    /// The shader, in the scene's shader table.
    pub shader: ShaderId,
}

/// A scene that passed every check: ready to accelerate and render.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// The image to render.
    pub image: ImageSettings,
    /// The deepest generation of secondary rays traced (camera rays are generation 0).
    pub ray_depth: u32,
    /// The colour of rays that hit nothing.
    pub background: Color,
    /// The lights.
    pub lights: Vec<Light>,
    /// Every shader, by id.
    pub shaders: ShaderTable,
    /// The objects, in file order.
    pub objects: Vec<Object>,
    /// The effects the scene calls for, derived when it was built.
    pub plan: plan::EffectPlan,
}
