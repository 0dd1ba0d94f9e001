//! The stability cases' log: in-memory recordings and one line of events per check.

use super::*;
use rerun::RecordingStream;
use std::path::Path;

/// A finished recording held in memory, saved with others into one `.rrd` file.
pub struct MemoryRecording(pub(super) rerun::sink::MemorySinkStorage);

impl std::fmt::Debug for MemoryRecording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("MemoryRecording")
    }
}

/// Write `recordings` one after another into one `.rrd` file (the viewer lists each by name).
pub fn save_recordings(path: &Path, recordings: &[MemoryRecording]) -> Result<(), LogError> {
    let sinks: Vec<&rerun::sink::MemorySinkStorage> = recordings.iter().map(|r| &r.0).collect();
    let bytes = rerun::sink::MemorySinkStorage::concat_memory_sinks_as_bytes(&sinks).map_err(rr)?;
    create_parent(path)?;
    std::fs::write(path, bytes).map_err(|source| LogError::Io { what: "write", path: path.to_path_buf(), source })
}

/// A recording of a check that is not a session run: named series along a `sample` timeline
/// and a text log, in memory.
pub struct CaseLog {
    rec: RecordingStream,
    storage: rerun::sink::MemorySinkStorage,
}

impl CaseLog {
    /// A new in-memory recording named `name`, with `about` (markdown) as its description.
    pub fn new(name: &str, about: &str) -> Result<CaseLog, LogError> {
        // Its own application id, so the viewer lays it out by itself rather than with the
        // session blueprint of decant's runs.
        let (rec, storage) =
            rerun::RecordingStreamBuilder::new("decant-check").recording_name(name.to_string()).memory().map_err(rr)?;
        rec.set_log_time_enabled(false);
        rec.log_static("meta/about", &rerun::TextDocument::from_markdown(about.to_string())).map_err(rr)?;
        Ok(CaseLog { rec, storage })
    }

    /// Log the series `path` (e.g. `check/v`) as `values[i]` at sample i.
    pub fn series(&self, path: &str, values: &[f64]) -> Result<(), LogError> {
        let samples = rerun::log::TimeColumn::new_sequence("sample", 0..values.len() as i64);
        let column = rerun::Scalars::new(values.iter().copied()).columns_of_unit_batches().map_err(rr)?;
        self.rec.send_columns(path, [samples], column).map_err(rr)
    }

    /// One line in the `events` log (at sample and frame 0: it belongs to the whole check).
    pub fn text(&self, level: Level, line: &str) -> Result<(), LogError> {
        self.rec.set_time_sequence("sample", 0);
        self.rec.set_time_sequence("frame", 0);
        self.rec.log("events", &rerun::TextLog::new(line.to_string()).with_level(text_level(level))).map_err(rr)
    }

    /// Flush and hand the recording over for [`save_recordings`].
    pub fn finish(self) -> Result<MemoryRecording, LogError> {
        self.rec.flush_blocking().map_err(rr)?;
        Ok(MemoryRecording(self.storage))
    }
}
