//! `decant test [PATH...]`: run each session that states expectations (`"expect"`), read its
//! recording back and check them, one line per check in the style of `cargo test`; or check an
//! existing recording against the session it embeds.

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::input::InputError;
use crate::logging::Sink;
use crate::logging::readback::Logged;
use crate::run::{Prepared, Record, Setup};
use crate::session::expect::{Outcome, Recorded, evaluate};
use crate::session::{self, Session};

/// Options of `decant test`.
#[derive(Debug, clap::Args)]
pub struct TestArgs {
    /// Sessions, folders of sessions (searched below, `out/` left out) or recordings (`.rrd`);
    /// default `recordings`.
    paths: Vec<PathBuf>,
    /// Check recordings against this session file's expectations instead of their own.
    #[arg(long, value_name = "SESSION")]
    expect: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Also write the results as a JUnit XML report (for CI systems).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Where the sessions' recordings go (default: `out/` beside each session).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// One checked session or recording.
#[derive(Debug, serde::Serialize)]
struct Tested {
    session: String,
    recording: String,
    checks: Vec<Outcome>,
}

/// Run the command: 0 when every check holds, 1 when one fails (2 on bad input).
pub fn run(args: &TestArgs) -> Result<i32, Error> {
    let paths = if args.paths.is_empty() { vec![PathBuf::from("recordings")] } else { args.paths.clone() };
    let mut targets = Vec::new();
    for p in &paths {
        collect(p, &mut targets, args.expect.is_some())?;
    }
    let override_session = args.expect.as_deref().map(session::file::load).transpose()?;
    let mut tested = Vec::new();
    for t in &targets {
        let one = if t.extension().is_some_and(|e| e == "rrd") {
            check_recording(t, override_session.as_ref())?
        } else {
            check_session(t, args.out.as_deref())?
        };
        if !args.json {
            for c in &one.checks {
                if c.passed {
                    println!("test {}::{} ... ok", one.session, c.name);
                } else {
                    println!("test {}::{} ... FAILED\n    {}", one.session, c.name, c.detail);
                }
            }
        }
        tested.push(one);
    }
    let all: Vec<&Outcome> = tested.iter().flat_map(|t| &t.checks).collect();
    let failed = all.iter().filter(|c| !c.passed).count();
    let passed = all.len() - failed;
    if let Some(path) = &args.junit {
        std::fs::write(path, junit(&tested)).map_err(|source| crate::logging::LogError::Io {
            what: "write",
            path: path.clone(),
            source,
        })?;
    }
    if args.json {
        println!("{}", serde_json::json!({ "tested": tested, "passed": passed, "failed": failed }));
    } else {
        println!("\n{passed} passed, {failed} failed ({} sessions)", tested.len());
    }
    Ok(if failed == 0 { 0 } else { 1 })
}

/// The sessions with expectations under `p` (or `p` itself), and recordings named directly.
fn collect(p: &Path, out: &mut Vec<PathBuf>, any: bool) -> Result<(), Error> {
    if p.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| {
                InputError::new(Some(p), "", format!("cannot read the folder: {e}"), "give a folder of sessions")
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for e in entries {
            if e.is_dir() {
                if e.file_name().is_some_and(|n| n != "out") {
                    collect(&e, out, any)?;
                }
            } else if e.extension().is_some_and(|x| x == "json") && states_expectations(&e) {
                out.push(e);
            }
        }
        return Ok(());
    }
    if !p.exists() {
        return Err(InputError::new(
            Some(p),
            "",
            "no such file or folder",
            "give sessions (.json), folders of them, or recordings (.rrd)",
        )
        .into());
    }
    let rrd = p.extension().is_some_and(|x| x == "rrd");
    if rrd || any || states_expectations(p) {
        out.push(p.to_path_buf());
        return Ok(());
    }
    Err(InputError::new(
        Some(p),
        "expect",
        "the session states no expectations",
        "add an \"expect\" list (see README.md, Testing your own model), or test a recording with --expect",
    )
    .into())
}

/// Whether a JSON file is an object with an `expect` list (a session that states checks).
fn states_expectations(p: &Path) -> bool {
    std::fs::read_to_string(p)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("expect").is_some_and(|e| e.is_array()))
}

/// Check one recording's logged series and events against a session's expectations.
fn outcomes(session: &Session, logged: &Logged) -> Vec<Outcome> {
    let recorded = Recorded {
        scalars: &logged.scalars,
        events: logged.texts.iter().filter(|(_, e, _)| e == "events").map(|(f, _, t)| (*f, t.as_str())).collect(),
        frame_rate: session.frame_rate,
    };
    session.expect.iter().map(|e| evaluate(e, &recorded)).collect()
}

/// Run a session to its recording (in `out`, or `out/` beside it), read it back and check it.
fn check_session(path: &Path, out: Option<&Path>) -> Result<Tested, Error> {
    let session = session::file::load(path)?;
    let file = match out {
        Some(dir) => dir.join(format!("{}.rrd", session.name)),
        None => crate::logging::default_path(&session.path, &session.name),
    };
    let record = Record::to(Sink::File(file.clone()), std::env::args().collect());
    let setup = Setup::frames(session.frames);
    {
        let mut run = Prepared::new(&session, &setup, Some(&record))?;
        run.run(&mut [])?;
    }
    let logged = Logged::from_file(&file)?;
    Ok(Tested {
        session: session.name.clone(),
        recording: file.display().to_string(),
        checks: outcomes(&session, &logged),
    })
}

/// Check an existing recording against the session it embeds (or `given`).
fn check_recording(path: &Path, given: Option<&Session>) -> Result<Tested, Error> {
    let logged = Logged::from_file(path)?;
    let embedded;
    let session = match given {
        Some(s) => s,
        None => {
            let bundle =
                logged.bundle(path, "give a recording written by `decant run`, or the session with --expect")?;
            let loaded = bundle.in_temp_dir("test", |p| session::file::load(p).map_err(Error::from));
            embedded = loaded?;
            &embedded
        }
    };
    if session.expect.is_empty() {
        return Err(InputError::new(
            Some(path),
            "expect",
            format!("session {} states no expectations", session.name),
            "give a session with an \"expect\" list with --expect",
        )
        .into());
    }
    Ok(Tested {
        session: session.name.clone(),
        recording: path.display().to_string(),
        checks: outcomes(session, &logged),
    })
}

/// The results as JUnit XML: one test suite per session, one test case per check.
fn junit(tested: &[Tested]) -> String {
    let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
    let total: usize = tested.iter().map(|t| t.checks.len()).sum();
    let failed: usize = tested.iter().flat_map(|t| &t.checks).filter(|c| !c.passed).count();
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"decant\" tests=\"{total}\" failures=\"{failed}\">\n"
    );
    for t in tested {
        let f = t.checks.iter().filter(|c| !c.passed).count();
        s += &format!("  <testsuite name=\"{}\" tests=\"{}\" failures=\"{f}\">\n", esc(&t.session), t.checks.len());
        for c in &t.checks {
            s += &format!("    <testcase classname=\"{}\" name=\"{}\"", esc(&t.session), esc(&c.name));
            if c.passed {
                s += "/>\n";
            } else {
                s += &format!("><failure message=\"{}\"/></testcase>\n", esc(&c.detail));
            }
        }
        s += "  </testsuite>\n";
    }
    s + "</testsuites>\n"
}
