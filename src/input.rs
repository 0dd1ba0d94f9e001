//! Bad input, as every layer reports it (exit code 2): the file, the field or line, and the fix.

use std::fmt;
use std::path::{Path, PathBuf};

/// A number as a message shows it: plain when it is of everyday size, in e-notation otherwise
/// (1e300 is not printed as 301 digits).
pub fn num(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-4 && x.abs() < 1e9) || !x.is_finite() { format!("{x}") } else { format!("{x:e}") }
}

/// Bad input: which file (or command-line value), where in it, what is wrong, and what would be valid.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file, or `None` for a command-line value or standard input.
    pub file: Option<PathBuf>,
    /// The field (`mouth[2]`), line (`line 12`) or option (`--method`) at fault.
    pub location: String,
    /// What is wrong.
    pub problem: String,
    /// What would be valid.
    pub fix: String,
}

impl InputError {
    /// An error in `file` at `location`.
    pub fn new(
        file: Option<&Path>,
        location: impl Into<String>,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> Self {
        InputError {
            file: file.map(Path::to_path_buf),
            location: location.into(),
            problem: problem.into(),
            fix: fix.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        if !self.location.is_empty() {
            write!(f, "{}: ", self.location)?;
        }
        write!(f, "{}", self.problem)?;
        if !self.fix.is_empty() {
            write!(f, "\n  fix: {}", self.fix)?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}
