//! A session with every file it reads, as one value: embedded in recordings so that a `.rrd`
//! attached to a bug report is enough to run the session again (`decant reproduce`).

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::LogError;
use crate::input::InputError;
use crate::pose::PoseSource;
use crate::session::Session;

/// The files of a session, relative to their common folder, with the program that ran them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bundle {
    /// decant's version that made the recording.
    pub version: String,
    /// The command line of the run.
    pub command: Vec<String>,
    /// Frames the run stepped.
    pub frames: u64,
    /// The uphold solver it used.
    pub uphold: crate::interaction::uphold::Method,
    /// The session file's path inside `files`.
    pub session: String,
    /// Every text file (session, vessel shapes, pose CSVs, meshes): relative path → contents.
    pub files: BTreeMap<String, String>,
    /// Binary files (a binary STL or PLY, a GLB, a glTF's buffers): relative path → base64
    /// (left out of the JSON when there are none, so a recording without meshes is as before).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub binary: BTreeMap<String, String>,
    /// Each vessel's functions in the run (absent in older recordings: exact).
    #[serde(default)]
    pub functions: Vec<crate::plan::choice::VesselFunctions>,
    /// The run's plan was off (`--no-plan`: every pair tested, every stream logged).
    #[serde(default)]
    pub everything: bool,
}

fn normal(p: &Path) -> PathBuf {
    let abs = if p.is_absolute() { p.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(p) };
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

impl Bundle {
    /// Gather `session`'s files (read again from disk, as they are now).
    pub fn of(
        session: &Session,
        command: Vec<String>,
        frames: u64,
        uphold: crate::interaction::uphold::Method,
    ) -> Result<Bundle, InputError> {
        let mut paths = vec![normal(&session.path)];
        for v in &session.vessels {
            // The shape file and what it reads: a mesh form's mesh, a glTF's buffers.
            for p in crate::vessel::file::files_of(&v.shape) {
                let p = normal(&p);
                if !paths.contains(&p) {
                    paths.push(p);
                }
            }
            if let PoseSource::Recorded(csv) = &v.track.source {
                paths.push(normal(csv));
            }
        }
        let mut root = paths[0].parent().map(Path::to_path_buf).unwrap_or_default();
        while !paths.iter().all(|p| p.starts_with(&root)) {
            if !root.pop() {
                break;
            }
        }
        let mut files = BTreeMap::new();
        let mut binary = BTreeMap::new();
        for p in &paths {
            let bytes = std::fs::read(p).map_err(|e| {
                InputError::new(
                    Some(p),
                    "",
                    format!("cannot read it to embed it: {e}"),
                    "check the file is still there",
                )
            })?;
            let rel = p.strip_prefix(&root).unwrap_or(p).to_string_lossy().replace('\\', "/");
            match String::from_utf8(bytes) {
                Ok(text) => {
                    files.insert(rel, text);
                }
                Err(e) => {
                    use base64::Engine;
                    binary.insert(rel, base64::engine::general_purpose::STANDARD.encode(e.into_bytes()));
                }
            }
        }
        let session_rel = paths[0].strip_prefix(&root).unwrap_or(&paths[0]).to_string_lossy().replace('\\', "/");
        Ok(Bundle {
            version: env!("CARGO_PKG_VERSION").to_string(),
            command,
            frames,
            uphold,
            session: session_rel,
            files,
            binary,
            functions: Vec::new(),
            everything: false,
        })
    }

    /// Unpack into a fresh private temporary folder (its name starts `decant-{purpose}-`, the rest
    /// random), hand the session file's path there to `f`, and remove the folder again whatever
    /// `f` returns.
    pub fn in_temp_dir<T, E: From<LogError>>(
        &self,
        purpose: &str,
        f: impl FnOnce(&Path) -> Result<T, E>,
    ) -> Result<T, E> {
        // A private folder (0700, a random name: no other local user can make it first or read
        // it), removed when `dir` drops: on every way out, an error or a panic unwinding included.
        let prefix = format!("decant-{purpose}-");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix);
        // Its default is the umask's (0755 here): say 0700.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o700));
        let dir = builder.tempdir().map_err(|source| LogError::Io {
            what: "make a temporary folder in",
            path: std::env::temp_dir(),
            source,
        })?;
        let session = self.unpack(dir.path()).map_err(|source| LogError::Io {
            what: "unpack into",
            path: dir.path().to_path_buf(),
            source,
        })?;
        f(&session)
    }

    /// Write the files under `dir` and return the session file's path there.
    pub fn unpack(&self, dir: &Path) -> std::io::Result<PathBuf> {
        for (rel, text) in &self.files {
            let safe: PathBuf = Path::new(rel).components().filter(|c| matches!(c, Component::Normal(_))).collect();
            let path = dir.join(safe);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)?;
            }
            std::fs::write(&path, text)?;
        }
        for (rel, b64) in &self.binary {
            use base64::Engine;
            let bytes = base64::engine::general_purpose::STANDARD
                .decode(b64)
                .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{rel}: {e}")))?;
            let safe: PathBuf = Path::new(rel).components().filter(|c| matches!(c, Component::Normal(_))).collect();
            let path = dir.join(safe);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)?;
            }
            std::fs::write(&path, bytes)?;
        }
        Ok(dir.join(&self.session))
    }
}
