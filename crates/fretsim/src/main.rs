//! `fretsim`: tube/support impact and fretting-wear simulation of
//! heat-exchanger tubes in cross flow.
//!
//! A thin shell over `fretsim-core` (physics) and `fretsim-io` (case files,
//! writers): it parses the command line, runs, and maps the result to an
//! exit code (0 success, 2 error) with the error chain on stderr.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use fretsim_core::case::{Case, ContactModel};
use fretsim_core::contact::ContactType;
use fretsim_core::memory;
use fretsim_core::simulation::{self, RunOptions, SimulationResult};
use fretsim_core::tube::{Dof, NodeConstraint};
use fretsim_io::output::{self, TimeseriesWriter};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod converge;
mod coupled;
mod plot;
mod sweep;
mod wear;

/// Print to stdout; a closed pipe (`fretsim modes CASE | head`) ends the
/// program quietly instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = write!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("error: cannot write to stdout: {e}");
            std::process::exit(2);
        }
    }};
}
macro_rules! outln {
    ($($arg:tt)*) => {{
        out!($($arg)*);
        out!("\n");
    }};
}

#[derive(Parser)]
#[command(
    name = "fretsim",
    version,
    about = "Heat-exchanger tube vibration against loose supports in cross flow: impact forces, contact, work rate, wear.",
    long_about = "fretsim integrates a finite-element tube on its unconstrained modes (Newmark average acceleration with the pseudo-force iteration) against single-point or finite-width (edge + segment) supports with friction, under turbulence forcing, and reports the r.m.s. impact force, contact ratio, normal work rate and contact pressure by contact type. Units are SI. Exit code 0 on success, 2 on any error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a case file and print it with every default filled in (TOML). When a clearance is given as clearance_over_d_rsi, also run the linear support-inactive tube and print d_rsi and the clearances in metres (as TOML comments).
    Check {
        /// Case file (TOML, see docs/case-format.md).
        case: PathBuf,
        /// Refuse a case whose estimated peak memory exceeds this many GB (1e9 bytes).
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Print the unconstrained modes: frequency, plane, modal mass, joint acceptance.
    Modes {
        /// Case file (TOML).
        case: PathBuf,
        /// Instead of the supports-inactive modes, hold every support node pinned (translations and torsion fixed) or clamped (all DOFs fixed).
        #[arg(long, value_enum)]
        supports: Option<SupportsAs>,
        /// Print JSON: {"modes": [{"n", "frequency_hz", "plane", "modal_mass_kg", "joint_acceptance"}, ...]}.
        #[arg(long)]
        json: bool,
        /// Also write the mode shapes (uy, uz per node, mass normalised) to this CSV file.
        #[arg(long, value_name = "FILE")]
        shapes: Option<PathBuf>,
        /// Refuse a mesh whose modal analysis needs more than this many GB (1e9 bytes), estimated.
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Run a case and write summary.json, psd.csv and (when solver.output_stride > 0) timeseries.csv into DIR.
    Run {
        /// Case file (TOML).
        case: PathBuf,
        /// Output directory (created if missing; files are replaced atomically).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Threads: with 2, the lift and drag records are synthesised in parallel (more memory while they are) and the linear support-inactive run goes beside the nonlinear one; results do not depend on it.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=2))]
        threads: u64,
        /// No progress bar and no summary table.
        #[arg(long)]
        quiet: bool,
        /// Refuse a case whose estimated peak memory exceeds this many GB (1e9 bytes), before anything is allocated.
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Run a study (docs/studies.md): every point x seed, writing points/ID/seed-SEED/summary.json, study.json, results.csv, ensemble.csv and failures.csv into DIR, then the plots of `fretsim plot DIR`.
    Sweep {
        /// Study file (TOML, see docs/studies.md).
        study: PathBuf,
        /// Output directory (created if missing; files are replaced atomically).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Runs at a time, one thread each; default: the available cores.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only the jobs whose index mod N is K-1 (job index = point index x seeds + seed index), e.g. for a SLURM job array.
        #[arg(long, value_name = "K/N")]
        shard: Option<sweep::Shard>,
        /// Skip jobs whose summary.json holds the same resolved case, by the same fretsim version.
        #[arg(long)]
        resume: bool,
        /// Write no plots (by default the figures of `fretsim plot DIR` are drawn at the end).
        #[arg(long)]
        no_plot: bool,
        /// No progress bar and no closing line.
        #[arg(long)]
        quiet: bool,
        /// After the sweep, rerun points at a finer time step (--check-reference) and compare each statistic's change with its seed spread; writes DIR/check-dt/converge.json and exits 1 when a point changed by more than 2 standard errors.
        #[arg(long)]
        check_dt: bool,
        /// The points --check-dt reruns: comma-separated ids (p0000,p0007); default: every point.
        #[arg(long, value_name = "IDS", value_delimiter = ',', requires = "check_dt")]
        check_points: Option<Vec<String>>,
        /// The finer time step of --check-dt: half the point's step, or HWD05's.
        #[arg(long, value_enum, default_value_t = sweep::Reference::Half, requires = "check_dt")]
        check_reference: sweep::Reference,
        /// Memory limit of the whole command, in GB (1e9 bytes): each of the runs at a time may take its share (the limit divided by --jobs); a run whose estimated peak memory exceeds it fails before anything is allocated.
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Check the time step: run the case for N seeds at its dt and at dt/2 (and with --paper at HWD05's dt), and compare each statistic's change with its seed spread (converged when within 2 standard errors). Writes DIR/converge.json and the runs' tables; exits 1 when not converged.
    Converge {
        /// Case file (TOML).
        case: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Seeds per time step: the case's seed and the next ones (at least 2).
        #[arg(long, default_value_t = 4, value_name = "N")]
        seeds: usize,
        /// Also run at HWD05's time step (a tenth of the highest retained period).
        #[arg(long)]
        paper: bool,
        /// Runs at a time, one thread each; default: the available cores.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Skip runs whose summary.json holds the same resolved case, by the same fretsim version.
        #[arg(long)]
        resume: bool,
        /// No progress bar and no table.
        #[arg(long)]
        quiet: bool,
        /// Memory limit of the whole command, in GB (1e9 bytes): each of the runs at a time may take its share (the limit divided by --jobs); a run whose estimated peak memory exceeds it fails before anything is allocated.
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Draw the figures of a study from DIR/ensemble.csv into DIR/plots/ (PNG and SVG): against C_r/d_rsi, the dimensionless r.m.s. impact force, contact ratio, normal work rate and contact pressure, one panel per contact type (total, segment, edge, point), one curve per variant (and value of any axis other than the clearance), the seed spread as a band.
    Plot {
        /// Output directory of `fretsim sweep` (or `fretsim merge`).
        dir: PathBuf,
        /// x axis scale; default: log when every C_r/d_rsi is > 0 and they span more than a decade, linear otherwise.
        #[arg(long, value_enum, value_name = "SCALE")]
        x_scale: Option<plot::XScale>,
        /// Only these quantities (repeat or comma-separate); default: all.
        #[arg(long, value_enum, value_delimiter = ',', value_name = "Q")]
        quantity: Vec<plot::Quantity>,
        /// The band around each mean: one standard deviation over the seeds, one standard error of the mean, or none.
        #[arg(long, value_enum, default_value = "std")]
        band: plot::Band,
        /// No closing line.
        #[arg(long)]
        quiet: bool,
    },
    /// Wear of the tube at a support over time (HWD05 Sect. 4, docs/wear.md): from a study's work rate against clearance (a finished study directory, a study file run or resumed first into DIR/study, a CSV table, or in the coupled mode new runs of a case at the grown clearances), grow the clearance with the scar depth to a stop; writes wear.csv and wear.json into DIR.
    Wear {
        /// Wear file (TOML, see docs/wear.md).
        wear_file: PathBuf,
        /// Output directory (created if missing; files are replaced atomically).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Runs at a time when the study is run first; default: the available cores.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// No progress and no summary lines.
        #[arg(long)]
        quiet: bool,
        /// Memory limit of the whole command, in GB (1e9 bytes): each of the runs at a time may take its share (the limit divided by --jobs); a run whose estimated peak memory exceeds it fails before anything is allocated.
        #[arg(long, value_name = "GB", default_value_t = DEFAULT_MEMORY_LIMIT_GB, value_parser = memory_limit_gb)]
        memory_limit_gb: f64,
    },
    /// Combine the output directories of a sharded sweep into DIR: copy the summaries and build the tables of the whole study.
    Merge {
        /// Output directory (may be one of the shards).
        dir: PathBuf,
        /// Shard output directories of the same study.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// No closing line.
        #[arg(long)]
        quiet: bool,
    },
}

/// The default of `--memory-limit-gb`.
const DEFAULT_MEMORY_LIMIT_GB: f64 = fretsim_core::memory::DEFAULT_LIMIT_BYTES as f64 / 1e9;

/// `--memory-limit-gb`: a finite number of GB > 0.
fn memory_limit_gb(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(format!(
            "`{s}` is not a memory size in GB: give a number > 0, e.g. 8 or 0.5"
        )),
    }
}

/// GB to bytes.
fn limit_bytes(gb: f64) -> u64 {
    (gb * 1e9) as u64
}

#[derive(Clone, Copy, ValueEnum)]
enum SupportsAs {
    /// Translations and torsion fixed at every support node.
    Pinned,
    /// All six DOFs fixed at every support node.
    Clamped,
}

fn main() {
    let cli = Cli::parse();
    // Ctrl-C: no temporary file is left behind (final names only ever hold
    // complete files)
    let _ = ctrlc::set_handler(|| {
        output::remove_pending_temporaries();
        eprintln!("interrupted: no partial output file was left");
        std::process::exit(130);
    });
    if let Err(e) = dispatch(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { case, memory_limit_gb } => check(&case, limit_bytes(memory_limit_gb)),
        Command::Modes {
            case,
            supports,
            json,
            shapes,
            memory_limit_gb,
        } => modes(&case, supports, json, shapes.as_deref(), limit_bytes(memory_limit_gb)),
        Command::Run {
            case,
            out,
            threads,
            quiet,
            memory_limit_gb,
        } => run(&case, &out, threads as usize, quiet, limit_bytes(memory_limit_gb)),
        Command::Sweep {
            study,
            out,
            jobs,
            shard,
            resume,
            no_plot,
            quiet,
            check_dt,
            check_points,
            check_reference,
            memory_limit_gb,
        } => sweep::sweep(sweep::SweepOptions {
            study: &study,
            out: &out,
            jobs,
            shard,
            resume,
            plot: !no_plot,
            quiet,
            check_dt: check_dt.then_some(sweep::CheckDt {
                points: check_points,
                reference: check_reference,
            }),
            memory_limit_bytes: limit_bytes(memory_limit_gb),
        }),
        Command::Plot {
            dir,
            x_scale,
            quantity,
            band,
            quiet,
        } => plot::plot(
            &dir,
            &plot::PlotOptions {
                x_scale,
                quantities: quantity,
                band,
                quiet,
            },
        )
        .map(|_| ()),
        Command::Merge { dir, shards, quiet } => sweep::merge(&dir, &shards, quiet),
        Command::Wear {
            wear_file,
            out,
            jobs,
            quiet,
            memory_limit_gb,
        } => wear::wear(wear::WearOptions {
            wear_file: &wear_file,
            out: &out,
            jobs,
            quiet,
            memory_limit_bytes: limit_bytes(memory_limit_gb),
        }),
        Command::Converge {
            case,
            out,
            seeds,
            paper,
            jobs,
            resume,
            quiet,
            memory_limit_gb,
        } => {
            let converged = converge::converge(converge::ConvergeOptions {
                case: &case,
                out: &out,
                seeds,
                paper,
                jobs,
                resume,
                quiet,
                memory_limit_bytes: limit_bytes(memory_limit_gb),
            })?;
            if !converged {
                std::process::exit(1);
            }
            Ok(())
        }
    }
}

/// A spinner on stderr naming a phase that may take a while (reading a
/// long force history, the modal analysis of a large mesh), when stderr
/// is a terminal and not `quiet`; it goes when dropped.
struct Spinner(Option<indicatif::ProgressBar>);

impl Spinner {
    fn new(message: String, quiet: bool) -> Self {
        if quiet || !std::io::stderr().is_terminal() {
            return Spinner(None);
        }
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_style(
            indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}...").expect("valid template"),
        );
        pb.set_message(message);
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        Spinner(Some(pb))
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Some(pb) = &self.0 {
            pb.finish_and_clear();
        }
    }
}

fn load(path: &Path) -> Result<fretsim_io::LoadedCase> {
    load_quietly(path, false)
}

/// [`load`], with a spinner unless `quiet` (a case's tables, such as a long
/// force history, are read with it).
fn load_quietly(path: &Path, quiet: bool) -> Result<fretsim_io::LoadedCase> {
    let spinner = Spinner::new(format!("reading {} and its tables", path.display()), quiet);
    let loaded = fretsim_io::load_case(path).with_context(|| format!("case {}", path.display()));
    drop(spinner);
    let loaded = loaded?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    Ok(loaded)
}

fn check(path: &Path, memory_limit: u64) -> Result<()> {
    let loaded = load(path)?;
    // the memory the modal analysis needs, before it runs
    memory::MemoryEstimate::of_modes(&loaded.case)
        .check(memory_limit)
        .map_err(anyhow::Error::msg)?;
    out!("{}", loaded.resolved.to_toml());
    // the time step needs the modes: on a mesh too big for a quick modal
    // analysis, the run reports it instead
    let nodes = loaded.case.tube.node_x_m.len();
    let estimate = if nodes <= CHECK_MODES_MAX_NODES {
        let spinner = Spinner::new(format!("modal analysis of {} DOFs", loaded.case.tube.n_dofs()), false);
        let prep = simulation::prepare(&loaded.case).context("preparing the case");
        drop(spinner);
        let prep = prep?;
        for line in time_step_lines(&prep.time_step) {
            outln!("# {line}");
        }
        for w in &prep.warnings {
            eprintln!("warning: {w}");
        }
        memory::MemoryEstimate::of_run(&loaded.case, prep.n_steps, 1)
    } else {
        outln!("# time step: not computed by check for {nodes} nodes (more than {CHECK_MODES_MAX_NODES}); the run prints it");
        memory::of_case(&loaded.case, 1)
    };
    outln!(
        "# memory: estimated peak {estimate} on one thread, limit {}",
        memory::format_bytes(memory_limit)
    );
    estimate.check(memory_limit).map_err(anyhow::Error::msg)?;
    let mut case = loaded.case.clone();
    let Some(d_rsi) = simulation::resolve_clearances(&mut case).context("resolving clearance_over_d_rsi")? else {
        return Ok(());
    };
    // as comments, so that the output stays a case file
    outln!("# clearance_over_d_rsi resolved by the linear support-inactive run (d_rsi: r.m.s. resultant displacement at the support, mean included):");
    for line in resolved_clearance_lines(&loaded.resolved.with_resolved_clearances(&case), &d_rsi) {
        outln!("# {line}");
    }
    Ok(())
}

/// The largest mesh (nodes) on which `fretsim check` runs the modal
/// analysis to print the time step.
const CHECK_MODES_MAX_NODES: usize = 501;

/// The chosen time step, its rule and the time scale that set it, and
/// the paper's and the accuracy rule's steps (for `fretsim check`).
fn time_step_lines(t: &fretsim_core::timestep::TimeStepChoice) -> Vec<String> {
    let mut v = vec![format!("time step: dt = {:.4e} s ({} rule)", t.dt_s, t.rule)];
    if let Some(l) = &t.limit {
        v.push(format!("  set by the {l}"));
    }
    v.push(format!(
        "  paper rule {:.4e} s, accuracy rule {:.4e} s",
        t.dt_paper_s, t.dt_accuracy_s
    ));
    v
}

/// For each support with a clearance given in units of d_rsi: its d_rsi,
/// then each such clearance with the metres it resolved to, from the
/// record of [`fretsim_io::ResolvedCase::with_resolved_clearances`].
fn resolved_clearance_lines(record: &fretsim_io::ResolvedCase, d_rsi: &[f64]) -> Vec<String> {
    let mut lines = Vec::new();
    for (i, s) in record.spec.supports.iter().enumerate() {
        let mut given = Vec::new();
        if let (Some(q), Some(m)) = (s.clearance_over_d_rsi, s.clearance_m) {
            given.push(format!(
                "supports[{i}].clearance_over_d_rsi = {q} -> clearance_m = {m:e}"
            ));
        }
        for (k, b) in s.bars.iter().flatten().enumerate() {
            if let (Some(q), Some(m)) = (b.clearance_over_d_rsi, b.clearance_m) {
                given.push(format!(
                    "supports[{i}].bars[{k}].clearance_over_d_rsi = {q} -> clearance_m = {m:e}"
                ));
            }
        }
        if !given.is_empty() {
            let name = s.name.as_deref().unwrap_or_default();
            lines.push(format!("supports[{i}] ({name:?}): d_rsi = {:e} m", d_rsi[i]));
            lines.extend(given);
        }
    }
    lines
}

fn modes(
    path: &Path,
    supports: Option<SupportsAs>,
    json: bool,
    shapes: Option<&Path>,
    memory_limit: u64,
) -> Result<()> {
    let loaded = load(path)?;
    let case = &loaded.case;
    memory::MemoryEstimate::of_modes(case)
        .check(memory_limit)
        .map_err(anyhow::Error::msg)?;
    let constraint = supports.map(|s| match s {
        SupportsAs::Pinned => NodeConstraint::PINNED,
        SupportsAs::Clamped => NodeConstraint::CLAMPED,
    });
    let spinner = Spinner::new(format!("modal analysis of {} DOFs", case.tube.n_dofs()), false);
    let modes = simulation::modes_of(case, constraint);
    drop(spinner);
    let (basis, ja) = modes?;
    if let Some(p) = shapes {
        let mut s = String::from("node,x_m");
        for i in 0..basis.n_modes() {
            s.push_str(&format!(",mode{}_uy,mode{}_uz", i + 1, i + 1));
        }
        s.push('\n');
        for (n, x) in case.tube.node_x_m.iter().enumerate() {
            s.push_str(&format!("{n},{x:.9e}"));
            for i in 0..basis.n_modes() {
                let uy = basis.shapes[(fretsim_core::tube::dof_index(n, Dof::Uy), i)];
                let uz = basis.shapes[(fretsim_core::tube::dof_index(n, Dof::Uz), i)];
                s.push_str(&format!(",{uy:.9e},{uz:.9e}"));
            }
            s.push('\n');
        }
        output::write_atomic(p, s.as_bytes())?;
    }
    if json {
        let modes: Vec<serde_json::Value> = (0..basis.n_modes())
            .map(|i| {
                serde_json::json!({
                    "n": i + 1,
                    "frequency_hz": basis.frequencies_hz[i],
                    "plane": basis.planes[i].as_str(),
                    "modal_mass_kg": basis.modal_mass_unit_peak(i),
                    "joint_acceptance": ja[i],
                })
            })
            .collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "modes": modes }))?
        );
    } else {
        let what = match supports {
            None => "supports inactive",
            Some(SupportsAs::Pinned) => "supports pinned",
            Some(SupportsAs::Clamped) => "supports clamped",
        };
        outln!("{} modes of {} ({what})", basis.n_modes(), case.name);
        outln!(
            "{:>4} {:>12} {:>8} {:>14} {:>10}",
            "n",
            "f [Hz]",
            "plane",
            "m_peak [kg]",
            "J"
        );
        for (i, j) in ja.iter().enumerate() {
            outln!(
                "{:>4} {:>12.3} {:>8} {:>14.5e} {:>10.5}",
                i + 1,
                basis.frequencies_hz[i],
                basis.planes[i].as_str(),
                basis.modal_mass_unit_peak(i),
                j
            );
        }
        outln!(
            "residual {:.2e}, |Phi^T M Phi - I| {:.2e}",
            basis.max_residual,
            basis.max_orthonormality_error
        );
    }
    Ok(())
}

fn contact_types(case: &Case) -> Vec<(String, Vec<ContactType>)> {
    case.supports
        .iter()
        .map(|s| {
            let t = match s.model {
                ContactModel::Point => vec![ContactType::Point],
                ContactModel::FiniteWidth { .. } => vec![ContactType::Segment, ContactType::Edge],
            };
            (s.name.clone(), t)
        })
        .collect()
}

/// The files `fretsim run` writes into its output directory.
const RUN_OUTPUTS: [&str; 3] = ["summary.json", "psd.csv", "timeseries.csv"];

fn run(path: &Path, out: &Path, threads: usize, quiet: bool, memory_limit: u64) -> Result<()> {
    let loaded = load_quietly(path, quiet)?;
    let case = &loaded.case;
    // one run at a time in a directory, which must be writable before the
    // simulation starts; the previous run's outputs go, so that the
    // directory never mixes two runs (a failed run leaves none)
    let _lock = output::lock_output_dir(out)?;
    for name in RUN_OUTPUTS {
        match std::fs::remove_file(out.join(name)) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(e).with_context(|| format!("cannot remove the previous {}", out.join(name).display()))
            }
        }
    }
    let ts_path = out.join("timeseries.csv");
    let provenance = output::csv_provenance(&case.name, &path.display().to_string(), case.seed);
    let mut writer = if case.solver.output_stride > 0 {
        TimeseriesWriter::create(&ts_path, &provenance, &contact_types(case))?
    } else {
        TimeseriesWriter::disabled()
    };
    let bar = if !quiet && std::io::stderr().is_terminal() {
        // a spinner naming each phase before the run (modal analysis,
        // forcing synthesis, ...), then the run's bar, whose rate and ETA
        // start with the stepping
        let pb = indicatif::ProgressBar::new(1000);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}...").expect("valid template"),
        );
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(pb)
    } else {
        None
    };
    if let Some(pb) = bar.clone() {
        writer.progress = Some(Box::new(move |f| pb.set_position((f * 1000.0) as u64)));
    }
    if let Some(pb) = bar.clone() {
        writer.phase = Some(Box::new(move |phase| {
            if phase == simulation::PHASE_RUN {
                pb.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {bar:40} {percent}% eta {eta}",
                    )
                    .expect("valid template"),
                );
                // the rate, and so the first ETA, from the stepping alone
                pb.reset_eta();
                pb.set_position(0);
            } else {
                pb.set_message(phase.to_string());
            }
        }));
    }
    let t0 = Instant::now();
    let result = simulation::run(
        case,
        RunOptions {
            threads: threads.max(1),
            memory_limit_bytes: memory_limit,
        },
        &mut writer,
    );
    let wall = t0.elapsed().as_secs_f64();
    if let Some(pb) = &bar {
        pb.finish_and_clear();
    }
    let mut result = match result {
        Ok(r) => r,
        Err(e) => {
            writer.finish(false)?;
            return Err(e).context("simulation failed; no result was written");
        }
    };
    result.solver.wall_s = wall;
    // every warning of the run in summary.json, those of reading the case
    // first (they were printed when the case was read)
    let mut all = loaded.warnings.clone();
    all.append(&mut result.warnings);
    let printed = loaded.warnings.len();
    result.warnings = all;
    // the resolved case records the metres of every clearance given in
    // units of d_rsi, from the d_rsi the run resolved them with
    let mut resolved = case.clone();
    if let Err(e) = simulation::apply_clearance_ratios(&mut resolved, &result.linear_support_inactive.d_rsi_m()) {
        writer.finish(false)?;
        return Err(e.into());
    }
    let case_json = loaded.resolved.with_resolved_clearances(&resolved).to_json_value();
    let doc = match output::summary_json(&result, case.seed, case_json, &path.display().to_string()) {
        Ok(d) => d,
        Err(e) => {
            writer.finish(false)?;
            return Err(e.into());
        }
    };
    writer.finish(true)?;
    let names: Vec<String> = case.supports.iter().map(|s| s.name.clone()).collect();
    output::write_psd(&out.join("psd.csv"), &provenance, &names, &result.psd)?;
    output::write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&doc)?.as_bytes(),
    )?;
    for w in &result.warnings[printed..] {
        eprintln!("warning: {w}");
    }
    if let (Some(why), false) = (&result.solver.pressed_step_rejected, quiet) {
        eprintln!("note: {why}");
    }
    if !quiet {
        print_table(case, &result, out);
    }
    Ok(())
}

fn print_table(case: &Case, r: &SimulationResult, out: &Path) {
    let s = &r.solver;
    let sim_t = s.steps as f64 * s.dt_s;
    outln!(
        "{}: {} steps of {:.3e} s ({} rule{}), {} modes, {:.2} iterations/step (max {}, capped {}), {:.2} s wall ({:.2} simulated s per wall s, {:.0} ns/step)",
        case.name,
        s.steps,
        s.dt_s,
        s.dt_rule,
        s.dt_limited_by.as_ref().map(|l| format!(", {}", l.kind.as_str())).unwrap_or_default(),
        s.modes,
        s.mean_iterations,
        s.max_iterations,
        s.capped_steps,
        s.wall_s,
        sim_t / s.wall_s.max(1e-12),
        s.wall_s / s.steps.max(1) as f64 * 1e9
    );
    outln!(
        "energy: input {:.4e} W, dissipated {:.4e} W, stored change {:.3e} J, residual {:.1e}; W_tur {:.4e} W, F_tur {:.4e} N/m",
        r.energy.input_power_w,
        r.energy.dissipated_power_w,
        r.energy.stored_energy_change_j,
        r.energy.relative_residual,
        r.forcing.w_tur_w,
        r.forcing.f_tur_n_per_m
    );
    outln!(
        "{:<12} {:<8} {:>10} {:>8} {:>11} {:>9} {:>11} {:>8} {:>9} {:>9}",
        "support",
        "type",
        "d_rsi[m]",
        "Cr/drsi",
        "Frms[N]",
        "ratio",
        "W_N[W]",
        "W_imp/W",
        "imp/s",
        "f_pk[Hz]"
    );
    // the impact share of the work rate (0 when there is no work)
    let share = |t: &fretsim_core::stats::TypeStats| {
        if t.normal_work_rate_w > 0.0 {
            t.impact_work_rate_w / t.normal_work_rate_w
        } else {
            0.0
        }
    };
    for sp in &r.supports {
        outln!(
            "{:<12} {:<8} {:>10.3e} {:>8.3} {:>11.4e} {:>9.4} {:>11.4e} {:>8.3} {:>9.1} {:>9.1}",
            sp.name,
            "total",
            sp.d_rsi_m,
            sp.clearance_over_d_rsi,
            sp.total.rms_impact_force_n,
            sp.total.contact_ratio,
            sp.total.normal_work_rate_w,
            share(&sp.total),
            sp.total.impacts_per_s,
            sp.psd_peak_hz.unwrap_or(0.0)
        );
        for (t, ts) in &sp.by_type {
            outln!(
                "{:<12} {:<8} {:>10} {:>8} {:>11.4e} {:>9.4} {:>11.4e} {:>8.3} {:>9.1}",
                "",
                t,
                "",
                "",
                ts.rms_impact_force_n,
                ts.contact_ratio,
                ts.normal_work_rate_w,
                share(ts),
                ts.impacts_per_s
            );
        }
    }
    outln!("results in {}", out.display());
}
