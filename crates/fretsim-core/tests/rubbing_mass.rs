//! Rubbing mass with an analytic work rate (the Code_Aster test SDND104 of
//! the physics notes): a 1 kg mass pressed on a moving base with 10 N,
//! mu = 0.1, base acceleration A sin(2 pi t), normal work rate averaged over
//! 4 s to 12 s. It runs through the same support contact and integrator code
//! path as the tube: a two-mode modal system (normal y, tangential z, both
//! rigid-body) with a single-point flat-bar contact.

use fretsim_core::case::Friction;
use fretsim_core::integrator::Integrator;

const K: f64 = 1.0e7; // contact stiffness, N/m
const FN: f64 = 10.0; // normal force, N
const MU: f64 = 0.1; // friction coefficient of the reference

/// Normal work rate (W) and friction power (W) over 4-12 s.
fn rubbing_mass(friction: Friction, a: f64, dt: f64) -> (f64, f64) {
    let mut supports = vec![fretsim_core::canonical::single_node_stop(0.0, K, 0.0, friction)];
    let sys = fretsim_core::canonical::rigid_mass_on_a_stop();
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

/// Check W_N and the friction power against the analytic solution: the
/// mass slides at mu Fn against its velocity, so the friction power is
/// mu W_N of the reference. In permanent stick the exact friction power is
/// 0; an adherence spring-damper (K_a, C_a) holding the mass lets it
/// vibrate by at most mu Fn / K_a at 1 Hz, which dissipates at most
/// `stick_power_w` = C_a (2 pi mu Fn / K_a)^2.
fn check(friction: Friction, tol: f64, dt: f64, stick_power_w: f64) {
    for (a, wref) in REFERENCE {
        let (w, pf) = rubbing_mass(friction, a, dt);
        eprintln!("{friction:?} A = {a}: W_N = {w:.6e} W (reference {wref:.6e}), friction power {pf:.6e} W");
        if wref == 0.0 {
            assert_eq!(w, 0.0, "A = {a}: permanent stick must give exactly zero work rate");
            assert!(
                (-1e-15..=stick_power_w + 1e-15).contains(&pf),
                "A = {a}: friction power {pf:e} W in permanent stick"
            );
        } else {
            let rel = (w - wref).abs() / wref;
            assert!(
                rel < tol,
                "A = {a}: W_N = {w} vs {wref}, relative error {rel:.2e} > {tol:e}"
            );
            let pref = MU * wref;
            let rel = (pf - pref).abs() / pref;
            assert!(
                rel < tol,
                "A = {a}: friction power {pf} W vs mu W_N = {pref} W, relative error {rel:.2e} > {tol:e}"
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
        0.0,
    );
}

#[test]
fn spring_damper_friction_matches_analytic_work_rate() {
    let (ka, ca) = (1e7, 2.0 * (1e7f64).sqrt());
    check(
        Friction::SpringDamper {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            stiffness_n_per_m: ka,
            damping_n_s_per_m: ca,
        },
        1e-3,
        1e-5,
        ca * (2.0 * std::f64::consts::PI * MU * FN / ka).powi(2),
    );
}

/// The velocity-limited model cannot stick: below V0 the mass creeps, so
/// the work rate stays finite at A = 0.99 and deviates where the exact
/// solution sticks. Measured here with V0 = 1 mm/s: 0.001 % at A = 15,
/// 2.3 % at A = 1.5, and 6.3e-3 W instead of 0 at A = 0.99.
///
/// The bounds, from the model: at A = 15 the mass slides throughout and
/// the friction is short of mu Fn only around the two velocity reversals
/// of a period, for V0 / a ~ 1e-4 s each (a ~ 10 m/s^2 there); the
/// impulse missed, mu Fn V0 / a, shifts the velocity (amplitude ~2.4 m/s)
/// by ~1e-5 of itself: asserted within 5e-4. At A = 1.5 the exact
/// solution sticks for much of each period, where the mass creeps at up
/// to V0 A / (mu g) = 1.5 V0; over half a period that adds Fn 1.5 V0 / 2 =
/// 7.5e-3 W, 1.8 % of W_N, and the creep shifts the slips that follow by a
/// like amount: a few per cent, asserted within 3 %. The sharper check is
/// that the deviation is of first order in V0: a tenth of it with V0 =
/// 0.1 mm/s (measured 0.23 %; the ratio is asserted within 0.05-0.2).
#[test]
fn velocity_limited_friction_is_close_to_analytic_work_rate() {
    let law = |v0| Friction::VelocityLimited { mu: MU, v0_m_per_s: v0 };
    let mut dev = Vec::new();
    for (a, wref, tol, v0) in [
        (15.0, 15.2671, 5e-4, 1e-3),
        (1.5, 0.409062, 3e-2, 1e-3),
        (1.5, 0.409062, 3e-3, 1e-4),
    ] {
        let (w, pf) = rubbing_mass(law(v0), a, 1e-5);
        let rel = (w - wref).abs() / wref;
        eprintln!(
            "VLFM V0 = {v0} m/s, A = {a}: W_N = {w:.6e} W (reference {wref:.6e}, {:.3} %), friction power {pf:.6e} W",
            rel * 100.0
        );
        assert!(rel < tol, "A = {a}: relative deviation {rel:.3e} > {tol:e}");
        // |F| = mu Fn min(|v| / V0, 1) <= mu Fn at every step
        assert!(
            pf <= MU * w * (1.0 + 1e-12) && pf > 0.0,
            "friction power {pf} vs mu W_N {}",
            MU * w
        );
        assert!((pf - MU * wref).abs() < tol * MU * wref, "friction power {pf} W");
        dev.push(rel);
    }
    let order = dev[2] / dev[1];
    assert!(
        (0.05..0.2).contains(&order),
        "the deviation must fall with V0 to first order: ratio {order} for V0 / 10"
    );
    let (w, _) = rubbing_mass(law(1e-3), 0.99, 1e-5);
    eprintln!("VLFM A = 0.99: W_N = {w:.3e} W (exact solution sticks: 0)");
    assert!(w > 0.0, "VLFM creeps below V0, so it cannot give exactly zero");
}
