//! The force solve's acceptance after one evaluation: a step whose first
//! iterate (the force extrapolated from the last two steps) was close
//! enough is accepted with the error estimate `rho / (1 - rho) |F(f_0) -
//! f_0| <= eps_F |F(f_0)|`, `rho` the largest contraction factor of the
//! recent steps (docs/theory.md §4). These tests step a 1 kg mass pressed
//! on a stop (K = 1e7 N/m) by a static force of 10 N with a 100 Hz
//! modulation, at a step whose contraction factor `K dt^2 / 4m` is 0.02,
//! and compare every step's accepted force with the fixed point of the
//! same step solved from the same state to 1e-13.

use fretsim_core::canonical::{rigid_mass_on_a_stop, single_node, single_node_stop, support};
use fretsim_core::case::{Bar, ContactModel, Friction, Support, SupportGeometry};
use fretsim_core::contact::SupportContact;
use fretsim_core::integrator::{Integrator, State};

const M: f64 = 1.0; // kg (the carrier's unit modal mass)
const K: f64 = 1.0e7; // N/m
const FN: f64 = 10.0; // N
const EPS_F: f64 = 1.0e-4;
/// Force-balance friction, mu = 0.1.
const FBFM: Friction = Friction::ForceBalance {
    mu_static: 0.1,
    mu_dynamic: 0.1,
    v0_m_per_s: 1e-4,
};

/// The step of contraction factor `rho = K dt^2 / (4 m)` on the stop.
fn dt_for(rho: f64) -> f64 {
    (4.0 * M * rho / K).sqrt()
}

struct Record {
    /// Largest `|f - f*| / |f*|` over the steps, in units of eps_F.
    worst: f64,
    /// Steps accepted after one evaluation, of `steps`.
    single: u64,
    steps: u64,
}

/// Step the mass with eps_F = 1e-4 under the modal loads `load(t)` and,
/// from the same state before each step, a copy of the supports with a
/// solve to 1e-13; compare the forces of each step.
fn pressed_mass(friction: Friction, alpha: f64, rho: f64, load: impl Fn(f64) -> [f64; 2], steps: usize) -> Record {
    pressed_on(single_node_stop(0.0, K, alpha, friction), rho, load, steps)
}

/// [`pressed_mass`] on the support `stop`.
fn pressed_on(stop: SupportContact, rho: f64, load: impl Fn(f64) -> [f64; 2], steps: usize) -> Record {
    pressed_on_at(stop, rho, load, steps, [FN / K, 0.0])
}

/// [`pressed_on`] from the modal displacements `q0` (m: `u_y`, `u_z`).
fn pressed_on_at(stop: SupportContact, rho: f64, load: impl Fn(f64) -> [f64; 2], steps: usize, q0: [f64; 2]) -> Record {
    let dt = dt_for(rho);
    let mut supports: Vec<SupportContact> = vec![stop];
    let mut loose = Integrator::new(rigid_mass_on_a_stop(), dt, EPS_F, 100, &mut supports);
    let mut tight_supports = supports.clone();
    let mut tight = Integrator::new(rigid_mass_on_a_stop(), dt, 1e-13, 200, &mut tight_supports);
    let mut st: State = loose.initial_state(q0.to_vec(), vec![0.0, 0.0], &load(0.0), &mut supports);
    let mut worst = 0.0f64;
    let mut single = 0;
    for k in 1..=steps {
        let t = k as f64 * dt;
        let mut st_ref = st.clone();
        let mut sup_ref = supports.clone();
        tight.step(&mut st_ref, &load(t), &mut sup_ref);
        let before = loose.stats.total_iterations;
        loose.step(&mut st, &load(t), &mut supports);
        if loose.stats.total_iterations - before == 1 {
            single += 1;
        }
        let norm = st_ref.f_c.iter().map(|x| x * x).sum::<f64>().sqrt();
        let err = st
            .f_c
            .iter()
            .zip(&st_ref.f_c)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(norm > 0.0, "the mass stays on the stop (step {k})");
        // after the first steps, where nothing was measured yet
        if k > 20 {
            worst = worst.max(err / norm / EPS_F);
        }
    }
    assert_eq!(loose.stats.capped_steps, 0);
    Record {
        worst,
        single,
        steps: steps as u64,
    }
}

/// The modulated press: `FN (1 + a sin(2 pi 100 t))` along the stop's
/// normal, and a pull `p FN sin(2 pi 30 t)` along it.
fn press(a: f64, p: f64) -> impl Fn(f64) -> [f64; 2] {
    move |t: f64| {
        let w = 2.0 * std::f64::consts::PI;
        [FN * (1.0 + a * (w * 100.0 * t).sin()), p * FN * (w * 30.0 * t).sin()]
    }
}

/// Point stops of stiffness K on the unit mass, no impact damping, at
/// `(normal angle in deg, clearance in m)` each.
fn stops(name: &str, bars: &[(f64, f64)], friction: Friction) -> SupportContact {
    let geometry = SupportGeometry::Bars(
        bars.iter()
            .map(|&(deg, c)| Bar {
                normal_angle_rad: deg.to_radians(),
                clearance_m: c,
            })
            .collect(),
    );
    let s = Support {
        name: name.into(),
        contact_stiffness_n_per_m: K,
        damping_alpha_s_per_m: 0.0,
        friction,
        ..support(0, geometry, ContactModel::Point)
    };
    SupportContact::new(&single_node(), &s)
}

/// A linear stop without friction or damping: the step's map `f -> F(f)`
/// is affine with the factor `K G = rho`, so the estimate is exact and the
/// accepted force is within eps_F of the fixed point. The steps accepted
/// after one evaluation are those whose extrapolated force was close
/// enough: at most 32 in 33 (a measuring step after 32 without a
/// measurement), and at least a quarter for the fast contractions (the
/// undamped 500 Hz oscillation of the mass on the stop, 11-45 steps per
/// period, keeps the extrapolation from doing better); with `rho = 0.1`
/// the bound is 11 times looser than the residual, and few pass.
#[test]
fn a_linear_stop_accepts_after_one_evaluation_within_the_tolerance() {
    let runs: Vec<_> = [0.005, 0.02, 0.1]
        .into_iter()
        .map(|rho| {
            let r = pressed_mass(Friction::None, 0.0, rho, press(0.5, 0.0), 3000);
            let share = r.single as f64 / r.steps as f64;
            eprintln!(
                "rho {rho}: largest error {:.3} eps_F, {:.3} of the steps after one evaluation",
                r.worst, share
            );
            (rho, r.worst, share)
        })
        .collect();
    for (rho, worst, share) in runs {
        assert!(worst <= 1.0 + 1e-6, "rho {rho}: error {worst} eps_F");
        assert!(share <= 32.0 / 33.0 + 0.001, "rho {rho}: {share}");
        if rho <= 0.02 {
            assert!(share > 0.25, "rho {rho}: {share}");
        }
    }
}

/// Nonlinear maps: Hunt-Crossley damping (alpha = 0.5 s/m) and
/// force-balance friction with a pull that makes the mass stick and slip
/// (up to 1.5 mu Fn). The estimate is no longer exact; the accepted force
/// must stay within 1.5 eps_F of the fixed point (measured: 0.96). With the
/// window's factor taken from the ratio of the second residual to the
/// first, which the friction force's one-iteration convergence makes an
/// underestimate, the friction cases reached 4.0 eps_F.
#[test]
fn damping_and_stick_slip_keep_the_accepted_force_within_the_tolerance() {
    let runs: Vec<_> = [(Friction::None, 0.5, 0.0), (FBFM, 0.0, 0.15), (FBFM, 0.5, 0.15)]
        .into_iter()
        .map(|(friction, alpha, pull)| {
            let r = pressed_mass(friction, alpha, 0.02, press(0.5, pull), 3000);
            let share = r.single as f64 / r.steps as f64;
            eprintln!(
                "{friction:?}, alpha {alpha}: largest error {:.3} eps_F, {:.3} after one evaluation",
                r.worst, share
            );
            (friction, alpha, r.worst, share)
        })
        .collect();
    for (friction, alpha, worst, share) in runs {
        assert!(worst <= 1.5, "{friction:?}, alpha {alpha}: error {worst} eps_F");
        assert!(share > 0.25, "{friction:?}, alpha {alpha}: {share}");
    }
}

/// Two stops along the same normal, the second `c2` behind the first
/// (K = 1e7 N/m each, no friction, no damping): the modulated press
/// (10 N +- 50 %) brings the mass onto the second one and off it again
/// every cycle, and on both the map of the contact forces contracts by
/// twice the factor of one stop. The first-iteration estimate takes its
/// factor from the steps measured in the configuration the step starts
/// in; with one window for all configurations, the factors of the one-stop
/// steps vouched for the two-stop ones and a force accepted after one
/// evaluation was up to 1.81 eps_F off the fixed point (c2 = 1.2 um,
/// rho = 0.02; 0.96 now).
#[test]
fn a_second_stop_engaging_keeps_the_accepted_force_within_the_tolerance() {
    let two_stops = |c2: f64| stops("two stops", &[(0.0, 0.0), (0.0, c2)], Friction::None);
    for (rho, behind) in [(0.02, 1.2), (0.02, 1.05), (0.05, 1.1)] {
        // the static press puts the mass FN / K onto the first stop
        let r = pressed_on(two_stops(behind * FN / K), rho, press(0.5, 0.0), 6000);
        let share = r.single as f64 / r.steps as f64;
        eprintln!(
            "rho {rho}, second stop at {behind} FN / K: largest error {:.3} eps_F, {share:.3} after one evaluation",
            r.worst
        );
        assert!(r.worst <= 1.0, "rho {rho}, {behind}: error {} eps_F", r.worst);
        if rho <= 0.02 {
            assert!(share > 0.15, "rho {rho}, {behind}: {share}");
        }
    }
}

/// The mass pressed into a V (two bars, normals at 30 and 150 deg from +y
/// toward +z, K = 1e7 N/m each, no clearance) by a static 10 N along +z
/// with a 50 % modulation at 100 Hz, and pulled along y at 30 Hz by up to
/// 0.2 of the press, with force-balance friction (mu = 0.1): each bar
/// carries the press and sticks or slides on its own, and a sliding force
/// turns with its velocity. The step's map is no longer close to affine
/// and the estimate `rho / (1 - rho) |F(f_k) - f_k|` is not a bound.
/// Measured: 0.31-0.99 eps_F off the fixed point in every case but the
/// strongest pull at the slowest contraction (0.2 FN, rho = 0.05: 2.26,
/// at the second evaluation, with the same sticking and sliding contacts
/// as the fixed point). With the floor of the second evaluation's
/// estimate the last ratio measured alone, which may be a ratio of the
/// second residual to the first (an underestimate), the pulls of 0.05 and
/// 0.1 FN at rho = 0.05 reached 1.86 and 2.39 eps_F; a factor of 2 or 3 on
/// that estimate left 1.64 and 1.68. docs/theory.md §4 gives what this
/// does to the statistics. Pinned: within 1.5 eps_F up to a pull of 0.1
/// FN, within 3 eps_F at 0.2 FN, and a quarter of the steps or more
/// after one evaluation where the contraction is fast.
#[test]
fn stick_slip_in_a_v_keeps_the_accepted_force_close_to_the_tolerance() {
    let v_support = || stops("v", &[(30.0, 0.0), (150.0, 0.0)], FBFM);
    // at rest in the V under the static press: u_z = 2 FN / K compresses
    // each bar by n_z u_z = FN / K (normal force FN, whose z components
    // FN / 2 add up to the press)
    let q0 = [0.0, 2.0 * FN / K];
    for pull in [0.0, 0.05, 0.1, 0.2] {
        for rho in [0.01, 0.02, 0.05] {
            let load = move |t: f64| {
                let w = 2.0 * std::f64::consts::PI;
                [
                    pull * FN * (w * 30.0 * t).sin(),
                    FN * (1.0 + 0.5 * (w * 100.0 * t).sin()),
                ]
            };
            let r = pressed_on_at(v_support(), rho, load, 3000, q0);
            let share = r.single as f64 / r.steps as f64;
            eprintln!(
                "pull {pull} FN, rho {rho}: largest error {:.3} eps_F, {share:.3} after one evaluation",
                r.worst
            );
            let limit = if pull <= 0.1 { 1.5 } else { 3.0 };
            assert!(r.worst <= limit, "pull {pull}, rho {rho}: error {} eps_F", r.worst);
            if rho <= 0.02 {
                assert!(share > 0.25, "pull {pull}, rho {rho}: {share}");
            }
        }
    }
}
