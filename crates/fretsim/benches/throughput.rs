//! Throughput benchmark of the shipped benchmark cases (single thread).
//!
//! `cargo bench -p fretsim` runs each case a few times and reports the best
//! and median wall time, simulated seconds per wall second and ns per step.
//! Wall time on a shared machine is noisy: compare medians, and rerun.
//!
//! The `*-default-dt` cases are the same two without their explicit
//! `dt_s` (2 us, the paper's rule for 24 modes per plane): at the step of
//! the default accuracy rule.
//!
//! The `pressed-*` cases are the paper's set-up of issue 7's case A:
//! `bench-width` with the static drag of Cd = 1 pressing the tube into the
//! V of the rhomboid lattice, every clearance 2.43e-6 m, 12 modes per
//! plane, 2 s, with each friction law, and the same without the static
//! drag, all at the impacting rule's step (10 per contact time scale, the
//! velocity-limited case's default), so that their ratios per step, to
//! VLFM and to the case without drag, printed at the end, compare the
//! force solves; and `pressed-fbfm-default-dt` at the default step, which
//! is twice that for the pressed tube with force-balance friction, with
//! its cost per simulated second against the case without drag.

use fretsim_core::case::{Case, FlexuralCount, ForcingSource, Friction, SupportGeometry};
use fretsim_core::simulation::{self, NoObserver, RunOptions};
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let filter: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let repeats: usize = std::env::var("FRETSIM_BENCH_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let mut cases: Vec<(String, Case)> = Vec::new();
    for name in ["bench-point", "bench-width"] {
        let path = root.join("examples").join(format!("{name}.toml"));
        match fretsim_io::load_case(&path) {
            Ok(l) => cases.push((name.to_string(), l.case)),
            Err(e) => eprintln!("{name}: cannot load {}: {e}", path.display()),
        }
    }
    // the same cases at the default time step (the accuracy rule) instead
    // of their explicit paper-rule step
    for name in ["bench-point", "bench-width"] {
        if let Some((_, c)) = cases.iter().find(|(n, _)| n == name).cloned() {
            let mut c = c;
            c.solver.dt_s = None;
            c.solver.dt_rule = fretsim_core::timestep::DtRule::Accuracy;
            cases.push((format!("{name}-default-dt"), c));
        }
    }
    if let Some((_, width)) = cases.iter().find(|(n, _)| n == "bench-width").cloned() {
        let laws = [
            ("fbfm", width.supports[0].friction),
            (
                "vlfm",
                Friction::VelocityLimited {
                    mu: 0.1,
                    v0_m_per_s: 1e-4,
                },
            ),
            (
                "sdfm",
                Friction::SpringDamper {
                    mu_static: 0.1,
                    mu_dynamic: 0.1,
                    stiffness_n_per_m: 1e5,
                    damping_n_s_per_m: 0.0,
                },
            ),
        ];
        // the laws compared per step at one step: the impacting rule's
        // (the velocity-limited case's default; force-balance friction
        // takes twice it by default where the tube is pressed)
        let fine = simulation::prepare(&pressed(&width, laws[1].1, true))
            .map(|p| p.dt_s)
            .ok();
        for (law, friction) in laws {
            let mut c = pressed(&width, friction, true);
            c.solver.dt_s = fine;
            cases.push((format!("pressed-{law}"), c));
        }
        let mut c = pressed(&width, width.supports[0].friction, false);
        c.solver.dt_s = fine;
        cases.push(("pressed-fbfm-no-drag".into(), c));
        cases.push((
            "pressed-fbfm-default-dt".into(),
            pressed(&width, width.supports[0].friction, true),
        ));
    }
    let mut medians = std::collections::BTreeMap::new();
    let mut per_sim_s = std::collections::BTreeMap::new();
    for (name, case) in &cases {
        if !filter.is_empty() && !filter.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        let mut times = Vec::new();
        let mut steps = 0;
        let mut dt = 0.0;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let r = simulation::run(case, RunOptions::default(), &mut NoObserver).expect("benchmark case runs");
            times.push(t0.elapsed().as_secs_f64());
            steps = r.solver.steps;
            dt = r.solver.dt_s;
        }
        times.sort_by(f64::total_cmp);
        let med = times[times.len() / 2];
        let best = times[0];
        let sim = steps as f64 * dt;
        medians.insert(name.clone(), med / steps as f64);
        per_sim_s.insert(name.clone(), med / sim);
        println!(
            "{name}: {steps} steps of {dt:.1e} s ({sim:.2} s simulated): best {best:.3} s, median {med:.3} s wall; {:.2} simulated s per wall s, {:.0} ns/step (median)",
            sim / med,
            med / steps as f64 * 1e9
        );
    }
    let ratio = |a: &str, b: &str| medians.get(a).zip(medians.get(b)).map(|(x, y)| x / y);
    for (a, b) in [
        ("pressed-fbfm", "pressed-vlfm"),
        ("pressed-sdfm", "pressed-vlfm"),
        ("pressed-fbfm", "pressed-fbfm-no-drag"),
    ] {
        if let Some(r) = ratio(a, b) {
            println!("cost per step {a} / {b}: {r:.2}");
        }
    }
    if let (Some(a), Some(b)) = (
        per_sim_s.get("pressed-fbfm-default-dt"),
        per_sim_s.get("pressed-fbfm-no-drag"),
    ) {
        println!(
            "cost per simulated second, each at its default step, pressed-fbfm / pressed-fbfm-no-drag: {:.2}",
            a / b
        );
    }
}

/// Issue 7's case A from `bench-width`: see the module docs.
fn pressed(width: &Case, friction: Friction, drag: bool) -> Case {
    let mut c = width.clone();
    c.supports[0].friction = friction;
    if let SupportGeometry::Bars(bars) = &mut c.supports[0].geometry {
        for b in bars {
            b.clearance_m = 2.43e-6;
        }
    }
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut c.excitation.source
    {
        let f = c.excitation.flow;
        *static_drag_n_per_m = if drag {
            0.5 * f.density_kg_per_m3 * f.velocity_m_per_s.powi(2) * f.diameter_m
        } else {
            0.0
        };
    }
    c.modes.flexural = FlexuralCount::PerPlane(12);
    c.solver.dt_s = None;
    c.solver.duration_s = 2.0;
    c
}
