//! Newmark average acceleration and the pseudo-force contact loop on
//! single-degree-of-freedom problems with closed-form or independent
//! solutions.

use fretsim_core::case::Friction;
use fretsim_core::integrator::{Integrator, ModalSystem};
use std::f64::consts::PI;

/// Free modes; a single mode gets a unit load pattern (the step's load
/// scalar is its modal force).
fn free_system(omega: Vec<f64>, zeta: Vec<f64>) -> ModalSystem {
    let load_patterns = if omega.len() == 1 { vec![vec![1.0]] } else { vec![] };
    ModalSystem {
        omega,
        zeta,
        contact_shapes: vec![],
        n_contact_dofs: 0,
        load_patterns,
    }
}

#[test]
fn free_damped_oscillator_matches_closed_form() {
    let f = 27.8; // Hz, the HWD05 cantilever's first mode
    let w = 2.0 * PI * f;
    let z = 0.01;
    let q0 = 1e-4; // m kg^1/2
    let dt = 1.0 / f / 400.0;
    let mut integ = Integrator::new(free_system(vec![w], vec![z]), dt, 1e-9, 1, &mut []);
    let mut st = integ.initial_state(vec![q0], vec![0.0], &[0.0], &mut []);
    let wd = w * (1.0 - z * z).sqrt();
    let mut worst: f64 = 0.0;
    for k in 1..=4000 {
        integ.step(&mut st, &[0.0], &mut []);
        let t = k as f64 * dt;
        let exact = q0 * (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin());
        worst = worst.max((st.q[0] - exact).abs());
    }
    // period elongation of average acceleration: (w dt)^2 / 12 per period,
    // phase error after 10 periods ~ 2 pi 10 (w dt)^2/12 = 1.3e-3 rad
    assert!(worst < 2e-3 * q0, "max deviation {:.3e} of amplitude {q0:e}", worst);
}

#[test]
fn harmonic_steady_state_amplitude() {
    let w = 2.0 * PI * 100.0;
    let z = 0.02;
    let wf = 0.8 * w;
    let p0 = 1.0;
    let dt = 2.0 * PI / wf / 200.0;
    let mut integ = Integrator::new(free_system(vec![w], vec![z]), dt, 1e-9, 1, &mut []);
    let mut st = integ.initial_state(vec![0.0], vec![0.0], &[0.0], &mut []);
    let n = (4.0 / (z * w) * 3.0 / dt) as usize; // settle ~ 12 time constants
    let mut amp: f64 = 0.0;
    for k in 1..=n + 2000 {
        let t = k as f64 * dt;
        integ.step(&mut st, &[p0 * (wf * t).sin()], &mut []);
        if k > n {
            amp = amp.max(st.q[0].abs());
        }
    }
    let r = wf / w;
    let exact = p0 / (w * w) / ((1.0 - r * r).powi(2) + (2.0 * z * r).powi(2)).sqrt();
    assert!((amp - exact).abs() < 2e-3 * exact, "amplitude {amp:e} vs {exact:e}");
}

#[test]
fn average_acceleration_conserves_energy_without_damping() {
    let omega: Vec<f64> = [27.8, 174.3, 488.0, 956.2].iter().map(|f| 2.0 * PI * f).collect();
    let n = omega.len();
    let dt = 2e-5; // coarse for the top mode: w dt = 0.12
    let mut integ = Integrator::new(free_system(omega, vec![0.0; n]), dt, 1e-9, 1, &mut []);
    let mut st = integ.initial_state(
        vec![1e-4, -3e-5, 2e-6, 1e-6],
        vec![0.01, 0.0, -0.02, 0.003],
        &[],
        &mut [],
    );
    let e0 = integ.mechanical_energy(&st);
    let mut drift: f64 = 0.0;
    for _ in 0..200_000 {
        integ.step(&mut st, &[], &mut []);
        drift = drift.max((integ.mechanical_energy(&st) - e0).abs() / e0);
    }
    // exact in exact arithmetic; what remains is round-off, growing by about
    // 3e-16 per step
    assert!(drift < 1e-9, "relative energy drift {drift:e}");
}

/// A free mass `m` hitting a stiff stop at velocity `v0`: returns the
/// contact duration and the rebound velocity.
fn bounce(m: f64, k: f64, alpha: f64, v0: f64, dt: f64) -> (f64, f64) {
    let mut supports = vec![fretsim_core::canonical::single_node_stop(0.0, k, alpha, Friction::None)];
    // one rigid-body mode moving uy; mass-normalised shape 1/sqrt(m)
    let mut shapes = vec![0.0; 6];
    shapes[1] = 1.0 / m.sqrt();
    let sys = ModalSystem {
        omega: vec![0.0],
        zeta: vec![0.0],
        contact_shapes: shapes,
        n_contact_dofs: 6,
        load_patterns: vec![],
    };
    let mut integ = Integrator::new(sys, dt, 1e-12, 100, &mut supports);
    // start just off the stop, moving toward it
    let y0 = -v0 * 10.0 * dt;
    let mut st = integ.initial_state(vec![y0 * m.sqrt()], vec![v0 * m.sqrt()], &[], &mut supports);
    let mut contact_steps = 0usize;
    let mut was_in = false;
    let mut left = false;
    for _ in 0..1_000_000 {
        integ.step(&mut st, &[], &mut supports);
        let on = supports[0].outputs()[0].normal_n > 0.0;
        if on {
            contact_steps += 1;
        }
        if was_in && !on {
            left = true;
        }
        was_in = on;
        if left && st.u_c[1] < -v0 * 20.0 * dt {
            break;
        }
    }
    assert!(left, "the mass never left the stop");
    assert_eq!(integ.stats.capped_steps, 0);
    (contact_steps as f64 * dt, st.v_c[1])
}

#[test]
fn impact_on_stiff_stop_lasts_half_a_period() {
    let (m, k, v0): (f64, f64, f64) = (0.32 * 0.617, 1e6, 0.05);
    let expected = PI * (m / k).sqrt();
    let dt = expected / 500.0;
    let (dur, v1) = bounce(m, k, 0.0, v0, dt);
    assert!(
        (dur - expected).abs() <= 2.0 * dt,
        "contact {dur:e} s vs pi sqrt(m/K) = {expected:e} s"
    );
    // elastic: rebound speed equals impact speed
    assert!((v1 + v0).abs() < 1e-4 * v0, "rebound {v1} vs {}", -v0);
}

/// Independent reference: the Hunt-Crossley bounce by RK4 with a fine step.
fn hunt_crossley_reference(m: f64, k: f64, alpha: f64, v0: f64) -> f64 {
    let h = PI * (m / k).sqrt() / 200_000.0;
    let (mut x, mut v) = (0.0f64, v0);
    let acc = |x: f64, v: f64| {
        if x > 0.0 {
            -(k * x * (1.0 + 1.5 * alpha * v)).max(0.0) / m
        } else {
            0.0
        }
    };
    loop {
        let (k1x, k1v) = (v, acc(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if x < 0.0 && v < 0.0 {
            return -v / v0;
        }
    }
}

#[test]
fn hunt_crossley_restitution_matches_independent_integration() {
    let (m, k, v0): (f64, f64, f64) = (0.2, 1e6, 0.05);
    for alpha in [0.5, 2.0, 5.0] {
        let e_ref = hunt_crossley_reference(m, k, alpha, v0);
        let dt = PI * (m / k).sqrt() / 1000.0;
        let (_, v1) = bounce(m, k, alpha, v0, dt);
        let e = -v1 / v0;
        assert!((e - e_ref).abs() < 2e-3, "alpha {alpha}: e = {e} vs reference {e_ref}");
        // and the classical small-damping estimate e ~ 1 - alpha v0
        if alpha * v0 <= 0.1 {
            assert!(
                (e - (1.0 - alpha * v0)).abs() < 0.1 * alpha * v0,
                "alpha {alpha}: e = {e}"
            );
        }
    }
}
