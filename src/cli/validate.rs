//! `ronray validate`: check scenes, print every problem.

use super::Outcome;
use super::args::Format;
use super::args::ValidateArgs;
use super::report::{style, write_diagnostics, write_summary};
use crate::error::ErrorKind;
use crate::scene::load;
use std::io::{IsTerminal, Write};

/// Runs `ronray validate`.
#[must_use]
pub fn run(args: &ValidateArgs) -> Outcome {
    let mut outcome = Outcome::Success;
    let stdout = std::io::stdout();
    let style = style(args.color, stdout.is_terminal());
    let mut out = stdout.lock();
    for path in &args.scenes {
        let name = path.display().to_string();
        let summary = |out: &mut std::io::StdoutLock, d: &[crate::scene::Diagnostic]| {
            if args.format == Format::Human {
                write_summary(out, &name, d, style);
            }
        };
        match load(path) {
            Ok(loaded) => {
                write_diagnostics(&mut out, &loaded.warnings, args.format, style);
                summary(&mut out, &loaded.warnings);
            }
            Err(e) => {
                write_diagnostics(&mut out, &e.diagnostics, args.format, style);
                summary(&mut out, &e.diagnostics);
                // A scene file that cannot be read at all is an I/O error (2); anything
                // wrong inside it makes it invalid (1).
                let unreadable = e.diagnostics.len() == 1
                    && e.diagnostics[0].location.is_none()
                    && matches!(e.kind(), Some(ErrorKind::NotFound | ErrorKind::Io));
                outcome = match (outcome, unreadable) {
                    (Outcome::Error, _) | (_, true) => Outcome::Error,
                    _ => Outcome::Failure,
                };
            }
        }
    }
    let _ = out.flush();
    outcome
}
