//! The contact laws' conventions, one support evaluated at prescribed
//! displacements and velocities, in set-ups that are not mirror-symmetric
//! (a mirror image of a wrong sign is a right answer in a symmetric one):
//! the bar angle from +y toward +z, the drilled hole's normal, the sliding
//! velocity at the tube surface under torsion and bending-rotation rates,
//! the friction force against it, and the stored energy of the contact
//! springs.
//!
//! Supports at node 29 of the HWD05 cantilever (outer radius R = 7.94 mm,
//! elements of 20.57 mm), contact stiffness K = 1e6 N/m and no impact
//! damping (`canonical::support`).

use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, EdgeContact, Friction, SupportGeometry};
use fretsim_core::contact::{ContactType, SupportContact};
use fretsim_core::integrator::{Integrator, ModalSystem};
use fretsim_core::tube::{Dof, DOF_PER_NODE};

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const KG: f64 = 2e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)
const NODE: usize = canonical::HWD05_CANTILEVER_SUPPORT_NODE;

fn radius() -> f64 {
    0.5 * canonical::HWD05_OD_M
}

fn bars(angles_deg: &[f64]) -> SupportGeometry {
    canonical::bars_at_deg(angles_deg, C)
}

fn contact(geometry: SupportGeometry, model: ContactModel, friction: Friction) -> SupportContact {
    let mut s = canonical::support(NODE, geometry, model);
    s.friction = friction;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn width() -> ContactModel {
    ContactModel::FiniteWidth {
        width_m: W,
        gap_stiffness_n_per_m2: KG,
        edge_contact: EdgeContact::Distributed,
    }
}

/// Generalized contact forces at displacements `u` and velocities `v`.
fn forces(sup: &mut SupportContact, u: &[f64], v: &[f64]) -> Vec<f64> {
    let nd = sup.n_dofs();
    let mut f = vec![0.0; nd];
    sup.evaluate(u, v, &vec![0.0; nd], 2e5, &mut f);
    f
}

/// Point-model DOF vector with the lateral displacement `(y, z)`.
fn lateral(y: f64, z: f64) -> Vec<f64> {
    let mut u = vec![0.0; DOF_PER_NODE];
    u[Dof::Uy as usize] = y;
    u[Dof::Uz as usize] = z;
    u
}

/// `int_0^b f(x) dx` by Simpson's rule on `n` (even) intervals.
fn simpson(mut f: impl FnMut(f64) -> f64, b: f64, n: usize) -> f64 {
    let h = b / n as f64;
    let sum: f64 = (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(i as f64 * h)
        })
        .sum();
    sum * h / 3.0
}

/// `|a - b| <= tol * scale` for each component.
fn assert_close(got: &[f64], want: &[f64], scale: f64, what: &str) {
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= 1e-12 * scale, "{what}[{i}]: {g:e} vs {w:e}");
    }
}

#[test]
fn bar_angle_runs_from_plus_y_toward_plus_z() {
    let v = vec![0.0; DOF_PER_NODE];
    // a bar at 90 deg has the outward normal +z: the tube touches it when
    // pushed along +z, never along -z; the reaction is along -z, K (3C - C)
    let mut s = contact(bars(&[90.0]), ContactModel::Point, Friction::None);
    let f = forces(&mut s, &lateral(0.0, 3.0 * C), &v);
    assert_close(&[f[1], f[2]], &[0.0, -2.0 * K * C], 2.0 * K * C, "bar at 90 deg");
    assert_eq!(s.outputs()[0].kind, ContactType::Point);
    let f = forces(&mut s, &lateral(0.0, -3.0 * C), &v);
    assert!(f.iter().all(|&x| x == 0.0) && s.outputs()[0].normal_n == 0.0);
    // a bar at 30 deg, n = (cos 30, sin 30): the tube at (0, +3C) is 1.5 C
    // along n, 0.5 C into the bar; at (0, -3C) it is clear of it
    let mut s = contact(bars(&[30.0]), ContactModel::Point, Friction::None);
    let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let f = forces(&mut s, &lateral(0.0, 3.0 * C), &v);
    let fn_n = 0.5 * K * C;
    assert!((s.outputs()[0].normal_n - fn_n).abs() <= 1e-12 * fn_n);
    assert_close(&[f[1], f[2]], &[-fn_n * c, -fn_n * sn], fn_n, "bar at 30 deg");
    forces(&mut s, &lateral(0.0, -3.0 * C), &v);
    assert_eq!(s.outputs()[0].normal_n, 0.0, "a 30 deg bar is on the +z side");
    // the finite-width model reads the same frames: the tube translated by
    // 2C along +z presses a 90 deg bar with K_g w (2C - C) over the width,
    // and is clear of a -90 deg one
    for (angle, pressed) in [(90.0, true), (-90.0, false)] {
        let mut s = contact(bars(&[angle]), width(), Friction::None);
        let nd = s.n_dofs();
        let mut u = vec![0.0; nd];
        for k in 0..3 {
            u[k * DOF_PER_NODE + Dof::Uz as usize] = 2.0 * C;
        }
        let f = forces(&mut s, &u, &vec![0.0; nd]);
        let fz: f64 = (0..3).map(|k| f[k * DOF_PER_NODE + Dof::Uz as usize]).sum();
        let want = if pressed { -KG * W * C } else { 0.0 };
        assert!(
            (fz - want).abs() <= 1e-9 * KG * W * C,
            "bar at {angle} deg: F_z {fz} vs {want}"
        );
    }
}

#[test]
fn drilled_hole_reacts_against_the_displacement() {
    let v = vec![0.0; DOF_PER_NODE];
    let mut s = contact(
        SupportGeometry::DrilledHole { clearance_m: C },
        ContactModel::Point,
        Friction::None,
    );
    // pushed along +z by 2C: the reaction is K C along -z
    let f = forces(&mut s, &lateral(0.0, 2.0 * C), &v);
    assert_close(&[f[1], f[2]], &[0.0, -K * C], K * C, "hole, +z");
    // displaced 2C along (0.6, 0.8): K C along (-0.6, -0.8)
    let f = forces(&mut s, &lateral(1.2 * C, 1.6 * C), &v);
    assert_close(&[f[1], f[2]], &[-0.6 * K * C, -0.8 * K * C], K * C, "hole, oblique");
    // and along (0.8, -0.6): K C along (-0.8, +0.6)
    let f = forces(&mut s, &lateral(1.6 * C, -1.2 * C), &v);
    assert_close(
        &[f[1], f[2]],
        &[-0.8 * K * C, 0.6 * K * C],
        K * C,
        "hole, oblique below",
    );
    // within the clearance: no force
    forces(&mut s, &lateral(0.6 * C, 0.7 * C), &v);
    assert_eq!(s.outputs()[0].normal_n, 0.0);
    // the finite-width hole: the tube translated by (1.2C, 1.6C) presses
    // the hole with K_g w C along -(0.6, 0.8)
    let mut s = contact(SupportGeometry::DrilledHole { clearance_m: C }, width(), Friction::None);
    let nd = s.n_dofs();
    let mut u = vec![0.0; nd];
    for k in 0..3 {
        u[k * DOF_PER_NODE + Dof::Uy as usize] = 1.2 * C;
        u[k * DOF_PER_NODE + Dof::Uz as usize] = 1.6 * C;
    }
    let f = forces(&mut s, &u, &vec![0.0; nd]);
    let sum = |d: Dof| (0..3).map(|k| f[k * DOF_PER_NODE + d as usize]).sum::<f64>();
    let fw = KG * W * C;
    assert!((sum(Dof::Uy) + 0.6 * fw).abs() <= 1e-9 * fw, "F_y {}", sum(Dof::Uy));
    assert!((sum(Dof::Uz) + 0.8 * fw).abs() <= 1e-9 * fw, "F_z {}", sum(Dof::Uz));
}

/// Velocities of a prescribed motion: axial rate `ux`, lateral rate `lat`
/// (y, z), torsion rate `rx` and bending-slope rate `slope` (y, z), the
/// same at every node of a point support (one node).
fn point_rates(ux: f64, lat: [f64; 2], rx: f64, slope: [f64; 2]) -> Vec<f64> {
    let mut v = vec![0.0; DOF_PER_NODE];
    v[Dof::Ux as usize] = ux;
    v[Dof::Uy as usize] = lat[0];
    v[Dof::Uz as usize] = lat[1];
    v[Dof::Rx as usize] = rx;
    v[Dof::Sy as usize] = slope[0];
    v[Dof::Sz as usize] = slope[1];
    v
}

/// The sliding velocity of the material point of the tube surface at R n:
/// `v_t = t . d' + R rx'` (the torsion rate carries the surface point along
/// t = e_x x n) and `v_a = ux' - R n . s'` (a section turning by the slope
/// s moves its point at R n axially by -R n . s).
fn surface_velocity(n: [f64; 2], ux: f64, lat: [f64; 2], rx: f64, slope: [f64; 2]) -> [f64; 2] {
    let t = [-n[1], n[0]];
    let r = radius();
    [
        t[0] * lat[0] + t[1] * lat[1] + r * rx,
        ux - r * (n[0] * slope[0] + n[1] * slope[1]),
    ]
}

#[test]
fn point_contact_slides_with_the_tube_surface() {
    // an oblique bar (30 deg), 0.5 C of penetration, and every rate at once
    let a = 30f64.to_radians();
    let n = [a.cos(), a.sin()];
    let mut s = contact(bars(&[30.0]), ContactModel::Point, Friction::None);
    let u = lateral(1.5 * C * n[0], 1.5 * C * n[1]);
    let (ux, lat, rx, slope) = (0.01, [0.02, -0.03], 2.0, [0.5, -0.7]);
    forces(&mut s, &u, &point_rates(ux, lat, rx, slope));
    let got = s.outputs()[0].slide_velocity;
    let want = surface_velocity(n, ux, lat, rx, slope);
    assert_close(&got, &want, 0.03, "point sliding velocity");
    // each term alone, with its sign: torsion carries the surface along +t,
    // a slope rate along n moves it along -x
    forces(&mut s, &u, &point_rates(0.0, [0.0; 2], rx, [0.0; 2]));
    assert_close(&s.outputs()[0].slide_velocity, &[radius() * rx, 0.0], 0.03, "torsion");
    forces(&mut s, &u, &point_rates(0.0, [0.0; 2], 0.0, [1.0, 0.0]));
    assert_close(
        &s.outputs()[0].slide_velocity,
        &[0.0, -radius() * n[0]],
        0.03,
        "bending rate",
    );
}

#[test]
fn segment_contact_slides_with_the_tube_surface() {
    // the tube pressed 0.5 C into a 30 deg bar over the whole width, moving
    // as a rigid body: lateral rate v0 + Omega (x - x_A) at the nodes
    // (x_A - le, x_A, x_A + le), slope rates Omega, torsion and axial rates
    // uniform. The load is uniform and symmetric about the PCN, so its
    // centroid slides like the surface point at x_A.
    let a = 30f64.to_radians();
    let n = [a.cos(), a.sin()];
    let mut s = contact(bars(&[30.0]), width(), Friction::None);
    let le = canonical::hwd05_cantilever().length_m() / 30.0;
    let nd = s.n_dofs();
    assert_eq!(nd, 3 * DOF_PER_NODE);
    let (ux, v0, rx, omega) = (0.01, [0.02, -0.03], 2.0, [0.5, -0.7]);
    let (mut u, mut v) = (vec![0.0; nd], vec![0.0; nd]);
    for (k, dx) in [-le, 0.0, le].into_iter().enumerate() {
        let o = k * DOF_PER_NODE;
        u[o + Dof::Uy as usize] = 1.5 * C * n[0];
        u[o + Dof::Uz as usize] = 1.5 * C * n[1];
        v[o + Dof::Ux as usize] = ux;
        v[o + Dof::Uy as usize] = v0[0] + omega[0] * dx;
        v[o + Dof::Uz as usize] = v0[1] + omega[1] * dx;
        v[o + Dof::Rx as usize] = rx;
        v[o + Dof::Sy as usize] = omega[0];
        v[o + Dof::Sz as usize] = omega[1];
    }
    forces(&mut s, &u, &v);
    let out = s.outputs()[0];
    assert_eq!(out.kind, ContactType::Segment);
    assert!(
        (out.length_m - W).abs() <= 1e-12,
        "contact over the width: {}",
        out.length_m
    );
    let want = surface_velocity(n, ux, v0, rx, omega);
    assert_close(&out.slide_velocity, &want, 0.03, "segment sliding velocity");
}

#[test]
fn friction_opposes_the_sliding_of_the_surface() {
    // velocity-limited friction far above V0: -mu Fn along the sliding
    // direction of the surface point, on a 30 deg bar
    let mu = 0.2;
    let law = Friction::VelocityLimited { mu, v0_m_per_s: 1e-7 };
    let a = 30f64.to_radians();
    let (n, t) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
    let r = radius();
    let u = lateral(1.5 * C * n[0], 1.5 * C * n[1]);
    let fn_n = 0.5 * K * C;
    let ff = mu * fn_n;
    let mut s = contact(bars(&[30.0]), ContactModel::Point, law);
    // torsion rx' > 0 moves the surface point along +t: friction on the tube
    // along -t, i.e. a lateral force -mu Fn t at the centre line and a
    // torque -R mu Fn about x
    let f = forces(&mut s, &u, &point_rates(0.0, [0.0; 2], 2.0, [0.0; 2]));
    assert_close(&s.outputs()[0].friction_n, &[-ff, 0.0], ff, "torsion: friction");
    assert_close(
        &[f[1] + fn_n * n[0], f[2] + fn_n * n[1], f[3], f[0]],
        &[-ff * t[0], -ff * t[1], -r * ff, 0.0],
        ff,
        "torsion: generalized forces",
    );
    // a slope rate sy' = 1 (n . s' = cos 30 deg > 0) moves the surface
    // point along -x: friction along +x, and its moment about the centre
    // line -R f_a n on the slopes
    let f = forces(&mut s, &u, &point_rates(0.0, [0.0; 2], 0.0, [1.0, 0.0]));
    assert_close(&s.outputs()[0].friction_n, &[0.0, ff], ff, "bending: friction");
    assert_close(
        &[f[0], f[4], f[5], f[3]],
        &[ff, -r * ff * n[0], -r * ff * n[1], 0.0],
        ff,
        "bending: generalized forces",
    );
    // rolling without slip: the centre line moves along t at -R rx', the
    // surface point is at rest and there is no friction
    let rx = 2.0;
    let f = forces(
        &mut s,
        &u,
        &point_rates(0.0, [-r * rx * t[0], -r * rx * t[1]], rx, [0.0; 2]),
    );
    assert!(
        s.outputs()[0].slide_velocity.iter().all(|x| x.abs() < 1e-15),
        "rolling: {:?}",
        s.outputs()[0].slide_velocity
    );
    assert_eq!(s.outputs()[0].friction_n, [0.0, 0.0]);
    assert_eq!(f[3], 0.0);
}

#[test]
fn contact_spring_energy_is_the_work_against_the_contact_force() {
    // the tube moved from clear of a 30 deg bar to 2C into it along the
    // normal: the stored energy equals the work done against the contact
    // force (composite Simpson, exact for these piecewise polynomials
    // because the path's nodes fall on the kink at the clearance), K (2C)^2/2
    // for the point spring and K_g w (2C)^2/2 for the segment
    let a = 30f64.to_radians();
    let n = [a.cos(), a.sin()];
    for (model, stiffness) in [(ContactModel::Point, K), (width(), KG * W)] {
        let mut s = contact(bars(&[30.0]), model, Friction::None);
        let nd = s.n_dofs();
        let nodes = nd / DOF_PER_NODE;
        let at = |d: f64| {
            let mut u = vec![0.0; nd];
            for k in 0..nodes {
                u[k * DOF_PER_NODE + Dof::Uy as usize] = d * n[0];
                u[k * DOF_PER_NODE + Dof::Uz as usize] = d * n[1];
            }
            u
        };
        let d_end = 3.0 * C;
        // the power of the force along the path, f . du/dd, integrated
        let work = -simpson(
            |d| {
                let f = forces(&mut s, &at(d), &vec![0.0; nd]);
                (0..nodes)
                    .map(|k| {
                        f[k * DOF_PER_NODE + Dof::Uy as usize] * n[0] + f[k * DOF_PER_NODE + Dof::Uz as usize] * n[1]
                    })
                    .sum()
            },
            d_end,
            600,
        );
        forces(&mut s, &at(d_end), &vec![0.0; nd]);
        let stored = s.outputs()[0].energy_j;
        let want = 0.5 * stiffness * (2.0 * C).powi(2);
        eprintln!("{model:?}: stored {stored:.6e} J, work {work:.6e} J, closed form {want:.6e} J");
        assert!((work - want).abs() <= 1e-9 * want, "work {work} vs {want}");
        assert!((stored - want).abs() <= 1e-9 * want, "stored {stored} vs {want}");
    }
}

#[test]
fn a_mass_bouncing_on_a_stop_keeps_its_energy() {
    // a rigid-body mass m hitting an elastic stop (K, no damping, no
    // friction) at v0: kinetic + contact spring energy stays m v0^2 / 2
    // through the impact. Average acceleration conserves the energy of a
    // linear system exactly, and the start is ten steps of travel from the
    // stop, so the onset falls on a step; what remains is the step across
    // the separation and the force tolerance (measured: 2e-8 of the energy;
    // bound 1e-6).
    let (m, k, v0) = (0.2, 1e6, 0.05);
    let mut supports = vec![canonical::single_node_stop(0.0, k, 0.0, Friction::None)];
    let mut shapes = vec![0.0; 6];
    shapes[1] = 1.0 / f64::sqrt(m);
    let sys = ModalSystem {
        omega: vec![0.0],
        zeta: vec![0.0],
        contact_shapes: shapes,
        n_contact_dofs: 6,
        load_patterns: vec![],
    };
    let dt = std::f64::consts::PI * (m / k).sqrt() / 800.0;
    let mut integ = Integrator::new(sys, dt, 1e-12, 100, &mut supports);
    let mut st = integ.initial_state(
        vec![-10.0 * v0 * dt * m.sqrt()],
        vec![v0 * m.sqrt()],
        &[],
        &mut supports,
    );
    let e0 = 0.5 * m * v0 * v0;
    let (mut worst, mut peak_spring) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        integ.step(&mut st, &[], &mut supports);
        let spring = supports[0].outputs()[0].energy_j;
        peak_spring = peak_spring.max(spring);
        worst = worst.max((integ.mechanical_energy(&st) + spring - e0).abs());
    }
    eprintln!("peak spring energy {peak_spring:e} J, largest error {worst:e} J of {e0:e} J");
    assert!(st.v_c[1] < 0.0, "the mass rebounds");
    // at the deepest point all the energy is in the spring
    assert!(
        (peak_spring - e0).abs() < 1e-6 * e0,
        "peak spring energy {peak_spring} vs {e0}"
    );
    assert!(worst < 1e-6 * e0, "energy error {worst:e} J of {e0:e} J");
}

#[test]
fn a_tube_inside_the_clearance_at_its_nodes_still_touches_between_them() {
    // every node of the support on the axis, only the PCN's slope non-zero
    // (theta about the PCN): between the nodes the axis bulges out by
    // le theta H2(xi) on the tip side, H2 = xi - 2 xi^2 + xi^3, and passes
    // the clearance of a bar at 0 deg inside the support's half width. A
    // free-flight shortcut judging by the nodes alone would miss it. Its
    // normal load is K_g times the penetration integrated over the part of
    // the support where it is positive (the consistent nodal loads sum to
    // it, H1 + H3 = 1).
    let mut s = contact(bars(&[0.0]), width(), Friction::None);
    let le = canonical::hwd05_cantilever().length_m() / 30.0;
    let nd = s.n_dofs();
    let xi_edge = 0.5 * W / le;
    let h2 = |xi: f64| xi - 2.0 * xi * xi + xi * xi * xi;
    // the bulge at the support's edge is 2 C
    let theta = 2.0 * C / (le * h2(xi_edge));
    let mut u = vec![0.0; nd];
    u[DOF_PER_NODE + Dof::Sy as usize] = theta;
    let f = forces(&mut s, &u, &vec![0.0; nd]);
    let fy: f64 = (0..3).map(|k| f[k * DOF_PER_NODE + Dof::Uy as usize]).sum();
    // over the tip-side half of the support
    let pen = |xi: f64| (le * theta * h2(xi) - C).max(0.0);
    let integral = simpson(pen, xi_edge, 20_000) * le;
    let want = -KG * integral;
    assert!(want < 0.0, "the set-up penetrates: {want:e}");
    assert!(
        (fy - want).abs() <= 1e-6 * want.abs(),
        "normal load {fy:e} N vs K_g int pen dx = {want:e} N"
    );
    assert!(s.outputs()[0].normal_n > 0.0);
}

#[test]
fn a_tube_a_hair_past_the_clearance_feels_the_bar() {
    // the point model against a bar at 0 deg, the tube 3e-13 C past the
    // clearance along the normal: a force K (u_y - C) of a few pN, however
    // small, so that no free-flight shortcut skips a true contact (its
    // margin is 1e-12 of C^2 inward)
    let mut s = contact(bars(&[0.0]), ContactModel::Point, Friction::None);
    let y = C * (1.0 + 3e-13);
    let f = forces(&mut s, &lateral(y, 0.0), &[0.0; DOF_PER_NODE]);
    let want = -K * (y - C);
    assert!(want < 0.0);
    assert!(
        (f[Dof::Uy as usize] - want).abs() <= 1e-9 * want.abs(),
        "{:e} N vs {want:e} N",
        f[Dof::Uy as usize]
    );
}

#[test]
fn a_tube_near_the_clearance_bulging_toward_the_bar_touches_it() {
    // every node 0.9 C toward a bar at 0 deg, the PCN's slope bulging the
    // tip-side element further toward it: v(xi) = 0.9 C + le theta H2(xi),
    // le theta = 1.5 C, past C inside the support's half width. (The
    // bulge's direction matters here: mirrored, the control points would
    // all lie within the clearance.) Its load is K_g times the integrated
    // penetration, as in the test above.
    let mut s = contact(bars(&[0.0]), width(), Friction::None);
    let le = canonical::hwd05_cantilever().length_m() / 30.0;
    let nd = s.n_dofs();
    let xi_edge = 0.5 * W / le;
    let h2 = |xi: f64| xi - 2.0 * xi * xi + xi * xi * xi;
    let theta = 1.5 * C / le;
    let mut u = vec![0.0; nd];
    for k in 0..3 {
        u[k * DOF_PER_NODE + Dof::Uy as usize] = 0.9 * C;
    }
    u[DOF_PER_NODE + Dof::Sy as usize] = theta;
    let f = forces(&mut s, &u, &vec![0.0; nd]);
    let fy: f64 = (0..3).map(|k| f[k * DOF_PER_NODE + Dof::Uy as usize]).sum();
    let pen = |xi: f64| (0.9 * C + le * theta * h2(xi) - C).max(0.0);
    let want = -KG * simpson(pen, xi_edge, 20_000) * le;
    assert!(want < 0.0, "the set-up penetrates: {want:e}");
    // (the kink where the penetration starts costs Simpson's rule some
    // accuracy: 1e-6 relative at 20,000 intervals)
    assert!(
        (fy - want).abs() <= 1e-5 * want.abs(),
        "normal load {fy:e} N vs K_g int pen dx = {want:e} N"
    );
}

#[test]
fn an_interference_fit_presses_a_centred_tube() {
    // a bar at 0 deg with a clearance of -C (interference): the centred
    // tube is pressed by K C, in -y
    let mut s = contact(
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: 0.0,
            clearance_m: -C,
        }]),
        ContactModel::Point,
        Friction::None,
    );
    let f = forces(&mut s, &lateral(0.0, 0.0), &[0.0; DOF_PER_NODE]);
    assert!(
        (f[Dof::Uy as usize] + K * C).abs() <= 1e-12 * K * C,
        "{:e} N",
        f[Dof::Uy as usize]
    );
}
