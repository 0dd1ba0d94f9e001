//! The one place that talks to Rerun: a read-only pass over the world and each step's report,
//! turned into Rerun calls (entity paths are a contract, see README.md), and reading them back.
//!
//! In files that say what they hold: `recorder` (the run's recording, [`Recorder`]), `blueprint`
//! (the viewer layout), [`plots`] (the report plots), `cases` (the stability cases' log),
//! [`inspector`] (`decant vessel show`) and [`readback`] (reading recordings back).

mod blueprint;
pub mod bundle;
mod cases;
mod columns;
pub mod inspector;
mod liquid;
pub mod plots;
pub mod readback;
mod recorder;

use std::path::{Path, PathBuf};

use crate::input::InputError;

#[allow(unused_imports)]
use blueprint::*;
pub use cases::*;
pub use columns::{BATCH_BYTES, BATCH_FRAMES, SEND_BYTES};
pub use plots::save_plot;
pub use recorder::*;

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The Rerun SDK refused a call (its errors come in several types; this keeps the message).
    #[error("rerun: {0}")]
    Rerun(String),
    /// A file or folder could not be written.
    #[error("cannot {what} {}: {source}", path.display())]
    Io {
        /// What was being done (`create`, `write`).
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The bundle could not be serialised.
    #[error("the bundle: {0}")]
    Bundle(#[from] serde_json::Error),
    /// A recording or a file it names is not what it should be (exit code 2, as any bad input).
    #[error("{0}")]
    Input(#[from] InputError),
    /// The thread drawing the liquid failed.
    #[error("{0}")]
    Drawing(String),
}

fn rr(e: impl std::fmt::Display) -> LogError {
    LogError::Rerun(e.to_string())
}

/// Create the folder `path` is in, if it has one.
fn create_parent(path: &Path) -> Result<(), LogError> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|source| LogError::Io {
            what: "create",
            path: dir.to_path_buf(),
            source,
        }),
        None => Ok(()),
    }
}

/// The default recording path of a session: `out/<name>.rrd` beside the session file.
pub fn default_path(session_path: &Path, name: &str) -> PathBuf {
    session_path.parent().unwrap_or(Path::new(".")).join("out").join(format!("{name}.rrd"))
}
