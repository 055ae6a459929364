//! What the mutation run of the rest of `simulation/` (the linear
//! support-inactive run, the forcing records, the initial state, the
//! defaults of `prepare` and the nonlinear run's loop) left open, against
//! closed forms on the HWD05 cantilever:
//!
//! - the statistics of both runs over exactly the steps after the
//!   transient, against the exact discrete response of the trapezoidal
//!   rule to a drag applied at rest (undamped, every mode a rotation of
//!   angle `2 atan(omega dt / 2)` per step);
//! - the linear run's input and modal-damping powers for a measured
//!   history, against the closed-form response from rest;
//! - the default impact limit (half the period of the lowest flexural
//!   mode, or of the lowest non-zero mode) and PSD peak band (the flexural
//!   modes, rigid-body ones left out, the upper end at least 5 times the
//!   lower) against Euler-Bernoulli and rod frequencies;
//! - the static start of a tube with a rigid-body mode;
//! - W_tur of Eq. (30) counting the modes below the synthesis cut-off
//!   only, with the cantilever's joint acceptances `2 sigma_n / beta_n L`;
//! - F_tur of a measured history, its means removed;
//! - the observer's outputs at the stride and progress fractions, the PSD
//!   grid of docs/outputs.md, and a finite relative residual with no
//!   input;
//! - the stored energy of a tube settling onto a bar against its static
//!   equilibrium's potential energy (the contact spring counted once).

mod common;

use common::beam::CANTILEVER;
use common::forced_from_rest;
use fretsim_core::canonical;
use fretsim_core::case::{
    Case, ContactModel, Damping, EdgeContact, FlexuralCount, ForceHistory, ForcingSource, Friction, InitialState,
    Spectrum, Support,
};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult, StepView};
use fretsim_core::tube::{dof_index, Dof, NodeConstraint, Section};
use std::f64::consts::PI;

const NODE: usize = canonical::HWD05_CANTILEVER_SUPPORT_NODE;

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap_or_else(|e| panic!("{e}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn ei() -> f64 {
    canonical::HWD05_E_PA * Section::circular_tube(canonical::HWD05_OD_M, canonical::HWD05_WALL_M).second_moment_m4
}

/// Euler-Bernoulli frequency (Hz) of the HWD05 tube for `beta_l`.
fn beam_hz(beta_l: f64) -> f64 {
    let l = canonical::hwd05_cantilever().length_m();
    beta_l * beta_l / (2.0 * PI * l * l) * (ei() / canonical::HWD05_MASS_KG_PER_M).sqrt()
}

/// A point support at `node` whose bars (normals +-y, 1 m away) the tube
/// never reaches.
fn far(node: usize) -> Support {
    let mut s = canonical::support(node, canonical::flat_bar_pair(1.0), ContactModel::Point);
    s.name = format!("node{node}");
    s
}

/// The cantilever, 4 modes per plane, undamped, at rest and undeflected
/// at t = 0, when the static drag `q` of the paper (Cd = 1) is applied,
/// `duration_s` in steps of 0.1 ms, the last fifth analysed; two supports
/// out of reach: a finite-width one at node 15 (w = 15 mm, over nodes 14
/// to 16, its principal contact node the second of three) and a point one
/// at node 29.
fn drag_from_rest(duration_s: f64) -> Case {
    let mut wide = far(15);
    wide.model = ContactModel::FiniteWidth {
        width_m: 0.015,
        gap_stiffness_n_per_m2: 2e8,
        edge_contact: EdgeContact::Distributed,
    };
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![wide, far(NODE)], 4, duration_s, 1);
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: canonical::hwd05_static_drag_n_per_m(),
        max_frequency_hz: None,
    };
    case.damping = Damping::Uniform(0.0);
    case.solver.dt_s = Some(1e-4);
    case.solver.transient_s = 0.8 * duration_s;
    case.solver.initial_state = InitialState::Rest;
    case
}

/// Mean, r.m.s. (mean included) and standard deviation of `u` over the
/// steps `k0 + 1 ..= k1`.
fn stats(u: impl Fn(usize) -> f64, k0: usize, k1: usize) -> (f64, f64, f64) {
    let n = (k1 - k0) as f64;
    let v: Vec<f64> = (k0 + 1..=k1).map(u).collect();
    let mean = v.iter().sum::<f64>() / n;
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    (mean, rms, std)
}

/// The statistics of the linear support-inactive run and of the nonlinear
/// run (its supports out of reach) are those of the steps after the
/// transient, no more, no fewer. From rest, an undamped mode under the
/// constant modal force `g q` moves by the trapezoidal rule's rotation of
/// angle `theta = 2 atan(omega dt / 2)` per step about its static
/// deflection: `q_k = (g q / omega^2) (1 - cos(k theta))` exactly (the
/// deviation from the static point starts at rest, so its recursion
/// `x_{k+1} = 2 cos(theta) x_k - x_{k-1}` is even in k). Summed over the
/// modes at each support's drag DOF, at steps 81 to 100: 20 samples, so a
/// sample more moves the mean by 0.8 % (the first mode rising); the lift
/// stays zero. Tolerance 1e-9 (round-off of 100 steps, measured 6e-15).
/// The same through the linear run alone, the run on one thread (the
/// integrator's companion), on two (the linear run beside it) and, for a
/// measured history of the same constant drag, the linear run that tracks
/// its energy (no fluctuating force: input and modal damping 0).
#[test]
fn the_analysed_statistics_are_those_of_the_steps_after_the_transient() {
    let case = drag_from_rest(0.01);
    let q = canonical::hwd05_static_drag_n_per_m();
    let prep = simulation::prepare(&case).unwrap();
    let dt = case.solver.dt_s.unwrap();
    // the record: 0.01 s of 0.1 ms steps, the transient 8 ms of them
    let (k0, k1) = (80, 100);
    assert_eq!((prep.first_analysed_step, prep.n_steps), (k0, k1));
    let exact: Vec<(f64, f64, f64)> = case
        .supports
        .iter()
        .map(|s| {
            let d = dof_index(s.node, Dof::Uz);
            let u = |k: usize| {
                (0..prep.basis.n_modes())
                    .map(|i| {
                        let w = prep.basis.omega_rad_per_s[i];
                        let theta = 2.0 * (0.5 * w * dt).atan();
                        prep.basis.shapes[(d, i)] * prep.g_drag[i] * q / (w * w) * (1.0 - (k as f64 * theta).cos())
                    })
                    .sum::<f64>()
            };
            // a sample more moves the mean by 0.8 %, ten million times
            // the tolerance
            let (m, _, _) = stats(u, k0, k1);
            let (m_more, _, _) = stats(u, k0 - 1, k1);
            assert!(rel(m_more, m) > 1e-3, "{m_more} vs {m}");
            stats(u, k0, k1)
        })
        .collect();
    let check = |what: &str, i: usize, mean: f64, rms: f64, std: f64| {
        let (m, r, s) = exact[i];
        eprintln!(
            "{what}, support {i}: mean {mean:.9e} m ({m:.9e}), r.m.s. {rms:.9e} m ({r:.9e}), std {std:.9e} m ({s:.9e}); errors {:.1e} {:.1e} {:.1e}",
            rel(mean, m),
            rel(rms, r),
            rel(std, s)
        );
        assert!(rel(mean, m) < 1e-9, "{what}, support {i}: mean {mean:e} vs {m:e}");
        assert!(rel(rms, r) < 1e-9, "{what}, support {i}: r.m.s. {rms:e} vs {r:e}");
        assert!(rel(std, s) < 1e-9, "{what}, support {i}: std {std:e} vs {s:e}");
    };
    let check_linear = |what: &str, lin: &simulation::LinearRun| {
        for i in 0..2 {
            let (r, s, m) = (
                lin.rms_displacement_m[i],
                lin.std_displacement_m[i],
                lin.mean_displacement_m[i],
            );
            check(what, i, m.z, r.z, s.z);
            assert_eq!((m.y, r.y, s.y), (0.0, 0.0, 0.0), "{what}: no lift");
            assert_eq!((r.resultant, s.resultant), (r.z, s.z));
        }
    };
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    check_linear("linear run", &simulation::linear_run(&case, &prep, &forcing));
    let r = run(&case);
    check_linear("companion", &r.linear_support_inactive);
    for (i, s) in r.supports.iter().enumerate() {
        assert_eq!(s.total.contact_ratio, 0.0);
        check(
            "nonlinear run",
            i,
            s.mean_displacement_m.z,
            s.rms_displacement_m.z,
            s.std_displacement_m.z,
        );
        assert_eq!(s.d_rsi_m, r.linear_support_inactive.rms_displacement_m[i].resultant);
    }
    let two = simulation::run(
        &case,
        RunOptions {
            threads: 2,
            ..Default::default()
        },
        &mut NoObserver,
    )
    .unwrap();
    check_linear("two threads", &two.linear_support_inactive);
    let mut history = case.clone();
    history.excitation.source = ForcingSource::History(ForceHistory {
        time_s: vec![0.0, 1.0],
        fy_n_per_m: vec![0.0, 0.0],
        fz_n_per_m: vec![q, q],
    });
    let h = run(&history);
    let lin = &h.linear_support_inactive;
    check_linear("history", lin);
    assert_eq!(lin.input_power_w, Some(0.0));
    assert_eq!(lin.dissipated_power_w, Some(0.0));
}

/// For a measured history the linear run tracks its energy (W_tur is its
/// input power): its input and modal-damping powers over the analysed
/// record against the closed-form response of each mode from rest to the
/// lift `a sin(2 pi 10 t)` (3 % damping, the tube undeflected at rest at
/// t = 0, a support out of reach): the input `f(t) sum_i g_i q_i'(t)` and
/// the damping `sum_i 2 zeta omega_i q_i'(t)^2`, integrated by Simpson's
/// rule on 10 panels per step over the 0.4 s analysed. At 1000 steps per
/// lift period the trapezoidal rule's phase error per period is
/// `(w dt)^2 / 12`, 3e-5 at the first mode (27.8 Hz), and the higher
/// modes carry little: tolerance 1e-3 (measured 8e-5 and 8e-6). The
/// start's free vibration still decays over the record (the damping takes
/// 5 % more than the input), so the two are not one number.
#[test]
fn the_linear_runs_input_and_damping_powers_are_those_of_the_closed_form() {
    let (a, w) = (0.2, 2.0 * PI * 10.0);
    let dt = 1e-4;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![far(NODE)], 4, 0.5, 1);
    // whole lift periods: the history's mean (the static load) is 0
    let time_s: Vec<f64> = (0..=5000).map(|k| k as f64 * dt).collect();
    case.excitation.source = ForcingSource::History(ForceHistory {
        fy_n_per_m: time_s.iter().map(|&t| a * (w * t).sin()).collect(),
        fz_n_per_m: vec![0.0; time_s.len()],
        time_s,
    });
    case.damping = Damping::Uniform(0.03);
    case.solver.dt_s = Some(dt);
    case.solver.transient_s = 0.1;
    case.solver.initial_state = InitialState::Rest;
    let prep = simulation::prepare(&case).unwrap();
    let modes: Vec<_> = (0..prep.basis.n_modes())
        .map(|i| {
            let (om, z, g) = (prep.basis.omega_rad_per_s[i], prep.zeta[i], prep.g_lift[i]);
            (om, z, g, forced_from_rest(om, z, g * a, w))
        })
        .collect();
    let input = |t: f64| a * (w * t).sin() * modes.iter().map(|(_, _, g, q)| g * q(t).1).sum::<f64>();
    let damping = |t: f64| {
        modes
            .iter()
            .map(|(om, z, _, q)| 2.0 * z * om * q(t).1.powi(2))
            .sum::<f64>()
    };
    let (k0, k1) = (prep.first_analysed_step, prep.n_steps);
    let h = dt / 10.0;
    let (mut w_in, mut w_damp) = (0.0, 0.0);
    for j in 0..(k1 - k0) * 10 {
        let t = k0 as f64 * dt + j as f64 * h;
        w_in += h / 6.0 * (input(t) + 4.0 * input(t + 0.5 * h) + input(t + h));
        w_damp += h / 6.0 * (damping(t) + 4.0 * damping(t + 0.5 * h) + damping(t + h));
    }
    let t_an = (k1 - k0) as f64 * dt;
    let (p_in, p_damp) = (w_in / t_an, w_damp / t_an);
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    let lin = simulation::linear_run(&case, &prep, &forcing);
    let (got_in, got_damp) = (lin.input_power_w.unwrap(), lin.dissipated_power_w.unwrap());
    eprintln!(
        "input {got_in:.7e} W (closed form {p_in:.7e} W, {:.1e}), modal damping {got_damp:.7e} W (closed form {p_damp:.7e} W, {:.1e})",
        rel(got_in, p_in),
        rel(got_damp, p_damp)
    );
    assert!(
        rel(p_in, p_damp) > 0.03,
        "the record is not stationary: {p_in} vs {p_damp}"
    );
    assert!(rel(got_in, p_in) < 1e-3, "input {got_in:e} vs {p_in:e}");
    assert!(rel(got_damp, p_damp) < 1e-3, "modal damping {got_damp:e} vs {p_damp:e}");
}

/// The cantilever's defaults: the impact limit is half the period of the
/// first flexural mode, `1 / (2 f_1)`, and the PSD peak band with one mode
/// per plane is `[f_1, 5 f_1]`, a torsion mode (890 Hz, six times `5 f_1`)
/// left out; `f_1` from the Euler-Bernoulli cantilever (`beta L =
/// 1.8751`; the 30 Hermite elements are within 1e-8 of it at the first
/// mode, tolerance 1e-6); the same limit when the torsion mode is the
/// lowest mode of all. A pinned-free tube's band starts at its first
/// elastic mode (`tan beta L = tanh beta L`, 3.9266), not at its rigid
/// rotation (0 Hz), and its impact limit is half that mode's period.
#[test]
fn the_default_impact_limit_and_psd_band_follow_the_flexural_modes() {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 1, 0.1, 1);
    case.modes.torsion = 1;
    case.solver.dt_s = Some(1e-4);
    let prep = simulation::prepare(&case).unwrap();
    let f1 = beam_hz(CANTILEVER[0]);
    let (lo, hi) = prep.psd_peak_band_hz;
    eprintln!(
        "cantilever: f_1 {f1:.6} Hz; band [{lo:.6}, {hi:.6}] Hz; impact limit {:.6e} s; modes {:?} Hz",
        prep.impact_max_duration_s, prep.basis.frequencies_hz
    );
    let torsion = prep.basis.frequencies_hz.iter().copied().fold(0.0, f64::max);
    assert!(torsion > 5.0 * 5.0 * f1, "the torsion mode {torsion} Hz");
    assert!(rel(lo, f1) < 1e-6 && rel(hi, 5.0 * f1) < 1e-6, "band [{lo}, {hi}]");
    assert!(rel(prep.impact_max_duration_s, 0.5 / f1) < 1e-6);
    // a torsional inertia 1e4 times the tube's (a heavy attachment) puts
    // the torsion mode below the first flexural one, at `sqrt(G J / I_t) /
    // (4 L)` (linear elements: `(pi / 60)^2 / 24 = 1e-4` high, tolerance
    // 1e-3): the limit still follows the flexural mode
    let t = &mut case.tube;
    t.torsional_inertia_kg_m *= 1e4;
    let g = t.youngs_modulus_pa / (2.0 * (1.0 + t.poisson_ratio));
    let f_t = (g * t.section.torsion_constant_m4 / t.torsional_inertia_kg_m).sqrt() / (4.0 * t.length_m());
    let prep = simulation::prepare(&case).unwrap();
    let lowest = prep.basis.frequencies_hz.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "heavy torsion: {f_t:.4} Hz (lowest mode {lowest:.4} Hz); impact limit {:.6e} s",
        prep.impact_max_duration_s
    );
    assert!(rel(lowest, f_t) < 1e-3 && f_t < 0.5 * f1, "torsion {lowest} Hz");
    assert!(rel(prep.impact_max_duration_s, 0.5 / f1) < 1e-6);

    // pinned at the root (displacements and torsion held, slopes free)
    let mut pinned = canonical::hwd05_cantilever();
    pinned.constraints[0] = NodeConstraint::PINNED;
    let mut case = canonical::turbulence_case(pinned, vec![], 3, 0.1, 1);
    case.solver.dt_s = Some(1e-4);
    let prep = simulation::prepare(&case).unwrap();
    assert_eq!(prep.basis.frequencies_hz.iter().filter(|&&f| f == 0.0).count(), 2);
    let fe = beam_hz(3.926_602_312_047_919);
    let (lo, hi) = prep.psd_peak_band_hz;
    eprintln!(
        "pinned-free: first elastic {fe:.6} Hz; band [{lo:.6}, {hi:.6}] Hz; impact limit {:.6e} s",
        prep.impact_max_duration_s
    );
    // its third mode (beta L 7.0686) is 3.2 times the first elastic one
    assert!(rel(lo, fe) < 1e-6 && rel(hi, 5.0 * fe) < 1e-6, "band [{lo}, {hi}]");
    assert!(rel(prep.impact_max_duration_s, 0.5 / fe) < 1e-6);
}

/// The HWD05 tube held at its root in every DOF but the axial one is free
/// axially: a rigid translation (0 Hz) and the free-free rod's modes, `f_n
/// = n c / (2 L)`, `c = sqrt(E A / m)`. With no flexural mode retained,
/// the impact limit is half the period of the lowest mode above 0 Hz,
/// `L / c` (linear elements with consistent mass: `(pi / 30)^2 / 24 =
/// 5e-4` high at 30 elements, tolerance 1e-3), not the duration, and the
/// PSD band is empty. With flexural modes, the static start leaves the
/// rigid mode at 0 (it takes no drag) and both runs rest in the
/// cantilever's static deflection `q x^2 (6 L^2 - 4 L x + x^2) / (24 E I)`
/// (12 modes per plane: the truncation of `d_rsi.rs`, 1e-6).
#[test]
fn a_rigid_axial_mode_sets_neither_the_impact_limit_nor_the_static_start() {
    let mut tube = canonical::hwd05_cantilever();
    tube.constraints[0].fixed[Dof::Ux as usize] = false;
    let l = tube.length_m();
    let c = (canonical::HWD05_E_PA * tube.section.area_m2 / tube.mass_per_length_kg_per_m).sqrt();
    let mut case = canonical::turbulence_case(tube.clone(), vec![], 0, 0.1, 1);
    case.modes.flexural = FlexuralCount::PerPlane(0);
    case.modes.axial = 2;
    case.solver.dt_s = Some(1e-5);
    let prep = simulation::prepare(&case).unwrap();
    let f = &prep.basis.frequencies_hz;
    eprintln!(
        "axial modes {f:?} Hz (rod {:.3} Hz); impact limit {:.6e} s (L / c = {:.6e} s)",
        c / (2.0 * l),
        prep.impact_max_duration_s,
        l / c
    );
    assert_eq!(f[0], 0.0);
    assert!(rel(f[1], c / (2.0 * l)) < 1e-3);
    assert!(rel(prep.impact_max_duration_s, l / c) < 1e-3);
    assert_eq!(prep.psd_peak_band_hz, (0.0, 0.0));

    let q = canonical::hwd05_static_drag_n_per_m();
    let mut case = canonical::turbulence_case(tube, vec![far(NODE)], 12, 0.01, 1);
    case.modes.axial = 1;
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: q,
        max_frequency_hz: None,
    };
    case.solver.dt_s = Some(1e-4);
    let prep = simulation::prepare(&case).unwrap();
    assert!(prep.basis.frequencies_hz.contains(&0.0));
    let x = case.tube.node_x_m[NODE];
    let w = canonical::cantilever_deflection(q, x, l, ei());
    // both runs (the support displacements of the linear one see the
    // flexural modes only; the nonlinear run steps every mode and stops
    // on a non-finite one)
    let r = run(&case);
    let (d, m) = (r.supports[0].d_rsi_m, r.supports[0].mean_displacement_m.z);
    eprintln!("d_rsi {d:.9e} m, nonlinear run's mean {m:.9e} m, static deflection {w:.9e} m");
    assert!(rel(d, w) < 1e-6, "d_rsi {d:e} vs {w:e}");
    assert!(rel(m, w) < 1e-6, "mean {m:e} vs {w:e}");
}

/// W_tur of HWD05 Eq. (30), `sum_i S(f_i) J_i^2 L / (4 m)`, counts the
/// modes the synthesis reaches: flat lift and drag spectra (S_y, S_z = 3
/// S_y) over 1 Hz to 10 kHz, the cut-off at 700 Hz between the third
/// (488 Hz) and the fourth (956 Hz) cantilever mode of 6 per plane: `(S_y +
/// S_z) sum_{n <= 3} J_n^2 L / (4 m)`, `J_n = 2 sigma_n / (beta_n L)`,
/// `sigma_n = (sinh - sin) / (cosh + cos)` of `beta_n L` (the modes of 30
/// Hermite elements and their consistent loads agree to 1e-7; tolerance
/// 1e-5). The fourth mode alone would add 4 %.
#[test]
fn w_tur_counts_the_modes_below_the_synthesis_cut_off() {
    let s_y = 2.0e-4;
    let band = |psd| Spectrum::FlatBand {
        f_min_hz: 1.0,
        f_max_hz: 1.0e4,
        psd_n2_per_m2_per_hz: psd,
    };
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 6, 0.05, 1);
    case.excitation.source = ForcingSource::Turbulence {
        lift: Some(band(s_y)),
        drag: Some(band(3.0 * s_y)),
        static_drag_n_per_m: 0.0,
        max_frequency_hz: Some(700.0),
    };
    case.solver.dt_s = Some(1e-4);
    let prep = simulation::prepare(&case).unwrap();
    assert_eq!(prep.max_frequency_hz, 700.0);
    let l = case.tube.length_m();
    let m = case.tube.mass_per_length_kg_per_m;
    let j2: f64 = CANTILEVER
        .iter()
        .map(|&b| {
            let sigma = (b.sinh() - b.sin()) / (b.cosh() + b.cos());
            (2.0 * sigma / b).powi(2)
        })
        .sum();
    let want = 4.0 * s_y * j2 * l / (4.0 * m);
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    let got = forcing.w_tur_w.unwrap();
    eprintln!(
        "W_tur {got:.9e} W, closed form {want:.9e} W ({:.1e}); modes {:?} Hz",
        rel(got, want),
        prep.basis.frequencies_hz
    );
    assert!(rel(got, want) < 1e-5, "W_tur {got:e} vs {want:e}");
}

/// Records the outputs' steps and times and the progress fractions.
#[derive(Default)]
struct Recorder {
    outputs: Vec<(u64, f64)>,
    progress: Vec<f64>,
}

impl simulation::Observer for Recorder {
    fn on_output(&mut self, v: &StepView<'_>) {
        self.outputs.push((v.step, v.time_s));
    }
    fn on_progress(&mut self, f: f64) {
        self.progress.push(f);
    }
}

/// The observer (`Observer`'s contract): outputs at step 0 and every
/// `output_stride` steps, none with a stride of 0; the progress about 200
/// times, the fraction of the steps done, rising to 1 at the last step.
/// 1000 steps: every third step from 0 to 999 (334 outputs, at `k dt`),
/// and the fraction every 5 steps.
#[test]
fn the_observer_sees_every_stride_and_the_fraction_done() {
    let mut case = drag_from_rest(0.1);
    case.solver.output_stride = 3;
    let dt = case.solver.dt_s.unwrap();
    let mut rec = Recorder::default();
    simulation::run(&case, RunOptions::default(), &mut rec).unwrap();
    assert_eq!(rec.outputs.len(), 334);
    for (j, &(k, t)) in rec.outputs.iter().enumerate() {
        assert_eq!(k, 3 * j as u64);
        assert!((t - k as f64 * dt).abs() < 1e-12, "step {k} at {t} s");
    }
    let n = rec.progress.len();
    assert!((100..=400).contains(&n), "{n} progress reports");
    assert_eq!(n, 200);
    for (j, &f) in rec.progress.iter().enumerate() {
        assert!((f - (j + 1) as f64 / 200.0).abs() < 1e-12, "report {j}: {f}");
    }
    assert_eq!(rec.progress.last(), Some(&1.0));
    case.solver.output_stride = 0;
    let mut rec = Recorder::default();
    simulation::run(&case, RunOptions::default(), &mut rec).unwrap();
    assert!(
        rec.outputs.is_empty(),
        "{} outputs with a stride of 0",
        rec.outputs.len()
    );
}

/// The PSD's frequencies (docs/outputs.md, `psd.csv`): the displacement
/// averaged over blocks of `max(1, floor(1 / (5000 Hz dt)))` steps, so the
/// last frequency, the Nyquist frequency of the blocks, is `1 / (2 b dt)`:
/// `b = 6` at dt = 30 us (2777.8 Hz), `b = 1` at dt = 0.5 ms (1000 Hz).
#[test]
fn the_psd_reaches_the_nyquist_frequency_of_its_blocks() {
    for (dt, blocks) in [(3e-5, 6.0), (5e-4, 1.0)] {
        let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![far(NODE)], 2, 0.6, 1);
        case.solver.dt_s = Some(dt);
        case.solver.transient_s = 0.1;
        let r = run(&case);
        let f = &r.psd.frequency_hz;
        let nyquist = 1.0 / (2.0 * blocks * dt);
        eprintln!(
            "dt {dt:e} s: {} bins, last {:.4} Hz (Nyquist {nyquist:.4} Hz)",
            f.len(),
            f[f.len() - 1]
        );
        assert!(rel(f[f.len() - 1], nyquist) < 1e-12, "{} vs {nyquist}", f[f.len() - 1]);
        assert!(rel(f[1] * (f.len() - 1) as f64, nyquist) < 1e-12);
    }
}

/// With no fluctuating force the input work is 0, and the relative
/// residual of the energy balance is the absolute one (J), finite
/// (summary.json takes no infinity or NaN) and a round-off.
#[test]
fn with_no_input_the_energy_residual_is_finite() {
    let r = run(&drag_from_rest(0.01));
    let e = &r.energy;
    eprintln!("input {:e} W, residual {:e}", e.input_power_w, e.relative_residual);
    assert_eq!(e.input_power_w, 0.0);
    assert!(
        e.relative_residual.is_finite() && e.relative_residual < 1e-12,
        "{}",
        e.relative_residual
    );
}

/// F_tur of a measured history is the r.m.s. of its fluctuating part, the
/// mean of each component removed: lift `c + a sin(2 pi 10 t)` and drag
/// `s + b sin(2 pi 14 t)` over 0.5 s (whole periods of both) give
/// `sqrt((a^2 + b^2) / 2)` whatever the means `c` and `s` (the 5001
/// samples' variance is `N / (N + 1)` of the sines', 2e-4 low; measured
/// 1e-4 in F_tur, tolerance 1e-3). With the lift mean (0.3 N/m, larger
/// than the lift's amplitude) left in or doubled, F_tur would be 0.33 or
/// 0.62 N/m, not 0.15.
#[test]
fn f_tur_of_a_history_removes_the_mean_of_each_component() {
    let (c, a, s, b) = (0.3, 0.2, 0.6, 0.06);
    let dt = 1e-4;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 2, 0.5, 1);
    let time_s: Vec<f64> = (0..=5000).map(|k| k as f64 * dt).collect();
    case.excitation.source = ForcingSource::History(ForceHistory {
        fy_n_per_m: time_s.iter().map(|&t| c + a * (2.0 * PI * 10.0 * t).sin()).collect(),
        fz_n_per_m: time_s.iter().map(|&t| s + b * (2.0 * PI * 14.0 * t).sin()).collect(),
        time_s,
    });
    case.solver.dt_s = Some(dt);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    let want = ((a * a + b * b) / 2.0).sqrt();
    eprintln!("F_tur {:.9e} N/m, closed form {want:.9e} N/m", forcing.f_tur_n_per_m);
    assert!(
        rel(forcing.f_tur_n_per_m, want) < 1e-3,
        "{} vs {want}",
        forcing.f_tur_n_per_m
    );
}

/// The stored energy of the balance counts the contact springs' energy
/// once, with the tube's: the cantilever (6 modes per plane, 30 %
/// damping) at rest and undeflected at t = 0, when the static drag `q` is
/// applied, falls onto a frictionless point bar at node 29 (normal +z, C
/// = 30 um, K = 1e4 N/m) and settles there within the 0.3 s analysed from
/// t = 0. Its total potential energy then is that of the static
/// equilibrium on the bar: with the free deflection `w0` at the bar, the
/// tube's flexibility `g = x^3 / (3 E I)` there and `d = (w0 - C) / (1 + K
/// g)` the spring's compression, `-q^2 L^5 / (40 E I) + K d (w0 - C) / 2`
/// (the free cantilever's `-q int w dx / 2` plus the support's share),
/// of which the spring stores `K d^2 / 2`, 8 %. With no fluctuating force
/// the input is 0, so the dissipated energy is minus that, and the
/// residual is a round-off (measured 1.5e-19 J; tolerance 1e-9 of the
/// energy; counting the spring's energy twice or not at all would leave
/// `K d^2`, 3.5e-7 J). Tolerance 1e-3 on the stored and dissipated
/// energies: the point flexibility of 6 modes per plane is about 1.5e-3
/// short of the beam's (the modes' `1 / n^4` tail), which the support's
/// share of the energy scales down (measured 7e-6 and 3e-5).
#[test]
fn the_stored_energy_counts_the_contact_springs_once() {
    let q = canonical::hwd05_static_drag_n_per_m();
    let (c, k) = (3e-5, 1e4);
    let mut bar = canonical::support(NODE, canonical::bars_at_deg(&[90.0], c), ContactModel::Point);
    bar.contact_stiffness_n_per_m = k;
    bar.friction = Friction::None;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![bar], 6, 0.3, 1);
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: q,
        max_frequency_hz: None,
    };
    case.damping = Damping::Uniform(0.3);
    case.solver.transient_s = 0.0;
    case.solver.initial_state = InitialState::Rest;
    let r = run(&case);
    let e = &r.energy;
    let l = case.tube.length_m();
    let x = case.tube.node_x_m[NODE];
    let w0 = canonical::cantilever_deflection(q, x, l, ei());
    let g = x.powi(3) / (3.0 * ei());
    let d = (w0 - c) / (1.0 + k * g);
    let spring = 0.5 * k * d * (w0 - c);
    let want = -q * q * l.powi(5) / (40.0 * ei()) + spring;
    eprintln!(
        "stored {:.7e} J (closed form {want:.7e} J, {:.1e}; spring {spring:.3e} J), dissipated {:.7e} J, input {:e} W, residual {:e} J; contact ratio {}",
        e.stored_energy_change_j,
        rel(e.stored_energy_change_j, want),
        e.dissipated_power_w * case.solver.duration_s,
        e.input_power_w,
        e.relative_residual,
        r.supports[0].total.contact_ratio
    );
    assert!(r.supports[0].total.contact_ratio > 0.9, "the tube rests on the bar");
    assert!(
        0.5 * k * d * d > 0.05 * want.abs(),
        "the spring's energy {:e} J",
        0.5 * k * d * d
    );
    assert!(rel(e.stored_energy_change_j, want) < 1e-3);
    assert_eq!(e.input_power_w, 0.0);
    assert!(rel(e.dissipated_power_w * case.solver.duration_s, -want) < 1e-3);
    assert!(
        e.relative_residual < 1e-12 * want.abs(),
        "residual {:e} J",
        e.relative_residual
    );
}

/// The relative residual of the energy balance is relative to the input
/// (docs/outputs.md): a bookkeeping figure free of the force scale. The
/// free cantilever (4 modes per plane, 1 % damping) under a flat lift
/// and drag band, then the same with the spectra 2^40 times stronger:
/// every force is 2^20 times larger, exactly (a power of two scales each
/// product and sum without rounding anew, and `sqrt` of a power of four
/// times `x` is the power of two times `sqrt(x)`), so every energy is 2^40
/// times larger to the bit and the relative residual, a round-off, is the
/// same number, not 2^40 (or 2^80) times it.
#[test]
fn the_relative_residual_is_free_of_the_force_scale() {
    let band = |psd| Spectrum::FlatBand {
        f_min_hz: 10.0,
        f_max_hz: 500.0,
        psd_n2_per_m2_per_hz: psd,
    };
    let residual = |scale: f64| {
        let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 4, 0.2, 3);
        case.excitation.source = ForcingSource::Turbulence {
            lift: Some(band(1e-4 * scale)),
            drag: Some(band(2e-4 * scale)),
            static_drag_n_per_m: 0.0,
            max_frequency_hz: None,
        };
        case.solver.dt_s = Some(1e-4);
        case.solver.transient_s = 0.05;
        let e = run(&case).energy;
        (e.input_power_w, e.relative_residual)
    };
    let s = 2f64.powi(40);
    let (p1, r1) = residual(1.0);
    let (p2, r2) = residual(s);
    eprintln!(
        "input {p1:e} W, residual {r1:e}; scaled: input {p2:e} W ({} times), residual {r2:e}",
        p2 / p1
    );
    assert_eq!(p2, s * p1, "the forces did not scale exactly");
    assert!(r1 > 0.0 && r1 < 1e-9, "{r1}");
    assert_eq!(r2, r1);
}
