//! `d_rsi` as HWD05 define it, the r.m.s. resultant displacement at the
//! support of the linear support-inactive tube with the mean included,
//! `sqrt(mean(u_y^2 + u_z^2))`, against independent results; clearances
//! given in units of `d_rsi`; the band of the `psd_peak_hz` search.

use fretsim_core::canonical::{self, HWD05_CANTILEVER_SUPPORT_NODE as NODE};
use fretsim_core::case::{Case, ContactModel, ForceHistory, ForcingSource};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationError, SimulationResult};

/// The HWD05 cantilever with point supports at nodes 15, 29 and 30 (the
/// tip), clearances far out of reach, 12 modes per plane.
fn cantilever_with_probes(duration_s: f64, seed: u64) -> Case {
    let supports = [15, NODE, 30]
        .iter()
        .map(|&n| {
            let mut s = canonical::support(n, canonical::flat_bar_pair(1.0), ContactModel::Point);
            s.name = format!("node{n}");
            s
        })
        .collect();
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), supports, 12, duration_s, seed);
    case.solver.transient_s = 0.1 * duration_s;
    case
}

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn d_rsi_of_a_static_load_is_the_static_deflection() {
    // static drag only: the tube rests in its static deflection, so d_rsi
    // (mean included) is |deflection| at the support and its fluctuating
    // part is zero; the reference is the beam's closed form (the
    // 30-element Hermite mesh is exact at the nodes for a uniform load, so
    // the difference is the truncation to 12 modes per plane)
    let q = canonical::hwd05_static_drag_n_per_m();
    let mut case = cantilever_with_probes(0.2, 1);
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: q,
        max_frequency_hz: None,
    };
    let l = case.tube.length_m();
    let ei = case.tube.youngs_modulus_pa * case.tube.section.second_moment_m4;
    let r = run(&case);
    for (s, sup) in r.supports.iter().zip(&case.supports) {
        let x = case.tube.node_x_m[sup.node];
        let w = canonical::cantilever_deflection(q, x, l, ei);
        let e = rel(s.d_rsi_m, w);
        eprintln!(
            "{}: x = {x:.4} m, d_rsi {:.6e} m, closed form {w:.6e} m ({e:.1e}), fluctuating {:.1e} m",
            s.name, s.d_rsi_m, s.d_rsi_fluctuating_m
        );
        // measured 4e-8 to 3.1e-7 (modal truncation)
        assert!(e < 1e-6, "{}: d_rsi {:e} vs static deflection {w:e}", s.name, s.d_rsi_m);
        assert!(
            s.d_rsi_fluctuating_m < 1e-9 * w,
            "{}: fluctuating {:e}",
            s.name,
            s.d_rsi_fluctuating_m
        );
        assert_eq!(s.clearance_over_d_rsi, s.clearance_m / s.d_rsi_m);
    }
    // the tip, q L^4 / (8 E I)
    let tip = q * l.powi(4) / (8.0 * ei);
    assert!(
        rel(r.supports[2].d_rsi_m, tip) < 1e-6,
        "tip {:e} vs {tip:e}",
        r.supports[2].d_rsi_m
    );
    // the linear run's statistics: the mean is the deflection, along +z
    let lin = &r.linear_support_inactive;
    assert_eq!(lin.rms_displacement_m[1].resultant, r.supports[1].d_rsi_m);
    assert_eq!(lin.std_displacement_m[1].resultant, r.supports[1].d_rsi_fluctuating_m);
    assert!(rel(lin.mean_displacement_m[1].z, r.supports[1].d_rsi_m) < 1e-12);
    assert_eq!(lin.mean_displacement_m[1].y, 0.0);
}

#[test]
fn d_rsi_of_a_constant_lift_and_drag_history_is_the_resultant_deflection() {
    // a measured history of constant lift a and drag b per unit length:
    // the resultant deflection is sqrt(a^2 + b^2) / q times that under q
    let (a, b) = (0.3, -0.4);
    let mut case = cantilever_with_probes(0.2, 1);
    case.excitation.source = ForcingSource::History(ForceHistory {
        time_s: vec![0.0, 1.0],
        fy_n_per_m: vec![a, a],
        fz_n_per_m: vec![b, b],
    });
    let l = case.tube.length_m();
    let ei = case.tube.youngs_modulus_pa * case.tube.section.second_moment_m4;
    let r = run(&case);
    for (i, s) in r.supports.iter().enumerate() {
        let w1 = canonical::cantilever_deflection(1.0, case.tube.node_x_m[case.supports[i].node], l, ei);
        let lin = &r.linear_support_inactive;
        let (rms, mean) = (lin.rms_displacement_m[i], lin.mean_displacement_m[i]);
        eprintln!(
            "{}: rms y {:.6e} z {:.6e} resultant {:.6e} m; closed form {:.6e} {:.6e} {:.6e} m",
            s.name,
            rms.y,
            rms.z,
            rms.resultant,
            a.abs() * w1,
            b.abs() * w1,
            (a * a + b * b).sqrt() * w1
        );
        // the modal truncation of the static load test, 1e-6
        assert!(rel(rms.y, a.abs() * w1) < 1e-6 && rel(rms.z, b.abs() * w1) < 1e-6);
        assert!(
            rel(mean.y, a * w1) < 1e-6 && rel(mean.z, b * w1) < 1e-6,
            "signs of the mean"
        );
        assert!(rel(s.d_rsi_m, (a * a + b * b).sqrt() * w1) < 1e-6);
    }
}

#[test]
fn d_rsi_with_static_drag_adds_the_static_deflection_to_the_turbulent_response() {
    // the paper's set-up: turbulence in lift and drag plus the static drag
    // of Cd = 1. The tube is linear, so the response is that to the
    // turbulence alone plus the static deflection, u = u_t + u_s (the same
    // seed gives the same turbulence records); hence, per direction,
    // mean(u^2) = mean(u_t^2) + 2 u_s mean(u_t) + u_s^2, from three
    // separate runs, and the fluctuating part is that of u_t alone
    let q = canonical::hwd05_static_drag_n_per_m();
    let with_drag = |static_drag: f64, turbulence: bool| {
        let mut case = cantilever_with_probes(2.0, 7);
        if let ForcingSource::Turbulence {
            lift,
            drag,
            static_drag_n_per_m,
            ..
        } = &mut case.excitation.source
        {
            *static_drag_n_per_m = static_drag;
            if !turbulence {
                *lift = None;
                *drag = None;
            }
        }
        let prep = simulation::prepare(&case).unwrap();
        let forcing = simulation::forcing_records(&case, &prep).unwrap();
        simulation::linear_run(&case, &prep, &forcing)
    };
    let all = with_drag(q, true);
    let turbulence = with_drag(0.0, true);
    let stat = with_drag(q, false);
    for i in 0..3 {
        let (ra, ma, sa) = (
            all.rms_displacement_m[i],
            all.mean_displacement_m[i],
            all.std_displacement_m[i],
        );
        let (rt, mt, st) = (
            turbulence.rms_displacement_m[i],
            turbulence.mean_displacement_m[i],
            turbulence.std_displacement_m[i],
        );
        let us = stat.mean_displacement_m[i];
        let msq_y = rt.y * rt.y + 2.0 * us.y * mt.y + us.y * us.y;
        let msq_z = rt.z * rt.z + 2.0 * us.z * mt.z + us.z * us.z;
        let expected = (msq_y + msq_z).sqrt();
        let e = rel(ra.resultant, expected);
        // the definitions: rms^2 = mean^2 + std^2
        let pythagoras = rel(ra.resultant.powi(2), ma.y * ma.y + ma.z * ma.z + sa.resultant.powi(2));
        let e_std = rel(sa.resultant, st.resultant);
        eprintln!(
            "support {i}: d_rsi {:.6e} m (superposition {expected:.6e} m, {e:.1e}); fluctuating {:.6e} m (turbulence alone {:.6e} m, {e_std:.1e}); mean {:.4e} m; d_rsi / fluctuating {:.2}; |d^2 - mean^2 - std^2| / d^2 = {pythagoras:.1e}",
            ra.resultant,
            sa.resultant,
            st.resultant,
            ma.z,
            ra.resultant / sa.resultant
        );
        // round-off: measured below 1e-14, 2.5e-14 and 2e-14
        assert!(
            e < 1e-12,
            "support {i}: d_rsi {:e} vs superposition {expected:e}",
            ra.resultant
        );
        assert!(
            e_std < 1e-12,
            "support {i}: fluctuating {:e} vs {:e}",
            sa.resultant,
            st.resultant
        );
        assert!(pythagoras < 1e-12, "support {i}: {pythagoras:e}");
        // the static deflection dominates, as in the paper's set-up
        assert!(ra.resultant > 5.0 * sa.resultant);
    }
}

/// The paper's rhomboid lattice (normals at 30, 150, 210, 330 degrees) at
/// the cantilever's support node, point model, the static drag of Cd = 1;
/// the two upstream bars' clearances in units of d_rsi, the two downstream
/// ones in metres.
fn lattice_case(ratio: f64) -> Case {
    let sup = canonical::support(NODE, canonical::rhomboid_lattice(5e-5), ContactModel::Point);
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, 1.0, 3);
    case.solver.transient_s = 0.2;
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = canonical::hwd05_static_drag_n_per_m();
    }
    case.supports[0].clearance_over_d_rsi = vec![Some(ratio), Some(ratio), None, None];
    case
}

#[test]
fn clearance_over_d_rsi_resolves_to_ratio_times_d_rsi_and_runs_as_the_metres() {
    let ratio = 0.2;
    let given = lattice_case(ratio);
    let mut resolved = given.clone();
    let d = simulation::resolve_clearances(&mut resolved).unwrap().unwrap();
    let c = resolved.supports[0].geometry.clearance_m();
    eprintln!("d_rsi {:.6e} m: clearances {c:?} m", d[0]);
    assert_eq!(c, vec![ratio * d[0], ratio * d[0], 5e-5, 5e-5]);
    // the metres alone: the same case without the ratios
    let mut metres = resolved.clone();
    metres.supports[0].clearance_over_d_rsi.clear();
    assert!(
        simulation::resolve_clearances(&mut metres).unwrap().is_none(),
        "nothing to resolve"
    );
    let a = run(&given);
    let b = run(&metres);
    let two = simulation::run(
        &given,
        RunOptions {
            threads: 2,
            ..Default::default()
        },
        &mut NoObserver,
    )
    .unwrap();
    let (sa, sb) = (&a.supports[0], &b.supports[0]);
    eprintln!(
        "ratio {ratio}: d_rsi {:.6e} m, clearance {:.6e} m, C/d_rsi {}, F_rms {:.6e} N, contact ratio {:.4}; metres: F_rms {:.6e} N",
        sa.d_rsi_m, sa.clearance_m, sa.clearance_over_d_rsi, sa.total.rms_impact_force_n, sa.total.contact_ratio,
        sb.total.rms_impact_force_n
    );
    assert_eq!(sa.d_rsi_m, d[0], "the run resolves with the d_rsi it reports");
    assert_eq!(sa.clearance_m, ratio * sa.d_rsi_m);
    assert!(rel(sa.clearance_over_d_rsi, ratio) < 1e-15);
    assert!(sa.total.contact_ratio > 0.0, "the tube rests on the downstream bars");
    assert_eq!(sa.total, sb.total, "ratio and metres give different results");
    assert_eq!(sa.by_type, sb.by_type);
    assert_eq!(sa.d_rsi_m, sb.d_rsi_m);
    assert_eq!(two.supports[0].total, sa.total, "threads change the numbers");
    assert_eq!(a.energy.input_power_w, b.energy.input_power_w);
}

#[test]
fn clearance_over_d_rsi_needs_a_moving_support_and_one_ratio_per_clearance() {
    // a support on the clamped node never moves: d_rsi = 0
    let mut case = lattice_case(0.2);
    case.supports[0].node = 0;
    case.solver.duration_s = 0.05;
    match simulation::resolve_clearances(&mut case) {
        Err(e @ SimulationError::Setting { .. }) => {
            let m = e.to_string();
            assert!(
                m.starts_with("supports[0].clearance_over_d_rsi: d_rsi of support \"support\" is 0 m"),
                "{m}"
            );
        }
        other => panic!("{other:?}"),
    }
    let mut case = lattice_case(0.2);
    case.supports[0].clearance_over_d_rsi.pop();
    let e = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap_err();
    assert_eq!(
        e.to_string(),
        "supports[0].clearance_over_d_rsi: 3 entries for the 4 clearance(s) of support \"support\": give one per clearance (None where it is in metres) or none"
    );
}

#[test]
fn psd_peak_is_taken_within_the_flexural_band_or_the_given_one() {
    // lift turbulence, no contact (clearances far out of reach), 6 modes
    // per plane: the support displacement PSD peaks at the first mode,
    // 27.8 Hz; within [100, 400] Hz at the second, 174.3 Hz
    let mut case = canonical::turbulence_case(
        canonical::hwd05_cantilever(),
        vec![canonical::support(
            NODE,
            canonical::flat_bar_pair(1.0),
            ContactModel::Point,
        )],
        6,
        6.0,
        5,
    );
    case.solver.transient_s = 1.0;
    let (basis, _) = simulation::modes_of(&case, None).unwrap();
    let f = &basis.frequencies_hz;
    let (lo, hi) = (
        f.iter().copied().fold(f64::INFINITY, f64::min),
        f.iter().copied().fold(0.0, f64::max),
    );
    let r = run(&case);
    let s = &r.supports[0];
    let df = r.psd.frequency_hz[1];
    let peak = s.psd_peak_hz.unwrap();
    eprintln!(
        "default band {:?} Hz (modes {lo:.3} to {hi:.3} Hz): peak {peak:.3} Hz (PSD step {df:.3} Hz)",
        s.psd_peak_band_hz
    );
    assert_eq!(s.psd_peak_band_hz, [lo, hi]);
    assert!((peak - 27.8).abs() <= 2.0 * df, "default band peak {peak} Hz");
    case.solver.psd_peak_band_hz = Some((100.0, 400.0));
    let r = run(&case);
    let s = &r.supports[0];
    let peak = s.psd_peak_hz.unwrap();
    eprintln!("band [100, 400] Hz: peak {peak:.3} Hz");
    assert_eq!(s.psd_peak_band_hz, [100.0, 400.0]);
    assert!((peak - 174.3).abs() <= 2.0 * df, "band peak {peak} Hz");
    // a band beyond the PSD: no peak, and a warning says why
    case.solver.psd_peak_band_hz = Some((1.0e5, 2.0e5));
    let r = run(&case);
    assert_eq!(r.supports[0].psd_peak_hz, None);
    assert!(
        r.warnings.iter().any(|w| w.contains("psd_peak_hz band")),
        "{:?}",
        r.warnings
    );
    case.solver.psd_peak_band_hz = Some((400.0, 100.0));
    match simulation::prepare(&case) {
        Err(e) => assert_eq!(
            e.to_string(),
            "solver.psd_peak_band_hz: [400, 100] must be [f_lo, f_hi] with 0 <= f_lo < f_hi, finite"
        ),
        Ok(_) => panic!("reversed band accepted"),
    }
    // an empty band (f_lo = f_hi) has no peak to find: refused too
    case.solver.psd_peak_band_hz = Some((100.0, 100.0));
    assert!(simulation::prepare(&case).is_err(), "empty band accepted");
}
