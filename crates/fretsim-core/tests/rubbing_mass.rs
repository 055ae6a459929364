//! Rubbing mass with an analytic work rate (the Code_Aster test SDND104 of
//! the physics notes): a 1 kg mass pressed on a moving base with 10 N,
//! mu = 0.1, base acceleration A sin(2 pi t), normal work rate averaged over
//! 4 s to 12 s. It runs through the same support contact and integrator code
//! path as the tube: a two-mode modal system (normal y, tangential z, both
//! rigid-body) with a single-point flat-bar contact.

use fretsim_core::case::Friction;
use fretsim_core::integrator::{Integrator, ModalSystem};

const K: f64 = 1.0e7; // contact stiffness, N/m
const FN: f64 = 10.0; // normal force, N

/// Normal work rate (W) and friction power (W) over 4-12 s.
fn rubbing_mass(friction: Friction, a: f64, dt: f64) -> (f64, f64) {
    let mut supports = vec![fretsim_core::canonical::single_node_stop(0.0, K, 0.0, friction)];
    // contact DOFs ux, uy, uz, rx, sy, sz; mode 0 moves uy, mode 1 moves uz
    let mut shapes = vec![0.0; 12];
    shapes[2] = 1.0; // uy, mode 0
    shapes[2 * 2 + 1] = 1.0; // uz, mode 1
    let sys = ModalSystem {
        omega: vec![0.0, 0.0],
        zeta: vec![0.0, 0.0],
        contact_shapes: shapes,
        n_contact_dofs: 6,
        // the load scalars are the two modal forces
        load_patterns: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
    };
    let mut integ = Integrator::new(sys, dt, 1e-9, 100, &mut supports);
    let force = |t: f64| [FN, -a * (2.0 * std::f64::consts::PI * t).sin()];
    let mut st = integ.initial_state(vec![FN / K, 0.0], vec![0.0, 0.0], &force(0.0), &mut supports);
    let n = (12.0 / dt).round() as usize;
    let n0 = (4.0 / dt).round() as usize;
    let (mut w, mut pf) = (0.0, 0.0);
    for k in 1..=n {
        let t = k as f64 * dt;
        integ.step(&mut st, &force(t), &mut supports);
        if k > n0 {
            let o = supports[0].outputs()[0];
            let v = o.slide_velocity;
            if !o.sticking {
                w += o.normal_n * (v[0] * v[0] + v[1] * v[1]).sqrt();
            }
            pf -= o.friction_n[0] * v[0] + o.friction_n[1] * v[1];
        }
    }
    let m = (n - n0) as f64;
    eprintln!(
        "capped steps: {}, mean iterations {:.2}",
        integ.stats.capped_steps,
        integ.stats.mean_iterations()
    );
    // stick/slip switches may chatter at a step; they must stay rare
    assert!(
        integ.stats.capped_steps <= 10,
        "{} steps hit the iteration cap",
        integ.stats.capped_steps
    );
    (w / m, pf / m)
}

const REFERENCE: [(f64, f64); 4] = [(15.0, 15.2671), (1.5, 0.409062), (1.01, 2.26164e-4), (0.99, 0.0)];

fn check(friction: Friction, tol: f64, dt: f64) {
    for (a, wref) in REFERENCE {
        let (w, pf) = rubbing_mass(friction, a, dt);
        eprintln!("{friction:?} A = {a}: W_N = {w:.6e} W (reference {wref:.6e}), friction power {pf:.6e} W");
        if wref == 0.0 {
            assert_eq!(w, 0.0, "A = {a}: permanent stick must give exactly zero work rate");
        } else {
            let rel = (w - wref).abs() / wref;
            assert!(
                rel < tol,
                "A = {a}: W_N = {w} vs {wref}, relative error {rel:.2e} > {tol:e}"
            );
        }
    }
}

#[test]
fn force_balance_friction_matches_analytic_work_rate() {
    check(
        Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-6,
        },
        1e-3,
        1e-5,
    );
}

#[test]
fn spring_damper_friction_matches_analytic_work_rate() {
    check(
        Friction::SpringDamper {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            stiffness_n_per_m: 1e7,
            damping_n_s_per_m: 2.0 * (1e7f64).sqrt(),
        },
        1e-3,
        1e-5,
    );
}

/// The velocity-limited model cannot stick: below V0 the mass creeps, so
/// the work rate stays finite at A = 0.99 and deviates where the exact
/// solution sticks. Measured here with V0 = 1 mm/s: 0.001 % at A = 15,
/// 2.3 % at A = 1.5 (asserted within 0.5 % and 3 %), and 6.3e-3 W instead
/// of 0 at A = 0.99.
#[test]
fn velocity_limited_friction_is_close_to_analytic_work_rate() {
    let law = Friction::VelocityLimited {
        mu: 0.1,
        v0_m_per_s: 1e-3,
    };
    for (a, wref, tol) in [(15.0, 15.2671, 5e-3), (1.5, 0.409062, 3e-2)] {
        let (w, _) = rubbing_mass(law, a, 1e-5);
        let rel = (w - wref).abs() / wref;
        eprintln!(
            "VLFM A = {a}: W_N = {w:.6e} W (reference {wref:.6e}, {:.3} %)",
            rel * 100.0
        );
        assert!(rel < tol, "A = {a}: relative deviation {rel:.3e} > {tol:e}");
    }
    let (w, _) = rubbing_mass(law, 0.99, 1e-5);
    eprintln!("VLFM A = 0.99: W_N = {w:.3e} W (exact solution sticks: 0)");
    assert!(w > 0.0, "VLFM creeps below V0, so it cannot give exactly zero");
}
