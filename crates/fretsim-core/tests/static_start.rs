//! The static equilibrium of the tube on its supports (`statics`), where
//! the nonlinear run starts under a static drag: the HWD05 cantilever
//! (Sect. 3.1, SI scale: 0.617 m, EI = 114.6 N m^2) pressed by the static
//! drag of Cd = 1 (0.60 N/m along +z) onto a support 0.0206 m from its tip,
//! whose free deflection there (91 um) is some 9 times the clearance.

use fretsim_core::canonical::{self, HWD05_CANTILEVER_SUPPORT_NODE as NODE};
use fretsim_core::case::{Bar, Case, ContactModel, EdgeContact, ForcingSource, Friction, SupportGeometry};
use fretsim_core::contact::SupportContact;
use fretsim_core::simulation::{self, Prepared};
use fretsim_core::statics::{supported_static_deflection, StaticEquilibrium};
use fretsim_core::tube::{dof_index, Dof};

const C: f64 = 1.0e-5; // radial clearance, m
const K: f64 = 1.0e6; // point contact stiffness, N/m

fn pressed_case(geometry: SupportGeometry, model: ContactModel, friction: Friction) -> Case {
    let mut s = canonical::support(NODE, geometry, model);
    s.contact_stiffness_n_per_m = K;
    s.friction = friction;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![s], 12, 1.0, 1);
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = canonical::hwd05_static_drag_n_per_m();
    }
    case
}

/// The free tube's static modal deflection, the modes at the support's
/// contact DOFs, and the equilibrium found from them.
fn solve(case: &Case) -> (Prepared, SupportContact, Vec<usize>, Vec<f64>, StaticEquilibrium) {
    let prep = simulation::prepare(case).expect("the case is valid");
    let b = &prep.basis;
    let nm = b.n_modes();
    let mut supports = vec![SupportContact::new(&case.tube, &case.supports[0])];
    let dofs = supports[0].global_dofs();
    let mut shapes = vec![0.0; dofs.len() * nm];
    for (c, &d) in dofs.iter().enumerate() {
        for i in 0..nm {
            shapes[c * nm + i] = b.shapes[(d, i)];
        }
    }
    let q_free: Vec<f64> = (0..nm)
        .map(|i| {
            let w = b.omega_rad_per_s[i];
            (prep.g_lift[i] * prep.mean_force_n_per_m[0] + prep.g_drag[i] * prep.mean_force_n_per_m[1]) / (w * w)
        })
        .collect();
    let eq = supported_static_deflection(&b.omega_rad_per_s, &shapes, &[0, dofs.len()], &q_free, &mut supports);
    let s = supports.pop().unwrap();
    (prep, s, dofs, shapes, eq)
}

/// The displacement of global DOF `d` for the modal coordinates `q`.
fn displacement(prep: &Prepared, d: usize, q: &[f64]) -> f64 {
    (0..q.len()).map(|i| prep.basis.shapes[(d, i)] * q[i]).sum()
}

/// A point support of two bars facing the drag at an asymmetric V,
/// normals at 60 and 150 deg from +y toward +z (`n = (cos, sin)`), and a
/// third at 300 deg facing away from it. The beam's closed forms: the
/// free deflection at the support `w_f = q x^2 (6 L^2 - 4 L x + x^2) / (24
/// E I)` along +z, the flexibility there `g = x^3 / (3 E I)` in either
/// plane, so that with both bars of the V pressed,
/// `(I + g K sum n n^T) u = w_f e_z + g K C sum n` and the force on the
/// tube `-K sum n (n . u - C)`; the bar at 300 deg carries nothing. The
/// forces within 2e-5 of the reaction, the displacements within 1e-7 of
/// the support's deflection `w_f - u_z` (the 12 modes per plane truncate
/// the static flexibility at the support; measured 5e-6 and 8e-9: the
/// stiff bars, `g K` = 600, fix the displacement, the flexibility the
/// force).
#[test]
fn a_point_support_holds_the_tube_in_its_v_with_the_beams_closed_form() {
    let bars = [60.0f64, 150.0, 300.0]
        .iter()
        .map(|a| Bar {
            normal_angle_rad: a.to_radians(),
            clearance_m: C,
        })
        .collect();
    let case = pressed_case(
        SupportGeometry::Bars(bars),
        ContactModel::Point,
        Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        },
    );
    let (prep, _, dofs, _, eq) = solve(&case);
    assert!(eq.converged && eq.iterations >= 1, "{eq:?}");
    assert!(eq.relative_residual <= 1e-10);

    let t = &case.tube;
    let ei = t.youngs_modulus_pa * t.section.second_moment_m4;
    let (l, x) = (t.length_m(), t.node_x_m[NODE]);
    let w_f = canonical::cantilever_deflection(canonical::hwd05_static_drag_n_per_m(), x, l, ei);
    let g = x.powi(3) / (3.0 * ei);
    let n: Vec<[f64; 2]> = [60.0f64, 150.0]
        .iter()
        .map(|a| [a.to_radians().cos(), a.to_radians().sin()])
        .collect();
    // (I + g K sum n n^T) u = w_f e_z + g K C sum n, by Cramer's rule
    let mut a = [[1.0, 0.0], [0.0, 1.0]];
    let mut rhs = [0.0, w_f];
    for nb in &n {
        for i in 0..2 {
            rhs[i] += g * K * C * nb[i];
            for j in 0..2 {
                a[i][j] += g * K * nb[i] * nb[j];
            }
        }
    }
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let u = [
        (rhs[0] * a[1][1] - a[0][1] * rhs[1]) / det,
        (a[0][0] * rhs[1] - a[1][0] * rhs[0]) / det,
    ];
    let pen: Vec<f64> = n.iter().map(|nb| nb[0] * u[0] + nb[1] * u[1] - C).collect();
    assert!(pen.iter().all(|&p| p > 0.0), "both bars of the V pressed: {pen:?}");
    let force = [
        -K * (n[0][0] * pen[0] + n[1][0] * pen[1]),
        -K * (n[0][1] * pen[0] + n[1][1] * pen[1]),
    ];
    // the drag is balanced by a support reaction along -z of about the
    // 3/8 q L of a propped cantilever; and pushed toward -y by the steeper bar
    assert!(force[1] < 0.0 && force[0] < 0.0, "{force:?}");

    let at = |dof: Dof| dofs.iter().position(|&d| d == dof_index(NODE, dof)).unwrap();
    for (k, dof) in [(0, Dof::Uy), (1, Dof::Uz)] {
        let got = eq.force[at(dof)];
        assert!(
            (got - force[k]).abs() <= 2e-5 * force[1].abs(),
            "{dof:?}: force {got} N vs {} N",
            force[k]
        );
        let disp = displacement(&prep, dof_index(NODE, dof), &eq.q);
        assert!(
            (disp - u[k]).abs() <= 1e-7 * (w_f - u[1]).abs(),
            "{dof:?}: displacement {disp} m vs {} m",
            u[k]
        );
    }
    // the support pushes on the translations only
    for dof in [Dof::Ux, Dof::Rx, Dof::Sy, Dof::Sz] {
        if let Some(c) = dofs.iter().position(|&d| d == dof_index(NODE, dof)) {
            assert!(eq.force[c].abs() <= 1e-12, "{dof:?}: {}", eq.force[c]);
        }
    }
}

/// The paper's set-up itself: a finite-width support (w = 15 mm, K_g =
/// 2e8 N/m^2, the distributed edge law) of the rhomboid lattice. The
/// equilibrium is that of the modal equations, `omega_i^2 q_i = Q_mean,i +
/// phi_c,i^T f` for every mode, with `f` the support's normal forces at
/// the equilibrium's displacements, both to 1e-9 of the largest term; the
/// reaction along -z, none along y (the V is symmetric about z), and the
/// tube is no longer inside the support by many clearances: its
/// displacement at the support is within 1.2 C of the bars' corner.
#[test]
fn the_paper_lattice_seats_the_tube_on_its_two_upper_bars() {
    let case = pressed_case(
        canonical::rhomboid_lattice(C),
        ContactModel::FiniteWidth {
            width_m: 0.015,
            gap_stiffness_n_per_m2: 2e8,
            edge_contact: EdgeContact::Distributed,
        },
        Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        },
    );
    let (prep, mut support, dofs, shapes, eq) = solve(&case);
    assert!(eq.converged, "{eq:?}");
    let nm = eq.q.len();
    let nc = dofs.len();
    // the support's own normal forces at the equilibrium
    let u: Vec<f64> = (0..nc)
        .map(|c| (0..nm).map(|i| shapes[c * nm + i] * eq.q[i]).sum())
        .collect();
    let mut f = vec![0.0; nc];
    assert!(support.evaluate_normal(&u, &vec![0.0; nc], &mut f));
    let fmax = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (c, (fc, ec)) in f.iter().zip(&eq.force).enumerate() {
        assert!((fc - ec).abs() <= 1e-9 * fmax, "DOF {c}: {fc} vs {ec}");
    }
    // the modal equations, to 1e-9 of the largest modal force
    let terms: Vec<(f64, f64, f64)> = (0..nm)
        .map(|i| {
            let w2 = prep.basis.omega_rad_per_s[i].powi(2);
            let q_mean = prep.g_lift[i] * prep.mean_force_n_per_m[0] + prep.g_drag[i] * prep.mean_force_n_per_m[1];
            let contact: f64 = (0..nc).map(|c| shapes[c * nm + i] * f[c]).sum();
            (w2 * eq.q[i], q_mean, contact)
        })
        .collect();
    let scale = terms.iter().fold(0.0f64, |m, t| m.max(t.1.abs()).max(t.2.abs()));
    assert!(scale > 0.0);
    for (i, &(stiff, q_mean, contact)) in terms.iter().enumerate() {
        assert!(
            (stiff - q_mean - contact).abs() <= 1e-9 * scale,
            "mode {i}: {stiff} vs {q_mean} + {contact}"
        );
    }
    let (fy, fz): (f64, f64) = dofs.iter().zip(&f).fold((0.0, 0.0), |(y, z), (&d, &fc)| match d % 6 {
        1 => (y + fc, z),
        2 => (y, z + fc),
        _ => (y, z),
    });
    assert!(fz < 0.0, "reaction {fz} N along z");
    assert!(fy.abs() <= 1e-6 * fz.abs(), "reaction {fy} N along y");
    let corner = C / 30f64.to_radians().sin();
    let uz = displacement(&prep, dof_index(NODE, Dof::Uz), &eq.q);
    let uz_free = displacement(&prep, dof_index(NODE, Dof::Uz), &{
        let b = &prep.basis;
        (0..nm)
            .map(|i| prep.g_drag[i] * prep.mean_force_n_per_m[1] / b.omega_rad_per_s[i].powi(2))
            .collect::<Vec<_>>()
    });
    assert!(uz_free > 4.0 * corner, "free deflection {uz_free} m, corner {corner} m");
    assert!(uz > corner && uz < 1.2 * corner, "seated at {uz} m, corner {corner} m");
}

/// A tube whose free deflection touches nothing (the clearance above it)
/// keeps it: no iteration, no force.
#[test]
fn a_tube_clear_of_its_support_keeps_its_free_deflection() {
    let case = pressed_case(
        canonical::rhomboid_lattice(2e-4),
        ContactModel::Point,
        Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        },
    );
    let (prep, _, _, _, eq) = solve(&case);
    assert_eq!(eq.iterations, 0);
    assert!(eq.converged);
    assert!(eq.force.iter().all(|&x| x == 0.0));
    let uz = displacement(&prep, dof_index(NODE, Dof::Uz), &eq.q);
    let t = &case.tube;
    let want = canonical::cantilever_deflection(
        canonical::hwd05_static_drag_n_per_m(),
        t.node_x_m[NODE],
        t.length_m(),
        t.youngs_modulus_pa * t.section.second_moment_m4,
    );
    assert!((uz / want - 1.0).abs() <= 1e-4, "{uz} m vs {want} m");
}

/// A unit mass on an elastic mode along the stop's normal (+y, omega = 100
/// rad/s) and a rigid-body mode along it (z, omega = 0), pressed by a
/// static 10 N along +y onto the stop (K = 1e7 N/m, zero clearance): the
/// free deflection Q / omega^2 = 1 mm is 1000 times the equilibrium's
/// `u = Q / (omega^2 + K)` = 0.999 um, with the stop's force `-K u` along
/// y (to 1e-9). The rigid-body mode has no static flexibility and keeps
/// its coordinate (1 mm here, not to be divided by omega^2 = 0).
#[test]
fn an_elastic_mode_on_a_stop_beside_a_rigid_body_mode() {
    let mut sys = canonical::rigid_mass_on_a_stop();
    let omega = 100.0;
    sys.omega[0] = omega;
    let q_load = 10.0;
    let q_free = vec![q_load / (omega * omega), 1e-3];
    let mut supports = vec![canonical::single_node_stop(
        0.0,
        1e7,
        0.0,
        Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        },
    )];
    let eq = supported_static_deflection(&sys.omega, &sys.contact_shapes, &[0, 6], &q_free, &mut supports);
    assert!(eq.converged, "{eq:?}");
    let u = q_load / (omega * omega + 1e7);
    assert!((eq.q[0] / u - 1.0).abs() <= 1e-9, "{} m vs {u} m", eq.q[0]);
    assert_eq!(eq.q[1], 1e-3);
    // contact DOFs ux, uy, uz, rx, sy, sz
    assert!((eq.force[1] / (-1e7 * u) - 1.0).abs() <= 1e-9, "{} N", eq.force[1]);
    for c in [0, 2, 3, 4, 5] {
        assert_eq!(eq.force[c], 0.0, "DOF {c}");
    }
}
