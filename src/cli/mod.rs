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
    if let Err(message) = check_thread_variable(std::env::var_os("RAYON_NUM_THREADS")) {
        report::eprint_error(&message);
        return ExitCode::from(2);
    }
    run(args).into()
}

/// Rayon ignores a `RAYON_NUM_THREADS` it cannot read and uses every core without a word;
/// a user who set it meant something, so a value that is not a whole number is refused.
fn check_thread_variable(value: Option<std::ffi::OsString>) -> Result<(), String> {
    let Some(value) = value else { return Ok(()) };
    match value.to_str().map(|v| v.trim().parse::<usize>()) {
        Some(Ok(_)) => Ok(()),
        _ => Err(format!(
            "RAYON_NUM_THREADS must be a whole number of threads (0 for every core), found `{}`",
            value.to_string_lossy()
        )),
    }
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

#[cfg(test)]
mod tests {
    use super::check_thread_variable;

    #[test]
    fn thread_variable_must_be_a_number() {
        assert!(check_thread_variable(None).is_ok());
        for ok in ["0", "1", "16", " 2 "] {
            assert!(check_thread_variable(Some(ok.into())).is_ok(), "{ok}");
        }
        for bad in ["abc", "-1", "1.5", ""] {
            let e = check_thread_variable(Some(bad.into())).unwrap_err();
            assert!(e.contains(&format!("found `{bad}`")), "{e}");
        }
    }
}
