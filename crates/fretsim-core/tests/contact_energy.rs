//! Energy of the tube/support contact: the distributed finite-width force
//! law is conservative, contact and friction are passive in the paper's pressed
//! set-up, and a tube pressed on a bar sticks below mu Fn and slides above.

use fretsim_core::canonical;
use fretsim_core::case::{
    Bar, Case, ContactModel, Damping, EdgeContact, ForceHistory, ForcingSource, Friction, SupportGeometry,
};
use fretsim_core::contact::{ContactType, SupportContact};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult};
use fretsim_core::tube::{Dof, DOF_PER_NODE};

const C: f64 = 1.0e-5; // clearance (m)
const KG: f64 = 2.0e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)
/// Force-balance friction, mu = 0.1.
const FBFM: Friction = Friction::ForceBalance {
    mu_static: 0.1,
    mu_dynamic: 0.1,
    v0_m_per_s: 1e-4,
};

fn width_support(law: EdgeContact) -> SupportContact {
    let tube = canonical::hwd05_two_span();
    let node = tube.n_nodes() / 2;
    let mut sup = canonical::support(
        node,
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: 0.0,
            clearance_m: C,
        }]),
        ContactModel::FiniteWidth {
            width_m: W,
            gap_stiffness_n_per_m2: KG,
            edge_contact: law,
        },
    );
    sup.friction = Friction::None;
    SupportContact::new(&tube, &sup)
}

/// Contact DOFs of the three support nodes on a closed path: the PCN moves
/// from inside the clearance to a penetration of 3 C while the tube rocks
/// (slope up to 2.5e-3, so that the tube touches the bar beyond the PCN
/// while the PCN is free: edge contact) and bends.
fn path(theta: f64, le: f64, u: &mut [f64]) {
    u.iter_mut().for_each(|x| *x = 0.0);
    let ya = C * (1.0 + 2.0 * theta.cos());
    // not mirror-symmetric: the slope where the PCN crosses the clearance
    // (theta = pi/2, 3 pi/2) is 4.5e-3 on one side and -2.5e-3 on the other
    let slope = 3.5e-3 * theta.sin() + 1.0e-3;
    let bend = 4e-6 * (2.0 * theta).sin();
    for (k, dx) in [-le, 0.0, le].into_iter().enumerate() {
        let o = k * DOF_PER_NODE;
        u[o + Dof::Uy as usize] = ya + slope * dx + bend * (dx / le).powi(2);
        u[o + Dof::Sy as usize] = slope + 2.0 * bend * dx / (le * le);
        // motion the force law must ignore or couple to consistently
        u[o + Dof::Uz as usize] = 2e-6 * theta.sin();
        u[o + Dof::Ux as usize] = 1e-6 * theta.cos();
    }
}

/// Work of the support force around the closed path, by the composite
/// Gauss-Legendre rule (2 points per panel) of `f . du/dtheta`, its
/// absolute-value integral for scale, and the contact types met.
fn loop_work(law: EdgeContact, panels: usize) -> (f64, f64, [bool; 3]) {
    let mut sup = width_support(law);
    let nd = sup.n_dofs();
    let le = canonical::hwd05_two_span().length_m() / 30.0;
    let (mut u, mut up, mut um) = (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
    let v = vec![0.0; nd];
    let zero = vec![0.0; nd];
    let mut f = vec![0.0; nd];
    let (mut work, mut scale) = (0.0, 0.0);
    let mut seen = [false; 3];
    let h = 2.0 * std::f64::consts::PI / panels as f64;
    let g = 0.5 / 3f64.sqrt();
    for p in 0..panels {
        for x in [0.5 - g, 0.5 + g] {
            let th = (p as f64 + x) * h;
            path(th, le, &mut u);
            // du/dtheta by a central difference of the smooth path
            let d = 1e-6;
            path(th + d, le, &mut up);
            path(th - d, le, &mut um);
            sup.evaluate(&u, &v, &zero, 1e5, &mut f);
            let mut p_th = 0.0;
            for i in 0..nd {
                p_th += f[i] * (up[i] - um[i]) / (2.0 * d);
            }
            work += 0.5 * h * p_th;
            scale += 0.5 * h * p_th.abs();
            for o in sup.outputs() {
                if o.normal_n > 0.0 {
                    seen[o.kind.index()] = true;
                }
            }
        }
    }
    (work, scale, seen)
}

#[test]
fn distributed_edge_law_does_no_work_around_a_closed_path() {
    let (work, scale, seen) = loop_work(EdgeContact::Distributed, 40_000);
    eprintln!("distributed: loop work {work:.3e} J, |work| {scale:.3e} J, types {seen:?}");
    assert!(
        seen[ContactType::Edge.index()] && seen[ContactType::Segment.index()],
        "the path must pass through edge and segment states"
    );
    assert!(scale > 0.0);
    assert!(work.abs() <= 1e-9 * scale, "loop work {work:e} J against {scale:e} J");
}

#[test]
fn hwd05_edge_switch_is_not_conservative() {
    // the same path with the paper's switch between the edge spring and the
    // gap stiffness: where the PCN crosses the clearance with the tube
    // tilted, the edge spring's energy K delta_B^2 / 2 differs from the gap
    // stiffness's, and the two crossings differ, so the loop does net work
    let (work, scale, seen) = loop_work(EdgeContact::Hwd05, 40_000);
    eprintln!("hwd05: loop work {work:.3e} J, |work| {scale:.3e} J, types {seen:?}");
    assert!(seen[ContactType::Edge.index()] && seen[ContactType::Segment.index()]);
    assert!(
        work.abs() > 1e-3 * scale,
        "the switch was expected to do net work: {work:e} J against {scale:e} J"
    );
}

/// The paper's set-up: the cantilever pressed by the static drag (Cd = 1)
/// into the V of a rhomboid lattice (bars at 30, 150, 210, 330 deg),
/// finite width 15 mm, 12 modes per plane, 0.8 s.
fn pressed_lattice(friction: Friction, clearance_m: f64, seed: u64) -> Case {
    let mut sup = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        canonical::rhomboid_lattice(clearance_m),
        ContactModel::FiniteWidth {
            width_m: W,
            gap_stiffness_n_per_m2: KG,
            edge_contact: EdgeContact::Distributed,
        },
    );
    sup.friction = friction;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, 0.8, seed);
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = canonical::hwd05_static_drag_n_per_m();
    }
    case.solver.transient_s = 0.3;
    case
}

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn contact_and_friction_are_passive_in_the_pressed_lattice() {
    let laws = [
        ("none", Friction::None),
        (
            "VLFM",
            Friction::VelocityLimited {
                mu: 0.1,
                v0_m_per_s: 1e-4,
            },
        ),
        (
            "SDFM",
            Friction::SpringDamper {
                mu_static: 0.1,
                mu_dynamic: 0.1,
                stiffness_n_per_m: 1e5,
                damping_n_s_per_m: 0.0,
            },
        ),
        ("FBFM", FBFM),
    ];
    // issue cases A (C = 2.43e-6 m, w = 15 mm) and B (C = 1.96e-7 m)
    for clearance in [2.43e-6, 1.96e-7] {
        for (name, law) in laws {
            let r = run(&pressed_lattice(law, clearance, 3));
            let e = &r.energy;
            let s = &r.supports[0];
            eprintln!(
                "C = {clearance:e} m, {name}: input {:.3e} W, contact dissipated {:.3e} W, friction {:.3e} W, W_N {:.3e} W, Newton steps {}",
                e.input_power_w, e.contact_dissipated_power_w, s.total.friction_power_w, s.total.normal_work_rate_w, r.solver.newton_steps
            );
            assert!(
                s.total.contact_ratio > 0.5,
                "{name}: the drag presses the tube on the bars"
            );
            assert!(e.input_power_w > 0.0);
            assert!(
                e.contact_dissipated_power_w >= -1e-3 * e.input_power_w,
                "{name}: contact puts energy in: {:e} W against {:e} W",
                e.contact_dissipated_power_w,
                e.input_power_w
            );
            assert!(
                s.total.friction_power_w >= -2e-3 * e.input_power_w,
                "{name}: friction puts energy in: {:e} W",
                s.total.friction_power_w
            );
            assert_eq!(r.solver.capped_steps, 0);
            // 12 modes per plane tell every contact DOF apart
            assert!(!r.solver.indeterminate_forces, "{name}");
            assert!(
                r.warnings.iter().all(|w| !w.contains("passivity")),
                "{name}: {:?}",
                r.warnings
            );
            assert!(
                e.relative_residual < 1e-9,
                "{name}: energy bookkeeping {:e}",
                e.relative_residual
            );
        }
    }
}

/// The largest friction force relative to the normal force of a support's
/// slots over a run's steps.
struct FrictionWatch {
    largest: f64,
    steps: u64,
}

impl simulation::Observer for FrictionWatch {
    fn on_output(&mut self, view: &simulation::StepView<'_>) {
        self.steps += 1;
        for o in view.supports[0].outputs() {
            if o.normal_n > 0.0 {
                let f = o.friction_n[0].hypot(o.friction_n[1]);
                self.largest = self.largest.max(f / o.normal_n);
            }
        }
    }
}

/// The pressed lattice with its static drag alone (no fluctuating force):
/// the tube starts seated at rest on the bars (the equilibrium of its
/// normal forces) and nothing moves it, so force-balance friction has
/// nothing to oppose. Its force must stay far below its capacity at every
/// step (measured: 3.7e-4 of the normal force, 0.4 % of the capacity, at
/// the paper's step; 4e-7 at the accuracy rule's over 2 s), and the
/// contact must neither take nor give energy: no passivity warning, and a
/// contact power within eps_F of the contact springs' energy per record.
/// With the first state's contact evaluated from a zero force before it,
/// the normal forces' jump from zero gave the friction its capacity,
/// `mu F_n` (ratio 0.1), from the first step on; sticking, it kept it, and
/// at eps_F = 1e-4 later flipped to a sticking force 20 % lower: -3.3e-10
/// W of contact power with no input over a 2 s run, a passivity warning.
#[test]
fn a_tube_seated_by_the_static_drag_alone_keeps_no_friction() {
    let mut case = pressed_lattice(FBFM, 2.43e-6, 1);
    if let ForcingSource::Turbulence { lift, drag, .. } = &mut case.excitation.source {
        *lift = None;
        *drag = None;
    }
    case.solver.output_stride = 1;
    let mut watch = FrictionWatch { largest: 0.0, steps: 0 };
    let r = simulation::run(&case, RunOptions::default(), &mut watch).unwrap_or_else(|e| panic!("{e}"));
    let e = &r.energy;
    let s = &r.supports[0];
    eprintln!(
        "largest friction / normal force {:.3e} over {} steps; contact dissipated {:.3e} W, friction {:.3e} W, F_n {:.4} N; {:?}",
        watch.largest, watch.steps, e.contact_dissipated_power_w, s.total.friction_power_w, s.total.rms_impact_force_n, r.warnings
    );
    assert_eq!(e.input_power_w, 0.0);
    assert!(watch.steps > 1000);
    assert_eq!(s.total.contact_ratio, 1.0, "the drag seats the tube on the bars");
    assert!(watch.largest < 1e-2, "friction {} of the normal force", watch.largest);
    // the contact springs hold about U = F_n^2 / (2 K_g w) = 1.3e-8 J at
    // either end of the record; the contact power is their difference and
    // the work, each accurate to eps_F: within eps_F 2 U / T (5.2e-14 W at
    // eps_F = 1e-6 over the 0.5 s record; measured -3.2e-14 W, and
    // -3.3e-10 W of a 2 s record at 1e-4 with the friction at capacity)
    let u_springs = s.total.rms_impact_force_n.powi(2) / (2.0 * KG * W);
    let record_s = case.solver.duration_s - case.solver.transient_s;
    let bound = case.solver.tolerance * 2.0 * u_springs / record_s;
    assert!(
        e.contact_dissipated_power_w.abs() < bound,
        "contact power {:e} W, bound {bound:e} W",
        e.contact_dissipated_power_w
    );
    assert!(r.warnings.iter().all(|w| !w.contains("passivity")), "{:?}", r.warnings);
}

/// Few modes. The 15 mm support spans the PCN and its two neighbours
/// (elements of 20.6 mm), so its contact DOFs hold 6 bending DOFs per
/// plane (3 displacements, 3 slopes). With fewer modes per plane the
/// retained modes cannot tell them apart, the step flexibility `G` of the
/// contact DOFs is singular, and the force-balance sticking forces of the V
/// are statically indeterminate. The run must still finish (no unconverged
/// step accepted, no divergence), converging on the motion with a warning,
/// and stay passive; with 6 modes per plane `G` is regular and the force
/// itself converges.
#[test]
fn few_modes_in_the_pressed_lattice_converge_and_stay_passive() {
    for per_plane in [1usize, 2, 3, 6] {
        let mut case = pressed_lattice(FBFM, 2.43e-6, 3);
        case.modes.flexural = fretsim_core::case::FlexuralCount::PerPlane(per_plane);
        // the default rule: the paper's (a tenth of the highest mode's
        // period, 3.6 ms with one mode) would step over whole contacts
        case.solver.dt_rule = fretsim_core::timestep::DtRule::Accuracy;
        let r = run(&case);
        let e = &r.energy;
        eprintln!(
            "{per_plane} per plane: dt {:.3e} s, indeterminate {}, mean iterations {:.2}, largest Coulomb sweeps {}, Newton steps {}, contact dissipated {:.3e} W, input {:.3e} W, contact ratio {:.3}",
            r.solver.dt_s,
            r.solver.indeterminate_forces,
            r.solver.mean_iterations,
            r.solver.max_coulomb_sweeps,
            r.solver.newton_steps,
            e.contact_dissipated_power_w,
            e.input_power_w,
            r.supports[0].total.contact_ratio
        );
        assert_eq!(r.solver.capped_steps, 0);
        assert_eq!(r.solver.indeterminate_forces, per_plane < 6, "{per_plane} per plane");
        assert_eq!(
            r.warnings.iter().any(|w| w.contains("cannot tell")),
            per_plane < 6,
            "{:?}",
            r.warnings
        );
        // nor the Coulomb programme its sweep cap (2,000; an
        // ill-conditioned programme ran there on most steps, 500 times
        // slower)
        assert!(
            r.solver.max_coulomb_sweeps <= 100,
            "{per_plane} per plane: {} Coulomb sweeps",
            r.solver.max_coulomb_sweeps
        );
        // the motion test must not need the fallbacks all the time
        assert!(
            r.solver.newton_steps * 100 <= r.solver.steps,
            "{per_plane} per plane: {} of {} steps needed the fallbacks",
            r.solver.newton_steps,
            r.solver.steps
        );
        assert!(
            r.supports[0].total.contact_ratio > 0.5,
            "the drag presses the tube on the bars"
        );
        // the run starts at rest on the static deflection, out of the V, so
        // the transient's contact energy is part of the record: passivity
        // is checked against the tube's stored-energy change (as a power
        // over the analysed record) as well
        let analysed_s = case.solver.duration_s - case.solver.transient_s;
        let scale = e.input_power_w.abs() + e.stored_energy_change_j.abs() / analysed_s;
        assert!(
            e.contact_dissipated_power_w >= -1e-3 * scale,
            "{per_plane} per plane: contact puts energy in: {:e} W",
            e.contact_dissipated_power_w
        );
        // the bookkeeping residual as a power, against the turbulence's
        // reference power W_tur (a stuck one-mode tube takes almost no
        // input power, so the input is no scale for round-off)
        let residual_w = e.relative_residual * e.input_power_w.abs();
        assert!(
            residual_w <= 1e-9 * r.forcing.w_tur_w,
            "energy bookkeeping {residual_w:e} W against W_tur {:e} W",
            r.forcing.w_tur_w
        );
    }
}

/// The HWD05 cantilever on one bar at 90 deg (normal +z) at its tip node,
/// point contact, pressed by a static load `s` (N/m) along +z and driven by
/// a harmonic lift `a sin(2 pi 20 t)` (N/m) along the bar (tangential),
/// 5 % damping. For a propped cantilever under a uniform load q the prop
/// carries 3 q L / 8, so the tip needs a friction force of about
/// (3 L / 8) a to stick against a normal force of (3 L / 8) s: the tube
/// sticks for a < mu s (20 Hz is far below the first pinned mode, 130 Hz).
fn pressed_tube(friction: Friction, a: f64, s: f64) -> Case {
    let tube = canonical::hwd05_cantilever();
    let node = tube.n_nodes() - 1;
    let mut sup = canonical::support(
        node,
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: std::f64::consts::FRAC_PI_2,
            clearance_m: 0.0,
        }]),
        ContactModel::Point,
    );
    sup.friction = friction;
    let mut case = canonical::turbulence_case(tube, vec![sup], 8, 3.0, 1);
    case.damping = Damping::Uniform(0.05);
    let dt = 1e-4;
    let n = (3.2 / dt) as usize;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    // the lift ramps in over 0.2 s so that the start is quiet
    let fy = time_s
        .iter()
        .map(|&t| a * (t / 0.2).min(1.0) * (2.0 * std::f64::consts::PI * 20.0 * t).sin())
        .collect();
    let fz = vec![s; n + 1];
    case.excitation.source = ForcingSource::History(ForceHistory {
        time_s,
        fy_n_per_m: fy,
        fz_n_per_m: fz,
    });
    case.solver.transient_s = 1.0;
    case
}

#[test]
fn a_pressed_tube_sticks_below_mu_fn_and_slides_above() {
    let mu = 0.2;
    let s = 1.0;
    let laws = [
        Friction::SpringDamper {
            mu_static: mu,
            mu_dynamic: mu,
            stiffness_n_per_m: 1e6,
            damping_n_s_per_m: 0.0,
        },
        Friction::ForceBalance {
            mu_static: mu,
            mu_dynamic: mu,
            v0_m_per_s: 1e-4,
        },
    ];
    for law in laws {
        // below: half the sticking limit
        let r = run(&pressed_tube(law, 0.5 * mu * s, s));
        let t = &r.supports[0].total;
        let fn_expected = 3.0 * canonical::hwd05_cantilever().length_m() / 8.0 * s;
        eprintln!(
            "{law:?} stick: Fn {:.4} N (propped cantilever {:.4} N), W_N {:e} W",
            t.mean_impact_force_n, fn_expected, t.normal_work_rate_w
        );
        assert!(t.contact_ratio == 1.0);
        // the prop is the contact spring K = 1e6 N/m in series with the
        // tube's tip compliance L^3 / (3 E I) = 6.8e-4 m/N: Fn is 0.15 %
        // below the rigid prop's (measured 0.13 %); within 0.5 %
        assert!((t.mean_impact_force_n - fn_expected).abs() < 0.005 * fn_expected);
        assert_eq!(t.normal_work_rate_w, 0.0, "{law:?}: the tube must stick for good");
        // above: three times the limit; the tube slides, and the work rate
        // from the contact outputs (Fn |v_slide|) agrees with the friction
        // dissipation of the integrator's energy balance (trapezoidal work
        // of the contact forces on the modal coordinates)
        let r = run(&pressed_tube(law, 3.0 * mu * s, s));
        let t = &r.supports[0].total;
        let from_balance = r.energy.contact_dissipated_power_w / mu;
        let rel = (t.normal_work_rate_w - from_balance).abs() / from_balance;
        eprintln!(
            "{law:?} slide: W_N {:.5e} W, contact dissipation / mu {:.5e} W ({:.2} %)",
            t.normal_work_rate_w,
            from_balance,
            100.0 * rel
        );
        assert!(t.normal_work_rate_w > 0.0);
        // with mu_s = mu_d the sliding friction is mu Fn exactly and
        // adherence adds nothing to either book (no adherence damping; a
        // force-balance stick does not move), so the two agree up to the
        // sampled power against the step's trapezoidal work (measured
        // 5e-5): within 1e-3
        assert!(rel < 1e-3, "{law:?}: W_N {} vs {from_balance}", t.normal_work_rate_w);
    }
}
