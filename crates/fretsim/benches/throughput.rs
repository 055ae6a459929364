//! Throughput benchmark of the shipped benchmark cases (single thread).
//!
//! `cargo bench -p fretsim` runs each case a few times and reports the best
//! and median wall time, simulated seconds per wall second and ns per step.
//! Wall time on a shared machine is noisy: compare medians, and rerun.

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
    for name in ["bench-point", "bench-width"] {
        if !filter.is_empty() && !filter.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        let path = root.join("examples").join(format!("{name}.toml"));
        let loaded = match fretsim_io::load_case(&path) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("{name}: cannot load {}: {e}", path.display());
                continue;
            }
        };
        let mut times = Vec::new();
        let mut steps = 0;
        let mut dt = 0.0;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let r =
                simulation::run(&loaded.case, RunOptions { threads: 1 }, &mut NoObserver).expect("benchmark case runs");
            times.push(t0.elapsed().as_secs_f64());
            steps = r.solver.steps;
            dt = r.solver.dt_s;
        }
        times.sort_by(f64::total_cmp);
        let med = times[times.len() / 2];
        let best = times[0];
        let sim = steps as f64 * dt;
        println!(
            "{name}: {steps} steps of {dt:.1e} s ({sim:.2} s simulated): best {best:.3} s, median {med:.3} s wall; {:.2} simulated s per wall s, {:.0} ns/step (median)",
            sim / med,
            med / steps as f64 * 1e9
        );
    }
}
