//! The assembled beam matrices of `fretsim_core::beam` against closed forms
//! of Euler-Bernoulli beams, bars and shafts, on a steam-generator tube at
//! SI scale (outer diameter 19.05 mm, wall 1.09 mm, E = 2e11 Pa, 8000
//! kg/m^3) and on a graded mesh (unequal elements), with the loads at the
//! free end far from the clamp at x = 0, so that a reversed node order or
//! a wrong element length shows.
//!
//! Hermite cubic elements with consistent loads are exact at the nodes for
//! point loads and moments (the exact deflection is cubic between nodes)
//! and for a uniform line load (the nodal values of the quartic are exact
//! for Euler-Bernoulli elements); linear bar and shaft elements are exact
//! at the nodes for end loads. The tolerances are round-off of a dense
//! solve of a few hundred DOFs with condition number ~1e10 (1e-9
//! relative).

use fretsim_core::beam::{assemble, element_mass, element_stiffness, line_load_vector};
use fretsim_core::tube::{dof_index, Dof, Section, Tube};
use nalgebra::DVector;

const E: f64 = 2.0e11;
const NU: f64 = 0.29;
const RHO: f64 = 8000.0;
const OD: f64 = 0.01905;
const WALL: f64 = 0.00109;

/// A tube of `length` m on a graded mesh: the node positions are
/// `L (i/n)^1.3`, so elements grow from the clamp to the free end.
fn graded_tube(length: f64, n_el: usize) -> Tube {
    let section = Section::circular_tube(OD, WALL);
    let m = RHO * section.area_m2;
    let mut t = Tube::uniform(length, n_el, section, E, m);
    t.poisson_ratio = NU;
    t.node_x_m = (0..=n_el)
        .map(|i| length * (i as f64 / n_el as f64).powf(1.3))
        .collect();
    t
}

fn ei(t: &Tube) -> f64 {
    t.youngs_modulus_pa * t.section.second_moment_m4
}

fn gj(t: &Tube) -> f64 {
    t.youngs_modulus_pa / (2.0 * (1.0 + t.poisson_ratio)) * t.section.torsion_constant_m4
}

/// Solves `K u = f` with every DOF of node 0 (x = 0) held at zero: a
/// cantilever clamped at x = 0. Returns the full DOF vector.
fn cantilever_solve(t: &Tube, f: &DVector<f64>) -> DVector<f64> {
    let (k, _) = assemble(t);
    let free: Vec<usize> = (6..t.n_dofs()).collect();
    let kf = k.select_rows(&free).select_columns(&free);
    let ff = DVector::from_iterator(free.len(), free.iter().map(|&i| f[i]));
    let uf = kf.lu().solve(&ff).expect("the clamped stiffness is regular");
    let mut u = DVector::zeros(t.n_dofs());
    for (r, &i) in free.iter().enumerate() {
        u[i] = uf[r];
    }
    u
}

/// Largest `|got - want|` over the nodes relative to the largest `|want|`.
fn worst_rel(t: &Tube, u: &DVector<f64>, dof: Dof, want: impl Fn(f64) -> f64) -> f64 {
    let scale = t.node_x_m.iter().map(|&x| want(x).abs()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    (0..t.n_nodes())
        .map(|n| (u[dof_index(n, dof)] - want(t.node_x_m[n])).abs() / scale)
        .fold(0.0, f64::max)
}

/// A point force `P` at the free end of a cantilever: `w(x) = P x^2 (3 L -
/// x) / (6 E I)`, slope `P x (2 L - x) / (2 E I)`; tip `P L^3 / (3 E I)`.
/// Lift (y) and drag (z) loads of different sizes, both on the same tube:
/// each plane carries its own load and nothing of the other's.
#[test]
fn tip_force_on_a_cantilever_gives_p_l3_over_3_ei() {
    let t = graded_tube(1.2, 17);
    let l = t.length_m();
    let tip = t.n_nodes() - 1;
    let (py, pz) = (3.0, -7.5);
    let mut f = DVector::zeros(t.n_dofs());
    f[dof_index(tip, Dof::Uy)] = py;
    f[dof_index(tip, Dof::Uz)] = pz;
    let u = cantilever_solve(&t, &f);
    let ei = ei(&t);
    for (p, w, s) in [(py, Dof::Uy, Dof::Sy), (pz, Dof::Uz, Dof::Sz)] {
        let tip_want = p * l.powi(3) / (3.0 * ei);
        assert!((u[dof_index(tip, w)] / tip_want - 1.0).abs() < 1e-9);
        assert!(worst_rel(&t, &u, w, |x| p * x * x * (3.0 * l - x) / (6.0 * ei)) < 1e-9);
        assert!(worst_rel(&t, &u, s, |x| p * x * (2.0 * l - x) / (2.0 * ei)) < 1e-9);
    }
    // No axial or torsion motion from lateral loads.
    for n in 0..t.n_nodes() {
        assert_eq!(u[dof_index(n, Dof::Ux)], 0.0);
        assert_eq!(u[dof_index(n, Dof::Rx)], 0.0);
    }
}

/// A moment `M` conjugate to the slope at the free end: uniform curvature,
/// `w = M x^2 / (2 E I)`, slope `M x / (E I)`.
#[test]
fn tip_moment_on_a_cantilever_bends_it_uniformly() {
    let t = graded_tube(0.9, 13);
    let tip = t.n_nodes() - 1;
    let (my, mz) = (0.4, 1.1);
    let mut f = DVector::zeros(t.n_dofs());
    f[dof_index(tip, Dof::Sy)] = my;
    f[dof_index(tip, Dof::Sz)] = mz;
    let u = cantilever_solve(&t, &f);
    let ei = ei(&t);
    for (mo, w, s) in [(my, Dof::Uy, Dof::Sy), (mz, Dof::Uz, Dof::Sz)] {
        assert!(worst_rel(&t, &u, w, |x| mo * x * x / (2.0 * ei)) < 1e-9);
        assert!(worst_rel(&t, &u, s, |x| mo * x / ei) < 1e-9);
    }
}

/// A uniform line load `q` over the whole cantilever (the consistent load
/// of `line_load_vector`): `w(x) = q x^2 (6 L^2 - 4 L x + x^2) / (24 E I)`,
/// tip `q L^4 / (8 E I)`, exact at the nodes.
#[test]
fn uniform_line_load_on_a_cantilever_gives_q_l4_over_8_ei() {
    let t = graded_tube(1.4, 19);
    let l = t.length_m();
    let q = 25.0; // N/m, the order of a cross-flow drag
    let f = line_load_vector(&t, 0.0, l, Dof::Uz) * q;
    let u = cantilever_solve(&t, &f);
    let ei = ei(&t);
    let tip = t.n_nodes() - 1;
    assert!((u[dof_index(tip, Dof::Uz)] / (q * l.powi(4) / (8.0 * ei)) - 1.0).abs() < 1e-9);
    let w = |x: f64| q * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * ei);
    assert!(worst_rel(&t, &u, Dof::Uz, w) < 1e-9);
    // slope q x (3 L^2 - 3 L x + x^2) / (6 E I)
    let s = |x: f64| q * x * (3.0 * l * l - 3.0 * l * x + x * x) / (6.0 * ei);
    assert!(worst_rel(&t, &u, Dof::Sz, s) < 1e-9);
    for n in 0..t.n_nodes() {
        assert_eq!(u[dof_index(n, Dof::Uy)], 0.0);
    }
}

/// A load over the outer part `[a, L]` of the cantilever only, `a` inside
/// an element: beyond `a` the deflection of the loaded part, before it the
/// tube is bent by the resultant `q (L - a)` and moment `q (L - a)^2 / 2`
/// at `a`. Closed form by superposition: for x <= a,
/// `w = q (L-a) x^2 (3 c - x) / (6 E I)` with the load's centroid
/// `c = (L + a) / 2`; the tip deflection
/// `q / (24 E I) (3 L^4 - 4 a^3 L + a^4)`.
#[test]
fn partial_line_load_on_a_cantilever_matches_superposition() {
    let t = graded_tube(1.0, 16);
    let l = t.length_m();
    let a = 0.4321; // inside an element of the graded mesh
    assert!(t.node_x_m.iter().all(|&x| (x - a).abs() > 1e-3));
    let q = -12.0;
    let f = line_load_vector(&t, a, l + 1.0, Dof::Uy) * q;
    let u = cantilever_solve(&t, &f);
    let ei = ei(&t);
    let tip = t.n_nodes() - 1;
    let tip_want = q / (24.0 * ei) * (3.0 * l.powi(4) - 4.0 * a.powi(3) * l + a.powi(4));
    assert!((u[dof_index(tip, Dof::Uy)] / tip_want - 1.0).abs() < 1e-9);
    let c = 0.5 * (l + a);
    for n in 0..t.n_nodes() {
        let x = t.node_x_m[n];
        if x <= a {
            let want = q * (l - a) * x * x * (3.0 * c - x) / (6.0 * ei);
            assert!(
                (u[dof_index(n, Dof::Uy)] - want).abs() < 1e-9 * tip_want.abs(),
                "node {n}"
            );
        }
    }
}

/// Axial end force and end torque: `u_x = P x / (E A)`,
/// `r_x = T x / (G J)` with `G = E / (2 (1 + nu))` (nu = 0.29 here, not the
/// default 0.3).
#[test]
fn end_force_and_torque_stretch_and_twist_linearly() {
    let t = graded_tube(1.1, 11);
    let tip = t.n_nodes() - 1;
    let (p, tq) = (5.0e3, 2.5);
    let mut f = DVector::zeros(t.n_dofs());
    f[dof_index(tip, Dof::Ux)] = p;
    f[dof_index(tip, Dof::Rx)] = tq;
    let u = cantilever_solve(&t, &f);
    let ea = t.youngs_modulus_pa * t.section.area_m2;
    assert!(worst_rel(&t, &u, Dof::Ux, |x| p * x / ea) < 1e-9);
    assert!(worst_rel(&t, &u, Dof::Rx, |x| tq * x / gj(&t)) < 1e-9);
    for n in 0..t.n_nodes() {
        assert_eq!(u[dof_index(n, Dof::Uy)], 0.0);
        assert_eq!(u[dof_index(n, Dof::Uz)], 0.0);
    }
}

/// The kinetic energy of rigid motions of the whole assembled tube:
/// translations `u^T M u = m L`; the rigid rotation about the clamp
/// (`w = x`, `s = 1`) `m int x^2 dx = m L^3 / 3`; its coupling with the
/// translation `m int x dx = m L^2 / 2`; torsion `I_t L`; the coupling of
/// axial with lateral translation 0.
#[test]
fn assembled_mass_gives_the_rigid_body_inertia_of_the_tube() {
    let t = graded_tube(1.3, 9);
    let l = t.length_m();
    let m_len = t.mass_per_length_kg_per_m;
    let (_, m) = assemble(&t);
    let vec_of = |f: &dyn Fn(usize) -> [(Dof, f64); 2]| {
        let mut u = DVector::zeros(t.n_dofs());
        for n in 0..t.n_nodes() {
            for (d, v) in f(n) {
                u[dof_index(n, d)] += v;
            }
        }
        u
    };
    let quad = |a: &DVector<f64>, b: &DVector<f64>| a.dot(&(&m * b));
    let close = |got: f64, want: f64| assert!((got - want).abs() < 1e-12 * want.abs(), "{got} vs {want}");
    for (w, s) in [(Dof::Uy, Dof::Sy), (Dof::Uz, Dof::Sz)] {
        let tr = vec_of(&|_| [(w, 1.0), (s, 0.0)]);
        let rot = vec_of(&|n| [(w, t.node_x_m[n]), (s, 1.0)]);
        close(quad(&tr, &tr), m_len * l);
        close(quad(&rot, &rot), m_len * l.powi(3) / 3.0);
        close(quad(&tr, &rot), m_len * l * l / 2.0);
    }
    let ax = vec_of(&|_| [(Dof::Ux, 1.0), (Dof::Rx, 0.0)]);
    let tor = vec_of(&|_| [(Dof::Rx, 1.0), (Dof::Ux, 0.0)]);
    close(quad(&ax, &ax), m_len * l);
    close(quad(&tor, &tor), t.torsional_inertia_kg_m * l);
    let lat = vec_of(&|_| [(Dof::Uy, 1.0), (Dof::Uz, 1.0)]);
    assert_eq!(quad(&ax, &lat), 0.0);
    assert_eq!(quad(&tor, &lat), 0.0);
}

/// The consistent mass of linear (axial, torsion) elements integrates the
/// kinetic energy of a linear velocity field exactly: `u = x` along the
/// tube gives `m int x^2 dx = m L^3 / 3` (a lumped or wrongly weighted mass
/// would not).
#[test]
fn assembled_axial_and_torsion_mass_integrate_a_linear_field() {
    let t = graded_tube(0.8, 7);
    let l = t.length_m();
    let (_, m) = assemble(&t);
    for (d, per_len) in [
        (Dof::Ux, t.mass_per_length_kg_per_m),
        (Dof::Rx, t.torsional_inertia_kg_m),
    ] {
        let mut u = DVector::zeros(t.n_dofs());
        for n in 0..t.n_nodes() {
            u[dof_index(n, d)] = t.node_x_m[n];
        }
        let want = per_len * l.powi(3) / 3.0;
        let got = u.dot(&(&m * &u));
        assert!((got - want).abs() < 1e-12 * want, "{d:?}: {got} vs {want}");
    }
}

/// An element matrix asked for an element the tube does not have panics
/// with the message naming it, for stiffness and mass alike.
#[test]
#[should_panic(expected = "element 7 out of range: the tube has 7 elements")]
fn element_stiffness_of_a_missing_element_panics() {
    let t = graded_tube(0.8, 7);
    let _ = element_stiffness(&t, 7);
}

#[test]
#[should_panic(expected = "element 7 out of range: the tube has 7 elements")]
fn element_mass_of_a_missing_element_panics() {
    let t = graded_tube(0.8, 7);
    let _ = element_mass(&t, 7);
}
