//! `fretsim converge`: is a case's time step fine enough for its
//! statistics? The case runs for N seeds at its step and at half of it
//! (optionally also at HWD05's step), as a study with `solver.dt_s` as its
//! one axis; then each statistic's change is compared with its seed spread
//! (`fretsim_io::converge`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use fretsim_core::simulation;
use fretsim_io::converge::{self, Comparison, Level};
use fretsim_io::output;
use fretsim_io::study;

use crate::sweep::{self, SweepOptions};

/// The options of `fretsim converge`.
pub struct ConvergeOptions<'a> {
    /// The case file.
    pub case: &'a Path,
    /// The output directory.
    pub out: &'a Path,
    /// Seeds per time step: the case's seed and the next ones.
    pub seeds: usize,
    /// Also run at HWD05's step.
    pub paper: bool,
    /// Runs at a time.
    pub jobs: Option<usize>,
    /// Skip runs already finished.
    pub resume: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Memory limit of the whole command (bytes), shared by the runs at a
    /// time ([`SweepOptions::memory_limit_bytes`]).
    pub memory_limit_bytes: u64,
}

/// The time steps of a check: the case's, half of it, and the paper's.
fn levels(dt: f64, dt_paper: f64, paper: bool) -> Vec<(String, f64)> {
    let mut v = vec![("dt".to_string(), dt), ("dt/2".to_string(), 0.5 * dt)];
    if paper && dt_paper < 0.5 * dt * (1.0 - 1e-9) {
        v.push(("paper".to_string(), dt_paper));
    }
    v
}

/// The study that runs `case` at each of `levels` for `seeds`.
fn study_text(case: &Path, seeds: &[u64], levels: &[(String, f64)]) -> String {
    let base = toml::Value::String(case.display().to_string());
    let seeds: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let values: Vec<String> = levels.iter().map(|(_, dt)| format!("{dt:e}")).collect();
    format!(
        "base = {base}\nseeds = [{}]\n\n[[axes]]\nkey = \"solver.dt_s\"\nvalues = [{}]\n",
        seeds.join(", "),
        values.join(", ")
    )
}

/// Print the comparisons, the failing ones marked.
pub fn print_comparisons(comparisons: &[Comparison]) {
    println!(
        "{:<12} {:<8} {:<29} {:>7} {:>12} {:>12} {:>9} {:>7}  verdict",
        "support", "type", "statistic", "vs", "mean", "mean(ref)", "change", "|d|/se"
    );
    for c in comparisons {
        println!(
            "{:<12} {:<8} {:<29} {:>7} {:>12.4e} {:>12.4e} {:>8.2}% {:>7}  {}",
            c.support,
            c.contact_type,
            c.statistic,
            c.reference,
            c.at_level.mean,
            c.at_reference.mean,
            c.relative_change.map_or(0.0, |r| 100.0 * r),
            c.change_over_stderr.map_or("-".to_string(), |r| format!("{r:.2}")),
            if c.converged {
                "ok"
            } else if !c.spread_consistent {
                "SPREAD CHANGED"
            } else {
                "MEAN CHANGED"
            }
        );
    }
}

/// `fretsim converge`. Returns whether the case has converged.
pub fn converge(o: ConvergeOptions<'_>) -> Result<bool> {
    if o.seeds < 2 {
        bail!("--seeds must be at least 2: the check compares the change of each statistic with its seed spread");
    }
    let case_path: PathBuf =
        std::fs::canonicalize(o.case).with_context(|| format!("cannot read case {}", o.case.display()))?;
    let loaded = crate::load(&case_path)?;
    let prep = simulation::prepare(&loaded.case).context("preparing the case")?;
    let dt = prep.dt_s;
    let levels = levels(dt, prep.time_step.dt_paper_s, o.paper);
    let seeds: Vec<u64> = (0..o.seeds as u64).map(|k| loaded.case.seed.wrapping_add(k)).collect();
    let text = study_text(&case_path, &seeds, &levels);
    let dir = case_path.parent().unwrap_or(Path::new("."));
    let study = study::parse_study(&text, dir, &format!("convergence study of {}", o.case.display()))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let _lock = output::lock_output_dir(o.out)?;
    if !o.quiet {
        let what: Vec<String> = levels.iter().map(|(l, dt)| format!("{l} = {dt:.4e} s")).collect();
        eprintln!(
            "converge: {} at {} ({} rule), {} seeds",
            o.case.display(),
            what.join(", "),
            prep.time_step.rule,
            seeds.len()
        );
    }
    let run = sweep::run_study(
        &study,
        &SweepOptions {
            study: o.case,
            out: o.out,
            jobs: o.jobs,
            shard: None,
            resume: o.resume,
            quiet: o.quiet,
            plot: false,
            check_dt: None,
            memory_limit_bytes: o.memory_limit_bytes,
        },
    )?;
    let n = seeds.len();
    let level_of = |p: usize| Level {
        label: levels[p].0.clone(),
        dt_s: levels[p].1,
        summaries: (0..n).map(|k| run.summaries[&(p * n + k)].clone()).collect(),
    };
    let base = level_of(0);
    let mut comparisons = Vec::new();
    for p in 1..levels.len() {
        comparisons.extend(converge::compare(&base, &level_of(p)).map_err(|e| anyhow::anyhow!(e))?);
    }
    let converged = comparisons.iter().all(|c| c.converged);
    let doc = serde_json::json!({
        "fretsim_version": fretsim_core::VERSION,
        "case_file": o.case.display().to_string(),
        "case": loaded.resolved.to_json_value(),
        "dt_rule": prep.time_step.rule,
        "dt_limited_by": prep.time_step.limit,
        "seeds": seeds,
        "levels": levels.iter().map(|(l, dt)| serde_json::json!({"label": l, "dt_s": dt})).collect::<Vec<_>>(),
        "standard_errors": converge::STANDARD_ERRORS,
        "converged": converged,
        "failing": comparisons.iter().filter(|c| !c.converged).count(),
        "comparisons": comparisons,
    });
    let mut text = serde_json::to_string_pretty(&doc)?;
    text.push('\n');
    output::write_atomic(&o.out.join("converge.json"), text.as_bytes())?;
    if !o.quiet {
        print_comparisons(&comparisons);
        let failing = comparisons.iter().filter(|c| !c.converged).count();
        println!(
            "{}: {} of {} statistics changed (mean by more than {} standard errors, or spread); report in {}",
            if converged { "converged" } else { "NOT converged" },
            failing,
            comparisons.len(),
            converge::STANDARD_ERRORS,
            o.out.join("converge.json").display()
        );
    }
    Ok(converged)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_step_is_added_only_when_finer_than_half() {
        assert_eq!(levels(1e-5, 2e-6, true).len(), 3);
        assert_eq!(levels(1e-5, 6e-6, true).len(), 2);
        assert_eq!(levels(1e-5, 2e-6, false).len(), 2);
    }

    #[test]
    fn the_study_text_reads_back() {
        let t = study_text(Path::new("/a/b c.toml"), &[1, 2], &levels(4e-5, 1e-6, true));
        let s: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(s["base"].as_str(), Some("/a/b c.toml"));
        let v = s["axes"][0]["values"].as_array().unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[1].as_float(), Some(2e-5));
    }
}
