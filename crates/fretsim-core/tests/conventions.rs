//! Conventions end to end, on static loads whose answer is a beam formula:
//! lift along y and drag along z, the static drag pushing along +z, node
//! numbering from the clamp at x = 0, and supports that are not
//! mirror-symmetric (a single bar at +-90 deg, a triangular lattice, an
//! oblique bar pair with unequal clearances, a drilled hole loaded
//! obliquely).
//!
//! The tube is the HWD05 cantilever (clamped at node 0, x = 0), 8 modes per
//! plane, 10 % modal damping. A constant force history is a static load:
//! the run starts in the static deflection of the free tube, and where a
//! support holds it the start-up decays within the 0.6 s transient (the
//! slowest mode decays as exp(-zeta omega_1 t) = exp(-10.5), 3e-5).
//!
//! Independent expectation: the Euler-Bernoulli cantilever under a
//! uniform load q, `w(x) = q x^2 (6 L^2 - 4 L x + x^2) / (24 E I)`, and the
//! flexibility of a point load at x = a, `a^3 / (3 E I)`. The finite
//! elements are exact for these at the nodes; what remains is the modal
//! truncation of the static flexibility (8 of the 30 modes per plane;
//! measured below 1e-4 on the support force) and the decay of the start:
//! the tolerances are 1e-3.

use fretsim_core::canonical;
use fretsim_core::case::{
    Bar, Case, ContactModel, Damping, EdgeContact, ForceHistory, ForcingSource, Friction, Support, SupportGeometry,
};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult};
use fretsim_core::tube::Section;

/// Support node (x = 29 L / 30 = 0.5964 m from the clamp).
const NODE: usize = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
/// Contact stiffness (N/m): softer than the tube at the support (3 E I /
/// a^3 = 1620 N/m), so the tube released from its free deflection stays
/// on the bars while the start-up decays (the system stays linear).
const K: f64 = 500.0;
const TOL: f64 = 1e-3;

fn ei() -> f64 {
    canonical::HWD05_E_PA * Section::circular_tube(canonical::HWD05_OD_M, canonical::HWD05_WALL_M).second_moment_m4
}

/// Deflection of the free cantilever at `x` (m from the clamp) under a
/// uniform load `q` (N/m).
fn free_deflection(q: f64, x: f64) -> f64 {
    let l = canonical::hwd05_cantilever().length_m();
    q * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * ei())
}

/// Flexibility of the cantilever for a point load at `x`, at `x` (m/N).
fn point_flexibility(x: f64) -> f64 {
    x.powi(3) / (3.0 * ei())
}

fn x_of(node: usize) -> f64 {
    canonical::hwd05_cantilever().node_x_m[node]
}

/// A support of `geometry` at `node`, point contact, K, no friction.
fn support(name: &str, node: usize, geometry: SupportGeometry) -> Support {
    let mut s = canonical::support(node, geometry, ContactModel::Point);
    s.name = name.into();
    s.contact_stiffness_n_per_m = K;
    s.friction = Friction::None;
    s
}

fn bars(list: &[(f64, f64)]) -> SupportGeometry {
    SupportGeometry::Bars(
        list.iter()
            .map(|&(deg, c)| Bar {
                normal_angle_rad: deg.to_radians(),
                clearance_m: c,
            })
            .collect(),
    )
}

/// The cantilever under constant lift `qy` and drag `qz` (N/m) over its
/// whole length, as a measured history.
fn static_case(supports: Vec<Support>, qy: f64, qz: f64) -> Case {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), supports, 8, 0.8, 1);
    case.damping = Damping::Uniform(0.1);
    case.solver.transient_s = 0.6;
    case.excitation.source = ForcingSource::History(ForceHistory {
        time_s: vec![0.0, 1.0],
        fy_n_per_m: vec![qy, qy],
        fz_n_per_m: vec![qz, qz],
    });
    case
}

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap_or_else(|e| panic!("{e}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn lift_is_along_y_drag_along_z_and_nodes_count_from_the_clamp() {
    // unequal lift and drag, observed at two nodes far from the middle
    // (nodes counted from the tip instead would swap 0.21 m and 0.60 m of
    // the clamp); supports far out of reach
    let far = bars(&[(0.0, 1.0), (180.0, 1.0)]);
    let (qy, qz) = (0.3, 0.6);
    let case = static_case(
        vec![support("near", 10, far.clone()), support("tip", NODE, far)],
        qy,
        qz,
    );
    let r = run(&case);
    for (s, node) in r.supports.iter().zip([10, NODE]) {
        let x = x_of(node);
        assert!((s.x_m - x).abs() < 1e-12 && (x - node as f64 * 0.617 / 30.0).abs() < 1e-12);
        let (y, z) = (s.mean_displacement_m.y, s.mean_displacement_m.z);
        let (wy, wz) = (free_deflection(qy, x), free_deflection(qz, x));
        eprintln!(
            "{} (x = {x:.4} m): mean ({y:.5e}, {z:.5e}) m, beam ({wy:.5e}, {wz:.5e}) m",
            s.name
        );
        assert!(rel(y, wy) < TOL, "{}: lift deflection {y} vs {wy}", s.name);
        assert!(rel(z, wz) < TOL, "{}: drag deflection {z} vs {wz}", s.name);
        // a static load keeps the tube at rest in its static deflection; the
        // one-pass variance of ~3e4 samples leaves sqrt(3e4 eps) = 3e-6 of
        // the mean (measured 5e-7)
        assert!(s.std_displacement_m.resultant < 1e-5 * wz, "{:?}", s.std_displacement_m);
        assert_eq!(s.total.contact_ratio, 0.0);
    }
}

#[test]
fn static_drag_of_the_turbulence_forcing_pushes_along_plus_z() {
    // the turbulence source's static drag alone (no spectra): the record is
    // the constant drag, so the tube rests in w(x) along +z
    let q = 0.6;
    let far = bars(&[(0.0, 1.0), (180.0, 1.0)]);
    let mut case = static_case(vec![support("tip", NODE, far)], 0.0, 0.0);
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: q,
        max_frequency_hz: None,
    };
    let r = run(&case);
    let (y, z) = (r.supports[0].mean_displacement_m.y, r.supports[0].mean_displacement_m.z);
    let w = free_deflection(q, x_of(NODE));
    eprintln!("static drag {q} N/m: mean ({y:e}, {z:e}) m, beam (0, {w:e}) m");
    assert!(rel(z, w) < TOL, "{z} vs {w}");
    assert_eq!(y, 0.0);
}

#[test]
fn drag_presses_on_a_bar_at_90_deg_and_not_on_one_at_minus_90() {
    // the drag pushes the support node w = 90 um along +z. A bar at 90 deg
    // (normal +z) with C = w/3 stops it: the tube and the contact spring in
    // series, F = (w - C) / (1/K + a^3/(3 E I)). A bar at -90 deg (normal
    // -z) is behind the tube: no contact.
    let q = 0.6;
    let a = x_of(NODE);
    let w = free_deflection(q, a);
    let c = w / 3.0;
    let f_want = (w - c) / (1.0 / K + point_flexibility(a));
    let r = run(&static_case(vec![support("up", NODE, bars(&[(90.0, c)]))], 0.0, q));
    let s = &r.supports[0];
    eprintln!(
        "bar at 90 deg: mean Fn {:.6e} N (closed form {f_want:.6e} N), contact ratio {}",
        s.total.mean_impact_force_n, s.total.contact_ratio
    );
    assert_eq!(s.total.contact_ratio, 1.0, "the tube rests on the bar");
    assert!(rel(s.total.mean_impact_force_n, f_want) < TOL);
    let z = s.mean_displacement_m.z;
    assert!(rel(z, c + f_want / K) < TOL, "rests at C + F/K: {z}");
    let r = run(&static_case(vec![support("down", NODE, bars(&[(-90.0, c)]))], 0.0, q));
    let s = &r.supports[0];
    assert_eq!(s.total.contact_ratio, 0.0, "a bar at -90 deg is on the -z side");
    assert!(rel(s.mean_displacement_m.z, w) < TOL);
}

#[test]
fn drag_presses_on_the_upper_bar_of_a_triangular_lattice() {
    // bars at 90, 210 and 330 deg (one above, two below): the drag presses
    // the tube on the 90 deg bar alone, as if it were by itself; mirrored
    // in z (normals at -90, 150, 30 deg) it would rest in the V of two bars
    let q = 0.6;
    let a = x_of(NODE);
    let w = free_deflection(q, a);
    let c = w / 3.0;
    let f_want = (w - c) / (1.0 / K + point_flexibility(a));
    let lattice = bars(&[(90.0, c), (210.0, c), (330.0, c)]);
    let r = run(&static_case(vec![support("triangle", NODE, lattice)], 0.0, q));
    let s = &r.supports[0];
    eprintln!(
        "triangle: mean Fn {:.6e} N (one bar: {f_want:.6e} N), mean ({:e}, {:e}) m",
        s.total.mean_impact_force_n, s.mean_displacement_m.y, s.mean_displacement_m.z
    );
    assert_eq!(s.total.contact_ratio, 1.0);
    assert!(rel(s.total.mean_impact_force_n, f_want) < TOL);
    assert!(s.mean_displacement_m.y.abs() < 1e-9 * w, "no lateral push along y");
}

#[test]
fn drag_splits_between_an_oblique_bar_pair_with_unequal_clearances() {
    // perpendicular bars at 60 and 150 deg: n1 = (0.5, 0.866), n2 =
    // (-0.866, 0.5); the free deflection w0 = (0, w) has n1.w0 = 0.866 w
    // and n2.w0 = 0.5 w. With perpendicular normals the two contacts
    // decouple: F_i = (n_i . w0 - C_i) / (1/K + a^3/(3 E I)), and the
    // support node rests at u = w0 - (F1 n1 + F2 n2) a^3/(3 E I). With
    // C1 = 0.1 w and C2 = 0.3 w the upper-right bar carries more and the
    // tube is pushed toward -y.
    let q = 0.6;
    let a = x_of(NODE);
    let w = free_deflection(q, a);
    let (c1, c2) = (0.1 * w, 0.3 * w);
    let n1 = [60f64.to_radians().cos(), 60f64.to_radians().sin()];
    let n2 = [150f64.to_radians().cos(), 150f64.to_radians().sin()];
    let series = 1.0 / K + point_flexibility(a);
    let f1 = (n1[1] * w - c1) / series;
    let f2 = (n2[1] * w - c2) / series;
    let u = [
        -(f1 * n1[0] + f2 * n2[0]) * point_flexibility(a),
        w - (f1 * n1[1] + f2 * n2[1]) * point_flexibility(a),
    ];
    assert!(f1 > 0.0 && f2 > 0.0 && u[0] < 0.0);
    let r = run(&static_case(
        vec![support("pair", NODE, bars(&[(60.0, c1), (150.0, c2)]))],
        0.0,
        q,
    ));
    let s = &r.supports[0];
    eprintln!(
        "oblique pair: mean Fn {:.6e} N (closed form {:.6e} N), mean ({:.5e}, {:.5e}) m (closed form ({:.5e}, {:.5e}))",
        s.total.mean_impact_force_n,
        f1 + f2,
        s.mean_displacement_m.y,
        s.mean_displacement_m.z,
        u[0],
        u[1]
    );
    assert_eq!(s.total.contact_ratio, 1.0);
    assert!(rel(s.total.mean_impact_force_n, f1 + f2) < TOL);
    assert!(
        rel(s.mean_displacement_m.y, u[0]) < TOL,
        "y: {:?}",
        s.mean_displacement_m
    );
    assert!(
        rel(s.mean_displacement_m.z, u[1]) < TOL,
        "z: {:?}",
        s.mean_displacement_m
    );
}

#[test]
fn drilled_hole_holds_an_oblique_load_along_its_direction() {
    // lift 0.3 N/m and drag 0.6 N/m: the free deflection w0 points along
    // (1, 2)/sqrt(5). The hole is round, so the tube rests on it along w0:
    // F = (|w0| - C) / (1/K + a^3/(3 E I)) and u = w0 (1 - F a^3 / (3 E I
    // |w0|)). Point model, and a narrow finite-width hole (w = 0.5 mm,
    // K_g w = K), whose extra moment restraint is of order (w/a)^2.
    let (qy, qz) = (0.3, 0.6);
    let a = x_of(NODE);
    let w0 = [free_deflection(qy, a), free_deflection(qz, a)];
    let r0 = w0[0].hypot(w0[1]);
    let c = 0.4 * r0;
    let f_want = (r0 - c) / (1.0 / K + point_flexibility(a));
    let scale = 1.0 - f_want * point_flexibility(a) / r0;
    let narrow = 5e-4;
    for model in [
        ContactModel::Point,
        ContactModel::FiniteWidth {
            width_m: narrow,
            gap_stiffness_n_per_m2: K / narrow,
            edge_contact: EdgeContact::Distributed,
        },
    ] {
        let mut sup = support("hole", NODE, SupportGeometry::DrilledHole { clearance_m: c });
        sup.model = model;
        let r = run(&static_case(vec![sup], qy, qz));
        let s = &r.supports[0];
        let (y, z) = (s.mean_displacement_m.y, s.mean_displacement_m.z);
        eprintln!(
            "{model:?}: mean Fn {:.6e} N (closed form {f_want:.6e} N), mean ({y:.5e}, {z:.5e}) m (closed form ({:.5e}, {:.5e}))",
            s.total.mean_impact_force_n,
            w0[0] * scale,
            w0[1] * scale
        );
        assert_eq!(s.total.contact_ratio, 1.0);
        assert!(rel(s.total.mean_impact_force_n, f_want) < TOL);
        assert!(rel(y, w0[0] * scale) < TOL && rel(z, w0[1] * scale) < TOL);
    }
}
