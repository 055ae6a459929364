//! Static and dynamic friction (mu_s > mu_d) at the moment of break-away:
//! a 1 kg mass pressed on a bar with Fn = 10 N and pulled along it by a
//! force growing at R = 10 N/s. It sticks until the pull reaches mu_s Fn,
//! at `t_b = mu_s Fn / R`, then slides against mu_d Fn:
//! `m v(t) = R (t^2 - t_b^2) / 2 - mu_d Fn (t - t_b)` for `t > t_b`.
//! Same carrier as the rubbing mass (two rigid-body modes, normal y and
//! tangential z, a single-point flat bar), through the support contact and
//! the integrator. The rubbing-mass and pressed-tube tests use
//! mu_s = mu_d, where a law that never sticks statically gives the same
//! answer.

use fretsim_core::case::Friction;
use fretsim_core::integrator::Integrator;

const K: f64 = 1.0e7; // contact stiffness, N/m
const FN: f64 = 10.0; // normal force, N
const MU_S: f64 = 0.15;
const MU_D: f64 = 0.1;
const R: f64 = 10.0; // pull rate, N/s
const DT: f64 = 1e-5; // s

/// Tangential displacement (m) and velocity (m/s) of the mass at `times`.
fn pulled_mass(friction: Friction, times: &[f64]) -> Vec<(f64, f64)> {
    let mut supports = vec![fretsim_core::canonical::single_node_stop(0.0, K, 0.0, friction)];
    let sys = fretsim_core::canonical::rigid_mass_on_a_stop();
    let mut integ = Integrator::new(sys, DT, 1e-9, 100, &mut supports);
    let force = |t: f64| [FN, R * t];
    let mut st = integ.initial_state(vec![FN / K, 0.0], vec![0.0, 0.0], &force(0.0), &mut supports);
    let mut out = Vec::new();
    let mut k = 0usize;
    for &t in times {
        let n = (t / DT).round() as usize;
        while k < n {
            k += 1;
            integ.step(&mut st, &force(k as f64 * DT), &mut supports);
        }
        out.push((st.q[1], st.qd[1]));
    }
    assert!(
        integ.stats.capped_steps <= 2,
        "{} capped steps",
        integ.stats.capped_steps
    );
    out
}

/// Held until mu_s Fn, then the closed-form sliding velocity. Before the
/// break-away the mass has not moved beyond the adherence spring's
/// stretch mu_s Fn / K_a (spring-damper; 1.5e-6 m) or at all
/// (force-balance; 1e-9 m allowed for the force tolerance). After it, the
/// velocity at 1.2 t_b and 1.7 t_b is within 1e-3 of the closed form (the
/// break-away is located within a step, 1e-5 s, which shifts the velocity
/// by (mu_s - mu_d) Fn dt / m = 5e-6 m/s, 5e-4 of it at 1.2 t_b; the
/// spring-damper's released spring stretch is 1.5e-6 m).
#[test]
fn a_pulled_mass_breaks_away_at_mu_s_fn_and_slides_against_mu_d_fn() {
    let ka = 1e6;
    let laws = [
        (
            Friction::ForceBalance {
                mu_static: MU_S,
                mu_dynamic: MU_D,
                v0_m_per_s: 1e-4,
            },
            1e-9,
        ),
        (
            Friction::SpringDamper {
                mu_static: MU_S,
                mu_dynamic: MU_D,
                stiffness_n_per_m: ka,
                damping_n_s_per_m: 2.0 * ka.sqrt(),
            },
            1.01 * MU_S * FN / ka,
        ),
    ];
    let tb = MU_S * FN / R;
    let v_exact = |t: f64| R * (t * t - tb * tb) / 2.0 - MU_D * FN * (t - tb);
    for (law, held) in laws {
        let times = [0.5 * tb, 0.95 * tb, 1.2 * tb, 1.7 * tb];
        let r = pulled_mass(law, &times);
        eprintln!("{law:?}: {r:?}");
        for (t, (x, _)) in times[..2].iter().zip(&r[..2]) {
            assert!(
                x.abs() <= held,
                "{law:?}: moved {x:e} m at {t} s, before the break-away"
            );
        }
        for (t, (_, v)) in times[2..].iter().zip(&r[2..]) {
            let want = v_exact(*t);
            assert!(
                (v - want).abs() <= 1e-3 * want,
                "{law:?}: v = {v} m/s at {t} s, closed form {want} m/s"
            );
        }
    }
}
