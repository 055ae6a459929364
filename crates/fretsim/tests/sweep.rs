//! `fretsim sweep` and `fretsim merge` end to end: the tables against the
//! summaries, the ensemble against a hand computation, byte-identical
//! tables for any `--jobs` and sharding, resuming (also after SIGKILL),
//! failing jobs, and bad studies rejected before anything runs.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{exe, fretsim, ok, scratch, study_text, study_text_modes, write_study};

fn sweep(study: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["sweep", study.to_str().unwrap(), "--out", out.to_str().unwrap()];
    a.extend_from_slice(extra);
    fretsim(&a)
}

/// "N ran, M skipped, F failed" of the closing line.
fn counts(stdout: &str) -> (usize, usize, usize) {
    let line = stdout.lines().find(|l| l.starts_with("sweep:")).expect("closing line");
    let n = |what: &str| -> usize {
        let i = line.find(what).unwrap_or_else(|| panic!("no `{what}` in {line}"));
        line[..i].trim_end().rsplit([' ', ':']).next().unwrap().parse().unwrap()
    };
    (n(" ran"), n(" skipped"), n(" failed"))
}

/// The rows of a CSV file as maps column -> cell.
fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            head.iter().cloned().zip(rec.iter().map(String::from)).collect()
        })
        .collect()
}

fn summary(dir: &Path, point: &str, seed: &str) -> Value {
    let p = dir
        .join("points")
        .join(point)
        .join(format!("seed-{seed}"))
        .join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// The summary.json value of a results.csv column, for a support, a bar
/// (`all` or an index into `bars`) and a contact type (`total` or a key of
/// `by_type`).
fn summary_value(s: &Value, support: usize, bar: &str, ty: &str, column: &str) -> Option<f64> {
    let whole = &s["supports"][support];
    let sup = match bar {
        "all" => whole,
        k => &whole["bars"][k.parse::<usize>().unwrap()],
    };
    let (stats, dl) = if ty == "total" {
        (sup, &sup["dimensionless"])
    } else {
        (&sup["by_type"][ty], &sup["dimensionless"]["by_type"][ty])
    };
    let v = match column {
        "clearance_m" | "clearance_over_d_rsi" => &sup[column],
        "d_rsi_m" => &whole[column],
        "rms_impact_force_N"
        | "contact_ratio"
        | "normal_work_rate_W"
        | "impact_work_rate_W"
        | "sliding_work_rate_W"
        | "rms_contact_pressure_N_per_m" => &stats[column],
        "force_over_ftur_l" => &dl["rms_impact_force"],
        "work_rate_over_wtur" => &dl["normal_work_rate"],
        "pressure_over_ptur" => &dl["contact_pressure"],
        "capped_steps" => &s["solver"]["capped_steps"],
        _ => panic!("{column}"),
    };
    v.as_f64()
}

const VALUES: [&str; 13] = [
    "clearance_m",
    "clearance_over_d_rsi",
    "d_rsi_m",
    "rms_impact_force_N",
    "contact_ratio",
    "normal_work_rate_W",
    "impact_work_rate_W",
    "sliding_work_rate_W",
    "rms_contact_pressure_N_per_m",
    "force_over_ftur_l",
    "work_rate_over_wtur",
    "pressure_over_ptur",
    "capped_steps",
];

#[test]
fn a_tiny_sweep_writes_tables_equal_to_its_summaries() {
    let dir = scratch("tiny");
    let study = write_study(&dir, &study_text("[1, 2, 3]", 0.05));
    let out = dir.join("out");
    let stdout = ok(&sweep(&study, &out, &["--jobs", "2"]));
    assert_eq!(counts(&stdout), (12, 0, 0));

    // study.json: the expanded study
    let rec: Value = serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    let points = rec["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    assert_eq!(rec["seeds"], serde_json::json!([1, 2, 3]));
    assert_eq!(points[3]["id"], "p0003");
    assert_eq!(points[3]["variant"], "spcm");
    assert!(points[3]["overrides"]
        .as_array()
        .unwrap()
        .iter()
        .any(|o| o["key"] == "supports[0].width_m" && o["unset"] == true));

    // one row per point x seed x support x (whole support, each bar) x
    // contact type
    let rows = read_csv(&out.join("results.csv"));
    let mut expected_rows = 0;
    for p in ["p0000", "p0001", "p0002", "p0003"] {
        for seed in ["1", "2", "3"] {
            let s = summary(&out, p, seed);
            assert_eq!(s["seed"], seed.parse::<u64>().unwrap());
            for sup in s["supports"].as_array().unwrap() {
                let bars = sup["bars"].as_array().unwrap().len();
                assert_eq!(bars, 2, "a flat-bar pair");
                expected_rows += (1 + sup["by_type"].as_object().unwrap().len()) * (1 + bars);
            }
        }
    }
    // finite width: total, segment, edge; single point: total, point; for
    // the support and each of its two bars
    assert_eq!(expected_rows, 2 * 3 * 3 * 3 + 2 * 3 * 2 * 3);
    assert_eq!(rows.len(), expected_rows);
    let types: Vec<(&str, &str)> = rows
        .iter()
        .take(9)
        .map(|r| (r["bar"].as_str(), r["contact_type"].as_str()))
        .collect();
    assert_eq!(
        types,
        [
            ("all", "total"),
            ("all", "segment"),
            ("all", "edge"),
            ("0", "total"),
            ("0", "segment"),
            ("0", "edge"),
            ("1", "total"),
            ("1", "segment"),
            ("1", "edge")
        ]
    );
    let last: Vec<(&str, &str)> = rows[rows.len() - 2..]
        .iter()
        .map(|r| (r["bar"].as_str(), r["contact_type"].as_str()))
        .collect();
    assert_eq!(last, [("1", "total"), ("1", "point")]);

    let mut contact = false;
    for r in &rows {
        let s = summary(&out, &r["point"], &r["seed"]);
        assert_eq!(r["support"], "tip");
        assert_eq!(r["variant"], if r["point"].as_str() < "p0002" { "w15" } else { "spcm" });
        // the axis column holds the point's value, which the case has
        let axis: f64 = r["supports[0].clearance_m"].parse().unwrap();
        assert_eq!(s["case"]["supports"][0]["clearance_m"].as_f64(), Some(axis));
        assert_eq!(s["supports"][0]["clearance_m"].as_f64(), Some(axis));
        for c in VALUES {
            let want = summary_value(&s, 0, &r["bar"], &r["contact_type"], c);
            let got = (!r[c].is_empty()).then(|| r[c].parse::<f64>().unwrap());
            assert_eq!(got, want, "{} seed {} {} {c}", r["point"], r["seed"], r["contact_type"]);
        }
        // physical values: a ratio in [0, 1], positive d_rsi, C_r/d_rsi
        let ratio: f64 = r["contact_ratio"].parse().unwrap();
        assert!((0.0..=1.0).contains(&ratio));
        let d_rsi: f64 = r["d_rsi_m"].parse().unwrap();
        assert!(d_rsi > 1e-7 && d_rsi < 1e-3, "{d_rsi}");
        let cod: f64 = r["clearance_over_d_rsi"].parse().unwrap();
        assert!((cod - axis / d_rsi).abs() <= 1e-12 * cod);
        contact |= r["contact_type"] == "total" && ratio > 0.0;
    }
    assert!(contact, "no run touched its support");
    // the bars' work rates, and their impact and sliding parts, add up to
    // the support's, per contact type
    for r in rows.iter().filter(|r| r["bar"] == "all") {
        for c in ["normal_work_rate_W", "impact_work_rate_W", "sliding_work_rate_W"] {
            let bars: f64 = rows
                .iter()
                .filter(|b| {
                    b["bar"] != "all"
                        && b["point"] == r["point"]
                        && b["seed"] == r["seed"]
                        && b["contact_type"] == r["contact_type"]
                })
                .map(|b| b[c].parse::<f64>().unwrap())
                .sum();
            let all: f64 = r[c].parse().unwrap();
            assert!((bars - all).abs() <= 1e-12 * all, "{r:?}: {c} of the bars {bars}");
        }
    }
    // the two parts sum to the work rate (summed per episode: 1e-9)
    for r in &rows {
        let part = |c: &str| r[c].parse::<f64>().unwrap();
        let w = part("normal_work_rate_W");
        let split = part("impact_work_rate_W") + part("sliding_work_rate_W");
        assert!((split - w).abs() <= 1e-9 * w, "{r:?}");
    }
    // segment rows have a pressure, edge and point rows none
    for r in &rows {
        let has = !r["rms_contact_pressure_N_per_m"].is_empty();
        assert_eq!(has, r["contact_type"] == "segment", "{r:?}");
    }

    // ensemble.csv: mean, sample std, standard error and n by hand
    let ens = read_csv(&out.join("ensemble.csv"));
    assert_eq!(ens.len(), expected_rows / 3);
    for e in &ens {
        let group: Vec<&BTreeMap<String, String>> = rows
            .iter()
            .filter(|r| {
                r["point"] == e["point"]
                    && r["support"] == e["support"]
                    && r["bar"] == e["bar"]
                    && r["contact_type"] == e["contact_type"]
            })
            .collect();
        assert_eq!(group.len(), 3);
        assert_eq!(e["n"], "3");
        assert_eq!(e["variant"], group[0]["variant"]);
        assert_eq!(e["supports[0].clearance_m"], group[0]["supports[0].clearance_m"]);
        for c in VALUES {
            if group[0][c].is_empty() {
                assert_eq!(e[&format!("{c}_mean")], "");
                continue;
            }
            let x: Vec<f64> = group.iter().map(|r| r[c].parse().unwrap()).collect();
            let mean = (x[0] + x[1] + x[2]) / 3.0;
            let std = (((x[0] - mean).powi(2) + (x[1] - mean).powi(2) + (x[2] - mean).powi(2)) / 2.0).sqrt();
            let stderr = std / 3f64.sqrt();
            let close = |name: &str, want: f64| {
                let got: f64 = e[&format!("{c}_{name}")].parse().unwrap();
                let tol = 1e-12 * want.abs().max(mean.abs()) + 1e-300;
                assert!(
                    (got - want).abs() <= tol,
                    "{} {} {c}_{name}: {got} vs {want}",
                    e["point"],
                    e["contact_type"]
                );
            };
            close("mean", mean);
            close("std", std);
            close("stderr", stderr);
        }
    }
    // the seeds give different forcing, so the spread is not zero
    let e = ens
        .iter()
        .find(|e| e["point"] == "p0000" && e["bar"] == "all" && e["contact_type"] == "total")
        .unwrap();
    assert!(e["d_rsi_m_std"].parse::<f64>().unwrap() > 0.0);
    assert_eq!(e["clearance_m_std"], "0.0");

    // no failures: a header only
    assert_eq!(
        std::fs::read_to_string(out.join("failures.csv")).unwrap(),
        "point,variant,seed,message\n"
    );
}

#[test]
fn tables_are_byte_identical_for_any_jobs_and_sharding() {
    let dir = scratch("identical");
    let study = write_study(&dir, &study_text("[1, 2]", 0.05));
    let (a, b, s1, s2, m) = (
        dir.join("a"),
        dir.join("b"),
        dir.join("s1"),
        dir.join("s2"),
        dir.join("merged"),
    );
    ok(&sweep(&study, &a, &["--jobs", "1"]));
    ok(&sweep(&study, &b, &["--jobs", "2"]));
    assert_eq!(
        counts(&ok(&sweep(&study, &s1, &["--shard", "1/2", "--jobs", "2"]))),
        (4, 0, 0)
    );
    assert_eq!(
        counts(&ok(&sweep(&study, &s2, &["--shard", "2/2", "--jobs", "1"]))),
        (4, 0, 0)
    );
    // a shard's tables hold what it ran: jobs 0, 2, 4, 6 = seed 1 of every point
    let rows = read_csv(&s1.join("results.csv"));
    assert!(rows.iter().all(|r| r["seed"] == "1"));
    assert!(!s1.join("points/p0000/seed-2").exists());
    // merging one shard alone is incomplete
    let o = fretsim(&["merge", dir.join("half").to_str().unwrap(), s1.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 missing of 8 jobs"));
    ok(&fretsim(&[
        "merge",
        m.to_str().unwrap(),
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
    ]));
    for t in ["results.csv", "ensemble.csv", "failures.csv", "study.json"] {
        let x = std::fs::read(a.join(t)).unwrap();
        assert_eq!(x, std::fs::read(b.join(t)).unwrap(), "{t}: --jobs 1 vs 2");
        assert_eq!(x, std::fs::read(m.join(t)).unwrap(), "{t}: one run vs merged shards");
    }
    assert!(m.join("points/p0003/seed-2/summary.json").is_file());
    // a merge into one of the shards works too
    ok(&fretsim(&[
        "merge",
        s1.to_str().unwrap(),
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
    ]));
    assert_eq!(
        std::fs::read(a.join("results.csv")).unwrap(),
        std::fs::read(s1.join("results.csv")).unwrap()
    );
    // shards of another study are refused
    let other = write_study(&dir.join("s1"), &study_text("[1, 3]", 0.05));
    let o3 = dir.join("other");
    ok(&sweep(&other, &o3, &["--shard", "1/2"]));
    let o = fretsim(&[
        "merge",
        dir.join("x").to_str().unwrap(),
        s2.to_str().unwrap(),
        o3.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another study"));
}

#[test]
fn resume_skips_finished_jobs_and_reruns_missing_or_changed_ones() {
    let dir = scratch("resume");
    let study = write_study(&dir, &study_text("[1, 2]", 0.05));
    let out = dir.join("out");
    assert_eq!(counts(&ok(&sweep(&study, &out, &[]))), (8, 0, 0));
    let tables = std::fs::read(out.join("results.csv")).unwrap();
    let kept = out.join("points/p0000/seed-1/summary.json");
    let mtime = std::fs::metadata(&kept).unwrap().modified().unwrap();

    assert_eq!(counts(&ok(&sweep(&study, &out, &["--resume"]))), (0, 8, 0));
    assert_eq!(std::fs::metadata(&kept).unwrap().modified().unwrap(), mtime);
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), tables);

    std::fs::remove_file(out.join("points/p0002/seed-2/summary.json")).unwrap();
    assert_eq!(counts(&ok(&sweep(&study, &out, &["--resume"]))), (1, 7, 0));
    assert!(out.join("points/p0002/seed-2/summary.json").is_file());
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), tables);

    // a changed case is not the finished one
    let changed = write_study(&dir, &study_text("[1, 2]", 0.06));
    assert_eq!(counts(&ok(&sweep(&changed, &out, &["--resume"]))), (8, 0, 0));
    // without --resume everything runs; --quiet prints nothing
    let o = sweep(&changed, &out, &["--quiet"]);
    assert_eq!(ok(&o), "");
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(counts(&ok(&sweep(&changed, &out, &[]))), (8, 0, 0));
}

#[test]
fn a_study_killed_with_sigkill_and_resumed_loses_no_finished_job() {
    let dir = scratch("kill");
    // 16 jobs of 2 s simulated on 12 modes per plane, one at a time
    // (about 0.2 s each): long enough to be killed in the middle
    let study = write_study(&dir, &study_text_modes("[1, 2, 3, 4]", 2.0, 12));
    let out = dir.join("out");
    let mut child = Command::new(exe())
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let finished = |out: &Path| -> Vec<PathBuf> {
        let mut v = Vec::new();
        for p in std::fs::read_dir(out.join("points")).into_iter().flatten().flatten() {
            for s in std::fs::read_dir(p.path()).into_iter().flatten().flatten() {
                let f = s.path().join("summary.json");
                if f.is_file() {
                    v.push(f);
                }
            }
        }
        v
    };
    let t0 = std::time::Instant::now();
    while finished(&out).len() < 2 && t0.elapsed().as_secs() < 300 {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = finished(&out);
    assert!(
        done.len() >= 2 && done.len() < 16,
        "killed after {} summaries",
        done.len()
    );
    // every summary under its final name is complete
    for f in &done {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        assert!(v["supports"][0]["d_rsi_m"].as_f64().unwrap() > 0.0);
    }
    let (ran, skipped, failed) = counts(&ok(&sweep(&study, &out, &["--resume", "--jobs", "2"])));
    assert_eq!((ran + skipped, skipped, failed), (16, done.len(), 0));
    // 4 seeds x (2 finite-width points x 3 rows + 2 single-point x 2), for
    // the support and its two bars
    assert_eq!(read_csv(&out.join("results.csv")).len(), 4 * 3 * (2 * 3 + 2 * 2));
}

#[test]
fn a_failing_job_is_recorded_and_the_others_go_on() {
    let dir = scratch("fail");
    let study = write_study(&dir, &study_text("[1, 2]", 0.05));
    let out = dir.join("out");
    // a file where point p0001 puts its results: its jobs cannot write
    std::fs::create_dir_all(out.join("points")).unwrap();
    std::fs::write(out.join("points/p0001"), "in the way").unwrap();
    let o = sweep(&study, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(counts(&String::from_utf8_lossy(&o.stdout)), (6, 0, 2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("2 of 8 jobs failed") && err.contains("failures.csv"),
        "{err}"
    );
    let f = read_csv(&out.join("failures.csv"));
    assert_eq!(f.len(), 2);
    assert_eq!((f[0]["point"].as_str(), f[0]["seed"].as_str()), ("p0001", "1"));
    assert_eq!(
        (f[1]["point"].as_str(), f[1]["seed"].as_str(), f[1]["variant"].as_str()),
        ("p0001", "2", "w15")
    );
    assert!(f[0]["message"].contains("cannot create"), "{}", f[0]["message"]);
    // the tables hold the six jobs that ran
    let rows = read_csv(&out.join("results.csv"));
    assert!(rows.iter().all(|r| r["point"] != "p0001"));
    assert_eq!(rows.len(), 3 * (2 * 3 + 4 * 2));
}

#[test]
fn bad_studies_exit_2_naming_the_field_before_anything_runs() {
    let dir = scratch("bad");
    let good = study_text("[1]", 0.05);
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "bad key path",
            good.replace("key = \"supports[0].clearance_m\"", "key = \"supports[1].clearance_m\""),
            &["axes[0].key", "index 1 is out of range"],
        ),
        (
            "missing table",
            good.replace(
                "key = \"supports[0].clearance_m\"",
                "key = \"solver.extra.clearance_m\"",
            ),
            &["axes[0].key", "no `solver.extra`"],
        ),
        (
            "empty axis",
            good.replace("values = [1.0e-6, 3.0e-6]", "values = []"),
            &["axes[0].values", "empty axis"],
        ),
        (
            "wrong type",
            good.replace("values = [1.0e-6, 3.0e-6]", "values = [1.0e-6, \"tight\"]"),
            &["axes[0].values[1]", "a string where the base case has a float"],
        ),
        (
            "values and lin_space",
            good.replace(
                "values = [1.0e-6, 3.0e-6]",
                "values = [1.0e-6]\nlin_space = [1e-6, 3e-6, 3]",
            ),
            &["axes[0]", "exactly one of values, lin_space, log_space"],
        ),
        (
            "failing point",
            good.replace("values = [1.0e-6, 3.0e-6]", "values = [1.0e-6, -3.0e-6]"),
            &[
                "point p0001",
                "invalid supports[0].clearance_m = -0.000003: must be >= 0",
            ],
        ),
        (
            "bad unset",
            good.replace("unset = [\"supports[0].width_m\"", "unset = [\"supports[0].height_m\""),
            &["variants[1].unset[0]", "no `supports[0].height_m` to remove"],
        ),
    ];
    for (what, text, parts) in cases {
        assert_ne!(text, good, "{what}: the edit did not apply");
        let study = write_study(&dir, &text);
        let out = dir.join("out");
        let o = sweep(&study, &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        for p in parts {
            assert!(err.contains(p), "{what}: `{p}` not in {err}");
        }
        assert!(!out.exists(), "{what}: the sweep started");
    }
    let study = write_study(&dir, &good);
    for shard in ["0/2", "3/2", "1"] {
        let o = sweep(&study, &dir.join("out"), &["--shard", shard]);
        assert_eq!(o.status.code(), Some(2), "--shard {shard}");
    }
}

/// `--memory-limit-gb` is the whole command's: each of the `--jobs` runs at
/// a time gets its share. With a limit of 1.5 times the largest estimate
/// of the study's runs, two at a time (0.75 each) refuse that run before
/// it allocates anything, and one at a time runs it.
#[test]
fn the_memory_limit_is_shared_by_the_jobs_at_a_time() {
    let dir = scratch("memory");
    let study = write_study(&dir, &study_text("[1]", 0.05));
    let full = dir.join("full");
    ok(&sweep(&study, &full, &["--quiet", "--no-plot", "--jobs", "1"]));
    let estimates: Vec<(String, f64)> = ["p0000", "p0001", "p0002", "p0003"]
        .iter()
        .map(|p| {
            let s = summary(&full, p, "1");
            (p.to_string(), s["solver"]["memory_estimate_bytes"].as_f64().unwrap())
        })
        .collect();
    let largest = estimates.iter().map(|e| e.1).fold(0.0, f64::max);
    assert!(largest > 1e5, "{estimates:?}");
    let limit_gb = format!("{:e}", 1.5 * largest / 1e9);

    let two = dir.join("two");
    let o = sweep(
        &study,
        &two,
        &["--quiet", "--no-plot", "--jobs", "2", "--memory-limit-gb", &limit_gb],
    );
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let failed = read_csv(&two.join("failures.csv"));
    let refused: Vec<&str> = estimates
        .iter()
        .filter(|e| e.1 > 0.75 * largest)
        .map(|e| e.0.as_str())
        .collect();
    assert_eq!(
        failed.iter().map(|f| f["point"].as_str()).collect::<Vec<_>>(),
        refused,
        "{failed:?}"
    );
    for f in &failed {
        assert!(f["message"].contains("above the limit of"), "{}", f["message"]);
    }

    let one = dir.join("one");
    ok(&sweep(
        &study,
        &one,
        &["--quiet", "--no-plot", "--jobs", "1", "--memory-limit-gb", &limit_gb],
    ));
    assert_eq!(read_csv(&one.join("failures.csv")).len(), 0);
}
