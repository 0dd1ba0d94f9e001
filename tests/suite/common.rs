//! Shared helpers for the integration tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use decant::Vessel;

/// The repository's `recordings/` folder.
pub fn recordings_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings")
}

/// Every shipped session (`recordings/*.json`), in file-name order.
pub fn shipped_sessions() -> Vec<decant::session::Session> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(recordings_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "ship at least five sessions: {files:?}");
    files.iter().map(|p| decant::session::file::load(p).unwrap_or_else(|e| panic!("{e}"))).collect()
}

/// Write a session JSON (shapes given as `VESSELS/...`, the repository's vessels) to a scratch
/// file and load it.
pub fn scratch_session(name: &str, json: &str) -> decant::session::Session {
    let path = scratch(name, &json.replace("VESSELS", vessels_dir().to_str().unwrap()));
    decant::session::file::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The repository's `vessels/` folder.
pub fn vessels_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("vessels")
}

/// Load a shipped vessel by file name.
pub fn shipped(name: &str) -> Vessel {
    decant::vessel::file::load(&vessels_dir().join(name)).unwrap_or_else(|e| panic!("{e}")).vessel
}

/// Every shipped vessel file.
pub fn all_shipped() -> Vec<(String, Vessel)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(vessels_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("json" | "obj")))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let v = decant::vessel::file::load(&p).unwrap_or_else(|e| panic!("{e}")).vessel;
            (p.file_name().unwrap().to_string_lossy().into_owned(), v)
        })
        .collect()
}

/// Output of one run of the `decant` binary.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Run `decant` with `args`, feeding `stdin` (written from a thread while the output is read).
pub fn decant(args: &[&str], stdin: &str) -> Run {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_decant"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("decant runs");
    // From a thread: a long input's answers can fill the pipe before the last line is written.
    let (mut pipe, input) = (child.stdin.take().unwrap(), stdin.to_string());
    let writer = std::thread::spawn(move || pipe.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// This test process's scratch folder, `decant-tests-{pid}` in the system's temporary folder.
/// A run's folder is left behind (a failing test's files can be read), and the first call of the
/// next run removes those of processes no longer running: a run leaves about 64 MB.
pub fn scratch_root() -> PathBuf {
    static ROOT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    ROOT.get_or_init(|| {
        let tmp = std::env::temp_dir();
        remove_stale(&tmp);
        tmp.join(format!("decant-tests-{}", std::process::id()))
    })
    .clone()
}

/// Remove the folders in `dir` that test processes no longer running left (`decant-tests-{pid}`,
/// and `decant-fuzz-{pid}` of older runs); only where a process's liveness can be read (`/proc`).
pub fn remove_stale(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let pid = ["decant-tests-", "decant-fuzz-"].iter().find_map(|p| name.strip_prefix(p)?.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// A real mesh from the shared data, or `None` (the test then skips, saying so).
pub fn shared_mesh(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/meshes/pybullet").join(name);
    if p.exists() {
        Some(p.canonicalize().unwrap())
    } else {
        eprintln!("skipped: {} is not here", p.display());
        None
    }
}

/// A vessel file `{name}.json` in the scratch folder around `mesh`, a real mesh from the shared
/// data, as a user writes one for a robotics asset: metres, z up, cut at `cut` m along z.
pub fn shared_vessel(name: &str, mesh: &Path, cut: f64) -> PathBuf {
    let json = format!(
        r#"{{"name": "{name}", "mesh": "{}", "units": "m", "up": "z", "mouth": {{"cut": {cut}}}}}"#,
        mesh.display()
    );
    scratch(&format!("{name}.json"), &json)
}

/// A scratch file with `contents`, unique to this test process.
pub fn scratch(name: &str, contents: &str) -> PathBuf {
    let dir = scratch_root();
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// An empty scratch folder `name`, unique to this test process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = scratch_root().join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Volume of a closed triangle mesh read back from a recording, Σ a·(b × c) / 6, in f64 from its
/// f32 vertices (the divergence theorem).
pub fn mesh_volume(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> f64 {
    let p = |i: u32| glam::Vec3::from_array(positions[i as usize]).as_dvec3();
    triangles.iter().map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2])))).sum::<f64>() / 6.0
}

/// An open 2 cm box whose floor is pushed up into a pyramid of height 1 (a bottle's kick-up),
/// as an OBJ: 8 − 4/3 cc, its hull 8 cc.
pub const DENTED_BOX: &str = "v 0 0 0\nv 2 0 0\nv 2 0 2\nv 0 0 2\nv 0 2 0\nv 2 2 0\nv 2 2 2\nv 0 2 2\nv 1 1 1\n\
    f 1 2 9\nf 2 3 9\nf 3 4 9\nf 4 1 9\n\
    f 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n";
