//! The command line, as typed values (clap derive). The first paragraph of each doc comment
//! is the flag's `-h` text; the rest extends it for `--help`.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// ronray renders scenes described in RON files.
///
/// Exit codes: 0 on success (a valid scene, warnings allowed; matching images); 1 when a
/// scene is invalid or images differ; 2 on a usage error or when a file cannot be read or
/// written.
#[derive(Debug, Parser)]
#[command(name = "ronray", version, about, long_about)]
pub struct Args {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to a PNG image.
    ///
    /// The scene is validated first; if it has errors they are printed and nothing is
    /// written (exit 1). The image is written atomically: a failed or interrupted render
    /// never leaves a partial file at the output path.
    Render(RenderArgs),
    /// Check scenes and print every problem found, with its place.
    ///
    /// Exit code 0 when every scene is valid (warnings allowed), 1 when any has an error,
    /// 2 when a scene file cannot be read.
    Validate(ValidateArgs),
    /// Print the JSON Schema of the scene format.
    Schema(SchemaArgs),
}

/// `ronray render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The scene file (.ron).
    pub scene: PathBuf,
    /// Where to write the image (.png).
    #[arg(short, long, value_name = "OUT.png")]
    pub output: PathBuf,
    /// Number of render threads.
    ///
    /// Default: every core, or RAYON_NUM_THREADS when it is set. The image is the same
    /// byte for byte whatever the number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Print what the render did: rays by kind, BVH shape, time per phase.
    #[arg(long)]
    pub stats: bool,
    /// Write the same statistics as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// When to show a progress bar on standard error.
    ///
    /// `auto` shows it when standard error is a terminal.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub progress: When,
    /// How diagnostics are coloured.
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
}

/// `ronray validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// The scene files to check.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// Output format of the diagnostics.
    ///
    /// `human` prints rustc-style snippets; `short` one line per diagnostic
    /// (`file:line:column: error[kind]: message`); `json` one JSON object per line with
    /// severity, kind, message, file, line, column and path.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// How diagnostics are coloured (human format only).
    #[arg(long, value_enum, default_value_t = When::Auto, value_name = "WHEN")]
    pub color: When,
}

/// `ronray schema`.
#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// Write the schema to FILE instead of standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Whether to do something.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum When {
    /// When the output is a terminal.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// Diagnostic output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// rustc-style snippets.
    Human,
    /// One line per diagnostic.
    Short,
    /// One JSON object per line.
    Json,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Args, clap::Error> {
        Args::try_parse_from(std::iter::once("ronray").chain(args.iter().copied()))
    }

    #[test]
    fn render_takes_scene_output_and_threads() {
        let a = parse(&[
            "render",
            "scenes/demo.ron",
            "-o",
            "demo.png",
            "--threads",
            "2",
            "--stats",
        ])
        .unwrap();
        let Command::Render(r) = a.command else {
            panic!("not render")
        };
        assert_eq!(r.scene, PathBuf::from("scenes/demo.ron"));
        assert_eq!(r.output, PathBuf::from("demo.png"));
        assert_eq!(r.threads, Some(2));
        assert!(r.stats);
        assert_eq!(r.progress, When::Auto);
    }

    #[test]
    fn render_needs_an_output_and_positive_threads() {
        assert!(parse(&["render", "scenes/demo.ron"]).is_err());
        assert!(parse(&["render", "a.ron", "-o", "a.png", "--threads", "0"]).is_err());
        assert!(parse(&["render", "a.ron", "-o", "a.png", "--threads", "x"]).is_err());
    }

    #[test]
    fn validate_takes_many_scenes_and_a_format() {
        let a = parse(&["validate", "a.ron", "b.ron", "--format", "json"]).unwrap();
        let Command::Validate(v) = a.command else {
            panic!("not validate")
        };
        assert_eq!(v.scenes.len(), 2);
        assert_eq!(v.format, Format::Json);
        assert!(parse(&["validate"]).is_err());
    }

    #[test]
    fn schema_writes_to_stdout_or_a_file() {
        let a = parse(&["schema"]).unwrap();
        assert!(matches!(
            a.command,
            Command::Schema(SchemaArgs { output: None })
        ));
    }

    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        Args::command().debug_assert();
    }
}
