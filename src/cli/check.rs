//! `decant check stability`: the stability suite as a markdown table (or `--json`).

use std::path::PathBuf;

use crate::error::Error;
use crate::stability::{self, Settings};

/// Checks.
#[derive(Debug, clap::Subcommand)]
pub enum CheckCommand {
    /// Run the stability suite of stiff and extreme cases; exit code 1 when a case fails.
    Stability {
        /// Print `{"cases": [...]}` instead of a table.
        #[arg(long)]
        json: bool,
        /// Record every case into this .rrd file (one recording per run, plus each case's checks).
        #[arg(long, value_name = "FILE.rrd")]
        save: Option<PathBuf>,
        /// Fewer frames and coarser tables (the test suite's setting).
        #[arg(long)]
        quick: bool,
        /// Run only these cases (default: all).
        #[arg(long = "case", value_name = "NAME")]
        cases: Vec<String>,
        /// The folder holding recordings/ and vessels/ (default: the current one).
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// Every vessel's outflow a weir with this discharge coefficient (default 0.6) instead of
        /// its own: conservation and finiteness must still hold; the cases' other checks assume
        /// the paper's instant spill.
        #[arg(long, value_name = "CD", num_args = 0..=1, default_missing_value = "0.6")]
        weir: Option<f64>,
    },
}

/// Run the command.
pub fn run(cmd: &CheckCommand) -> Result<i32, Error> {
    let CheckCommand::Stability { json, save, quick, cases, root, weir } = cmd;
    if let Some(path) = save {
        crate::cli::run::check_writable(path, "--save")?;
    }
    if let Some(cd) = weir.filter(|&c| !crate::interaction::weir::takes_discharge_coefficient(c)) {
        return Err(crate::input::InputError {
            file: None,
            location: "--weir".into(),
            problem: format!("{cd} is not a discharge coefficient"),
            fix: "give 0 < Cd ≤ 10⁶ (a sharp crest: 0.60–0.62)".into(),
        }
        .into());
    }
    let outflow = weir.map(|cd| crate::interaction::weir::Outflow::Weir { discharge_coefficient: cd });
    let settings = Settings { quick: *quick, record: save.is_some(), root: root.clone(), outflow };
    let mut outcomes = stability::run(&settings, cases)?;
    if let Some(path) = save {
        stability::save(path, &mut outcomes)?;
        eprintln!("recording: {}", path.display());
    }
    let failed = outcomes.iter().filter(|o| !o.pass).count();
    if *json {
        println!("{}", serde_json::json!({ "cases": outcomes }));
        return Ok(if failed > 0 { 1 } else { 0 });
    }
    println!(
        "Stability suite{} — {} cases, {} passed, {} failed\n",
        if *quick { " (quick)" } else { "" },
        outcomes.len(),
        outcomes.len() - failed,
        failed
    );
    println!(
        "| case | stresses | invariants held | pass | worst conservation cc | solver iterations | worst ΔV paper-lut cc | worst ΔV hull-lut cc | NaN/Inf | ms |"
    );
    println!("|---|---|---:|---|---:|---:|---:|---:|---:|---:|");
    let dv = |o: &stability::Outcome, m: &str| o.worst_dv.get(m).map_or("—".to_string(), |x| format!("{x:.2e}"));
    for o in &outcomes {
        println!(
            "| {} | {} | {}/{} | {} | {:.1e} | {} | {} | {} | {} | {:.0} |",
            o.name,
            o.stresses,
            o.checks.iter().filter(|c| c.pass).count(),
            o.checks.len(),
            if o.pass { "pass" } else { "**FAIL**" },
            o.worst_conservation_error,
            o.solver_iterations,
            dv(o, "paper-lut"),
            dv(o, "hull-lut"),
            o.non_finite,
            o.ms
        );
    }
    for o in &outcomes {
        println!("\n**{}** — expected: {}", o.name, o.expected);
        for c in &o.checks {
            println!("- {} {}: {}", if c.pass { "✓" } else { "✗" }, c.what, c.detail);
        }
        if !o.figures.is_empty() {
            let figs: Vec<String> = o.figures.iter().map(|(k, v)| format!("{k} = {v:.4e}")).collect();
            println!("- figures: {}", figs.join(", "));
        }
    }
    Ok(if failed > 0 { 1 } else { 0 })
}
