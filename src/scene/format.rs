//! The scene file format: these serde types *are* the RON syntax, and the source of the
//! JSON Schema in `schema/scene.schema.json` (`ronray schema`).
//!
//! A scene is a `Scene(...)` struct:
//!
//! ```ron
//! Scene(
//!     camera: (position: (0, 4, -10), look_at: (0, 0, 0), up: (0, 5, 0),
//!              distance: 3, width: 4, height: 3),
//!     image: (width: 640, height: 480, samples: 2),
//!     lights: [Point(position: (-10, 10, -10), color: (1, 1, 1))],
//!     shaders: {
//!         "white": SingleColor((1, 1, 1)),
//!         "blue": Phong(inner: SingleColor((0, 0, 1)), ambient: (0.05, 0.05, 0.05),
//!                       diffuse: 0.4, specular: 1.0, shininess: 15),
//!     },
//!     objects: [Sphere(center: (0, 1, 0), radius: 1, shader: "blue")],
//! )
//! ```
//!
//! The types check only the shape of the text (field names, numbers where numbers
//! belong); every value check lives in the factory layer, reached through
//! [`super::build`]. Fields that the original could be handed as a missing (`null`)
//! reference are [`Maybe`]: absent is allowed by the syntax and refused by the factory in
//! the spec's order.

use crate::factory::obj_attrs::{MeshUv, Normals};
use crate::geom::Winding;
use crate::render::camera::Handedness;
use crate::render::image::Transfer;
use crate::render::sampler::SamplePattern;
use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::{Deserialize, Deserializer, Serialize};
use std::borrow::Cow;

/// Three numbers `(x, y, z)`: a point or a direction. Read in f64, so that positions can
/// be moved into the camera's frame before they are rounded to f32.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Vec3Def(pub f64, pub f64, pub f64);

impl From<Vec3Def> for glam::Vec3 {
    fn from(v: Vec3Def) -> Self {
        glam::DVec3::from(v).as_vec3()
    }
}

impl From<Vec3Def> for glam::DVec3 {
    fn from(v: Vec3Def) -> Self {
        glam::DVec3::new(v.0, v.1, v.2)
    }
}

/// A colour `(r, g, b)`, each channel in [0, 1] (values outside are clamped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RgbDef(pub f32, pub f32, pub f32);

impl From<RgbDef> for glam::Vec3 {
    fn from(v: RgbDef) -> Self {
        glam::Vec3::new(v.0, v.1, v.2)
    }
}

/// A value that may be left out. Unlike `Option`, a present value is written as it is
/// (`shader: "blue"`, not `shader: Some("blue")`).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Maybe<T> {
    /// The field was written.
    Present(T),
    /// The field was left out.
    #[default]
    Absent,
}

impl<T> Maybe<T> {
    /// The value, if present.
    #[must_use]
    pub fn as_option(&self) -> Option<&T> {
        match self {
            Maybe::Present(v) => Some(v),
            Maybe::Absent => None,
        }
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Maybe<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        T::deserialize(d).map(Maybe::Present)
    }
}

impl<T: Serialize> Serialize for Maybe<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Maybe::Present(v) => v.serialize(s),
            Maybe::Absent => s.serialize_none(),
        }
    }
}

impl<T: JsonSchema> JsonSchema for Maybe<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        T::json_schema(generator)
    }
}

/// Named entries in file order (`{ "name": value, ... }`). A name defined twice is an
/// error, not a silent overwrite.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMap<T>(pub Vec<(String, T)>);

impl<T> Default for NamedMap<T> {
    fn default() -> Self {
        NamedMap(Vec::new())
    }
}

impl<T> NamedMap<T> {
    /// The value named `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&T> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }

    /// The names, in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(n, _)| n.as_str())
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for NamedMap<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for V<T> {
            type Value = NamedMap<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a map of names to definitions, such as { \"floor\": SingleColor((1, 1, 1)) }",
                )
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Self::Value, A::Error> {
                let mut entries: Vec<(String, T)> = Vec::new();
                let mut seen = std::collections::HashSet::new();
                while let Some(name) = map.next_key::<String>()? {
                    if !seen.insert(name.clone()) {
                        return Err(serde::de::Error::custom(format!(
                            "shader `{name}` is defined twice"
                        )));
                    }
                    let value = map.next_value()?;
                    entries.push((name, value));
                }
                Ok(NamedMap(entries))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

impl<T: Serialize> Serialize for NamedMap<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<T: JsonSchema> JsonSchema for NamedMap<T> {
    fn schema_name() -> Cow<'static, str> {
        <std::collections::BTreeMap<String, T>>::schema_name()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        <std::collections::BTreeMap<String, T>>::json_schema(generator)
    }
}

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, rename = "Scene")]
pub struct SceneDef {
    /// The perspective camera.
    pub camera: CameraDef,
    /// Size and sampling of the rendered image.
    pub image: ImageDef,
    /// The colour of rays that hit nothing. Default: black.
    #[serde(default = "black")]
    pub background: RgbDef,
    /// The lights. Default: none (every Phong surface shows only its ambient colour).
    #[serde(default)]
    pub lights: Vec<LightDef>,
    /// Named shaders, referred to by name from objects and other shaders.
    #[serde(default)]
    pub shaders: NamedMap<ShaderDef>,
    /// The objects of the scene.
    #[serde(default)]
    pub objects: Vec<ObjectDef>,
}

fn black() -> RgbDef {
    RgbDef(0.0, 0.0, 0.0)
}

fn one() -> f32 {
    1.0
}

/// The perspective camera of the original (film of `width` x `height` at `distance` in front
/// of the eye).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraDef {
    /// Where the eye is.
    pub position: Vec3Def,
    /// The point the camera looks at (the centre of the image).
    pub look_at: Vec3Def,
    /// Which way is up; any length, not parallel to the view direction.
    pub up: Vec3Def,
    /// Distance from the eye to the film.
    pub distance: f32,
    /// Film width (in scene units; with `distance` it sets the field of view).
    pub width: f32,
    /// Film height.
    pub height: f32,
    /// `Left` (the original's world: x right, y up, z away from the viewer) or `Right`.
    /// Default: `Left`.
    #[serde(default)]
    pub handedness: Handedness,
}

/// The rendered image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImageDef {
    /// Width in pixels (at least 1).
    #[schemars(range(min = 1))]
    pub width: u32,
    /// Height in pixels (at least 1).
    #[schemars(range(min = 1))]
    pub height: u32,
    /// Samples per axis: each pixel averages `samples x samples` camera rays (at least 1).
    /// Default: 1. The reference scene uses 2.
    #[serde(default = "one_u32")]
    #[schemars(range(min = 1))]
    pub samples: u32,
    /// Where samples sit in a pixel: `Spec` (the original's: offsets `(i - s/2)/s` from the
    /// pixel's corner), `Centered` (offsets `(i + 1/2)/s`) or `Jittered` (one sample at a
    /// fixed random place in each sub-cell). Default: `Spec`.
    #[serde(default)]
    pub pattern: SamplePattern,
    /// How colours become 8-bit values: `Linear` (the original's `floor(c * 255)`) or
    /// `Srgb` (the sRGB curve, rounded). Default: `Linear`.
    #[serde(default)]
    pub transfer: Transfer,
    /// Adaptive supersampling (POV-Ray's `+A`/`+R`): each pixel starts as
    /// `samples x samples` cells, traced at their corners, and a cell is split into four
    /// where its corners differ, `depth` times at most. Default: none (the full grid).
    /// Example: `adaptive: Some((threshold: 0.1, depth: 2))`.
    #[serde(default)]
    pub adaptive: Option<AdaptiveDef>,
    /// The deepest generation of rays traced for mirrors and glass: camera rays are
    /// generation 0, each reflection or refraction one more, and a ray beyond this
    /// generation is black and not cast (0: no secondary rays). At most 32. Default: 4, the
    /// original's (its `Trace.spawn` returned black beyond generation 4).
    #[serde(default = "default_ray_depth")]
    pub ray_depth: u32,
}

fn default_ray_depth() -> u32 {
    crate::render::tracer::DEFAULT_RAY_DEPTH
}

/// Adaptive supersampling (README, "What accuracy costs in time").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveDef {
    /// A cell is split when two of its corners differ by at least this much in some
    /// channel, in colour units (0..1, clamped): 0 splits every cell (the full grid of
    /// `samples * 2^depth`), 1 splits only black-to-white steps. Default: 0.3 (POV-Ray's).
    #[serde(default = "default_threshold")]
    pub threshold: f32,
    /// How many times a cell may be split (1 to 4): the finest grid has
    /// `samples * 2^depth` samples per axis, at most 64. Default: 2.
    #[serde(default = "default_depth")]
    #[schemars(range(min = 1, max = 4))]
    pub depth: u32,
}

fn default_threshold() -> f32 {
    0.3
}

fn default_depth() -> u32 {
    2
}

fn one_u32() -> u32 {
    1
}

/// A light source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum LightDef {
    /// A point light: no fall-off, light in every direction.
    Point {
        /// Where the light is.
        position: Vec3Def,
        /// Its colour.
        color: RgbDef,
    },
    /// A sphere light: a ball of light giving soft shadows, sampled by `samples x samples`
    /// shadow rays per shading point (stratified, the same in every render). Its colour
    /// is the whole light, shared among the samples: a sphere light lights an unshadowed
    /// point as a point light of that colour at its centre would, nearly. Not visible to
    /// camera rays.
    Sphere {
        /// Its centre.
        center: Vec3Def,
        /// Its radius (> 0).
        radius: f32,
        /// Its colour.
        color: RgbDef,
        /// Samples per axis, 1 to 64: `samples x samples` shadow rays per shading point.
        /// `1` is a point light at the centre (hard shadows).
        #[schemars(range(min = 1, max = 64))]
        samples: u32,
    },
    /// A rectangle (parallelogram) light `corner + s * u + t * v`, `s` and `t` in [0, 1]:
    /// soft shadows from `samples.0 x samples.1` shadow rays per shading point
    /// (`samples.0` along `u`). It shines to both sides, as an array of point lights
    /// sharing its colour, and is not visible to camera rays.
    Rect {
        /// One corner.
        corner: Vec3Def,
        /// The first edge from the corner (not zero).
        u: Vec3Def,
        /// The second edge from the corner (not zero, not parallel to `u`).
        v: Vec3Def,
        /// Its colour.
        color: RgbDef,
        /// Samples along `u` and along `v`, each 1 to 64. `(1, 1)` is a point light at
        /// the centre.
        samples: SamplesDef,
    },
}

/// Samples of a rectangle light along its two edges, `(nu, nv)`, each 1 to 64.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SamplesDef(
    #[schemars(range(min = 1, max = 64))] pub u32,
    #[schemars(range(min = 1, max = 64))] pub u32,
);

impl LightDef {
    /// The light's colour field.
    #[must_use]
    pub fn color(&self) -> &RgbDef {
        match self {
            LightDef::Point { color, .. }
            | LightDef::Sphere { color, .. }
            | LightDef::Rect { color, .. } => color,
        }
    }
}

/// A shader, by the name of one defined in `shaders` or written in place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum ShaderRef {
    /// The name of a shader in `shaders`.
    Name(String),
    /// A shader written in place.
    Inline(Box<ShaderDef>),
}

/// A shader definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum ShaderDef {
    /// One colour everywhere, whatever the light: `SingleColor((r, g, b))`.
    SingleColor(RgbDef),
    /// Two shaders alternating on squares of side `scale` in the surface's UV coordinates.
    Checkerboard {
        /// The shader where `floor(u/scale) + floor(v/scale)` is even.
        #[serde(default)]
        even: Maybe<ShaderRef>,
        /// The shader where it is odd.
        #[serde(default)]
        odd: Maybe<ShaderRef>,
        /// The side of a square: a finite number greater than 1e-5.
        scale: f32,
    },
    /// Phong lighting: `ambient + sum over visible lights of (light * inner) * diffuse *
    /// max(0, N.L) + light * specular * max(0, R.L)^shininess`.
    Phong {
        /// The shader giving the surface colour.
        #[serde(default)]
        inner: Maybe<ShaderRef>,
        /// Added as it is (not multiplied by the inner colour).
        #[serde(default)]
        ambient: Maybe<RgbDef>,
        /// The diffuse factor kd (finite, >= 0).
        diffuse: f32,
        /// The specular factor ks (finite, >= 0).
        specular: f32,
        /// The shininess n (finite, >= 0).
        shininess: f32,
        /// Light both sides of a surface alike (the normal is turned towards the viewer).
        /// Default: false, as in the original.
        #[serde(default)]
        two_sided: bool,
    },
    /// A mirror: `(1 - reflectance) * inner + reflectance * (the colour seen along the
    /// mirror direction)`, per channel. The reflected ray is one generation deeper than the
    /// ray that hit (see `image.ray_depth`).
    Mirror {
        /// The shader of the part that is not reflected.
        #[serde(default)]
        inner: Maybe<ShaderRef>,
        /// The share reflected, per channel, each from 0 to 1: `(1, 1, 1)` is a perfect
        /// mirror. Not clamped: a channel outside 0..1 is an error.
        reflectance: RgbDef,
    },
    /// Glass, in air: Snell's law, the exact Fresnel reflectance, total internal reflection.
    /// A ray meeting the side the surface's normal points to enters, one from the other side
    /// leaves (closed meshes need outward normals). Spheres with this shader are seen from
    /// inside too; other spheres only from outside, as in the original.
    Dielectric {
        /// The index of refraction (finite, > 0): glass about 1.5, water 1.33.
        ior: f32,
        /// Multiplies the light let through at each crossing. Default: `(1, 1, 1)`.
        #[serde(default = "white")]
        tint: RgbDef,
    },
}

fn white() -> RgbDef {
    RgbDef(1.0, 1.0, 1.0)
}

impl ShaderDef {
    /// The variant name as written in the file.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self {
            ShaderDef::SingleColor(_) => "SingleColor",
            ShaderDef::Checkerboard { .. } => "Checkerboard",
            ShaderDef::Phong { .. } => "Phong",
            ShaderDef::Mirror { .. } => "Mirror",
            ShaderDef::Dielectric { .. } => "Dielectric",
        }
    }

    /// Its shader-valued fields (name, value), in the order the factory checks them.
    #[must_use]
    pub fn shader_fields(&self) -> Vec<(&'static str, &Maybe<ShaderRef>)> {
        match self {
            ShaderDef::SingleColor(_) | ShaderDef::Dielectric { .. } => Vec::new(),
            ShaderDef::Checkerboard { even, odd, .. } => vec![("even", even), ("odd", odd)],
            ShaderDef::Phong { inner, .. } | ShaderDef::Mirror { inner, .. } => {
                vec![("inner", inner)]
            }
        }
    }

    /// Its colours that were written: (field, colour); the field is `None` for a colour
    /// that is the definition itself (`SingleColor((r, g, b))`).
    #[must_use]
    pub fn colors(&self) -> Vec<(Option<&'static str>, &RgbDef)> {
        match self {
            ShaderDef::SingleColor(c) => vec![(None, c)],
            ShaderDef::Checkerboard { .. } | ShaderDef::Mirror { .. } => Vec::new(),
            ShaderDef::Dielectric { tint, .. } => vec![(Some("tint"), tint)],
            ShaderDef::Phong { ambient, .. } => ambient
                .as_option()
                .map(|a| (Some("ambient"), a))
                .into_iter()
                .collect(),
        }
    }

    /// The shader this definition makes, checked by its factory in the spec's order;
    /// `shader(field)` is the id its shader-valued field `field` resolved to (`None`:
    /// left out, or broken). An error is about a field of the definition.
    ///
    /// # Errors
    /// The first problem the shader's `try_new` finds.
    pub fn make(
        &self,
        shader: &dyn Fn(&str) -> Option<crate::shade::ShaderId>,
    ) -> Result<crate::shade::Shader, crate::diagnostic::Diagnostic> {
        use crate::shade::{
            Checkerboard, Dielectric, Mirror, Phong, Shader, SingleColor, phong::PhongArgs,
        };
        match self {
            ShaderDef::SingleColor(rgb) => SingleColor::try_new((*rgb).into())
                .map(Shader::SingleColor)
                .map_err(|e| e.at_path(&crate::diagnostic::path::ScenePath::root())),
            ShaderDef::Checkerboard { scale, .. } => {
                Checkerboard::try_new(shader("even"), shader("odd"), *scale)
                    .map(Shader::Checkerboard)
            }
            ShaderDef::Phong {
                ambient,
                diffuse,
                specular,
                shininess,
                two_sided,
                ..
            } => Phong::try_new(PhongArgs {
                inner: shader("inner"),
                ambient: ambient.as_option().map(|a| (*a).into()),
                diffuse: *diffuse,
                specular: *specular,
                shininess: *shininess,
                two_sided: *two_sided,
            })
            .map(Shader::Phong),
            ShaderDef::Mirror { reflectance, .. } => {
                Mirror::try_new(shader("inner"), (*reflectance).into()).map(Shader::Mirror)
            }
            ShaderDef::Dielectric { ior, tint } => {
                Dielectric::try_new(*ior, (*tint).into()).map(Shader::Dielectric)
            }
        }
    }
}

/// An object of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum ObjectDef {
    /// A sphere.
    Sphere {
        /// Its centre.
        center: Vec3Def,
        /// Its radius (greater than 1e-5).
        radius: f32,
        /// Its shader.
        #[serde(default)]
        shader: Maybe<ShaderRef>,
        /// Steps that place it (README, "Transforms"): `Translate` and uniform `Scale`
        /// only, applied to the centre (and the scale to the radius) in list order.
        /// Default: none.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        transform: Vec<TransformDef>,
    },
    /// An infinite plane through `point` with normal `normal` (any length but zero).
    Plane {
        /// The normal; it is not flipped towards the viewer.
        normal: Vec3Def,
        /// A point on the plane; UV coordinates are measured from it.
        point: Vec3Def,
        /// Its shader.
        #[serde(default)]
        shader: Maybe<ShaderRef>,
    },
    /// An infinite plane through three points: normal `normalize((b - a) x (c - a))`,
    /// UV coordinates measured from `a`.
    PlaneThrough {
        /// First point, the support point.
        a: Vec3Def,
        /// Second point.
        b: Vec3Def,
        /// Third point (not on the line through `a` and `b`).
        c: Vec3Def,
        /// Its shader.
        #[serde(default)]
        shader: Maybe<ShaderRef>,
    },
    /// A triangle; its normal is `normalize((c - a) x (b - a))` and its UV the barycentric
    /// weights of `b` and `c`.
    Triangle {
        /// First corner.
        a: Vec3Def,
        /// Second corner.
        b: Vec3Def,
        /// Third corner.
        c: Vec3Def,
        /// Its shader.
        #[serde(default)]
        shader: Maybe<ShaderRef>,
        /// Steps that move its corners (README, "Transforms"), applied in list order.
        /// Default: none.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        transform: Vec<TransformDef>,
    },
    /// A triangle mesh from a Wavefront OBJ file (`v` and `f` lines), every vertex moved to
    /// `vertex * scale + offset`.
    Mesh {
        /// The OBJ file, relative to the scene file's folder.
        #[serde(default)]
        file: Maybe<String>,
        /// Uniform scale about the origin, applied first (finite; <= 0 is allowed).
        /// Default: 1.
        #[serde(default = "one")]
        scale: f32,
        /// Added after scaling. Write `(0, 0, 0)` to keep the mesh where it is.
        #[serde(default)]
        offset: Maybe<Vec3Def>,
        /// The shader of every triangle.
        #[serde(default)]
        shader: Maybe<ShaderRef>,
        /// Which way round the file's faces list their corners, seen from the front:
        /// `Clockwise` (the original's: normal `(c - a) x (b - a)`) or `CounterClockwise`
        /// (as Blender and most exporters write). Default: `Clockwise`.
        #[serde(default)]
        winding: Winding,
        /// The normals lighting uses: `Flat` (each triangle's own, the default), `FromFile`
        /// (the file's `vn`), `AngleWeighted` or `AreaWeighted` (computed per vertex from
        /// the faces around it); all but `Flat` are interpolated across each triangle.
        #[serde(default)]
        normals: Normals,
        /// The UV checkerboards read: `Barycentric` (the weights of each triangle's second
        /// and third corner, the default) or `FromFile` (the file's `vt`, interpolated).
        #[serde(default)]
        uv: MeshUv,
        /// Steps applied after `scale` and `offset`, in list order (README, "Transforms").
        /// A mesh with a transform, or whose file is placed more than once with the same
        /// `winding`, `normals` and `uv`, is an instance:
        /// its file is read and its BVH built once, however often it is placed.
        /// Default: none.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        transform: Vec<TransformDef>,
    },
    /// Many spheres from a text file: one per line, `x y z radius index`, where `index`
    /// (from 0) picks a shader from `shaders`. Lines starting with `#` are comments.
    Spheres {
        /// The text file, relative to the scene file's folder.
        #[serde(default)]
        file: Maybe<String>,
        /// The shaders a line's index picks from.
        shaders: Vec<ShaderRef>,
    },
}

/// One step of an object's `transform` (README, "Transforms"). Steps apply in list order,
/// each about the scene's origin: `[Scale((2, 1, 1)), Rotate(axis: (0, 1, 0), degrees: 30),
/// Translate((0, 0, 5))]` stretches, then turns, then moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub enum TransformDef {
    /// Scale per axis: every component finite and non-zero (negative mirrors).
    Scale(Vec3Def),
    /// Rotation by `degrees` about `axis` through the origin, by the right-hand rule in
    /// the scene's coordinates: 90 degrees about (0, 0, 1) turns (1, 0, 0) into (0, 1, 0).
    Rotate {
        /// The axis: any length but zero.
        axis: Vec3Def,
        /// The angle in degrees (finite; any sign and size).
        degrees: f64,
    },
    /// Translation by a vector of finite components.
    Translate(Vec3Def),
}

impl ObjectDef {
    /// The variant name as written in the file.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self {
            ObjectDef::Sphere { .. } => "Sphere",
            ObjectDef::Plane { .. } => "Plane",
            ObjectDef::PlaneThrough { .. } => "PlaneThrough",
            ObjectDef::Triangle { .. } => "Triangle",
            ObjectDef::Mesh { .. } => "Mesh",
            ObjectDef::Spheres { .. } => "Spheres",
        }
    }

    /// The object's shader field (`Absent` for a sphere list, which has several).
    #[must_use]
    pub fn shader(&self) -> &Maybe<ShaderRef> {
        match self {
            ObjectDef::Spheres { .. } => &Maybe::Absent,
            ObjectDef::Sphere { shader, .. }
            | ObjectDef::Plane { shader, .. }
            | ObjectDef::PlaneThrough { shader, .. }
            | ObjectDef::Triangle { shader, .. }
            | ObjectDef::Mesh { shader, .. } => shader,
        }
    }
}

/// The names serde's derive gives `T`'s fields (a struct) or variants (an enum), for
/// suggestions and notes: the `expected` list of the error it raises for a name it does not
/// know, so the list is the type's own and cannot fall out of step with it.
#[must_use]
pub fn names_of<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    use ron::error::Error;
    for probe in ["__", "(__: ())"] {
        if let Err(
            Error::NoSuchEnumVariant { expected, .. } | Error::NoSuchStructField { expected, .. },
        ) = ron::from_str::<T>(probe).map_err(|e| e.code)
        {
            return expected;
        }
    }
    &[]
}

/// The fields whose value is a shader (a name or a definition: [`ShaderRef`]), in any item.
/// Written out, not read from the JSON Schema of the types at every load (that took about
/// 2.3M instructions, half a millisecond, on the main thread before any scene could be
/// checked); a test reads them from the schema and names any field missing here.
pub const SHADER_FIELDS: [&str; 4] = ["shader", "even", "odd", "inner"];

/// [`SHADER_FIELDS`].
#[must_use]
pub fn shader_fields() -> &'static [&'static str] {
    &SHADER_FIELDS
}

/// The fields whose value is a [`ShaderRef`], read from the JSON Schema of the types.
#[cfg(test)]
fn shader_fields_in_schema() -> Vec<String> {
    fn walk(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(map) => {
                if let Some(serde_json::Value::Object(props)) = map.get("properties") {
                    for (name, p) in props {
                        let is_ref =
                            p.get("$ref").and_then(|r| r.as_str()) == Some("#/$defs/ShaderRef");
                        if is_ref && !out.contains(name) {
                            out.push(name.clone());
                        }
                    }
                }
                map.values().for_each(|v| walk(v, out));
            }
            serde_json::Value::Array(items) => items.iter().for_each(|v| walk(v, out)),
            _ => {}
        }
    }
    let schema = serde_json::to_value(schemars::schema_for!(SceneDef)).expect("a schema");
    let mut out = Vec::new();
    walk(&schema, &mut out);
    out
}

pub use super::schema::json_schema;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn name_lists_come_from_the_types() {
        assert_eq!(
            names_of::<SceneDef>(),
            [
                "camera",
                "image",
                "background",
                "lights",
                "shaders",
                "objects"
            ]
        );
        assert_eq!(
            names_of::<ShaderDef>(),
            [
                "SingleColor",
                "Checkerboard",
                "Phong",
                "Mirror",
                "Dielectric"
            ]
        );
        assert!(names_of::<ObjectDef>().contains(&"PlaneThrough"));
        assert_eq!(names_of::<LightDef>(), ["Point", "Sphere", "Rect"]);
        let mut fields = shader_fields().to_vec();
        fields.sort_unstable();
        assert_eq!(fields, ["even", "inner", "odd", "shader"]);
    }

    #[test]
    fn the_shader_fields_are_those_of_the_schema() {
        let in_schema = shader_fields_in_schema();
        for field in &in_schema {
            assert!(
                shader_fields().contains(&field.as_str()),
                "`{field}` holds a ShaderRef in the schema: add it to SHADER_FIELDS"
            );
        }
        for field in shader_fields() {
            assert!(
                in_schema.iter().any(|f| f == field),
                "`{field}` is in SHADER_FIELDS but holds no ShaderRef in the schema"
            );
        }
    }
}
