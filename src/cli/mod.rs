//! The command line: a file per subcommand over the library.
//!
//! Exit codes follow ripgrep's convention, documented in `--help` and README: 0 success,
//! 1 an invalid scene (or differing images), 2 a usage or I/O error; 70 an internal error
//! (a bug: see [`guard`]).

pub(crate) mod args;
pub(crate) mod assemble;
pub(crate) mod bench;
pub(crate) mod compare;
pub(crate) mod cost;
pub(crate) mod guard;
pub(crate) mod inspect;
pub(crate) mod interrupt;
pub(crate) mod render;
pub(crate) mod report;
pub(crate) mod schema;
pub(crate) mod serve;
pub(crate) mod validate;
pub(crate) mod watch;

use args::{Args, Command};
use clap::Parser;
use std::process::ExitCode;

/// What a command's outcome means for the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Everything worked (warnings allowed).
    Success,
    /// A scene was invalid (or images differed).
    Failure,
    /// A usage or I/O error.
    Error,
    /// A bug in ronray (a panic caught by [`guard`]).
    Internal,
}

impl From<Outcome> for ExitCode {
    fn from(o: Outcome) -> Self {
        match o {
            Outcome::Success => ExitCode::SUCCESS,
            Outcome::Failure => ExitCode::from(1),
            Outcome::Error => ExitCode::from(2),
            Outcome::Internal => ExitCode::from(guard::INTERNAL_ERROR_CODE),
        }
    }
}

/// Parses the process arguments and runs the command.
#[must_use]
pub fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    run(args).into()
}

/// Runs a parsed command.
#[must_use]
pub fn run(args: Args) -> Outcome {
    match args.command {
        Command::Render(a) => render::run(&a),
        Command::Validate(a) => validate::run(&a),
        Command::Schema(a) => schema::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Watch(a) => watch::run(&a),
        Command::Cost(a) => cost::run(&a),
        Command::Assemble(a) => assemble::run(&a),
    }
}
