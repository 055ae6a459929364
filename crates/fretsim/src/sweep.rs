//! `fretsim sweep` and `fretsim merge`: run a study (see `docs/studies.md`)
//! and combine the directories of its shards.
//!
//! Every point x seed is a job: a full run of the point's case with that
//! seed, on one thread, `--jobs` of them at a time. A job writes
//! `points/<id>/seed-<seed>/summary.json` atomically (temporary file, then
//! rename), so an interrupted study leaves only finished summaries under
//! their final names. The tables are built afterwards from the summaries
//! on disk and the expanded study, so they do not depend on `--jobs`, on
//! sharding or on resuming.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use fretsim_core::simulation::{self, NoObserver, RunOptions};
use fretsim_io::output;
use fretsim_io::study::{self, Job, Study, StudyRecord};
use fretsim_io::study_tables::{self, Failure};
use rayon::prelude::*;

/// `--shard K/N`: the jobs whose index mod N is K - 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number K.
    pub k: usize,
    /// Number of shards N.
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not K/N with 1 <= K <= N (e.g. 2/8)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    fn runs(&self, job: &Job) -> bool {
        job.index % self.n == self.k - 1
    }
}

/// The options of `fretsim sweep`.
pub struct SweepOptions<'a> {
    /// The study file.
    pub study: &'a Path,
    /// The output directory.
    pub out: &'a Path,
    /// Jobs at a time (default: the available cores).
    pub jobs: Option<usize>,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// Skip jobs already finished with the same resolved case and version.
    pub resume: bool,
    /// Draw the plots of `fretsim plot` at the end.
    pub plot: bool,
    /// No progress bar and no closing line.
    pub quiet: bool,
    /// After the sweep, check the time step on some of its points.
    pub check_dt: Option<CheckDt>,
    /// Memory limit of the whole command (bytes): each of the `jobs` runs
    /// at a time may take its share, and a run whose estimated peak
    /// exceeds that fails before it allocates (a failed job).
    pub memory_limit_bytes: u64,
}

/// The reference of `--check-dt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Reference {
    /// Half the point's time step.
    Half,
    /// HWD05's time step (a tenth of the highest retained period).
    Paper,
}

/// `fretsim sweep --check-dt`: which points, against which step.
#[derive(Debug, Clone)]
pub struct CheckDt {
    /// Point ids; `None`: every point of the sweep (or shard).
    pub points: Option<Vec<String>>,
    /// The finer step the points are run at.
    pub reference: Reference,
}

/// What became of a job.
enum Outcome {
    Ran,
    Skipped,
    Failed(String),
}

fn write_json(path: &Path, v: &serde_json::Value) -> Result<()> {
    let mut text = serde_json::to_string_pretty(v)?;
    text.push('\n');
    output::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Whether `summary` holds a finished run of `case` by this fretsim.
fn finished(summary: &Path, case: &serde_json::Value) -> bool {
    let Ok(text) = std::fs::read_to_string(summary) else {
        return false;
    };
    let Ok(doc) = serde_json::from_str::<serde_json::Value>(&text) else {
        return false;
    };
    doc.get("fretsim_version").and_then(|v| v.as_str()) == Some(fretsim_core::VERSION) && doc.get("case") == Some(case)
}

/// Run one job (or skip it when resuming and it is finished).
fn run_job(
    study: &Study,
    record: &StudyRecord,
    job: &Job,
    out: &Path,
    resume: bool,
    memory_limit_bytes: u64,
) -> Result<Outcome> {
    let dir = out.join(record.job_dir(job));
    let summary = dir.join("summary.json");
    let loaded = study.case(job.point, job.seed)?;
    let case_json = loaded.resolved.to_json_value();
    if resume && finished(&summary, &case_json) {
        return Ok(Outcome::Skipped);
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let t0 = Instant::now();
    let options = RunOptions {
        threads: 1,
        memory_limit_bytes,
    };
    let mut result = simulation::run(&loaded.case, options, &mut NoObserver)?;
    result.solver.wall_s = t0.elapsed().as_secs_f64();
    let doc = output::summary_json(
        &result,
        loaded.case.seed,
        case_json,
        &study.base_file.display().to_string(),
    )?;
    write_json(&summary, &doc)?;
    Ok(Outcome::Ran)
}

/// Read the summaries of `jobs` under `dir` (those that exist).
fn read_summaries(record: &StudyRecord, jobs: &[Job], dir: &Path) -> Result<BTreeMap<usize, serde_json::Value>> {
    let mut out = BTreeMap::new();
    for j in jobs {
        let p = dir.join(record.job_dir(j)).join("summary.json");
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", p.display())),
        };
        let v: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{} is not valid JSON", p.display()))?;
        out.insert(j.index, v);
    }
    Ok(out)
}

/// Write `study.json`, `results.csv`, `ensemble.csv` and `failures.csv`.
fn write_tables(
    dir: &Path,
    record: &StudyRecord,
    summaries: &BTreeMap<usize, serde_json::Value>,
    failures: &[Failure],
) -> Result<()> {
    let t = study_tables::build_tables(record, summaries)?;
    output::write_atomic(&dir.join("results.csv"), &t.results)?;
    output::write_atomic(&dir.join("ensemble.csv"), &t.ensemble)?;
    output::write_atomic(&dir.join("failures.csv"), &study_tables::failures_csv(failures))?;
    Ok(())
}

fn progress_bar(total: usize, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::with_draw_target(Some(total as u64), indicatif::ProgressDrawTarget::stderr());
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} jobs ({msg}) eta {eta}",
        )
        .expect("valid template"),
    );
    pb
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".into()
    }
}

/// `fretsim sweep`.
pub fn sweep(o: SweepOptions<'_>) -> Result<()> {
    let study = study::load_study(o.study).with_context(|| format!("study {}", o.study.display()))?;
    let _lock = output::lock_output_dir(o.out)?;
    run_study(&study, &o).map(|_| ())
}

/// The summaries of a finished study.
pub struct StudyRun {
    /// `summary.json` of every finished job, by job index.
    pub summaries: BTreeMap<usize, serde_json::Value>,
}

/// Run (or resume) the jobs of `study` into `o.out` and write its tables
/// (`o.study` is not read). Fails when any job failed.
pub fn run_study(study: &Study, o: &SweepOptions<'_>) -> Result<StudyRun> {
    for (w, n) in &study.warnings {
        eprintln!(
            "warning: {w} ({n} of {} point{})",
            study.points.len(),
            if study.points.len() == 1 { "" } else { "s" }
        );
    }
    let record = study.record();
    let threads = match o.jobs {
        Some(0) => bail!("--jobs must be at least 1"),
        Some(n) => n,
        None => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
    };
    let jobs: Vec<Job> = record
        .jobs()
        .into_iter()
        .filter(|j| o.shard.is_none_or(|s| s.runs(j)))
        .collect();
    std::fs::create_dir_all(o.out.join("points"))
        .with_context(|| format!("cannot create output directory {}", o.out.display()))?;
    write_json(&o.out.join("study.json"), &serde_json::to_value(&record)?)?;

    // each run at a time gets its share of the command's memory
    let per_run = o.memory_limit_bytes / threads as u64;
    let t0 = Instant::now();
    let pb = progress_bar(jobs.len(), o.quiet);
    let (done, failed, skipped) = (AtomicUsize::new(0), AtomicUsize::new(0), AtomicUsize::new(0));
    let show = |pb: &indicatif::ProgressBar| {
        pb.set_message(format!(
            "{} ran, {} failed, {} skipped",
            done.load(Ordering::Relaxed),
            failed.load(Ordering::Relaxed),
            skipped.load(Ordering::Relaxed)
        ));
    };
    show(&pb);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("fretsim-sweep-{i}"))
        .build()
        .context("cannot start the job threads")?;
    let outcomes: Vec<Outcome> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|job| {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_job(study, &record, job, o.out, o.resume, per_run)
                }));
                let outcome = match r {
                    Ok(Ok(x)) => x,
                    Ok(Err(e)) => Outcome::Failed(format!("{e:#}")),
                    Err(p) => Outcome::Failed(format!("panic: {}", panic_message(p.as_ref()))),
                };
                match &outcome {
                    Outcome::Ran => done.fetch_add(1, Ordering::Relaxed),
                    Outcome::Skipped => skipped.fetch_add(1, Ordering::Relaxed),
                    Outcome::Failed(_) => {
                        // no stale result of an earlier run stays behind
                        let p = o.out.join(record.job_dir(job)).join("summary.json");
                        let _ = std::fs::remove_file(p);
                        failed.fetch_add(1, Ordering::Relaxed)
                    }
                };
                pb.inc(1);
                show(&pb);
                outcome
            })
            .collect()
    });
    pb.finish_and_clear();

    let failures: Vec<Failure> = jobs
        .iter()
        .zip(&outcomes)
        .filter_map(|(j, r)| match r {
            Outcome::Failed(m) => Some(Failure {
                index: j.index,
                point: record.points[j.point].id.clone(),
                variant: record.points[j.point].variant.clone(),
                seed: j.seed,
                message: m.clone(),
            }),
            _ => None,
        })
        .collect();
    let finished: Vec<Job> = jobs
        .iter()
        .zip(&outcomes)
        .filter(|(_, r)| !matches!(r, Outcome::Failed(_)))
        .map(|(j, _)| *j)
        .collect();
    let summaries = read_summaries(&record, &finished, o.out)?;
    write_tables(o.out, &record, &summaries, &failures)?;
    // the plots of what finished, failures or not
    let (plots, plot_error) = if o.plot {
        let po = crate::plot::PlotOptions {
            quiet: true,
            ..crate::plot::PlotOptions::default()
        };
        match crate::plot::plot(o.out, &po) {
            Ok(files) => (files.len(), None),
            Err(e) => (0, Some(e)),
        }
    } else {
        (0, None)
    };

    let (ran, skip) = (done.into_inner(), skipped.into_inner());
    if !o.quiet {
        let shard = o.shard.map(|s| format!(", shard {}/{}", s.k, s.n)).unwrap_or_default();
        println!(
            "sweep: {} ({} x {}{shard}) on {}: {ran} ran, {skip} skipped, {} failed, {:.1} s; tables in {}{}",
            plural(jobs.len(), "job"),
            plural(record.points.len(), "point"),
            plural(record.seeds.len(), "seed"),
            plural(threads, "thread"),
            failures.len(),
            t0.elapsed().as_secs_f64(),
            o.out.display(),
            if plots > 0 {
                format!(", plots in {}", o.out.join("plots").display())
            } else {
                String::new()
            }
        );
    }
    if let Some(e) = plot_error {
        return Err(e.context(format!(
            "the tables are written, the plots failed (rerun `fretsim plot {}`)",
            o.out.display()
        )));
    }
    if !failures.is_empty() {
        bail!(
            "{} of {} jobs failed (first: {} seed {}: {}); all are listed in {}",
            failures.len(),
            jobs.len(),
            failures[0].point,
            failures[0].seed,
            failures[0].message,
            o.out.join("failures.csv").display()
        );
    }
    if let Some(c) = &o.check_dt {
        if !check_dt(study, &record, &summaries, o, c)? {
            std::process::exit(1);
        }
    }
    Ok(StudyRun { summaries })
}

/// `--check-dt`: run the chosen points at the reference step, compare
/// them with the sweep's own runs (`fretsim_io::converge`), and write
/// `DIR/check-dt/converge.json`. Returns whether every point converged.
fn check_dt(
    study: &Study,
    record: &StudyRecord,
    summaries: &BTreeMap<usize, serde_json::Value>,
    o: &SweepOptions<'_>,
    c: &CheckDt,
) -> Result<bool> {
    use fretsim_io::converge::{self, Level};
    let n = record.seeds.len();
    if n < 2 {
        bail!("--check-dt needs a study of at least 2 seeds: it compares each statistic's change with its seed spread");
    }
    let picked: Vec<usize> = match &c.points {
        None => (0..record.points.len())
            .filter(|&p| (0..n).all(|k| summaries.contains_key(&(p * n + k))))
            .collect(),
        Some(ids) => {
            let mut v = Vec::new();
            for id in ids {
                let p = record.points.iter().position(|q| q.id == *id).with_context(|| {
                    format!("--check-points: no point {id:?} in the study (ids are p0000, p0001, ...)")
                })?;
                if !(0..n).all(|k| summaries.contains_key(&(p * n + k))) {
                    bail!("--check-points: point {id} has not run in this sweep (another shard?)");
                }
                v.push(p);
            }
            v
        }
    };
    let dt_of = |p: usize, key: &str| -> Result<f64> {
        summaries[&(p * n)]
            .pointer(&format!("/solver/{key}"))
            .and_then(|v| v.as_f64())
            .with_context(|| format!("point {}: no solver.{key} in its summary", record.points[p].id))
    };
    let (label, from) = match c.reference {
        Reference::Half => ("dt/2", "check-dt (half the point's step)"),
        Reference::Paper => ("paper", "check-dt (the paper's step)"),
    };
    let mut picks = Vec::new();
    let mut steps = Vec::new();
    for &p in &picked {
        let dt = dt_of(p, "dt_s")?;
        let reference = match c.reference {
            Reference::Half => 0.5 * dt,
            Reference::Paper => dt_of(p, "dt_paper_s")?,
        };
        steps.push((dt, reference));
        picks.push((p, vec![("solver.dt_s".to_string(), toml::Value::Float(reference))]));
    }
    let derived = study.derived(&picks, from).map_err(|e| anyhow::anyhow!(e))?;
    let dir = o.out.join("check-dt");
    let fine = run_study(
        &derived,
        &SweepOptions {
            out: &dir,
            check_dt: None,
            plot: false,
            ..*o
        },
    )?;
    let mut points = Vec::new();
    let mut all = Vec::new();
    for (j, &p) in picked.iter().enumerate() {
        let level = Level {
            label: "dt".into(),
            dt_s: steps[j].0,
            summaries: (0..n).map(|k| summaries[&(p * n + k)].clone()).collect(),
        };
        let reference = Level {
            label: label.into(),
            dt_s: steps[j].1,
            summaries: (0..n).map(|k| fine.summaries[&(j * n + k)].clone()).collect(),
        };
        let cmp = converge::compare(&level, &reference).map_err(|e| anyhow::anyhow!(e))?;
        let ok = cmp.iter().all(|c| c.converged);
        let worst = cmp.iter().filter_map(|c| c.change_over_stderr).fold(0.0f64, f64::max);
        let pr = &record.points[p];
        points.push(serde_json::json!({
            "point": pr.id,
            "variant": pr.variant,
            "axes": pr.axes,
            "dt_s": steps[j].0,
            "reference_dt_s": steps[j].1,
            "converged": ok,
            "largest_change_over_stderr": worst,
            "comparisons": cmp,
        }));
        all.extend(cmp);
    }
    let within = all.iter().filter(|c| c.converged).count();
    let converged = within == all.len();
    let doc = serde_json::json!({
        "fretsim_version": fretsim_core::VERSION,
        "study_file": record.study_file,
        "reference": label,
        "seeds": record.seeds,
        "standard_errors": converge::STANDARD_ERRORS,
        "converged": converged,
        "statistics": all.len(),
        "statistics_within": within,
        "points": points,
    });
    write_json(&dir.join("converge.json"), &doc)?;
    if !o.quiet {
        let bad: Vec<&serde_json::Value> = points.iter().filter(|p| p["converged"] == false).collect();
        for p in &bad {
            println!(
                "check-dt: point {} ({}) changed by up to {:.2} standard errors",
                p["point"].as_str().unwrap_or_default(),
                p["variant"].as_str().unwrap_or_default(),
                p["largest_change_over_stderr"].as_f64().unwrap_or(0.0)
            );
        }
        println!(
            "check-dt against {label}: {} of {} points converged, {within} of {} statistics within {} standard errors; report in {}",
            points.len() - bad.len(),
            points.len(),
            all.len(),
            converge::STANDARD_ERRORS,
            dir.join("converge.json").display()
        );
    }
    Ok(converged)
}

/// `1 job`, `2 jobs`.
fn plural(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

fn read_record(dir: &Path) -> Result<StudyRecord> {
    let p = dir.join("study.json");
    let text = std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a study record", p.display()))
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// `fretsim merge`: copy the summaries of the shard directories into `out`
/// and build the tables of the whole study there.
pub fn merge(out: &Path, shards: &[PathBuf], quiet: bool) -> Result<()> {
    let Some(first) = shards.first() else {
        bail!("give at least one shard directory");
    };
    let record = read_record(first)?;
    let _lock = output::lock_output_dir(out)?;
    for s in &shards[1..] {
        if !read_record(s)?.same_study(&record) {
            bail!(
                "{} holds another study than {} (their study.json differ)",
                s.display(),
                first.display()
            );
        }
    }
    if out.join("study.json").exists() && !read_record(out)?.same_study(&record) {
        bail!(
            "{} holds another study than {} (their study.json differ)",
            out.display(),
            first.display()
        );
    }
    std::fs::create_dir_all(out.join("points"))
        .with_context(|| format!("cannot create output directory {}", out.display()))?;
    let jobs = record.jobs();
    let mut found = Vec::new();
    for j in &jobs {
        let rel = record.job_dir(j).join("summary.json");
        let Some(src) = shards.iter().map(|s| s.join(&rel)).find(|p| p.is_file()) else {
            continue;
        };
        let dst = out.join(&rel);
        if !same_file(&src, &dst) {
            let bytes = std::fs::read(&src).with_context(|| format!("cannot read {}", src.display()))?;
            let dir = dst.parent().expect("a job file has a directory");
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
            output::write_atomic(&dst, &bytes)?;
        }
        found.push(*j);
    }
    let summaries = read_summaries(&record, &found, out)?;
    let mut failures: BTreeMap<usize, Failure> = BTreeMap::new();
    for s in shards {
        let p = s.join("failures.csv");
        let bytes = match std::fs::read(&p) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", p.display())),
        };
        for f in
            study_tables::read_failures_csv(&record, &bytes).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
        {
            if !summaries.contains_key(&f.index) {
                failures.entry(f.index).or_insert(f);
            }
        }
    }
    let failures: Vec<Failure> = failures.into_values().collect();
    write_json(&out.join("study.json"), &serde_json::to_value(&record)?)?;
    write_tables(out, &record, &summaries, &failures)?;
    let missing = jobs.len() - summaries.len() - failures.len();
    if !quiet {
        println!(
            "merge: {} from {} director{}: {} results, {} failed, {missing} missing; tables in {}",
            plural(jobs.len(), "job"),
            shards.len(),
            if shards.len() == 1 { "y" } else { "ies" },
            summaries.len(),
            failures.len(),
            out.display()
        );
    }
    if !failures.is_empty() || missing > 0 {
        bail!(
            "the study is incomplete: {} failed and {missing} missing of {} jobs{}",
            failures.len(),
            jobs.len(),
            if failures.is_empty() {
                String::new()
            } else {
                format!(" (failures in {})", out.join("failures.csv").display())
            }
        );
    }
    Ok(())
}
