//! ronray: a ray tracer that renders scenes described in RON.
//!
//! The modules follow the data's path: a scene file is read and checked by [`scene`], whose
//! values are built into geometry ([`geom`]), shaders ([`shade`]) and lights ([`light`])
//! by the [`factory`] layer; [`accel`] builds the BVHs, [`render`] traces the image, and
//! [`cli`] is the command line over all of it.

// `unsafe` is denied everywhere but in one audited module, `accel::simd8`: calling its
// AVX2 box test, chosen at run time on a build for x86-64-v2, takes `unsafe` (that
// module's documentation says why each use is sound).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod accel;
pub(crate) mod atomic_write;
pub mod cli;
pub mod compare;
pub mod cost;
pub mod diagnostic;
pub mod error;
pub mod factory;
pub mod geom;
pub mod light;
pub mod render;
pub mod rng;
pub mod scene;
pub mod shade;
