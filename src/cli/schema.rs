//! `ronray schema`: print the JSON Schema of the scene format.

use super::Outcome;
use super::args::SchemaArgs;
use super::report::eprint_error;
use crate::scene::format::json_schema;

/// Runs `ronray schema`.
#[must_use]
pub fn run(args: &SchemaArgs) -> Outcome {
    let schema = json_schema();
    match &args.output {
        None => {
            print!("{schema}");
            Outcome::Success
        }
        Some(path) => match crate::render::image::write_atomically(path, schema.as_bytes()) {
            Ok(()) => Outcome::Success,
            Err(e) => {
                eprint_error(&e.to_string());
                Outcome::Error
            }
        },
    }
}
