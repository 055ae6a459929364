//! `fretsim wear`: the wear of a tube at a support over time (HWD05
//! Sect. 4; `docs/wear.md`). Reads a wear file, takes the work rate against
//! clearance from a finished study (running or resuming the study first
//! when the wear file names a study file), from a table, or from new runs
//! of a case at the grown clearances (the coupled mode), grows the
//! clearance with the scar depth and writes `wear.csv` and `wear.json`
//! atomically.

use std::path::Path;

use anyhow::{bail, Context, Result};
use fretsim_io::output;
use fretsim_io::wear::{self, Source, WearCurve};

use crate::coupled;
use crate::sweep;

/// The options of `fretsim wear`.
pub struct WearOptions<'a> {
    /// The wear file.
    pub wear_file: &'a Path,
    /// The output directory.
    pub out: &'a Path,
    /// Runs at a time when a study is run first.
    pub jobs: Option<usize>,
    /// No progress and no summary lines.
    pub quiet: bool,
    /// Memory limit of the whole command (bytes): shared by the study's
    /// runs at a time ([`sweep::SweepOptions::memory_limit_bytes`]); each
    /// run of the coupled mode (one at a time) may take all of it.
    pub memory_limit_bytes: u64,
}

/// The wear curves of a wear file and its output directory, for the plot of
/// depth against time (HWD05 Fig. 11): the curves as
/// `fretsim wear` writes them. Each curve's
/// [`WearCurve::depth_series`] is the `(t_s, depth_m, depth_over_d_rsi)`
/// series; [`fretsim_io::wear::read_depth_series`] reads the same from a
/// written `wear.csv`.
pub fn wear_curves(o: &WearOptions<'_>) -> Result<(wear::WearSettings, Option<String>, Vec<WearCurve>)> {
    let settings = wear::load_wear_file(o.wear_file).with_context(|| format!("wear file {}", o.wear_file.display()))?;
    let study_dir = match &settings.source {
        Source::StudyFile(p) => {
            let dir = o.out.join("study");
            if !o.quiet {
                eprintln!("running (or resuming) the study {} into {}", p.display(), dir.display());
            }
            sweep::sweep(sweep::SweepOptions {
                study: p,
                out: &dir,
                jobs: o.jobs,
                shard: None,
                resume: true,
                // the study's own figures: `fretsim plot DIR/study`
                plot: false,
                quiet: o.quiet,
                check_dt: None,
                memory_limit_bytes: o.memory_limit_bytes,
            })
            .with_context(|| format!("the study {} of the wear file", p.display()))?;
            Some(dir)
        }
        _ => None,
    };
    let context = || format!("wear file {}", o.wear_file.display());
    if let Source::Case(case) = &settings.source {
        std::fs::create_dir_all(o.out)
            .with_context(|| format!("cannot create output directory {}", o.out.display()))?;
        let (support, curves) =
            coupled::coupled_curves(&settings, case, o.out, o.quiet, o.memory_limit_bytes).with_context(context)?;
        return Ok((settings, Some(support), curves));
    }
    let (support, data) = wear::read_source(&settings, study_dir.as_deref()).with_context(context)?;
    let curves = wear::compute(&settings, &data).with_context(context)?;
    Ok((settings, support, curves))
}

/// HWD05 Fig. 11 from the rows of `wear.csv`: the scar depth over d_rsi
/// against time, one curve per variant (and bar, when bars wear
/// separately), the lower and upper curves as a band. `None` when no row
/// has a d_rsi.
fn wear_figure(csv: &[u8]) -> Result<Option<fretsim_plot::Figure>> {
    use fretsim_plot::{Point, Scale, Series};
    let series = wear::read_depth_series(csv).map_err(|e| anyhow::anyhow!("reading wear.csv back: {e}"))?;
    let several_bars = series.iter().any(|(_, bar, _)| bar != "all");
    let lines: Vec<Series> = series
        .into_iter()
        .map(|(variant, bar, pts)| Series {
            name: match (variant.is_empty(), several_bars) {
                (true, false) => "depth".to_string(),
                (true, true) => format!("bar {bar}"),
                (false, false) => variant,
                (false, true) => format!("{variant}, bar {bar}"),
            },
            // one marker every 1/40 of the curve (a curve has a point per
            // time step: thousands)
            points: thin(pts, 40)
                .into_iter()
                .filter(|p| p.1.is_finite())
                .map(|(t, y, lo, hi)| Point {
                    x: t,
                    y,
                    band: lo.zip(hi).filter(|(a, b)| a.is_finite() && b.is_finite()),
                })
                .collect(),
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    if lines.is_empty() {
        return Ok(None);
    }
    let mut fig = fretsim_plot::line_plot(
        "Wear depth at the support (HWD05 Fig. 11)",
        "t [s]",
        "h / d_{rsi}",
        lines,
        Scale::Linear,
        Scale::Linear,
    );
    fig.caption = "bands: lower and upper work rates (seed spread)".into();
    Ok(Some(fig))
}

/// At most about `n + 1` evenly picked items of `v`, the first and the last
/// kept.
fn thin<T: Copy>(v: Vec<T>, n: usize) -> Vec<T> {
    if v.len() <= n + 1 {
        return v;
    }
    let last = v.len() - 1;
    let mut out: Vec<T> = (0..n).map(|k| v[k * last / n]).collect();
    out.push(v[last]);
    out
}

/// Run `fretsim wear`.
pub fn wear(o: WearOptions<'_>) -> Result<()> {
    let _lock = output::lock_output_dir(o.out)?;
    let (settings, support, curves) = wear_curves(&o)?;
    let doc = wear::wear_json(
        &settings,
        &o.wear_file.display().to_string(),
        support.as_deref(),
        &curves,
    );
    if let Some(p) = output::find_null(&doc, "") {
        bail!("wear.json value {p} is not finite (NaN or infinite); nothing was written");
    }
    let mut text = serde_json::to_string_pretty(&doc)?;
    text.push('\n');
    let csv = wear::wear_csv(&curves);
    // the figure is drawn before any file is written: a plot error leaves
    // no partial set of outputs
    let figure = wear_figure(&csv)?;
    output::write_atomic(&o.out.join("wear.csv"), &csv)?;
    output::write_atomic(&o.out.join("wear.json"), text.as_bytes())?;
    if let Some(fig) = figure {
        let dir = o.out.join("plots");
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        fretsim_plot::write_figure(&fig, &dir.join("wear")).context("writing the wear plot")?;
    }
    if !o.quiet {
        for c in &curves {
            let last = c.mean.points.last().copied();
            let (t, fast, slow) = c.time_to_limit_s();
            let years = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{:.3}", t / 3.15576e7));
            println!(
                "wear: variant {:?} bar {}: depth {:.4e} m at t = {:.4e} s; time to the limit {} years (bounds {} .. {})",
                c.variant,
                c.bar,
                last.map_or(0.0, |p| p.depth_m),
                last.map_or(0.0, |p| p.t_s),
                years(t),
                years(fast),
                years(slow)
            );
        }
        println!("results in {}", o.out.display());
    }
    Ok(())
}
