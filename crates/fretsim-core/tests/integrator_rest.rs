//! What the mutation run of `integrator/mod.rs` left open: the energy terms
//! a step accumulates, the mechanical energy, the counters of the force
//! solve (steps, iterations, the fallback's steps and iterations, the
//! unconverged steps and the first of them) and the force of the initial
//! state. Each against an expectation computed here from the states the
//! integrator reports: the trapezoidal work of each force over a step and
//! the energy identity of average-acceleration Newmark, the Newmark
//! recurrence of a linear oscillator, counts of scripted situations, the
//! force-balance closed form `f = -2 m v / dt` of a contact stopped in
//! one step.

use fretsim_core::canonical::{bars_at_deg, rigid_mass_on_a_stop, single_node, single_node_stop, support};
use fretsim_core::case::{ContactModel, Friction, Support};
use fretsim_core::contact::SupportContact;
use fretsim_core::integrator::{Integrator, IterationStats, LinearModal, ModalSystem, State};
use std::f64::consts::PI;

/// Contact DOF of the stop's normal (uy of ux, uy, uz, rx, sy, sz).
const UY: usize = 1;
/// Contact DOF along the stop (uz).
const UZ: usize = 2;

/// One flexible mode of modal mass `m` (kg) moving the stop's node along
/// uy (mass-normalised shape `1 / sqrt(m)` on uy, on each of `n_stops`
/// stops at the node), with a load pattern that makes the step's load
/// scalar the physical force (N) on the node along y.
fn oscillator(m: f64, omega: f64, zeta: f64, n_stops: usize) -> ModalSystem {
    let mut shapes = vec![0.0; 6 * n_stops];
    for s in 0..n_stops {
        shapes[6 * s + UY] = 1.0 / m.sqrt();
    }
    ModalSystem {
        omega: vec![omega],
        zeta: vec![zeta],
        contact_shapes: shapes,
        n_contact_dofs: 6 * n_stops,
        load_patterns: vec![vec![1.0 / m.sqrt()]],
    }
}

/// The energy terms of each step against the work of each force over it,
/// computed here from the states at both ends (the trapezoidal rule, which
/// is the exact discrete work of average-acceleration Newmark):
/// input `g (L_n + L_n+1 - 2 L_s) / 2 dq` (the static part `L_s` a
/// potential), modal damping `2 zeta omega (qd_n + qd_n+1) / 2 dq`, contact
/// `(f_n + f_n+1) / 2 . (u_n+1 - u_n)`; and the identity
/// `E_n+1 - E_n = input - damping + contact` with
/// `E = qd^2 / 2 + omega^2 q^2 / 2 - g L_s q` ([`Integrator::mechanical_energy`]).
/// A 0.2 kg mode at 30 Hz, 2 % damping, a static drag of 0.1 N (14 um)
/// and a resonant 0.2 N force, hitting a stop (K = 1e6 N/m) at 20 um:
/// it impacts every cycle, so the steps take both the free path (the
/// prediction is the new state) and the update with contact forces.
#[test]
fn the_step_energy_terms_are_the_trapezoidal_work_of_each_force() {
    let (m, f1, zeta): (f64, f64, f64) = (0.2, 30.0, 0.02);
    let omega = 2.0 * PI * f1;
    let (k, c) = (1e6, 20e-6);
    let (l0, l1) = (0.1, 0.2);
    let load = |t: f64| l0 + l1 * (omega * t).sin();
    let dt = 1e-4; // 14 steps per contact (pi sqrt(m/K) = 1.4 ms)
    let g = 1.0 / m.sqrt();
    let mut supports = vec![single_node_stop(c, k, 0.0, Friction::None)];
    let mut integ = Integrator::new(oscillator(m, omega, zeta, 1), dt, 1e-10, 100, &mut supports);
    integ.set_static_loads(&[l0]);
    // from the static deflection, at rest
    let q0 = l0 / (m * omega * omega) * m.sqrt();
    let mut st = integ.initial_state(vec![q0], vec![0.0], &[load(0.0)], &mut supports);
    let energy = |st: &State| 0.5 * st.qd[0] * st.qd[0] + 0.5 * (omega * st.q[0]).powi(2) - g * l0 * st.q[0];
    assert!((integ.mechanical_energy(&st) - energy(&st)).abs() <= 1e-15 * energy(&st).abs());
    let (mut input, mut damping, mut contact) = (0.0, 0.0, 0.0);
    let (mut free_steps, mut contact_steps) = (0, 0);
    let mut worst_identity = 0.0f64;
    let steps = 5000; // 0.5 s, 15 cycles
    for n in 0..steps {
        let (t0, t1) = (n as f64 * dt, (n + 1) as f64 * dt);
        let before = st.clone();
        let e0 = integ.mechanical_energy(&st);
        integ.step(&mut st, &[load(t1)], &mut supports);
        let dq = st.q[0] - before.q[0];
        let w_in = g * (0.5 * (load(t0) + load(t1)) - l0) * dq;
        let w_damp = 2.0 * zeta * omega * 0.5 * (before.qd[0] + st.qd[0]) * dq;
        let w_contact: f64 = (0..6)
            .map(|i| 0.5 * (before.f_c[i] + st.f_c[i]) * (st.u_c[i] - before.u_c[i]))
            .sum();
        input += w_in;
        damping += w_damp;
        contact += w_contact;
        // the size of the terms of E, whose round-off the difference carries
        let terms = |st: &State| 0.5 * st.qd[0] * st.qd[0] + 0.5 * (omega * st.q[0]).powi(2) + (g * l0 * st.q[0]).abs();
        let scale = terms(&before) + terms(&st);
        let residual = integ.mechanical_energy(&st) - e0 - (w_in - w_damp + w_contact);
        worst_identity = worst_identity.max(residual.abs() / scale);
        if before.f_c.iter().chain(&st.f_c).all(|&x| x == 0.0) {
            free_steps += 1;
        } else {
            contact_steps += 1;
        }
    }
    eprintln!(
        "input {input:.6e} J, damping {damping:.6e} J, contact {contact:.6e} J; \
         {free_steps} free steps, {contact_steps} with contact; identity {worst_identity:.2e}"
    );
    assert!(
        free_steps > 1000 && contact_steps > 100,
        "{free_steps} free, {contact_steps} contact"
    );
    assert!(damping > 0.0 && input > 0.0 && contact != 0.0);
    // sums of 5000 terms: round-off of about 1e-13 relative
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(
        close(integ.energy.input_j, input),
        "input {} vs {input}",
        integ.energy.input_j
    );
    assert!(
        close(integ.energy.modal_damping_j, damping),
        "damping {} vs {damping}",
        integ.energy.modal_damping_j
    );
    assert!(
        close(integ.energy.contact_work_j, contact),
        "contact {} vs {contact}",
        integ.energy.contact_work_j
    );
    // the identity is exact in exact arithmetic (whatever force the solve
    // accepted): what remains is the round-off of the energy difference, a
    // few ulps of the terms of E
    assert!(
        worst_identity < 1e-13,
        "energy identity off by {worst_identity:e} of the terms of E"
    );
}

/// The mechanical energy of a state against `sum qd^2 / 2 + omega^2 q^2 /
/// 2 - Q_s q`, `Q_s,i = sum_k g_k,i L_s,k`, worked out here for two modes
/// and two load patterns (the HWD05 cantilever's first lift and drag
/// modes, their participations in kg^1/2 per N/m of line load), without and
/// with the static loads; every term differs from the others, so a wrong
/// sign or factor of any shows.
#[test]
fn the_mechanical_energy_is_kinetic_plus_strain_minus_the_static_potential() {
    let omega = vec![2.0 * PI * 27.8, 2.0 * PI * 174.3];
    let patterns = vec![vec![0.43, -0.21], vec![0.05, 0.38]];
    let sys = ModalSystem {
        omega: omega.clone(),
        zeta: vec![0.01, 0.02],
        contact_shapes: vec![],
        n_contact_dofs: 0,
        load_patterns: patterns.clone(),
    };
    let (q0, qd0) = (vec![3e-4, -7e-5], vec![0.021, 0.0043]);
    let mut integ = Integrator::new(sys, 1e-4, 1e-9, 50, &mut []);
    let st = integ.initial_state(q0.clone(), qd0.clone(), &[0.0, 0.0], &mut []);
    let strain_kinetic: f64 = (0..2)
        .map(|i| 0.5 * qd0[i] * qd0[i] + 0.5 * (omega[i] * q0[i]).powi(2))
        .sum();
    let e = integ.mechanical_energy(&st);
    assert!(
        (e - strain_kinetic).abs() <= 1e-14 * strain_kinetic,
        "{e} vs {strain_kinetic}"
    );
    let ls = [25.0, 110.0]; // N/m: a lift and a drag line load
    integ.set_static_loads(&ls);
    let potential: f64 = (0..2)
        .map(|i| (patterns[0][i] * ls[0] + patterns[1][i] * ls[1]) * q0[i])
        .sum();
    let expected = strain_kinetic - potential;
    assert!(potential.abs() > 0.1 * strain_kinetic, "a potential that shows");
    let e = integ.mechanical_energy(&st);
    assert!((e - expected).abs() <= 1e-13 * expected.abs(), "{e} vs {expected}");
}

/// The 1 kg mass of [`rigid_mass_on_a_stop`] pressed on a linear stop
/// (K = 1e7 N/m) by 10 N with a 50 % modulation at 100 Hz, from its
/// static deflection, at the step whose contraction factor `K dt^2 / 4m`
/// is `rho`; eps_F and the iteration cap as given. Returns the
/// integrator, the state, the supports, each step's returned iterations
/// and the stop's normal displacement after each step.
fn pressed(rho: f64, eps_f: f64, steps: usize) -> (Integrator, State, Vec<SupportContact>, Vec<u32>, Vec<f64>, f64) {
    let (m, k, fn_) = (1.0, 1e7, 10.0);
    let dt = (4.0 * m * rho / k).sqrt();
    let load = |t: f64| [fn_ * (1.0 + 0.5 * (2.0 * PI * 100.0 * t).sin()), 0.0];
    let mut supports = vec![single_node_stop(0.0, k, 0.0, Friction::None)];
    let mut integ = Integrator::new(rigid_mass_on_a_stop(), dt, eps_f, 100, &mut supports);
    let mut st = integ.initial_state(vec![fn_ / k, 0.0], vec![0.0, 0.0], &load(0.0), &mut supports);
    let mut iters = Vec::with_capacity(steps);
    let mut u = Vec::with_capacity(steps);
    for n in 1..=steps {
        iters.push(integ.step(&mut st, &load(n as f64 * dt), &mut supports));
        u.push(st.u_c[UY]);
    }
    (integ, st, supports, iters, u, dt)
}

/// The step counters against the steps taken and the iterations each
/// step returned: `steps`, the state's step and time, the sum, mean and
/// largest of the iterations; a contracting iteration (`rho = 0.02`) never
/// needs the fallback and every step converges.
#[test]
fn the_counters_count_the_steps_and_their_iterations() {
    let n = 600;
    let (integ, st, _, iters, _, dt) = pressed(0.02, 1e-4, n);
    let s = integ.stats;
    let total: u64 = iters.iter().map(|&i| i as u64).sum();
    let largest = *iters.iter().max().unwrap();
    eprintln!("{total} iterations over {n} steps, at most {largest}");
    assert_eq!(s.steps, n as u64);
    assert_eq!(st.step, n as u64);
    assert!(
        (st.time_s - n as f64 * dt).abs() <= 1e-12 * st.time_s,
        "time {}",
        st.time_s
    );
    assert_eq!(s.total_iterations, total);
    assert_eq!(s.max_iterations, largest);
    // between one (accepted after one evaluation) and a few per step
    assert!(total > n as u64 && largest >= 2);
    assert!((s.mean_iterations() - total as f64 / n as f64).abs() <= 1e-15 * s.mean_iterations());
    assert_eq!((s.newton_steps, s.newton_iterations, s.capped_steps), (0, 0, 0));
    assert_eq!(s.first_failure, None);
    // before any step
    assert_eq!(IterationStats::default().mean_iterations(), 0.0);
}

/// Newmark average acceleration on `m u'' + K u = L(t)` (the mass held on
/// the linear stop at clearance 0), from `u0` at rest: the displacement
/// after each step, by the effective-stiffness form of the textbook.
fn newmark_on_a_spring(m: f64, k: f64, dt: f64, u0: f64, load: impl Fn(f64) -> f64, steps: usize) -> Vec<f64> {
    let (mut u, mut v) = (u0, 0.0);
    let mut a = (load(0.0) - k * u) / m;
    let k_eff = k + 4.0 * m / (dt * dt);
    let mut out = Vec::with_capacity(steps);
    for n in 1..=steps {
        let p = load(n as f64 * dt) + m * (4.0 / (dt * dt) * u + 4.0 / dt * v + a);
        let u1 = p / k_eff;
        let v1 = 2.0 / dt * (u1 - u) - v;
        a = 4.0 / (dt * dt) * (u1 - u) - 4.0 / dt * v - a;
        u = u1;
        v = v1;
        out.push(u);
    }
    out
}

/// A fixed-point iteration that cannot converge: at `rho = K dt^2 / 4m =
/// 2` the map `f -> F(f)` of a linear stop has the factor -2, so from any
/// first iterate not already within eps_F (here 1e-10, with the force
/// changing every step) it diverges, and every step is solved by the
/// fallback. The counters: every step a fallback step, with at least one
/// fallback iteration each, none unconverged; and the mass, which never
/// leaves the stop, follows the Newmark recurrence of the linear oscillator
/// `m u'' + K u = L(t)` (to 1e-8 of the static deflection: the force
/// within 1e-10, the recurrence's round-off).
#[test]
fn a_diverging_iteration_is_solved_by_the_fallback_and_counted() {
    let n = 200;
    let (integ, _, _, iters, u, dt) = pressed(2.0, 1e-10, n);
    let s = integ.stats;
    eprintln!(
        "{} fallback steps, {} fallback iterations, {} fixed-point iterations over {n} steps",
        s.newton_steps, s.newton_iterations, s.total_iterations
    );
    assert_eq!(s.newton_steps, n as u64);
    assert!(s.newton_iterations >= s.newton_steps);
    assert_eq!(s.capped_steps, 0);
    assert!(iters.iter().all(|&i| i >= 2), "no step accepted at its first iterate");
    let (m, k, fn_) = (1.0, 1e7, 10.0);
    let load = |t: f64| fn_ * (1.0 + 0.5 * (2.0 * PI * 100.0 * t).sin());
    let expected = newmark_on_a_spring(m, k, dt, fn_ / k, load, n);
    let worst = u.iter().zip(&expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(expected.iter().all(|&x| x > 0.0), "the mass stays on the stop");
    assert!(worst <= 1e-8 * fn_ / k, "displacement off by {worst:e} m");
}

/// [`rigid_mass_on_a_stop`]'s 1 kg mass with `n_stops` stops at its node:
/// mode 0 moves uy, mode 1 uz of each.
fn rigid_mass_on_stops(n_stops: usize) -> ModalSystem {
    let mut shapes = vec![0.0; 12 * n_stops];
    for s in 0..n_stops {
        shapes[(6 * s + UY) * 2] = 1.0;
        shapes[(6 * s + UZ) * 2 + 1] = 1.0;
    }
    ModalSystem {
        n_contact_dofs: 6 * n_stops,
        contact_shapes: shapes,
        ..rigid_mass_on_a_stop()
    }
}

/// A tolerance no force can meet: with eps_F = 0 a step converges only on
/// an exact fixed point of the floating-point force map. On a stop with
/// the contraction factor `rho = K dt^2 / 4m = 1e4` that map moves in
/// steps of many ulps of the force for one ulp of the iterate, and few
/// forces are one (measured: 1 step in 100): the steps with a contact
/// force end unconverged after the fallback. The 1 kg mass pressed by 10 N
/// (10 % modulation at 10 Hz) from its static deflection onto the second
/// of two stops (K = 1e10 N/m; the first 1 m away, never touched): every
/// step solved by the fallback (the fixed-point map's factor is -1e4),
/// most of them (at least half asserted) counted unconverged, and the first
/// failure reported at the end of the first step the count rose in, at
/// the touched support (index 1).
#[test]
fn an_unmeetable_tolerance_counts_the_unconverged_steps_and_reports_the_first() {
    let (m, k, fn_, rho): (f64, f64, f64, f64) = (1.0, 1e10, 10.0, 1e4);
    let dt = (4.0 * m * rho / k).sqrt();
    let load = |t: f64| [fn_ * (1.0 + 0.1 * (2.0 * PI * 10.0 * t).sin()), 0.0];
    let mut supports = vec![
        single_node_stop(1.0, k, 0.0, Friction::None),
        single_node_stop(0.0, k, 0.0, Friction::None),
    ];
    let mut integ = Integrator::new(rigid_mass_on_stops(2), dt, 0.0, 20, &mut supports);
    let mut st = integ.initial_state(vec![fn_ / k, 0.0], vec![0.0, 0.0], &load(0.0), &mut supports);
    let n = 100;
    let mut first_unconverged = None;
    for i in 1..=n {
        let before = integ.stats.capped_steps;
        integ.step(&mut st, &load(i as f64 * dt), &mut supports);
        assert!(st.f_c[6 + UY] < 0.0, "the mass stays on the stop (step {i})");
        assert!(st.f_c[..6].iter().all(|&x| x == 0.0), "the first stop stays clear");
        if integ.stats.capped_steps > before && first_unconverged.is_none() {
            first_unconverged = Some(i);
        }
    }
    let s = integ.stats;
    eprintln!(
        "{} unconverged of {n} steps, {} fallback steps, {} fallback iterations; the first unconverged: {:?}",
        s.capped_steps, s.newton_steps, s.newton_iterations, first_unconverged
    );
    assert!(s.capped_steps >= n as u64 / 2 && s.capped_steps <= n as u64);
    assert_eq!(s.newton_steps, n as u64);
    assert!(s.newton_iterations >= n as u64);
    let i = first_unconverged.expect("a step is counted unconverged");
    let (t, support) = s.first_failure.expect("an unconverged step is reported");
    assert_eq!(support, 1);
    let end = i as f64 * dt;
    assert!(
        (t - end).abs() <= 1e-12 * end,
        "first failure at {t} s, the end of step {i} at {end} s"
    );
}

/// The initial state's force with force-balance friction, on two masses
/// of 1 and 4 kg, each free in y and z (two rigid-body modes of shapes
/// `1 / sqrt(m)`) on its own stop (K = 1e7 N/m), pressed 1 um into it
/// (10 N) and sliding along it at `v` below the capacity: the friction
/// force is the one that stops the contact point within a step, `(2/dt) G
/// f + v = 0` with the mass's own `G = dt^2 / 4m`, i.e. `f = -2 m v / dt`
/// (0.2 N and 1.6 N at 1e-5 and -2e-5 m/s, dt = 1e-4 s, below `mu_s F_n`
/// = 3 N); the normal forces `-K d`. Each stop's flexibility block is its
/// own mass's. A third stop on the 4 kg mass, 1 m away and never touched,
/// makes the contact DOFs as a whole rank-deficient (its rows are the
/// second stop's), while each stop's own are not: the stops' blocks are
/// not singular, and their sticking forces exact (a block flagged singular
/// would be solved with `A + 1e-6 max A_ii`, 1e-6 off).
#[test]
fn the_initial_force_balance_friction_stops_each_contact_in_one_step() {
    let (k, d, dt): (f64, f64, f64) = (1e7, 1e-6, 1e-4);
    let masses = [1.0f64, 4.0];
    let velocities = [1e-5, -2e-5];
    let fbfm = Friction::ForceBalance {
        mu_static: 0.3,
        mu_dynamic: 0.25,
        v0_m_per_s: 1e-3,
    };
    // modes 2s and 2s + 1 move uy and uz of the stops on mass s: stop 0
    // on mass 0, stops 1 and 2 on mass 1
    let mut shapes = vec![0.0; 18 * 4];
    for (stop, s) in [0, 1, 1].into_iter().enumerate() {
        let m: f64 = masses[s];
        shapes[(6 * stop + UY) * 4 + 2 * s] = 1.0 / m.sqrt();
        shapes[(6 * stop + UZ) * 4 + 2 * s + 1] = 1.0 / m.sqrt();
    }
    let sys = ModalSystem {
        omega: vec![0.0; 4],
        zeta: vec![0.0; 4],
        contact_shapes: shapes,
        n_contact_dofs: 18,
        load_patterns: vec![],
    };
    let mut supports = vec![
        single_node_stop(0.0, k, 0.0, fbfm),
        single_node_stop(0.0, k, 0.0, fbfm),
        single_node_stop(1.0, k, 0.0, fbfm),
    ];
    let mut integ = Integrator::new(sys, dt, 1e-8, 100, &mut supports);
    let q0: Vec<f64> = masses.iter().flat_map(|m| [d * m.sqrt(), 0.0]).collect();
    let qd0: Vec<f64> = masses
        .iter()
        .zip(&velocities)
        .flat_map(|(m, v)| [0.0, v * m.sqrt()])
        .collect();
    let st = integ.initial_state(q0, qd0, &[], &mut supports);
    for s in 0..2 {
        let expected = -2.0 * masses[s] * velocities[s] / dt;
        let (fy, fz) = (st.f_c[6 * s + UY], st.f_c[6 * s + UZ]);
        eprintln!("stop {s}: friction {fz:e} N (closed form {expected:e})");
        assert!((fy + k * d).abs() <= 1e-12 * k * d, "stop {s}: normal {fy}");
        assert!(
            (fz - expected).abs() <= 1e-9 * expected.abs(),
            "stop {s}: friction {fz} vs {expected}"
        );
    }
    assert!(st.f_c[12..].iter().all(|&x| x == 0.0), "the third stop is clear");
}

/// A tube node of 19 mm diameter on a point bar at 35 deg (K = 1e7 N/m,
/// clearance 0, velocity-limited friction mu = 0.1, V0 = 1 mm/s), with six
/// rigid-body modes of unit modal mass, one per contact DOF (ux, uy, uz,
/// rx, sy, sz), and one load pattern: a unit force along the bar's outward
/// normal. Sliding along the bar and along the axis at once, the contact
/// loads all six DOFs: the normal and tangential friction on uy and uz, the
/// axial friction on ux, the torsion moment `R f_t` on rx and the moments
/// of the axial friction at `R n` on sy and sz.
fn node_on_an_oblique_bar() -> (ModalSystem, SupportContact, [f64; 2], [f64; 2]) {
    let a = 35f64.to_radians();
    let mut tube = single_node();
    tube.section.outer_diameter_m = 0.019;
    let bar = Support {
        contact_stiffness_n_per_m: 1e7,
        ..support(0, bars_at_deg(&[35.0], 0.0), ContactModel::Point)
    };
    let mut shapes = vec![0.0; 36];
    for i in 0..6 {
        shapes[i * 6 + i] = 1.0;
    }
    let n = [a.cos(), a.sin()];
    let sys = ModalSystem {
        omega: vec![0.0; 6],
        zeta: vec![0.0; 6],
        contact_shapes: shapes,
        n_contact_dofs: 6,
        load_patterns: vec![vec![0.0, n[0], n[1], 0.0, 0.0, 0.0]],
    };
    (sys, SupportContact::new(&tube, &bar), n, [-n[1], n[0]])
}

/// The node pressed on the oblique bar by a constant 10 N along its normal,
/// from the static penetration `P / K` (1 um), sliding at 50 mm/s along the
/// bar and along the axis: every contact DOF carries a force at every step,
/// and the motion along the normal, decoupled from the sliding (the
/// friction acts along the bar and the axis, the normal force does not
/// depend on the rotations), stays in its equilibrium: the normal force is
/// the press, 10 N, at every step (1e-9 relative: the force solve's
/// eps_F of 1e-10, round-off).
#[test]
fn a_contact_loading_every_dof_stays_in_its_equilibrium() {
    let (p, k, dt) = (10.0, 1e7, 1e-4);
    let (sys, stop, n, t) = node_on_an_oblique_bar();
    let mut supports = vec![stop];
    let mut integ = Integrator::new(sys, dt, 1e-10, 100, &mut supports);
    let d = p / k;
    let v = 0.05;
    let q0 = vec![0.0, d * n[0], d * n[1], 0.0, 0.0, 0.0];
    let qd0 = vec![v, v * t[0], v * t[1], 0.0, 0.0, 0.0];
    let mut st = integ.initial_state(q0, qd0, &[p], &mut supports);
    assert!(
        st.f_c.iter().all(|&x| x != 0.0),
        "every DOF loaded at the start: {:?}",
        st.f_c
    );
    let mut worst = 0.0f64;
    for i in 1..=200 {
        integ.step(&mut st, &[p], &mut supports);
        assert!(
            st.f_c.iter().all(|&x| x != 0.0),
            "every DOF loaded (step {i}): {:?}",
            st.f_c
        );
        let out = supports[0].outputs()[0];
        worst = worst.max((out.normal_n - p).abs() / p);
    }
    eprintln!("normal force within {worst:.2e} of the press");
    assert!(worst <= 1e-9, "normal force off the press by {worst:e} of it");
}

/// The node of [`a_contact_loading_every_dof_stays_in_its_equilibrium`]
/// pressed 1 um into the bar with no load, sliding as there and leaving
/// the bar at 0.1 m/s (100 um a step, 1 um deep: it leaves within the
/// first step): from then on it flies free, every modal velocity
/// constant (1e-12 relative) and the normal displacement growing by
/// `v_n dt` a step. The initial state loads every contact DOF; the step
/// that leaves must drop the initial modal contact force.
#[test]
fn a_node_leaving_a_contact_that_loads_every_dof_flies_free() {
    let (k, dt) = (1e7, 1e-4);
    let (sys, stop, n, t) = node_on_an_oblique_bar();
    let mut supports = vec![stop];
    let mut integ = Integrator::new(sys, dt, 1e-10, 100, &mut supports);
    let d = 10.0 / k;
    let (v, vn) = (0.05, -0.1);
    let q0 = vec![0.0, d * n[0], d * n[1], 0.0, 0.0, 0.0];
    let qd0 = vec![v, v * t[0] + vn * n[0], v * t[1] + vn * n[1], 0.0, 0.0, 0.0];
    let mut st = integ.initial_state(q0, qd0, &[0.0], &mut supports);
    assert!(
        st.f_c.iter().all(|&x| x != 0.0),
        "every DOF loaded at the start: {:?}",
        st.f_c
    );
    integ.step(&mut st, &[0.0], &mut supports);
    assert!(
        st.f_c.iter().all(|&x| x == 0.0),
        "clear of the bar after the first step"
    );
    let (qd1, gap1) = (st.qd.clone(), n[0] * st.q[1] + n[1] * st.q[2]);
    for i in 2..=50 {
        integ.step(&mut st, &[0.0], &mut supports);
        for (a, b) in st.qd.iter().zip(&qd1) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1e-3),
                "step {i}: velocity {a} vs {b}"
            );
        }
        let gap = n[0] * st.q[1] + n[1] * st.q[2];
        let expected = gap1 + (i - 1) as f64 * dt * (n[0] * qd1[1] + n[1] * qd1[2]);
        assert!(
            (gap - expected).abs() <= 1e-12,
            "step {i}: normal displacement {gap} vs {expected}"
        );
    }
}

/// The step flexibility `G = phi_c diag(1 / k_hat) phi_c^T` against
/// Newmark's closed form for one mode: `k_hat = m (omega^2 + 2 zeta omega
/// (2/dt) + 4/dt^2)` on the physical DOF of a mode of modal mass `m` (the
/// 0.2 kg, 30 Hz, 2 % mode of the energy test, two stops at its node, so
/// every uy-uy entry of both stops is `1 / k_hat` and the rest zero), and
/// the time step given.
#[test]
fn the_step_flexibility_is_newmarks_for_each_mode() {
    let (m, omega, zeta, dt): (f64, f64, f64, f64) = (0.2, 2.0 * PI * 30.0, 0.02, 1e-4);
    let mut supports = vec![
        single_node_stop(20e-6, 1e6, 0.0, Friction::None),
        single_node_stop(1.0, 1e6, 0.0, Friction::None),
    ];
    let integ = Integrator::new(oscillator(m, omega, zeta, 2), dt, 1e-10, 100, &mut supports);
    assert_eq!(integ.dt(), dt);
    let k_hat = m * (omega * omega + 2.0 * zeta * omega * 2.0 / dt + 4.0 / (dt * dt));
    let g = integ.flexibility();
    assert_eq!(g.len(), 12 * 12);
    for a in 0..12 {
        for b in 0..12 {
            let expected = if a % 6 == UY && b % 6 == UY { 1.0 / k_hat } else { 0.0 };
            assert!(
                (g[a * 12 + b] - expected).abs() <= 1e-12 * (1.0 / k_hat),
                "G[{a}][{b}] = {} vs {expected}",
                g[a * 12 + b]
            );
        }
    }
}

/// [`LinearModal`], the support-inactive run, with a static load set as a
/// potential: the 0.2 kg, 30 Hz mode of the energy test (2 % damping)
/// from its static deflection under 0.1 N plus a resonant 0.2 N: the input
/// work against `g (L_n + L_n+1 - 2 L_s) / 2 dq` worked out from the modal
/// displacements (1e-9 over 2000 steps), the mechanical energy at the
/// start against `omega^2 q^2 / 2 - g L_s q`, and the balance `dE =
/// input - damping` over the run (1e-9 of the input: round-off).
#[test]
fn the_linear_run_counts_the_static_load_as_a_potential() {
    let (m, f1, zeta): (f64, f64, f64) = (0.2, 30.0, 0.02);
    let omega = 2.0 * PI * f1;
    let (l0, l1) = (0.1, 0.2);
    let load = |t: f64| l0 + l1 * (omega * t).sin();
    let dt = 1e-4;
    let g = 1.0 / m.sqrt();
    let q0 = l0 / (m * omega * omega) * m.sqrt();
    let mut lin = LinearModal::new(&oscillator(m, omega, zeta, 1), dt, &[q0], &[0.0], &[load(0.0)]);
    lin.set_static_loads(&[l0]);
    let e0 = lin.mechanical_energy();
    let expected_e0 = 0.5 * (omega * q0).powi(2) - g * l0 * q0;
    assert!(
        (e0 - expected_e0).abs() <= 1e-14 * expected_e0.abs(),
        "{e0} vs {expected_e0}"
    );
    let mut input = 0.0;
    for n in 0..2000 {
        let (t0, t1) = (n as f64 * dt, (n + 1) as f64 * dt);
        let q = lin.q()[0];
        lin.step(&[load(t1)]);
        input += g * (0.5 * (load(t0) + load(t1)) - l0) * (lin.q()[0] - q);
        // the observed DOF is uy = q / sqrt(m)
        assert!((lin.observed()[UY] - lin.q()[0] / m.sqrt()).abs() <= 1e-15 * lin.q()[0].abs().max(1e-12));
    }
    assert!(input > 0.0 && lin.energy.modal_damping_j > 0.0);
    assert!(
        (lin.energy.input_j - input).abs() <= 1e-9 * input,
        "input {} vs {input}",
        lin.energy.input_j
    );
    let balance = lin.mechanical_energy() - e0 - (lin.energy.input_j - lin.energy.modal_damping_j);
    assert!(balance.abs() <= 1e-9 * input, "energy balance off by {balance:e} J");
}
