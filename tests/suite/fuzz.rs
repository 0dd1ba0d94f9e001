//! Random mutations of the shipped files fed to the loaders: no panic, and every failure is a
//! clean input error that names the file. Fixed seed, bounded in count and time.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use decant::rng::SplitMix64;

const TOKENS: &[&str] = &[
    "NaN",
    "1e999",
    "-1",
    "0",
    "1e300",
    "-1e300",
    "[]",
    "{}",
    "\"\"",
    "null",
    "true",
    "[[0,0,0]]",
    ",",
    ":",
    "]",
    "}",
    "\"x\"",
    "4294967296",
    "-0",
    "1e-320",
    "\"../vessels/cube_30.json\"",
    "9",
    "#",
    "\n",
    "f 1 2 3",
    "v 1 2",
];

fn mutate(text: &str, rng: &mut SplitMix64) -> String {
    let mut s: Vec<char> = text.chars().collect();
    for _ in 0..1 + rng.below(3) {
        if s.is_empty() {
            s.extend("{".chars());
        }
        let at = rng.below(s.len() as u64) as usize;
        match rng.below(4) {
            0 => {
                s.remove(at);
            }
            1 => {
                let t = TOKENS[rng.below(TOKENS.len() as u64) as usize];
                for (k, c) in t.chars().enumerate() {
                    s.insert(at + k, c);
                }
            }
            2 => {
                // Replace a number-ish run with a token.
                let end = (at + 1 + rng.below(6) as usize).min(s.len());
                let t = TOKENS[rng.below(TOKENS.len() as u64) as usize];
                s.splice(at..end, t.chars());
            }
            _ => s.truncate(at),
        }
    }
    s.into_iter().collect()
}

fn inputs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["vessels", "recordings", "vessels/stability", "recordings/stability", "vessels/compound"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if matches!(p.extension().and_then(|e| e.to_str()), Some("json" | "obj" | "csv")) {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn thousands_of_mutated_files_load_or_fail_cleanly() {
    let dir = crate::common::temp_dir("fuzz");
    // Sessions refer to ../vessels/ (the stability ones to ../../vessels/) and to their CSV
    // beside them: mirror that layout.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mirror = |f: &Path| dir.join(f.strip_prefix(root).unwrap());
    for f in inputs() {
        std::fs::create_dir_all(mirror(&f).parent().unwrap()).unwrap();
        std::fs::copy(&f, mirror(&f)).unwrap();
    }
    let mut rng = SplitMix64::new(0xf022);
    let files = inputs();
    let start = Instant::now();
    let (mut tried, mut failed) = (0, 0);
    while tried < 3000 && start.elapsed() < Duration::from_secs(60) {
        let original = &files[rng.below(files.len() as u64) as usize];
        let name = original.file_name().unwrap().to_string_lossy().into_owned();
        let is_vessel = original.strip_prefix(root).unwrap().starts_with("vessels");
        let text = std::fs::read_to_string(original).unwrap();
        let mutated = mutate(&text, &mut rng);
        let target = mirror(original).with_file_name(format!("mut_{name}"));
        std::fs::write(&target, &mutated).unwrap();
        let ext = original.extension().unwrap().to_string_lossy().into_owned();
        let outcome = std::panic::catch_unwind(|| -> Result<(), decant::InputError> {
            match ext.as_str() {
                "csv" => decant::session::file::recorded(&target).map(|_| ()),
                "json" if !is_vessel => decant::session::file::load(&target).map(|_| ()),
                // A compound vessel: its own loader, and the convex loader refuses it cleanly.
                _ => decant::vessel::file::load_compound(&target)
                    .and_then(|c| if c.is_some() { Ok(()) } else { decant::vessel::file::load(&target).map(|_| ()) }),
            }
        });
        match outcome {
            Err(_) => panic!("the loader panicked on a mutation of {name}:\n{mutated}"),
            Ok(Err(e)) => {
                failed += 1;
                assert!(e.file.is_some(), "{name}: the error names no file: {e}");
                assert!(!e.problem.is_empty(), "{name}: an empty message");
            }
            Ok(Ok(())) => {}
        }
        tried += 1;
    }
    assert!(tried >= 500, "only {tried} mutations in the time allowed");
    assert!(failed > tried / 4, "{failed} of {tried} mutations failed: the mutations are too tame");
    eprintln!("{tried} mutations, {failed} refused cleanly, {} loaded", tried - failed);
}
