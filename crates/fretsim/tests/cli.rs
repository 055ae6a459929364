//! The `fretsim` command end to end: exit codes, messages, outputs,
//! reproducibility.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{exe, root, scratch};

fn base_case() -> String {
    std::fs::read_to_string(root().join("crates/fretsim/tests/data/cantilever-pair.toml")).unwrap()
}

/// Replace the first line starting with `key` (after trimming) by `with`.
fn set_line(text: &str, key: &str, with: &str) -> String {
    assert!(
        text.lines().any(|l| l.trim_start().starts_with(key)),
        "no line {key} to set"
    );
    let mut done = false;
    text.lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(key) {
                done = true;
                with.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn malformed_cases_exit_with_code_2_and_name_the_field() {
    let dir = scratch("bad");
    std::fs::write(
        dir.join("nan.csv"),
        "frequency_hz,psd_n2_per_m2_per_hz\n1,1e-6\n10,nan\n100,1e-9\n",
    )
    .unwrap();
    let b = base_case();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "negative clearance",
            set_line(&b, "clearance_m", "clearance_m = -1e-4"),
            "supports[0].clearance_m",
        ),
        (
            "support off the tube",
            set_line(&b, "node = 29", "node = 31"),
            "supports[0].node",
        ),
        (
            "unknown field",
            set_line(&b, "clearance_m", "clearence_m = 1e-4"),
            "clearence_m",
        ),
        (
            "wrong type",
            set_line(&b, "clearance_m", "clearance_m = \"small\""),
            "clearance_m",
        ),
        (
            "zero modes",
            set_line(&b, "per_plane", "per_plane = 0"),
            "modes.per_plane",
        ),
        (
            "dt zero",
            b.replace("transient_s = 0.5", "transient_s = 0.5\ndt_s = 0.0"),
            "solver.dt_s",
        ),
        (
            "dt negative",
            b.replace("transient_s = 0.5", "transient_s = 0.5\ndt_s = -1e-6"),
            "solver.dt_s",
        ),
        (
            "dt nan",
            b.replace("transient_s = 0.5", "transient_s = 0.5\ndt_s = nan"),
            "solver.dt_s",
        ),
        (
            "duration zero",
            set_line(&b, "duration_s", "duration_s = 0.0"),
            "solver.duration_s",
        ),
        (
            "transient too long",
            set_line(&b, "transient_s", "transient_s = 6.0"),
            "solver.transient_s",
        ),
        (
            "missing forcing file",
            set_line(
                &b,
                "spectrum = \"smooth\"",
                "spectrum = \"table\"\nfile = \"no-such.csv\"",
            ),
            "no-such.csv",
        ),
        (
            "NaN in a CSV",
            set_line(&b, "spectrum = \"smooth\"", "spectrum = \"table\"\nfile = \"nan.csv\""),
            "nan.csv",
        ),
        (
            "negative mu",
            set_line(&b, "mu = 0.1", "mu = -0.1"),
            "supports[0].friction.mu",
        ),
        (
            "negative stiffness",
            set_line(&b, "gap_stiffness_n_per_m2", "gap_stiffness_n_per_m2 = -1.0"),
            "gap_stiffness_n_per_m2",
        ),
        ("wall too thick", set_line(&b, "wall_m", "wall_m = 0.01"), "tube.wall_m"),
        (
            "zero modulus",
            set_line(&b, "youngs_modulus_pa", "youngs_modulus_pa = 0.0"),
            "tube.youngs_modulus_pa",
        ),
        (
            "zero elements",
            set_line(&b, "elements", "elements = 0"),
            "tube.elements",
        ),
        (
            "unknown geometry",
            set_line(&b, "geometry", "geometry = \"round_hole\""),
            "supports[0].geometry",
        ),
        (
            "unknown friction model",
            set_line(&b, "model = \"force_balance\"", "model = \"sticky\""),
            "supports[0].friction.model = \"sticky\"",
        ),
        (
            "width with point model",
            set_line(&b, "model = \"finite_width\"", "model = \"point\""),
            "supports[0].width_m",
        ),
        (
            "finite width without width",
            set_line(&b, "width_m", ""),
            "supports[0].width_m",
        ),
        (
            "tolerance too large",
            b.replace("transient_s = 0.5", "transient_s = 0.5\ntolerance = 2.0"),
            "solver.tolerance",
        ),
        (
            "no iterations",
            b.replace("transient_s = 0.5", "transient_s = 0.5\nmax_iterations = 0"),
            "solver.max_iterations",
        ),
        (
            "negative damping",
            set_line(&b, "damping_ratio", "damping_ratio = -0.01"),
            "modes.damping_ratio",
        ),
        (
            "span off the tube",
            b.replace("velocity_m_per_s = 8.0", "velocity_m_per_s = 8.0\nspan_m = [0.0, 0.7]"),
            "excitation.span_m",
        ),
        (
            "negative density",
            set_line(&b, "density_kg_per_m3", "density_kg_per_m3 = -1.0"),
            "excitation.density_kg_per_m3",
        ),
        (
            "clearance in metres and in units of d_rsi",
            set_line(&b, "clearance_m", "clearance_m = 2e-6\nclearance_over_d_rsi = 0.2"),
            "invalid supports[0].clearance_over_d_rsi = 0.2: conflicts with supports[0].clearance_m",
        ),
        (
            "no clearance",
            set_line(&b, "clearance_m", ""),
            "missing supports[0].clearance_m",
        ),
        (
            "negative clearance_over_d_rsi",
            set_line(&b, "clearance_m", "clearance_over_d_rsi = -0.2"),
            "invalid supports[0].clearance_over_d_rsi = -0.2: must be >= 0",
        ),
        (
            "reversed psd peak band",
            b.replace(
                "transient_s = 0.5",
                "transient_s = 0.5\npsd_peak_band_hz = [400.0, 100.0]",
            ),
            "solver.psd_peak_band_hz",
        ),
    ];
    // the unedited case is valid, so each failure below is its edit's
    let p = dir.join("base.toml");
    std::fs::write(&p, &b).unwrap();
    let o = Command::new(exe()).arg("check").arg(&p).output().unwrap();
    assert!(
        o.status.success(),
        "the base case must pass: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (what, text, needle) in &cases {
        assert_ne!(text, &b, "{what}: the edit changed nothing");
        let p = dir.join("case.toml");
        std::fs::write(&p, text).unwrap();
        for cmd in ["check", "run"] {
            let mut c = Command::new(exe());
            c.arg(cmd).arg(&p);
            if cmd == "run" {
                c.arg("--out").arg(dir.join("out")).arg("--quiet");
            }
            let o = c.output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(
                o.status.code(),
                Some(2),
                "{what} ({cmd}): exit code {:?}, stderr {err}",
                o.status.code()
            );
            assert!(
                err.contains(needle),
                "{what} ({cmd}): message does not name {needle}: {err}"
            );
            assert!(!err.contains("panicked"), "{what} ({cmd}): panic: {err}");
        }
        assert!(!dir.join("out/summary.json").exists(), "{what}: an output was written");
    }
}

#[test]
fn missing_case_file_is_a_clear_error() {
    let o = Command::new(exe())
        .args(["check", "/no/such/case.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such/case.toml"));
}

#[test]
fn modes_json_lists_planes_and_frequencies() {
    let o = Command::new(exe())
        .args(["modes", "--json"])
        .arg(root().join("examples/hwd05-cantilever.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 24);
    assert_eq!(modes[0]["n"], 1);
    assert_eq!(modes[0]["plane"], "y");
    assert_eq!(modes[1]["plane"], "z");
    let f1 = modes[0]["frequency_hz"].as_f64().unwrap();
    assert!((f1 - 27.8).abs() < 0.05, "first frequency {f1}");
    let o = Command::new(exe())
        .args(["modes", "--json", "--supports", "pinned"])
        .arg(root().join("examples/hwd05-cantilever.toml"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f1 = v["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!((f1 - 130.5).abs() < 0.5, "pinned first frequency {f1}");
}

/// A short version of the shipped cantilever case.
fn short_case(dir: &Path) -> PathBuf {
    let text = set_line(&base_case(), "duration_s", "duration_s = 0.4");
    let text = set_line(&text, "transient_s", "transient_s = 0.1\noutput_stride = 100");
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_summary(case: &Path, out: &Path, threads: usize) -> serde_json::Value {
    let o = Command::new(exe())
        .arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--threads", &threads.to_string()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn same_case_and_seed_give_identical_results_with_1_or_2_threads() {
    let dir = scratch("repro");
    let case = short_case(&dir);
    let mut a = run_summary(&case, &dir.join("a"), 1);
    let mut b = run_summary(&case, &dir.join("b"), 1);
    let mut c = run_summary(&case, &dir.join("c"), 2);
    for v in [&mut a, &mut b, &mut c] {
        v["solver"]["wall_s"] = serde_json::Value::Null;
    }
    assert_eq!(a, b, "two runs differ");
    assert_eq!(a, c, "1 and 2 threads differ");
    for key in ["fretsim_version", "seed", "case", "solver", "energy", "supports"] {
        assert!(a.get(key).is_some(), "summary.json lacks {key}");
    }
    let s = &a["supports"][0];
    for key in [
        "name",
        "x_m",
        "d_rsi_m",
        "d_rsi_fluctuating_m",
        "clearance_over_d_rsi",
        "rms_impact_force_N",
        "rms_impact_force_in_contact_N",
        "mean_impact_force_N",
        "max_impact_force_N",
        "contact_ratio",
        "impacts_per_s",
        "mean_contact_duration_s",
        "normal_work_rate_W",
        "rms_displacement_m",
        "std_displacement_m",
        "mean_displacement_m",
        "psd_peak_hz",
        "psd_peak_band_hz",
        "by_type",
    ] {
        assert!(s.get(key).is_some(), "support lacks {key}");
    }
    assert!(s["by_type"]["segment"]["rms_contact_pressure_N_per_m"].is_number());
    assert!(s["by_type"]["edge"]["rms_impact_force_N"].is_number());
    assert!(s["dimensionless"]["width_over_diameter"].is_number());
    check_summary_values(&a);
    let ts = std::fs::read_to_string(dir.join("a/timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let first = lines.next().unwrap();
    let version = env!("CARGO_PKG_VERSION");
    assert!(
        first.starts_with(&format!("# fretsim {version}; case ")) && first.contains("; seed 1;"),
        "provenance line: {first}"
    );
    assert!(lines
        .next()
        .unwrap()
        .starts_with("time_s,tip_y_m,tip_z_m,tip_fn_segment_N,tip_ff_segment_N,tip_fn_edge_N,tip_ff_edge_N,tip_b_m"));
    let psd = std::fs::read_to_string(dir.join("a/psd.csv")).unwrap();
    assert_eq!(psd.lines().next(), Some(first), "psd.csv carries the same provenance");
    assert!(psd.lines().nth(1).unwrap().starts_with("frequency_hz,tip_y_m2_per_hz"));
    assert!(!dir.join("a/summary.json.tmp").exists());
    // a different seed gives a different record
    let text = std::fs::read_to_string(&case).unwrap().replace("seed = 1", "seed = 2");
    std::fs::write(&case, text).unwrap();
    let d = run_summary(&case, &dir.join("d"), 1);
    assert_ne!(
        a["supports"][0]["rms_displacement_m"],
        d["supports"][0]["rms_displacement_m"]
    );
}

#[test]
fn the_impact_limit_of_the_case_moves_the_work_between_impact_and_sliding() {
    // the short cantilever with a limit longer than the record (every
    // contact an impact) and one shorter than a step (every contact
    // rubbing): the same run, all of W_N in one part, which the summary
    // records
    let dir = scratch("impact-limit");
    let case = short_case(&dir);
    let base = std::fs::read_to_string(&case).unwrap();
    for (limit, impact) in [(10.0, true), (1e-9, false)] {
        let text = set_line(
            &base,
            "transient_s",
            &format!("transient_s = 0.1\nimpact_max_duration_s = {limit:e}"),
        );
        std::fs::write(&case, text).unwrap();
        let v = run_summary(&case, &dir.join(format!("l{limit:e}")), 1);
        assert_eq!(v["solver"]["impact_max_duration_s"].as_f64(), Some(limit));
        assert_eq!(v["case"]["solver"]["impact_max_duration_s"].as_f64(), Some(limit));
        let s = &v["supports"][0];
        check_work_rate_split(s);
        let w = s["normal_work_rate_W"].as_f64().unwrap();
        let (all, none) = if impact {
            ("impact_work_rate_W", "sliding_work_rate_W")
        } else {
            ("sliding_work_rate_W", "impact_work_rate_W")
        };
        assert!(w > 0.0, "the tube works the support");
        assert_eq!(s[none].as_f64(), Some(0.0), "limit {limit} s: {s}");
        // the same samples summed per episode: 1e-9 relative
        let part = s[all].as_f64().unwrap();
        assert!((part - w).abs() <= 1e-9 * w, "{all} {part:e} W against W_N {w:e} W");
    }
}

#[test]
fn warnings_of_reading_the_case_reach_summary_json() {
    // a concentrated stiffness given to a finite-width support with the
    // distributed edge law is unused: a warning at reading, which must also
    // be in the run's summary.json, once
    let dir = scratch("load-warnings");
    let case = short_case(&dir);
    let text = std::fs::read_to_string(&case).unwrap();
    let text = set_line(
        &text,
        "gap_stiffness_n_per_m2",
        "gap_stiffness_n_per_m2 = 2.0e8\ncontact_stiffness_n_per_m = 1.0e6",
    );
    std::fs::write(&case, text).unwrap();
    let s = run_summary(&case, &dir.join("out"), 1);
    let w: Vec<&str> = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let hits = w
        .iter()
        .filter(|w| w.contains("contact_stiffness_n_per_m") && w.contains("not used"))
        .count();
    assert_eq!(hits, 1, "{w:?}");
}

/// The number after `key` in `text` (up to the next blank or end).
fn number_after(text: &str, key: &str) -> f64 {
    let i = text.find(key).unwrap_or_else(|| panic!("no {key} in\n{text}")) + key.len();
    text[i..].split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn clearance_over_d_rsi_is_resolved_by_check_and_run_as_the_metres() {
    let dir = scratch("ratio");
    let text = set_line(
        &std::fs::read_to_string(short_case(&dir)).unwrap(),
        "clearance_m",
        "clearance_over_d_rsi = 0.2",
    );
    let case = dir.join("ratio.toml");
    std::fs::write(&case, &text).unwrap();
    // check prints d_rsi and the clearance in metres, as TOML comments
    let o = Command::new(exe()).arg("check").arg(&case).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = String::from_utf8(o.stdout).unwrap();
    let d_rsi = number_after(&printed, "# supports[0] (\"tip\"): d_rsi = ");
    let metres = number_after(&printed, "# supports[0].clearance_over_d_rsi = 0.2 -> clearance_m = ");
    eprintln!("check: d_rsi {d_rsi:e} m, clearance {metres:e} m");
    assert_eq!(metres, 0.2 * d_rsi);
    assert!(printed.contains("\nclearance_over_d_rsi = 0.2\n"), "{printed}");
    let again = dir.join("printed.toml");
    std::fs::write(&again, &printed).unwrap();
    let o = Command::new(exe()).arg("check").arg(&again).output().unwrap();
    assert!(
        o.status.success(),
        "the printed case is a case file: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // a case in metres prints no d_rsi
    let o = Command::new(exe()).arg("check").arg(short_case(&dir)).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stdout).contains("d_rsi ="));
    // run: the same d_rsi; the resolved case records both values
    let a = run_summary(&case, &dir.join("a"), 1);
    let s = &a["supports"][0];
    assert_eq!(s["d_rsi_m"].as_f64(), Some(d_rsi));
    assert_eq!(s["clearance_m"].as_f64(), Some(metres));
    let c = &a["case"]["supports"][0];
    assert_eq!(c["clearance_over_d_rsi"].as_f64(), Some(0.2));
    assert_eq!(c["clearance_m"].as_f64(), Some(metres));
    // the clearance given in metres: the same results
    let in_metres = dir.join("metres.toml");
    std::fs::write(
        &in_metres,
        set_line(&text, "clearance_over_d_rsi", &format!("clearance_m = {metres:e}")),
    )
    .unwrap();
    let b = run_summary(&in_metres, &dir.join("b"), 1);
    assert_eq!(a["supports"], b["supports"], "ratio and metres differ");
    assert_eq!(a["linear_support_inactive"], b["linear_support_inactive"]);
    assert_eq!(a["energy"], b["energy"]);
    assert!(b["case"]["supports"][0].get("clearance_over_d_rsi").is_none());
}

#[test]
fn thread_counts_other_than_1_or_2_are_rejected() {
    // the run uses at most two threads (forcing synthesis and the linear
    // run beside the nonlinear one): 0 or 1000 is an error, not ignored
    let dir = scratch("threads");
    let case = short_case(&dir);
    for n in ["0", "3", "1000"] {
        let o = Command::new(exe())
            .args(["run"])
            .arg(&case)
            .arg("--out")
            .arg(dir.join("out"))
            .args(["--quiet", "--threads", n])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--threads {n}: {err}");
        assert!(err.contains("--threads") && err.contains(n), "--threads {n}: {err}");
        assert!(!dir.join("out").join("summary.json").exists());
    }
}

/// The impact and sliding work rates of a support, each of its contact
/// types, bars and the bars' types are >= 0 and sum to the normal work
/// rate: the same samples summed in another order (per episode), so to
/// 1e-9 relative (round-off of sums of up to 1e5 terms).
fn check_work_rate_split(s: &serde_json::Value) {
    let num = |x: &serde_json::Value| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}"));
    let mut all = vec![("support".to_string(), s)];
    for (t, st) in s["by_type"].as_object().unwrap() {
        all.push((format!("type {t}"), st));
    }
    for b in s["bars"].as_array().unwrap() {
        all.push((format!("bar {}", b["bar"]), b));
        for (t, st) in b["by_type"].as_object().unwrap() {
            all.push((format!("bar {} type {t}", b["bar"]), st));
        }
    }
    for (what, st) in all {
        let (w, i, sl) = (
            num(&st["normal_work_rate_W"]),
            num(&st["impact_work_rate_W"]),
            num(&st["sliding_work_rate_W"]),
        );
        assert!(i >= 0.0 && sl >= 0.0, "{what}: impact {i:e} W, sliding {sl:e} W");
        assert!(
            (i + sl - w).abs() <= 1e-9 * w,
            "{what}: impact {i:e} + sliding {sl:e} W against W_N {w:e} W"
        );
    }
}

/// `|a - b| <= 1e-12 |b|`: quantities that are the same arithmetic on the
/// same numbers, up to the last bits of a division.
fn same(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12 * b.abs(), "{what}: {a:e} vs {b:e}");
}

/// The values of the short cantilever's summary against what they must be:
/// the case's own numbers (node 29 of 30 on 0.617 m, w = 15 mm, D = 15.88
/// mm, C = 2 um, Cd = 1 in air at 8 m/s), the dimensionless values
/// recomputed from the dimensional ones with the definitions of HWD05
/// Sect. 3, the identities between the statistics, and the static drag
/// deflection of the linear run against the cantilever formula.
fn check_summary_values(v: &serde_json::Value) {
    let num = |x: &serde_json::Value| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}"));
    let s = &v["supports"][0];
    let l = 0.617;
    assert_eq!(s["node"], 29);
    same(num(&s["x_m"]), 29.0 * l / 30.0, "x_m");
    // d_rsi: the linear run's resultant r.m.s. at the support
    let d_rsi = num(&s["d_rsi_m"]);
    same(
        d_rsi,
        num(&v["linear_support_inactive"]["rms_displacement_m"][0]["resultant"]),
        "d_rsi",
    );
    let c = num(&s["clearance_m"]);
    same(c, 2.0e-6, "clearance");
    same(num(&s["clearance_over_d_rsi"]), c / d_rsi, "C / d_rsi");
    let dim = &s["dimensionless"];
    same(num(&dim["clearance"]), c / d_rsi, "dimensionless clearance");
    same(num(&dim["width_over_diameter"]), 0.015 / 0.01588, "w / D");
    let f_tur = num(&v["forcing"]["f_tur_n_per_m"]);
    let w_tur = num(&v["forcing"]["w_tur_W"]);
    assert!(f_tur > 0.0 && w_tur > 0.0);
    same(
        num(&dim["rms_impact_force"]),
        num(&s["rms_impact_force_N"]) / (f_tur * l),
        "F_rms / (F_tur L)",
    );
    same(
        num(&dim["normal_work_rate"]),
        num(&s["normal_work_rate_W"]) / w_tur,
        "W_N / W_tur",
    );
    let seg = &s["by_type"]["segment"];
    let edge = &s["by_type"]["edge"];
    same(
        num(&dim["contact_pressure"]),
        num(&seg["rms_contact_pressure_N_per_m"]) / f_tur,
        "P_imp / P_tur",
    );
    for (t, st) in [("segment", seg), ("edge", edge)] {
        let d = &dim["by_type"][t];
        same(
            num(&d["rms_impact_force"]),
            num(&st["rms_impact_force_N"]) / (f_tur * l),
            t,
        );
        same(num(&d["normal_work_rate"]), num(&st["normal_work_rate_W"]) / w_tur, t);
    }
    // statistics: impacts per second times mean duration is the contact
    // ratio; the r.m.s. over contact time, scaled by the contact ratio, is
    // the r.m.s. over the record; the support total sums the types
    for st in [s, seg, edge] {
        let ratio = num(&st["contact_ratio"]);
        assert!(ratio > 0.0 && ratio < 1.0, "contact ratio {ratio}");
        same(
            num(&st["impacts_per_s"]) * num(&st["mean_contact_duration_s"]),
            ratio,
            "impacts x duration",
        );
        same(
            num(&st["rms_impact_force_in_contact_N"]).powi(2) * ratio,
            num(&st["rms_impact_force_N"]).powi(2),
            "r.m.s. in contact",
        );
        let (mean, rms, max) = (
            num(&st["mean_impact_force_N"]),
            num(&st["rms_impact_force_N"]),
            num(&st["max_impact_force_N"]),
        );
        assert!(mean <= rms && rms <= max, "mean {mean} <= r.m.s. {rms} <= max {max}");
    }
    for key in [
        "mean_impact_force_N",
        "normal_work_rate_W",
        "impact_work_rate_W",
        "sliding_work_rate_W",
        "friction_power_W",
    ] {
        same(num(&s[key]), num(&seg[key]) + num(&edge[key]), key);
    }
    // the impact limit: half the period of the cantilever's first mode,
    // f_1 = (1.8751^2 / (2 pi)) sqrt(E I / (m L^4)) = 27.8 Hz (30 cubic
    // elements are within 1e-6 of the beam formula; 1e-4 allowed)
    let (ro, ri): (f64, f64) = (0.5 * 0.01588, 0.5 * 0.01588 - 0.0008);
    let ei = 106e9 * std::f64::consts::PI / 4.0 * (ro.powi(4) - ri.powi(4));
    let f1 = 1.875104068711961f64.powi(2) / std::f64::consts::TAU * (ei / (0.32 * l.powi(4))).sqrt();
    let limit = num(&v["solver"]["impact_max_duration_s"]);
    assert!(
        (limit - 0.5 / f1).abs() < 1e-4 * limit,
        "impact limit {limit} s vs 1/(2 f_1) = {} s",
        0.5 / f1
    );
    check_work_rate_split(s);
    let r = num(&s["contact_ratio"]);
    let (rs, re) = (num(&seg["contact_ratio"]), num(&edge["contact_ratio"]));
    // (to round-off: the three ratios are sums of step counts times dt / T)
    assert!(
        r >= rs.max(re) * (1.0 - 1e-12) && r <= (rs + re) * (1.0 + 1e-12),
        "contact ratio {r} from {rs} and {re}"
    );
    let rms = &s["rms_displacement_m"];
    same(
        num(&rms["resultant"]).powi(2),
        num(&rms["y"]).powi(2) + num(&rms["z"]).powi(2),
        "resultant r.m.s.",
    );
    // energy: the dissipated power is its two parts, and the residual is
    // |input - dissipated - stored change / T| / input over T = 0.3 s
    let e = &v["energy"];
    let (input, diss) = (num(&e["input_power_W"]), num(&e["dissipated_power_W"]));
    same(
        diss,
        num(&e["modal_damping_power_W"]) + num(&e["contact_dissipated_power_W"]),
        "dissipated power",
    );
    let t = num(&v["solver"]["dt_s"]) * (num(&v["solver"]["steps"]) - (0.1 / num(&v["solver"]["dt_s"])).round());
    let residual = (input - diss - num(&e["stored_energy_change_J"]) / t).abs() / input;
    assert!(residual < 1e-9, "energy residual {residual:e}");
    assert!(num(&e["relative_residual"]) < 1e-9);
    // the static drag 0.5 rho U^2 D Cd deflects the free tube at the
    // support by q a^2 (6 L^2 - 4 L a + a^2) / (24 E I) along +z; the
    // linear run's mean over 0.3 s carries the drag fluctuation's mean,
    // a narrow-band response at 27.8 Hz (sigma_z 3e-6 m) averaged over 8
    // periods, below 1e-7 m: within 1 %
    let q = 0.5 * 1.18 * 8.0f64.powi(2) * 0.01588;
    let (ro, ri): (f64, f64) = (0.5 * 0.01588, 0.5 * 0.01588 - 0.0008);
    let ei = 106e9 * std::f64::consts::PI / 4.0 * (ro.powi(4) - ri.powi(4));
    let a = 29.0 * l / 30.0;
    let w = q * a * a * (6.0 * l * l - 4.0 * l * a + a * a) / (24.0 * ei);
    let mean = &v["linear_support_inactive"]["mean_displacement_m"][0];
    let z = num(&mean["z"]);
    assert!((z - w).abs() < 0.01 * w, "static drag deflection {z:e} m vs {w:e} m");
    assert!(num(&mean["y"]).abs() < 0.01 * w, "no mean lift: {}", mean["y"]);
}

#[test]
fn a_mesh_too_large_for_memory_is_refused_by_run_modes_and_check() {
    // 100,000 elements: 600,006 DOFs, whose dense stiffness and mass
    // matrices alone are 5.8 TB; refused from the estimate, before the
    // modal analysis allocates anything
    let dir = scratch("memory");
    let mut text = set_line(&base_case(), "elements", "elements = 100000");
    for key in ["model = \"finite_width\"", "width_m", "gap_stiffness_n_per_m2"] {
        text = set_line(&text, key, "");
    }
    let case = dir.join("huge.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let case_s = case.to_str().unwrap();
    for args in [
        vec!["run", case_s, "--out", out.to_str().unwrap(), "--quiet"],
        vec!["modes", case_s],
        vec!["check", case_s],
    ] {
        let o = Command::new(exe()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("the case needs an estimated 15.2 TB of memory")
                && err.contains("modal analysis")
                && err.contains("above the limit of 8.00 GB")
                && err.contains("--memory-limit-gb"),
            "{args:?}: {err}"
        );
        assert!(!out.join("summary.json").exists());
    }
    // the limit is the user's: a lower one refuses the shipped-size case,
    // naming the limit given
    let small = dir.join("small.toml");
    std::fs::write(&small, base_case()).unwrap();
    let o = Command::new(exe())
        .args(["check", small.to_str().unwrap(), "--memory-limit-gb", "0.005"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("above the limit of 5.00 MB"), "{err}");
    let o = Command::new(exe())
        .args(["check", small.to_str().unwrap(), "--memory-limit-gb", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a memory size in GB"));
    // check prints the estimate
    let o = Command::new(exe())
        .args(["check", small.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.lines()
            .any(|l| l.starts_with("# memory: estimated peak ") && l.ends_with("on one thread, limit 8.00 GB")),
        "{text}"
    );
}
