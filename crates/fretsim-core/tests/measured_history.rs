//! The measured-history path and the modal damping against closed forms:
//! the response from rest to harmonic lift and drag on top of a static
//! drag (the history's mean is a static load), per-mode damping ratios
//! recovered from the free decay of each mode, and the energy balance of a
//! tube sliding on a bar (input = modal damping + contact dissipation, the
//! contact dissipation being the friction power).

use fretsim_core::canonical;
use fretsim_core::case::{Bar, Case, ContactModel, Damping, ForceHistory, ForcingSource, Friction, SupportGeometry};
use fretsim_core::integrator::{Integrator, ModalSystem};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult};
use fretsim_core::tube::{dof_index, Dof, Section};
use std::f64::consts::PI;

mod common;

use common::forced_from_rest;

const NODE: usize = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
const DT: f64 = 1e-4;

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap_or_else(|e| panic!("{e}"))
}

/// The cantilever (4 modes per plane) under the history `fy(t)`, `fz(t)`
/// (N/m) sampled at the time step `DT`, with `supports`.
fn history_case(
    supports: Vec<fretsim_core::case::Support>,
    fy: impl Fn(f64) -> f64,
    fz: impl Fn(f64) -> f64,
    duration_s: f64,
    transient_s: f64,
) -> Case {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), supports, 4, duration_s, 1);
    let n = (duration_s / DT).round() as usize + 1;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * DT).collect();
    case.excitation.source = ForcingSource::History(ForceHistory {
        fy_n_per_m: time_s.iter().map(|&t| fy(t)).collect(),
        fz_n_per_m: time_s.iter().map(|&t| fz(t)).collect(),
        time_s,
    });
    case.solver.dt_s = Some(DT);
    case.solver.transient_s = transient_s;
    case
}

fn ei() -> f64 {
    canonical::HWD05_E_PA * Section::circular_tube(canonical::HWD05_OD_M, canonical::HWD05_WALL_M).second_moment_m4
}

#[test]
fn harmonic_history_on_a_static_drag_matches_the_closed_form_response() {
    // lift a sin(2 pi 10 t), drag s + b sin(2 pi 13 t), 3 % damping; a
    // support far out of reach observes node 29. The history's mean, the
    // drag s, is a static load: the run starts at rest in its deflection,
    // w(a) = s a^2 (6 L^2 - 4 L a + a^2) / (24 E I) along +z. Each mode
    // then responds to the fluctuating forces as the closed form from rest
    // (steady state plus the free decay that starts it), summed over the
    // modes: means and r.m.s. values over the analysed record (0.5 s after
    // a 0.5 s transient), and the work of the fluctuating forces on it,
    // integrated by Simpson's rule on 10 panels per step. With 1000 steps
    // per lift period the trapezoidal rule errs by (w dt)^2 / 12 = 3e-6 at
    // 10 Hz and 3e-5 at the first mode (the decaying start): tolerance 1e-4
    // on displacements, 1e-3 on the power, the in-phase part of motions
    // lagging their forces by 1.4 and 2.1 deg only (measured: 1e-6 and
    // 3e-5).
    let (a, s, b) = (0.2, 0.6, 0.06);
    let (wy, wz) = (2.0 * PI * 10.0, 2.0 * PI * 13.0);
    let far = canonical::support(NODE, canonical::flat_bar_pair(1.0), ContactModel::Point);
    let mut case = history_case(vec![far], |t| a * (wy * t).sin(), |t| s + b * (wz * t).sin(), 1.0, 0.5);
    case.damping = Damping::Uniform(0.03);
    let prep = simulation::prepare(&case).unwrap();
    let modes: Vec<_> = (0..prep.basis.n_modes())
        .map(|i| {
            let (w, z) = (prep.basis.omega_rad_per_s[i], prep.zeta[i]);
            let (gy, gz) = (prep.g_lift[i], prep.g_drag[i]);
            let (qy, qz) = (forced_from_rest(w, z, gy * a, wy), forced_from_rest(w, z, gz * b, wz));
            let phi = |d: Dof| prep.basis.shapes[(dof_index(NODE, d), i)];
            let q = move |t: f64| {
                let (u, v) = (qy(t), qz(t));
                (u.0 + v.0, u.1 + v.1)
            };
            ([phi(Dof::Uy), phi(Dof::Uz)], [gy, gz], q)
        })
        .collect();
    // dynamic displacement at the support node, and the power of the
    // fluctuating forces f . sum_i g_i q_i'
    let disp = |t: f64| {
        let mut d = [0.0; 2];
        for (phi, _, q) in &modes {
            let qi = q(t).0;
            d[0] += phi[0] * qi;
            d[1] += phi[1] * qi;
        }
        d
    };
    let power = |t: f64| {
        let f = [a * (wy * t).sin(), b * (wz * t).sin()];
        modes
            .iter()
            .map(|(_, g, q)| (f[0] * g[0] + f[1] * g[1]) * q(t).1)
            .sum::<f64>()
    };
    let (k0, k1) = (prep.first_analysed_step, prep.n_steps);
    let n = (k1 - k0) as f64;
    let (mut sum, mut sq) = ([0.0; 2], [0.0; 2]);
    for k in k0 + 1..=k1 {
        let d = disp(k as f64 * DT);
        for c in 0..2 {
            sum[c] += d[c];
            sq[c] += d[c] * d[c];
        }
    }
    let mean = [sum[0] / n, sum[1] / n];
    let var = [sq[0] / n - mean[0].powi(2), sq[1] / n - mean[1].powi(2)];
    let (rms_y, rms_z) = (var[0].sqrt(), var[1].sqrt());
    let mut work = 0.0;
    let h = DT / 10.0;
    for j in 0..(k1 - k0) * 10 {
        let t = k0 as f64 * DT + j as f64 * h;
        work += h / 6.0 * (power(t) + 4.0 * power(t + 0.5 * h) + power(t + h));
    }
    let p_in = work / (n * DT);
    let l = case.tube.length_m();
    let x = case.tube.node_x_m[NODE];
    let w_static = s * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * ei());
    let r = run(&case);
    let sup = &r.supports[0];
    let lin = &r.linear_support_inactive;
    eprintln!(
        "r.m.s. ({:.7e}, {:.7e}) m (linear run ({:.7e}, {:.7e}), closed form ({rms_y:.7e}, {rms_z:.7e})); mean ({:.6e}, {:.6e}) m (closed form ({:.6e}, {:.6e})); input {:.7e} W, W_tur {:.7e} W ({}), closed form {p_in:.7e} W",
        sup.std_displacement_m.y,
        sup.std_displacement_m.z,
        lin.std_displacement_m[0].y,
        lin.std_displacement_m[0].z,
        sup.mean_displacement_m.y,
        sup.mean_displacement_m.z,
        mean[0],
        w_static + mean[1],
        r.energy.input_power_w,
        r.forcing.w_tur_w,
        r.forcing.w_tur_source,
    );
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert_eq!(sup.total.contact_ratio, 0.0);
    for (got, what) in [
        ([sup.std_displacement_m.y, sup.std_displacement_m.z], "support"),
        ([lin.std_displacement_m[0].y, lin.std_displacement_m[0].z], "linear run"),
    ] {
        assert!(rel(got[0], rms_y) < 1e-4, "{what}: r.m.s. y {} vs {rms_y}", got[0]);
        assert!(rel(got[1], rms_z) < 1e-4, "{what}: r.m.s. z {} vs {rms_z}", got[1]);
    }
    assert!(
        rel(sup.d_rsi_fluctuating_m, rms_y.hypot(rms_z)) < 1e-4,
        "d_rsi_fluctuating: the resultant r.m.s. of the fluctuating part"
    );
    // the paper's d_rsi includes the mean (the static drag deflection)
    let mean_sq = mean[0].powi(2) + (w_static + mean[1]).powi(2);
    assert!(
        rel(sup.d_rsi_m, (rms_y.powi(2) + rms_z.powi(2) + mean_sq).sqrt()) < 1e-4,
        "d_rsi: the resultant r.m.s. with the mean included"
    );
    // the mean lift over the record is what the decaying start leaves;
    // the mean drag deflection is the static one (the 4-mode static
    // flexibility errs by 2.4e-5 against the beam formula) plus that
    assert!(
        (sup.mean_displacement_m.y - mean[0]).abs() < 1e-4 * rms_y,
        "mean lift {} vs {}",
        sup.mean_displacement_m.y,
        mean[0]
    );
    assert!(
        rel(sup.mean_displacement_m.z, w_static + mean[1]) < 1e-4,
        "mean drag deflection"
    );
    // the energy split: the static drag is a potential, the input is the
    // fluctuating forces' only, in the run and in the linear run that gives
    // W_tur for a measured history
    assert_eq!(r.forcing.w_tur_source, "linear_run");
    assert!(rel(r.energy.input_power_w, p_in) < 1e-3, "input power");
    assert!(rel(r.forcing.w_tur_w, p_in) < 1e-3, "input power of the linear run");
}

/// Damping ratio recovered from a free decay of mode `(omega, zeta)` over
/// three damped periods: q(m T_d) = exp(-zeta omega m T_d) q(0) for a
/// start from rest at q(0) = 1.
fn free_decay_ratio(omega: f64, zeta: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let steps_per_period = 1000;
    let dt = 2.0 * PI / wd / steps_per_period as f64;
    let sys = ModalSystem {
        omega: vec![omega],
        zeta: vec![zeta],
        contact_shapes: vec![],
        n_contact_dofs: 0,
        load_patterns: vec![vec![0.0]],
    };
    let mut integ = Integrator::new(sys, dt, 1e-9, 1, &mut []);
    let mut st = integ.initial_state(vec![1.0], vec![0.0], &[0.0], &mut []);
    let periods = 3;
    for _ in 0..periods * steps_per_period {
        integ.step(&mut st, &[0.0], &mut []);
    }
    // zeta omega = -ln q / t, and omega = wd / sqrt(1 - zeta^2): solve for
    // zeta from c = -ln q / (wd t) = zeta / sqrt(1 - zeta^2)
    let c = -st.q[0].ln() / (wd * periods as f64 * 2.0 * PI / wd);
    c / (1.0 + c * c).sqrt()
}

#[test]
fn per_mode_damping_ratios_follow_their_modes() {
    // 3 modes per plane, 1 axial, 1 torsion: in ascending frequency y1, z1
    // (27.8 Hz), y2, z2, y3, z3, torsion, axial; the integrator groups
    // them by plane. Each ratio given in ascending order must stay with
    // its mode: recovered from the free decay of the mode the integrator
    // steps, it is the ratio given at that mode's place in the ascending
    // list of the modal analysis.
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 3, 0.1, 1);
    case.modes.axial = 1;
    case.modes.torsion = 1;
    let given = [0.011, 0.052, 0.023, 0.064, 0.035, 0.076, 0.047, 0.088];
    case.damping = Damping::PerMode(given.to_vec());
    let (ascending, _) = simulation::modes_of(&case, None).unwrap();
    assert_eq!(ascending.n_modes(), given.len());
    let prep = simulation::prepare(&case).unwrap();
    let mut moved = 0;
    for i in 0..prep.basis.n_modes() {
        let (f, plane) = (prep.basis.frequencies_hz[i], prep.basis.planes[i]);
        let k = (0..ascending.n_modes())
            .find(|&k| ascending.frequencies_hz[k] == f && ascending.planes[k] == plane)
            .expect("the same mode in the ascending basis");
        if k != i {
            moved += 1;
        }
        let zeta = free_decay_ratio(prep.basis.omega_rad_per_s[i], prep.zeta[i]);
        eprintln!(
            "mode {i} ({plane:?}, {f:.1} Hz, ascending place {k}): free decay zeta {zeta:.6}, given {}",
            given[k]
        );
        // the trapezoidal rule's decay per step errs by (omega dt)^2 / 12 =
        // 3e-6 relative at 1000 steps per period
        assert!(
            (zeta - given[k]).abs() < 1e-4 * given[k],
            "{plane:?} mode at {f:.1} Hz: decays with zeta = {zeta}, given {}",
            given[k]
        );
    }
    assert!(
        moved >= 4,
        "the grouping must reorder the modes for this test to mean anything"
    );
}

#[test]
fn energy_balance_of_a_tube_sliding_on_a_bar() {
    // the static drag (0.6 N/m) holds node 29 on a bar at 90 deg (normal
    // +z, no clearance, K = 500 N/m, softer than the tube there, so it
    // never leaves the bar) while a 10 Hz lift, 3.5 times what friction can
    // hold, makes it slide along the bar (along y). Velocity-limited
    // friction (mu = 0.2, V0 = 1 um/s), no impact damping. The response is
    // periodic: over the 5 periods analysed the stored energy returns, so
    // the input power is the modal damping plus the contact dissipation, and
    // the contact dissipates only by friction. Two independent books: the
    // integrator's work of the contact forces on the modal coordinates, and
    // the friction power -F . v_slide of the contact outputs sampled at the
    // steps.
    let mu = 0.2;
    let mut sup = canonical::support(
        NODE,
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: 0.5 * PI,
            clearance_m: 0.0,
        }]),
        ContactModel::Point,
    );
    sup.contact_stiffness_n_per_m = 500.0;
    sup.friction = Friction::VelocityLimited { mu, v0_m_per_s: 1e-6 };
    let w = 2.0 * PI * 10.0;
    let mut case = history_case(vec![sup], |t| 0.1 * (w * t).sin(), |_| 0.6, 1.5, 1.0);
    case.damping = Damping::Uniform(0.05);
    let r = run(&case);
    let e = &r.energy;
    let t = &r.supports[0].total;
    eprintln!(
        "input {:.6e} W = modal damping {:.6e} W + contact {:.6e} W (stored change {:.2e} J); friction power {:.6e} W, mu W_N {:.6e} W; contact ratio {}",
        e.input_power_w,
        e.modal_damping_power_w,
        e.contact_dissipated_power_w,
        e.stored_energy_change_j,
        t.friction_power_w,
        mu * t.normal_work_rate_w,
        t.contact_ratio
    );
    assert_eq!(t.contact_ratio, 1.0, "the drag keeps the tube on the bar");
    assert!(t.normal_work_rate_w > 0.0, "the tube slides");
    assert!(e.relative_residual < 1e-9, "bookkeeping {:e}", e.relative_residual);
    let bal = (e.input_power_w - e.modal_damping_power_w - e.contact_dissipated_power_w).abs() / e.input_power_w;
    assert!(
        bal < 1e-3,
        "periodic steady state: input - dissipated = {:.2e} of input",
        bal
    );
    assert!(
        e.contact_dissipated_power_w > 0.1 * e.input_power_w,
        "friction takes a good share"
    );
    // the sampled power and the trapezoidal work of one step differ by
    // O(dt^2) terms of a motion smooth at the step scale (measured 3e-6)
    let fr = (t.friction_power_w - e.contact_dissipated_power_w).abs() / e.contact_dissipated_power_w;
    assert!(
        fr < 1e-4,
        "friction power {} vs contact dissipation {}",
        t.friction_power_w,
        e.contact_dissipated_power_w
    );
    // sliding faster than V0 but near the reversals, the friction is mu Fn
    // (measured: mu W_N is 1e-4 above the friction power)
    assert!(t.friction_power_w <= mu * t.normal_work_rate_w);
    assert!(t.friction_power_w > 0.99 * mu * t.normal_work_rate_w);
}

/// Records the support node's lift and drag displacement at every output.
struct NodeTrace(Vec<(f64, f64, f64)>);

impl simulation::Observer for NodeTrace {
    fn on_output(&mut self, v: &simulation::StepView<'_>) {
        let pc = v.offsets[0] + v.supports[0].pcn_offset();
        self.0
            .push((v.time_s, v.u_c[pc + Dof::Uy as usize], v.u_c[pc + Dof::Uz as usize]));
    }
}

#[test]
fn harmonic_history_from_rest_matches_the_closed_form_response() {
    // lift a sin(2 pi 10 t), drag s + b sin(2 pi 13 t) applied at t = 0 to
    // the undeflected tube at rest (solver.initial_state = "rest"), 3 %
    // damping, a support far out of reach at node 29. Each mode responds
    // as the closed form from rest: to the step g_z s, (g_z s / w^2) (1 -
    // e^{-z w t} (cos w_d t + z w / w_d sin w_d t)), plus the harmonic
    // responses from rest; summed over the modes, at every step of the
    // run. Average-acceleration Newmark at 1000 steps per lift period errs
    // by (w dt)^2 / 12 in phase per period: 3e-5 at the first mode, the
    // higher ones carrying little displacement and decaying within 0.05 s;
    // tolerance 1e-3 of the largest displacement (measured 1.6e-4).
    // Started in the static deflection instead, the drag displacement at
    // t = 0 is the static one, not zero.
    let (a, s, b) = (0.2, 0.6, 0.06);
    let (wy, wz) = (2.0 * PI * 10.0, 2.0 * PI * 13.0);
    let far = canonical::support(NODE, canonical::flat_bar_pair(1.0), ContactModel::Point);
    let mut case = history_case(vec![far], |t| a * (wy * t).sin(), |t| s + b * (wz * t).sin(), 0.5, 0.1);
    case.damping = Damping::Uniform(0.03);
    case.solver.initial_state = fretsim_core::case::InitialState::Rest;
    case.solver.output_stride = 1;
    let prep = simulation::prepare(&case).unwrap();
    let modes: Vec<_> = (0..prep.basis.n_modes())
        .map(|i| {
            let (w, z) = (prep.basis.omega_rad_per_s[i], prep.zeta[i]);
            let (gy, gz) = (prep.g_lift[i], prep.g_drag[i]);
            let (qy, qz) = (forced_from_rest(w, z, gy * a, wy), forced_from_rest(w, z, gz * b, wz));
            let wd = w * (1.0 - z * z).sqrt();
            let step = move |t: f64| {
                gz * s / (w * w) * (1.0 - (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin()))
            };
            let phi = |d: Dof| prep.basis.shapes[(dof_index(NODE, d), i)];
            ([phi(Dof::Uy), phi(Dof::Uz)], move |t: f64| qy(t).0 + qz(t).0 + step(t))
        })
        .collect();
    let exact = |t: f64| {
        let mut d = [0.0; 2];
        for (phi, q) in &modes {
            let qi = q(t);
            d[0] += phi[0] * qi;
            d[1] += phi[1] * qi;
        }
        d
    };
    let mut trace = NodeTrace(Vec::new());
    simulation::run(&case, RunOptions::default(), &mut trace).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(trace.0.len(), prep.n_steps + 1);
    let scale = trace.0.iter().map(|p| p.1.abs().max(p.2.abs())).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for &(t, y, z) in &trace.0 {
        let e = exact(t);
        worst = worst.max((y - e[0]).abs()).max((z - e[1]).abs());
    }
    eprintln!(
        "largest displacement {scale:.4e} m, worst error {:.2e} of it",
        worst / scale
    );
    assert_eq!((trace.0[0].1, trace.0[0].2), (0.0, 0.0), "at rest, undeflected");
    assert!(
        worst < 1e-3 * scale,
        "worst error {:.2e} of the largest displacement",
        worst / scale
    );
    // the static start puts the node in its static deflection at t = 0
    case.solver.initial_state = fretsim_core::case::InitialState::Static;
    let mut trace = NodeTrace(Vec::new());
    simulation::run(&case, RunOptions::default(), &mut trace).unwrap_or_else(|e| panic!("{e}"));
    // under the record's mean force (the drag s and the means of the sines
    // over the 0.5 s record), q_i = (g_y f_y + g_z f_z) / w_i^2
    let [fy, fz] = prep.mean_force_n_per_m;
    let statics: f64 = (0..prep.basis.n_modes())
        .map(|i| {
            let w = prep.basis.omega_rad_per_s[i];
            prep.basis.shapes[(dof_index(NODE, Dof::Uz), i)] * (prep.g_lift[i] * fy + prep.g_drag[i] * fz) / (w * w)
        })
        .sum();
    assert!(
        (trace.0[0].2 - statics).abs() < 1e-6 * statics.abs(),
        "{} vs {statics}",
        trace.0[0].2
    );
}

#[test]
fn a_history_ramping_in_from_zero_starts_at_rest_by_default() {
    // drag ramping from 0 to 0.6 N/m over the first 0.05 s of 1 s, with a
    // 0.06 N/m fluctuation: the first rows lie 7 standard deviations from
    // the record's mean; the same record without the ramp starts static,
    // and so does a pure sine whose first rows sit at its crest (1.4
    // standard deviations at most)
    use fretsim_core::case::InitialState;
    let h = |ramp: bool, f: &dyn Fn(f64) -> f64| {
        let time_s: Vec<f64> = (0..=10_000).map(|k| k as f64 * 1e-4).collect();
        ForceHistory {
            fy_n_per_m: time_s.iter().map(|&t| 0.2 * (2.0 * PI * 10.0 * t).sin()).collect(),
            fz_n_per_m: time_s
                .iter()
                .map(|&t| if ramp { (t / 0.05).min(1.0) } else { 1.0 } * f(t))
                .collect(),
            time_s,
        }
    };
    let drag = |t: f64| 0.6 + 0.06 * (2.0 * PI * 13.0 * t).sin();
    let (start, why) = h(true, &drag).default_initial_state();
    assert_eq!(start, InitialState::Rest);
    assert!(why.unwrap().contains("drag starts at"));
    assert_eq!(h(false, &drag).default_initial_state().0, InitialState::Static);
    let crest = |t: f64| 0.6 * (2.0 * PI * 1.0 * t + 0.5 * PI).sin();
    assert_eq!(h(false, &crest).default_initial_state().0, InitialState::Static);
}

#[test]
fn a_run_announces_its_phases_before_its_progress() {
    // the command line shows a spinner per phase and starts its progress
    // bar (and ETA) with the stepping: the phases come in order, the run's
    // last, and every progress report after it
    #[derive(Default)]
    struct Phases(Vec<String>, usize);
    impl simulation::Observer for Phases {
        fn on_phase(&mut self, p: &str) {
            self.0.push(p.to_string());
        }
        fn on_progress(&mut self, f: f64) {
            assert_eq!(
                self.0.last().map(String::as_str),
                Some(simulation::PHASE_RUN),
                "progress {f} before the run"
            );
            self.1 += 1;
        }
    }
    let far = canonical::support(NODE, canonical::flat_bar_pair(1.0), ContactModel::Point);
    let case = history_case(vec![far], |t| 0.1 * t.sin(), |_| 0.6, 0.05, 0.01);
    let mut seen = Phases::default();
    simulation::run(&case, RunOptions::default(), &mut seen).unwrap();
    assert_eq!(
        seen.0,
        [
            simulation::PHASE_MODES,
            simulation::PHASE_FORCING,
            simulation::PHASE_RUN
        ]
    );
    assert!(seen.1 >= 100, "{} progress reports", seen.1);
}
