//! The coupled mode of `fretsim wear` (`mode = "coupled"`, docs/wear.md):
//! instead of interpolating a finished study, run the case again at the
//! grown clearances whenever one has grown by more than `rerun_fraction`
//! since the last run, and wear with the work rate of the last run
//! (explicit Euler, the work rate held between runs). With
//! `growth = "per_bar"` each bar keeps its own clearance, so the bars of a
//! lattice can wear unevenly; with `"uniform"` every bar's clearance grows
//! by the one scar's depth. The runs are cached in `DIR/coupled-runs.json`
//! (the case, the seeds and the fretsim version must match), so a repeated
//! command reruns nothing.

use std::path::Path;

use anyhow::{bail, Context, Result};
use fretsim_core::case::{Case, ContactModel, SupportGeometry};
use fretsim_core::simulation::{self, NoObserver, RunOptions};
use fretsim_core::wear::{ScarGeometry, WearPoint, MAX_GROW_STEPS};
use fretsim_io::output;
use fretsim_io::wear::{
    CurveData, GeometryKind, Grown, Growth, Length, SplitWork, Spread, StopSetting, WearCoefficients, WearCurve,
    WearSettings, WorkSeries,
};
use serde_json::{json, Value};

/// One cached run: the clearance of every surface of the support, and the
/// seed-mean work rates (W) of the support and of each surface, each with
/// its impact and sliding parts.
#[derive(Debug, Clone, PartialEq)]
struct Run {
    clearances_m: Vec<f64>,
    support_w: f64,
    bars_w: Vec<f64>,
    support_impact_w: f64,
    support_sliding_w: f64,
    bars_impact_w: Vec<f64>,
    bars_sliding_w: Vec<f64>,
    d_rsi_m: f64,
}

/// `(W_N, W_impact, W_sliding)` (W).
type Work = (f64, f64, f64);

impl Run {
    /// The work rates of scar `k`: the support's with one scar, else bar
    /// `k`'s.
    fn work(&self, k: usize, one_scar: bool) -> Work {
        if one_scar {
            (self.support_w, self.support_impact_w, self.support_sliding_w)
        } else {
            (self.bars_w[k], self.bars_impact_w[k], self.bars_sliding_w[k])
        }
    }
}

/// The volume rate (m^3/s) of the coefficients `c` under the work rates
/// `(W_N, W_impact, W_sliding)` (W): `C_w W_N` with one coefficient (or two
/// equal ones), else `K_i W_impact + K_s W_sliding`.
fn volume_rate(c: WearCoefficients, (w, wi, ws): Work) -> f64 {
    match (c.as_single(), c) {
        (Some(cw), _) => cw * w,
        (
            None,
            WearCoefficients::Split {
                impact_per_pa,
                sliding_per_pa,
            },
        ) => impact_per_pa * wi + sliding_per_pa * ws,
        (None, WearCoefficients::Single(cw)) => cw * w,
    }
}

fn set_clearances(case: &mut Case, si: usize, c: &[f64]) {
    let s = &mut case.supports[si];
    match &mut s.geometry {
        SupportGeometry::DrilledHole { clearance_m } => *clearance_m = c[0],
        SupportGeometry::Bars(bars) => {
            for (b, &x) in bars.iter_mut().zip(c) {
                b.clearance_m = x;
            }
        }
    }
    s.clearance_over_d_rsi = vec![None; c.len()];
}

/// The wear curves of the coupled mode.
pub fn coupled_curves(
    settings: &WearSettings,
    case_path: &Path,
    out: &Path,
    quiet: bool,
    memory_limit_bytes: u64,
) -> Result<(String, Vec<WearCurve>)> {
    let coupled = settings.coupled.clone().context("coupled settings")?;
    let loaded = fretsim_io::load_case(case_path).with_context(|| format!("case {}", case_path.display()))?;
    let base = loaded.case.clone();
    let si = match &settings.support {
        Some(n) => base
            .supports
            .iter()
            .position(|s| &s.name == n)
            .with_context(|| format!("invalid support = {n:?}: the case's supports are {:?}", names(&base)))?,
        None if base.supports.len() == 1 => 0,
        None => bail!(
            "missing support: the case has several supports, {:?}: name the one that wears",
            names(&base)
        ),
    };
    let support = base.supports[si].name.clone();
    let n_surf = base.supports[si].geometry.clearance_m().len();
    let drilled = matches!(base.supports[si].geometry, SupportGeometry::DrilledHole { .. });
    let r = 0.5
        * settings
            .tube_outer_diameter_m
            .unwrap_or(base.tube.section.outer_diameter_m);
    let width = match (settings.width_m, base.supports[si].model) {
        (Some(w), _) => w,
        (None, ContactModel::FiniteWidth { width_m, .. }) => width_m,
        (None, ContactModel::Point) => {
            bail!("missing width_m: the support is a single-point model: give the scar width width_m (m)")
        }
    };
    let wall = settings.wall_m.or(loaded.resolved.spec.tube.wall_m);
    let seeds = coupled.seeds.clone().unwrap_or(vec![base.seed]);

    // the cache of runs
    let cache_path = out.join("coupled-runs.json");
    let key = json!({
        "fretsim_version": fretsim_core::VERSION,
        "case": loaded.resolved.to_json_value(),
        "support": support,
        "seeds": seeds,
    });
    let mut runs: Vec<Run> = Vec::new();
    if let Ok(text) = std::fs::read_to_string(&cache_path) {
        if let Ok(doc) = serde_json::from_str::<Value>(&text) {
            if doc["key"] == key {
                for r in doc["runs"].as_array().into_iter().flatten() {
                    let v = |k: &str| -> Vec<f64> {
                        r[k].as_array()
                            .into_iter()
                            .flatten()
                            .filter_map(Value::as_f64)
                            .collect()
                    };
                    let x = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
                    let run = Run {
                        clearances_m: v("clearances_m"),
                        support_w: x("support_work_rate_W"),
                        bars_w: v("bars_work_rate_W"),
                        support_impact_w: x("support_impact_work_rate_W"),
                        support_sliding_w: x("support_sliding_work_rate_W"),
                        bars_impact_w: v("bars_impact_work_rate_W"),
                        bars_sliding_w: v("bars_sliding_work_rate_W"),
                        d_rsi_m: x("d_rsi_m"),
                    };
                    // an entry that does not read back whole is run again
                    let whole = run.clearances_m.len() == n_surf
                        && [&run.bars_w, &run.bars_impact_w, &run.bars_sliding_w]
                            .iter()
                            .all(|b| b.len() == n_surf)
                        && [run.support_w, run.support_impact_w, run.support_sliding_w, run.d_rsi_m]
                            .iter()
                            .all(|x| x.is_finite());
                    if whole {
                        runs.push(run);
                    }
                }
            }
        }
    }
    let save = |runs: &[Run]| -> Result<()> {
        let list: Vec<Value> = runs
            .iter()
            .map(|r| {
                json!({
                    "clearances_m": r.clearances_m,
                    "support_work_rate_W": r.support_w,
                    "bars_work_rate_W": r.bars_w,
                    "support_impact_work_rate_W": r.support_impact_w,
                    "support_sliding_work_rate_W": r.support_sliding_w,
                    "bars_impact_work_rate_W": r.bars_impact_w,
                    "bars_sliding_work_rate_W": r.bars_sliding_w,
                    "d_rsi_m": r.d_rsi_m,
                })
            })
            .collect();
        let mut text = serde_json::to_string_pretty(&json!({"key": key, "runs": list}))?;
        text.push('\n');
        output::write_atomic(&cache_path, text.as_bytes())?;
        Ok(())
    };
    let mut ran = 0usize;
    let mut run_at = |c: &[f64], runs: &mut Vec<Run>| -> Result<Run> {
        if let Some(r) = runs.iter().find(|r| r.clearances_m == c) {
            return Ok(r.clone());
        }
        let (mut support, mut bars, mut d_rsi) = ([0.0; 3], vec![[0.0; 3]; n_surf], 0.0);
        for &seed in &seeds {
            let mut case = base.clone();
            case.seed = seed;
            set_clearances(&mut case, si, c);
            let options = RunOptions {
                threads: 1,
                memory_limit_bytes,
            };
            let res = simulation::run(&case, options, &mut NoObserver)
                .with_context(|| format!("the run at clearances {c:?} m, seed {seed}"))?;
            let s = &res.supports[si];
            let add = |sum: &mut [f64; 3], t: &fretsim_core::stats::TypeStats| {
                sum[0] += t.normal_work_rate_w;
                sum[1] += t.impact_work_rate_w;
                sum[2] += t.sliding_work_rate_w;
            };
            add(&mut support, &s.total);
            for (b, x) in s.bars.iter().zip(bars.iter_mut()) {
                add(x, &b.total);
            }
            d_rsi += s.d_rsi_m;
        }
        let n = seeds.len() as f64;
        let bar_means = |j: usize| bars.iter().map(|x| x[j] / n).collect();
        let run = Run {
            clearances_m: c.to_vec(),
            support_w: support[0] / n,
            bars_w: bar_means(0),
            support_impact_w: support[1] / n,
            support_sliding_w: support[2] / n,
            bars_impact_w: bar_means(1),
            bars_sliding_w: bar_means(2),
            d_rsi_m: d_rsi / n,
        };
        ran += 1;
        if !quiet {
            eprintln!(
                "coupled: run {} at clearances {:?} m: support work rate {:.4e} W",
                runs.len() + 1,
                c,
                run.support_w
            );
        }
        runs.push(run.clone());
        save(runs)?;
        Ok(run)
    };

    // initial clearances: in metres, or in units of the support's d_rsi
    // (the linear support-inactive run of the case's seed)
    let c0: Vec<f64> = match settings.initial_clearance {
        Length::Metres(m) => vec![m; n_surf],
        Length::OverDrsi(q) => {
            let mut case = base.clone();
            case.supports[si].clearance_over_d_rsi = vec![Some(q); n_surf];
            simulation::resolve_clearances(&mut case)?;
            case.supports[si].geometry.clearance_m()
        }
    };
    let first = run_at(&c0, &mut runs)?;
    let d_rsi = first.d_rsi_m;
    let stop_c = match settings.stop {
        StopSetting::Clearance(Length::Metres(m)) => Some(m),
        StopSetting::Clearance(Length::OverDrsi(q)) => Some(q * d_rsi),
        _ => None,
    };
    let stop_h = match settings.stop {
        StopSetting::WallLoss(f) => {
            Some(f * wall.context("missing wall_m: stop.wall_loss_fraction needs the tube wall: give wall_m (m)")?)
        }
        _ => None,
    };
    let end_t = match settings.stop {
        StopSetting::Time(t) => Some(t),
        _ => None,
    };
    // the wearing scars: one for uniform growth, one per surface per bar
    let n_scar = if settings.growth == Growth::PerBar { n_surf } else { 1 };
    let scar_c0: Vec<f64> = (0..n_scar).map(|k| c0[k]).collect();
    if let Some(c) = stop_c {
        if let Some(k) = (0..n_scar).find(|&k| c <= scar_c0[k]) {
            bail!(
                "invalid stop: the limit clearance {c:e} m is already reached at the start (initial clearance {:e} m)",
                scar_c0[k]
            );
        }
    }
    let kind = GeometryKind::chosen(settings.geometry, drilled);
    let geoms: Vec<ScarGeometry> = (0..n_scar).map(|k| kind.scar(r, width, scar_c0[k])).collect();
    let rate_of = |run: &Run, k: usize| run.work(k, n_scar == 1).0;
    let cws: Vec<WearCoefficients> = (0..n_scar)
        .map(|k| settings.coefficient_of(&if n_scar == 1 { "all".to_string() } else { k.to_string() }))
        .collect::<Result<_, _>>()?;
    let dt = settings.time_step_s;
    let (mut t, mut v, mut h) = (0.0, vec![0.0; n_scar], vec![0.0; n_scar]);
    let mut last = first.clone();
    // the volume rate of scar k under a run
    let q_of = |run: &Run, k: usize| volume_rate(cws[k], run.work(k, n_scar == 1));
    let mut table: Vec<Vec<(f64, Work)>> = (0..n_scar)
        .map(|k| vec![(scar_c0[k], first.work(k, n_scar == 1))])
        .collect();
    let point = |t: f64, k: usize, h: f64, v: f64, w: f64| WearPoint {
        t_s: t,
        clearance_m: scar_c0[k] + h,
        depth_m: h,
        volume_m3: v,
        work_rate_w: w,
    };
    let mut points: Vec<Vec<WearPoint>> = (0..n_scar)
        .map(|k| vec![point(0.0, k, 0.0, 0.0, rate_of(&first, k))])
        .collect();
    let clearances = |h: &[f64]| -> Vec<f64> {
        (0..n_surf)
            .map(|j| c0[j] + h[if n_scar == 1 { 0 } else { j }])
            .collect()
    };
    for n in 1..=MAX_GROW_STEPS {
        let mut step = dt;
        if let Some(b) = settings.max_depth_step_m {
            // adaptive: no scar deepens by more than b in this step
            for k in 0..n_scar {
                let q = q_of(&last, k);
                if q > 0.0 {
                    let vb = if h[k] + b < geoms[k].max_depth_m() {
                        geoms[k].volume_m3(h[k] + b)?
                    } else {
                        geoms[k].max_volume_m3()?
                    };
                    step = step.min((vb - v[k]) / q);
                }
            }
        }
        let full = step;
        let mut step = end_t.map_or(step, |te| step.min(te - t));
        if let Some(te) = end_t {
            if te - t - step <= 1e-9 * full {
                step = te - t;
            }
        }
        // the stop within this step: the earliest scar to reach its target volume
        let target = |k: usize| -> Result<Option<f64>> {
            let depth = match (stop_c, stop_h) {
                (Some(c), _) => Some(c - scar_c0[k]),
                (_, Some(d)) => Some(d),
                _ => None,
            };
            Ok(match depth {
                Some(d) if d <= geoms[k].max_depth_m() => Some(geoms[k].volume_m3(d)?),
                Some(d) => bail!("the stop depth {d:e} m is beyond the tube's diameter"),
                None => None,
            })
        };
        let (mut frac, mut hit) = (1.0f64, None);
        for (k, &vk) in v.iter().enumerate() {
            let q = q_of(&last, k);
            if let (Some(vt), true) = (target(k)?, q > 0.0) {
                let f = (vt - vk) / (q * step);
                if f <= frac {
                    (frac, hit) = (f, Some((k, vt)));
                }
            }
        }
        if frac >= 1.0 {
            hit = None;
        }
        let stopping = frac < 1.0 || end_t.is_some_and(|te| t + step >= te);
        let step = step * frac.clamp(0.0, 1.0);
        t += step;
        for k in 0..n_scar {
            v[k] += q_of(&last, k) * step;
            let vmax = geoms[k].max_volume_m3()?;
            if v[k] > vmax {
                bail!("the tube is worn through at scar {k} by t = {t:e} s");
            }
            h[k] = geoms[k].depth_m(v[k])?;
        }
        // the scar that reaches the stop meets it exactly
        if let Some((k, vt)) = hit {
            v[k] = vt;
            h[k] = match (stop_c, stop_h) {
                (Some(c), _) => c - scar_c0[k],
                (_, Some(d)) => d,
                _ => h[k],
            };
        }
        // a run at the new clearances when one has grown by more than the fraction
        let c = clearances(&h);
        let grown = c
            .iter()
            .zip(&last.clearances_m)
            .any(|(now, then)| now - then > coupled.rerun_fraction * then.max(f64::MIN_POSITIVE));
        if grown && !stopping {
            last = run_at(&c, &mut runs)?;
            for (k, tb) in table.iter_mut().enumerate() {
                tb.push((scar_c0[k] + h[k], last.work(k, n_scar == 1)));
            }
        }
        for k in 0..n_scar {
            points[k].push(point(t, k, h[k], v[k], rate_of(&last, k)));
        }
        if stopping {
            break;
        }
        if (stop_c.is_some() || stop_h.is_some()) && (0..n_scar).all(|k| q_of(&last, k) == 0.0) {
            bail!("zero work rate at clearances {c:?} m (t = {t:e} s): the wear never reaches the stop");
        }
        if n == MAX_GROW_STEPS {
            bail!("more than {MAX_GROW_STEPS} steps needed (t = {t:e} s); raise time_step_s");
        }
    }
    if !quiet {
        eprintln!(
            "coupled: {} runs cached in {}, {ran} new",
            runs.len(),
            cache_path.display()
        );
    }
    let curves = (0..n_scar)
        .map(|k| {
            let tb = &table[k];
            WearCurve {
                variant: String::new(),
                bar: if n_scar == 1 { "all".into() } else { k.to_string() },
                geometry: geoms[k],
                d_rsi_m: Some(d_rsi),
                initial_clearance_m: scar_c0[k],
                stop_clearance_m: stop_c.or(stop_h.map(|d| scar_c0[k] + d)),
                wall_m: wall,
                spread: Spread::None,
                data: CurveData {
                    variant: String::new(),
                    bar: k.to_string(),
                    clearance_m: tb.iter().map(|p| p.0).collect(),
                    work_rate_w: tb.iter().map(|p| p.1 .0).collect(),
                    stderr_w: None,
                    std_w: None,
                    split: Some(SplitWork {
                        impact: WorkSeries {
                            w: tb.iter().map(|p| p.1 .1).collect(),
                            std_w: None,
                            stderr_w: None,
                        },
                        sliding: WorkSeries {
                            w: tb.iter().map(|p| p.1 .2).collect(),
                            std_w: None,
                            stderr_w: None,
                        },
                    }),
                    d_rsi_m: Some(d_rsi),
                    width_m: Some(width),
                    tube_outer_diameter_m: Some(2.0 * r),
                    wall_m: wall,
                    drilled_hole: drilled,
                    origin: case_path.display().to_string(),
                },
                mean: Grown {
                    points: points[k].clone(),
                    left_table_at_s: None,
                },
                bounds: None,
            }
        })
        .collect();
    Ok((support, curves))
}

fn names(case: &Case) -> Vec<&str> {
    case.supports.iter().map(|s| s.name.as_str()).collect()
}
