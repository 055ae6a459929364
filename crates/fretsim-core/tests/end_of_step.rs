//! The contact outputs a step reports are those of the motion it ends
//! with: the sliding velocity of a contact (from which the work rate
//! `F_n |v|` and the friction power `-f . v` are formed) is the velocity of
//! the step's end state, not the trial velocity of the force solve's last
//! evaluation, which differs from it by `(2/dt) G` times the last change of
//! the force (`SupportContact::end_of_step`).
//!
//! A 1 kg mass pressed on a stop (K = 1e7 N/m) by 10 N and pulled along it
//! by `2 sin(2 pi 20 t)` N, twice its friction capacity mu Fn = 1 N, so that
//! it slides and sticks in turn; a loose force tolerance (1e-3) makes the
//! difference between the two velocities large (about 1e-5 of the sliding
//! velocity).

use fretsim_core::canonical::{rigid_mass_on_a_stop, single_node_stop};
use fretsim_core::case::Friction;
use fretsim_core::integrator::Integrator;

const K: f64 = 1.0e7; // N/m
const FN: f64 = 10.0; // N
const DT: f64 = 1.0e-5; // s

#[test]
fn the_reported_sliding_velocity_is_that_of_the_step_end() {
    let laws = [
        Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        },
        Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-4,
        },
        Friction::SpringDamper {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            stiffness_n_per_m: 1e5,
            damping_n_s_per_m: 0.0,
        },
    ];
    for friction in laws {
        let mut supports = vec![single_node_stop(0.0, K, 0.0, friction)];
        let mut integ = Integrator::new(rigid_mass_on_a_stop(), DT, 1e-3, 100, &mut supports);
        let load = |t: f64| [FN, 0.2 * FN * (2.0 * std::f64::consts::PI * 20.0 * t).sin()];
        let mut st = integ.initial_state(vec![FN / K, 0.0], vec![0.0, 0.0], &load(0.0), &mut supports);
        let (mut worst, mut vmax, mut sliding_steps) = (0.0f64, 0.0f64, 0);
        let mut power_j = 0.0;
        for k in 1..=10_000 {
            integ.step(&mut st, &load(k as f64 * DT), &mut supports);
            let o = supports[0].outputs()[0];
            assert!(o.normal_n > 0.0, "{friction:?}: the mass stays on the stop");
            // the stop's normal is +y; its tangent t is +z, along mode 1
            // (unit modal mass), and the mass has no axial motion
            let v = st.qd[1];
            worst = worst
                .max((o.slide_velocity[0] - v).abs())
                .max(o.slide_velocity[1].abs());
            vmax = vmax.max(v.abs());
            if !o.sticking {
                sliding_steps += 1;
                power_j -= (o.friction_n[0] * o.slide_velocity[0] + o.friction_n[1] * o.slide_velocity[1]) * DT;
            }
        }
        eprintln!(
            "{friction:?}: largest |v_t - v| {worst:.3e} m/s of {vmax:.3e} m/s, {sliding_steps} sliding steps, friction work {power_j:.4e} J"
        );
        assert!(sliding_steps > 1000, "{friction:?}: the mass slides");
        // (round-off: 1e-11 of the speed; the trial velocity was 1e-6 off)
        assert!(worst <= 1e-10 * vmax, "{friction:?}: {worst:e} m/s");
        // friction takes energy out while sliding (it opposes the velocity
        // it is reported with)
        assert!(power_j > 0.0, "{friction:?}: friction work {power_j:e} J");
    }
}
