//! The finite-width support (`SupportContact` on the PCN and its two
//! neighbours, HWD05 Sect. 2.1-2.2) at prescribed displacements and
//! velocities, against closed forms: the tube's lateral displacement is a
//! polynomial of degree <= 2 in the axial coordinate x (m, from the PCN),
//! which the elements' Hermite interpolation reproduces exactly, so the
//! penetration `pen(x) = n . u(x) - C` and the part of the support
//! `[-w/2, w/2]` where it is positive are known by hand. The distributed
//! law loads the tube with the line density `q = K_g pen` along `-n`
//! (force `int q dx`, energy `K_g/2 int pen^2 dx`, centroid
//! `int q x dx / int q dx`); HWD05's edge law with a spring `K delta_B` at
//! the point B of the chord closest to the support edge. The sliding
//! velocity of friction is that of the tube surface at the load centroid;
//! a spring-damper contact held in adherence keeps its stretch when that
//! centroid moves.
//!
//! Supports of the HWD05 cantilever at node 29 (elements of 20.57 mm,
//! outer radius R = 7.94 mm, K = 1e6 N/m, no impact damping:
//! `canonical::support`), width w = 15 mm, K_g = 2e8 N/m^2, clearance
//! C = 10 um, on a bar at a = 0.6 rad (n = (cos a, sin a), t = e_x x n)
//! and in a drilled hole; set-ups that are not mirror-symmetric (a tube
//! tilted or bowed to one side, with unrelated tangential, axial and
//! torsion motion that must not load).
//!
//! Tolerances: the program integrates these polynomials exactly, so the
//! forces and energies match to round-off (1e-9 relative allowed, about
//! 1e-12 expected); the finite-difference gradient has a truncation error
//! of about 1e-9 of the force at the steps used (see that test).
#![allow(clippy::needless_range_loop)]

mod common;

use common::poly::{add, deriv, eval, integral, mul, scale, Poly};
use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, EdgeContact, Friction, SupportGeometry};
use fretsim_core::contact::{ContactType, SupportContact};
use fretsim_core::tube::{Dof, DOF_PER_NODE};

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const KG: f64 = 2e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)
const A: f64 = 0.6; // bar angle (rad)
const HALF: f64 = 0.5 * W;

/// A tube motion: lateral field `d(x) n + e(x) t` (bar frame), axial
/// `ux(x)` and torsion `rx(x)`.
struct Field {
    n: [f64; 2],
    d: Poly,
    e: Poly,
    ux: Poly,
    rx: Poly,
}

impl Field {
    fn along(n: [f64; 2], d: Poly) -> Field {
        Field {
            n,
            d,
            e: vec![0.0],
            ux: vec![0.0],
            rx: vec![0.0],
        }
    }

    /// y(x), z(x) as polynomials.
    fn yz(&self) -> (Poly, Poly) {
        let t = [-self.n[1], self.n[0]];
        (
            add(&scale(&self.d, self.n[0]), &scale(&self.e, t[0])),
            add(&scale(&self.d, self.n[1]), &scale(&self.e, t[1])),
        )
    }
}

/// A finite-width support at node 29 of the HWD05 cantilever.
fn support(geometry: SupportGeometry, law: EdgeContact, friction: Friction) -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        geometry,
        ContactModel::FiniteWidth {
            width_m: W,
            gap_stiffness_n_per_m2: KG,
            edge_contact: law,
        },
    );
    s.friction = friction;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn bar() -> SupportGeometry {
    SupportGeometry::Bars(vec![Bar {
        normal_angle_rad: A,
        clearance_m: C,
    }])
}

fn frame() -> ([f64; 2], [f64; 2]) {
    ([A.cos(), A.sin()], [-A.sin(), A.cos()])
}

/// The support nodes' axial positions from the PCN (m).
fn node_x(sup: &SupportContact) -> Vec<f64> {
    let tube = canonical::hwd05_cantilever();
    sup.nodes.iter().map(|&k| tube.node_x_m[k] - sup.x_m).collect()
}

/// The support's DOFs of `field` (displacements and slopes at the nodes).
fn dofs(sup: &SupportContact, field: &Field) -> Vec<f64> {
    let (y, z) = field.yz();
    let (dy, dz) = (deriv(&y), deriv(&z));
    let mut u = vec![0.0; sup.n_dofs()];
    for (k, &x) in node_x(sup).iter().enumerate() {
        let o = k * DOF_PER_NODE;
        u[o + Dof::Ux as usize] = eval(&field.ux, x);
        u[o + Dof::Uy as usize] = eval(&y, x);
        u[o + Dof::Uz as usize] = eval(&z, x);
        u[o + Dof::Rx as usize] = eval(&field.rx, x);
        u[o + Dof::Sy as usize] = eval(&dy, x);
        u[o + Dof::Sz as usize] = eval(&dz, x);
    }
    u
}

/// Contact forces (normal and friction) at `u`, `v`.
/// The DOFs of a tube at `d0` along `n` and `e0` along `t` at the
/// support's centre (x = 0), with slopes `s` along `n` and 1e-3 along `t`
/// (the spring-damper tests' contact, whose load centroid moves with `d0`).
fn tilted_along_t(sup: &SupportContact, n: [f64; 2], s: f64, d0: f64, e0: f64) -> Vec<f64> {
    dofs(
        sup,
        &Field {
            n,
            d: vec![d0, s],
            e: vec![e0, 1e-3],
            ux: vec![0.0],
            rx: vec![0.0],
        },
    )
}

fn forces(sup: &mut SupportContact, u: &[f64], v: &[f64]) -> Vec<f64> {
    let nd = sup.n_dofs();
    let mut f = vec![0.0; nd];
    sup.evaluate(u, v, &vec![0.0; nd], 2e5, &mut f);
    f
}

/// Contact forces at `u` at rest.
fn at_rest(sup: &mut SupportContact, u: &[f64]) -> Vec<f64> {
    let v = vec![0.0; sup.n_dofs()];
    forces(sup, u, &v)
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!((got - want).abs() <= tol, "{what}: {got:e} vs {want:e} (tol {tol:e})");
}

/// The resultant of the lateral forces on the support's nodes and its
/// moment about the PCN, `(sum f, sum (x f + m))` per component y, z.
fn resultant(sup: &SupportContact, f: &[f64]) -> ([f64; 2], [f64; 2]) {
    let (mut r, mut m) = ([0.0; 2], [0.0; 2]);
    for (k, &x) in node_x(sup).iter().enumerate() {
        let o = k * DOF_PER_NODE;
        for (c, (lat, slope)) in [(Dof::Uy, Dof::Sy), (Dof::Uz, Dof::Sz)].into_iter().enumerate() {
            r[c] += f[o + lat as usize];
            m[c] += x * f[o + lat as usize] + f[o + slope as usize];
        }
    }
    (r, m)
}

/// Force, energy and first moment `int q x dx` of the distributed law for
/// the penetration `pen` (a polynomial) on the intervals `set`.
fn distributed(pen: &[f64], set: &[(f64, f64)]) -> (f64, f64, f64) {
    let q = scale(pen, KG);
    let qx = mul(&q, &[0.0, 1.0]);
    let e = scale(&mul(pen, pen), 0.5 * KG);
    let sum = |p: &[f64]| set.iter().map(|&(a, b)| integral(p, a, b)).sum::<f64>();
    (sum(&q), sum(&e), sum(&qx))
}

/// A tube tilted by s = 4 mrad toward a bar at 0.6 rad, its axis 0.5 C
/// along the normal at the PCN (clear of the bar there), with a
/// tangential offset and tilt, an axial displacement and a torsion that
/// must not load: it presses the bar from x_c = 0.5 C / s = 1.25 mm to the
/// support edge w/2 on the tip side, b = 6.25 mm, an edge contact by
/// HWD05's rule; the distributed law gives `F = K_g s b^2 / 2` = 15.6 N
/// along -n, its moment about the PCN `-F (x_c + 2 b / 3) n`, the energy
/// `K_g s^2 b^3 / 6`, nothing along t. Moved by 2 C along n the PCN
/// presses too: a segment contact from x_c = -1.5 C / s = -3.75 mm (on the
/// clamp side) to w/2, b = 11.25 mm over both elements, the same closed
/// forms and the contact length b. Tilted the other way, s = -5 mrad, it
/// presses from -w/2 to x_c = 3 mm: on the tip-side element only the PCN
/// is past the clearance, of the four control points that bound the cubic
/// there.
#[test]
fn a_tilted_tube_loads_an_oblique_bar_with_the_triangle_of_its_penetration() {
    let (n, t) = frame();
    for (d0, s, kind) in [
        (0.5 * C, 4e-3, ContactType::Edge),
        (2.5 * C, 4e-3, ContactType::Segment),
        (2.5 * C, -5e-3, ContactType::Segment),
    ] {
        let mut sup = support(bar(), EdgeContact::Distributed, Friction::None);
        let field = Field {
            n,
            d: vec![d0, s],
            e: vec![3e-6, -2e-3],
            ux: vec![2e-6, 1e-4],
            rx: vec![1e-4, -0.01],
        };
        let u = dofs(&sup, &field);
        let f = at_rest(&mut sup, &u);
        // the triangle from the root x_c to the edge the tube rises toward
        let xc = (C - d0) / s;
        let b = if s > 0.0 { HALF - xc } else { xc + HALF };
        let fn_n = 0.5 * KG * s.abs() * b * b;
        let xbar = xc + s.signum() * 2.0 * b / 3.0;
        let o = sup.outputs()[0];
        let tol = 1e-9 * fn_n;
        assert_eq!(o.kind, kind, "d0 = {d0:e}: {o:?}");
        close(o.normal_n, fn_n, tol, "F_n");
        let e = KG * s * s * b.powi(3) / 6.0;
        close(o.energy_j, e, 1e-9 * e, "energy");
        if kind == ContactType::Segment {
            close(o.length_m, b, 1e-9 * b, "contact length");
        }
        let (r, m) = resultant(&sup, &f);
        for c in 0..2 {
            close(r[c], -fn_n * n[c], tol, "resultant");
            close(m[c], -fn_n * xbar * n[c], tol * HALF, "moment about the PCN");
        }
        close(t[0] * r[0] + t[1] * r[1], 0.0, 1e-12 * fn_n, "no tangential force");
        for k in 0..3 {
            for dof in [Dof::Ux, Dof::Rx] {
                assert_eq!(f[k * DOF_PER_NODE + dof as usize], 0.0, "node {k}, {dof:?}");
            }
        }
    }
}

/// The bowed tube `d(x) = 0.6 C + s x + k x^2` (s = 1 mrad, k = 0.4 1/m),
/// clear at the PCN, presses a bar at 0.6 rad near both support edges:
/// from -w/2 to the root x_l = -4.65 mm and from x_r = 2.15 mm to w/2.
/// The two sides' loads add: `F = K_g int pen dx` over both intervals,
/// energy `K_g/2 int pen^2 dx`, moment about the PCN `-int q x dx n`.
#[test]
fn a_tube_bowed_toward_both_edges_loads_both_sides() {
    let (n, _) = frame();
    let (d0, s, k) = (0.6 * C, 1e-3, 0.4);
    let pen = vec![d0 - C, s, k];
    let disc = (s * s - 4.0 * k * (d0 - C)).sqrt();
    let (xl, xr) = ((-s - disc) / (2.0 * k), (-s + disc) / (2.0 * k));
    assert!(-HALF < xl && xl < 0.0 && 0.0 < xr && xr < HALF);
    let (fn_n, e, fx) = distributed(&pen, &[(-HALF, xl), (xr, HALF)]);
    let mut sup = support(bar(), EdgeContact::Distributed, Friction::None);
    let u = dofs(&sup, &Field::along(n, vec![d0, s, k]));
    let f = at_rest(&mut sup, &u);
    let o = sup.outputs()[0];
    let tol = 1e-9 * fn_n;
    assert_eq!(o.kind, ContactType::Edge);
    close(o.normal_n, fn_n, tol, "F_n");
    close(o.energy_j, e, 1e-9 * e, "energy");
    let (r, m) = resultant(&sup, &f);
    for c in 0..2 {
        close(r[c], -fn_n * n[c], tol, "resultant");
        close(m[c], -fx * n[c], tol * HALF, "moment about the PCN");
    }
}

/// The tube surface's velocity at the load centroid x̄ under a rigid-body
/// motion of the lateral section (`v0 + Omega x`, slope rates Omega),
/// torsion and axial rates linear in x:
/// `v_t = t . (v0 + Omega x̄) + R rx'(x̄)`, `v_a = ux'(x̄) - R n . Omega`.
fn surface_velocity(n: [f64; 2], xbar: f64) -> [f64; 2] {
    let t = [-n[1], n[0]];
    let r = 0.5 * canonical::HWD05_OD_M;
    let (v0, om) = ([0.02, -0.03], [0.5, -0.7]);
    let rx = 2.0 + 30.0 * xbar;
    let ux = 0.01 - 0.5 * xbar;
    [
        t[0] * (v0[0] + om[0] * xbar) + t[1] * (v0[1] + om[1] * xbar) + r * rx,
        ux - r * (n[0] * om[0] + n[1] * om[1]),
    ]
}

/// The rates of [`surface_velocity`] at the support's nodes.
fn rigid_rates(sup: &SupportContact) -> Vec<f64> {
    let (v0, om) = ([0.02, -0.03], [0.5, -0.7]);
    let mut v = vec![0.0; sup.n_dofs()];
    for (k, &x) in node_x(sup).iter().enumerate() {
        let o = k * DOF_PER_NODE;
        v[o + Dof::Ux as usize] = 0.01 - 0.5 * x;
        v[o + Dof::Uy as usize] = v0[0] + om[0] * x;
        v[o + Dof::Uz as usize] = v0[1] + om[1] * x;
        v[o + Dof::Rx as usize] = 2.0 + 30.0 * x;
        v[o + Dof::Sy as usize] = om[0];
        v[o + Dof::Sz as usize] = om[1];
    }
    v
}

/// Friction slides with the tube surface at the centroid of the whole
/// normal load of the bar: for the bowed tube of the test above, loaded
/// unequally near both edges, `x̄ = int q x dx / int q dx` = 0.54 mm
/// (neither side's centroid nor the PCN); for the tilted tube pressed at
/// the PCN, `x̄ = x_c + 2 b / 3`. Each evaluation sets the rows anew
/// (the bowed tube's again after the tilted one's, the same).
#[test]
fn friction_slides_with_the_centroid_of_the_load_over_both_sides() {
    let (n, _) = frame();
    let mut sup = support(
        bar(),
        EdgeContact::Distributed,
        Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        },
    );
    let v = rigid_rates(&sup);
    let (d0, s, k) = (0.6 * C, 1e-3, 0.4);
    let disc = (s * s - 4.0 * k * (d0 - C)).sqrt();
    let (xl, xr) = ((-s - disc) / (2.0 * k), (-s + disc) / (2.0 * k));
    let (fn_n, _, fx) = distributed(&[d0 - C, s, k], &[(-HALF, xl), (xr, HALF)]);
    let bowed = (dofs(&sup, &Field::along(n, vec![d0, s, k])), fx / fn_n);
    let (d0, s) = (2.5 * C, 4e-3);
    let xc = (C - d0) / s;
    let tilted = (dofs(&sup, &Field::along(n, vec![d0, s])), xc + 2.0 * (HALF - xc) / 3.0);
    for (what, (u, xbar)) in [("bowed", &bowed), ("tilted", &tilted), ("bowed again", &bowed)] {
        let f = forces(&mut sup, u, &v);
        let o = sup.outputs()[0];
        let want = surface_velocity(n, *xbar);
        for c in 0..2 {
            close(o.slide_velocity[c], want[c], 1e-10, &format!("{what}: v[{c}]"));
        }
        // the friction force acts there too: its power is f . v_slide
        let power: f64 = f.iter().zip(&v).map(|(a, b)| a * b).sum();
        let friction_power = o.friction_n[0] * o.slide_velocity[0] + o.friction_n[1] * o.slide_velocity[1];
        assert!(friction_power < 0.0, "{what}: friction opposes the sliding");
        let normal_power = normal_power(&sup, u, &v);
        close(
            power - normal_power,
            friction_power,
            1e-9 * friction_power.abs(),
            &format!("{what}: friction power"),
        );
    }
}

/// The power of the normal forces alone at `u`, `v`.
fn normal_power(sup: &SupportContact, u: &[f64], v: &[f64]) -> f64 {
    let mut f = vec![0.0; sup.n_dofs()];
    let mut probe = sup.clone();
    probe.evaluate_normal(u, v, &mut f);
    f.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// A bowed tube with tangential, axial and torsion motion besides: `d(x)`
/// along n, `e(x)` along t (coefficients increasing powers).
fn bowed(n: [f64; 2], d: Poly) -> Field {
    Field {
        n,
        d,
        e: vec![-4e-6, 2e-3, -0.3],
        ux: vec![3e-6, -2e-4],
        rx: vec![2e-4, 0.02],
    }
}

/// Without impact damping both laws are elastic: the generalized forces
/// are minus the gradient of the stored energy in every one of the
/// support's 18 DOFs, checked by central differences of `energy_j`, for
/// the bowed tube clear at the PCN (distributed law: both sides' segments;
/// HWD05's law: the two edge springs, whose force also has an axial part)
/// and pressed at the PCN (segments over the whole width). Steps of
/// 1e-9 m (1e-4 C) and 1e-7 rad: the truncation error
/// `h^2 U''' / 6` is about 1e-9 of the force (U''' ~ K_g / s per unit
/// displacement where a segment ends), the round-off `eps U / h` 1e-11;
/// allowed: 1e-6 of the normal force.
#[test]
fn forces_are_minus_the_gradient_of_the_stored_energy() {
    let (n, _) = frame();
    for (law, d0) in [
        (EdgeContact::Distributed, 0.6 * C),
        (EdgeContact::Hwd05, 0.6 * C),
        (EdgeContact::Hwd05, 1.6 * C),
    ] {
        let mut sup = support(bar(), law, Friction::None);
        let nd = sup.n_dofs();
        let v = vec![0.0; nd];
        let u = dofs(&sup, &bowed(n, vec![d0, 1e-3, 0.4]));
        let mut f = vec![0.0; nd];
        sup.evaluate_normal(&u, &v, &mut f);
        let fn_n = sup.outputs()[0].normal_n;
        assert!(fn_n > 1.0, "{law:?}, d0 = {d0:e}: pressed, {fn_n} N");
        let mut energy = |u: &[f64]| {
            let mut g = vec![0.0; nd];
            sup.evaluate_normal(u, &v, &mut g);
            sup.outputs()[0].energy_j
        };
        for i in 0..nd {
            let h = match i % DOF_PER_NODE {
                k if k == Dof::Rx as usize || k == Dof::Sy as usize || k == Dof::Sz as usize => 1e-7,
                _ => 1e-9,
            };
            let (mut up, mut um) = (u.clone(), u.clone());
            up[i] += h;
            um[i] -= h;
            let grad = (energy(&up) - energy(&um)) / (2.0 * h);
            close(f[i], -grad, 1e-6 * fn_n, &format!("{law:?}, d0 = {d0:e}: DOF {i}"));
        }
    }
}

/// The point B of the element's chord (from node 0 at `x0` to node 1 at
/// `x1`, both moved axially by `a`) closest to the support edge
/// `(x_e, C)` in the (x, n) plane, as a material coordinate, and the
/// penetration `d(x_B) - C` there (HWD05 Eqs. 1-7).
fn edge_point(d: &[f64], x0: f64, x1: f64, a: f64, xe: f64) -> f64 {
    let (lx, ln) = (x1 - x0, eval(d, x1) - eval(d, x0));
    let eta = ((xe - x0 - a) * lx + (C - eval(d, x0)) * ln) / (lx * lx + ln * ln);
    eval(d, x0 + eta * lx) - C
}

/// HWD05's edge law, the PCN clear: a spring `K delta_B` at each support
/// edge the tube heads into, `delta_B` at the point of the chord closest
/// to the edge. The tilted tube of the first test (an axial offset of
/// 3 um moving B along the element) loads the tip-side edge alone; the
/// bowed tube loads both, `F = K (delta_1 + delta_2)`, energy
/// `K (delta_1^2 + delta_2^2) / 2`. Pressed at the PCN (moved by C along
/// n) the bowed tube is a segment contact of the distributed stiffness,
/// `K_g int pen dx` over [-w/2, w/2] (no root inside).
#[test]
fn hwd05_edge_springs_act_at_the_chord_points_nearest_the_edges() {
    let (n, _) = frame();
    let tube = canonical::hwd05_cantilever();
    let mut sup = support(bar(), EdgeContact::Hwd05, Friction::None);
    let x = node_x(&sup);
    let a = 3e-6;
    let tilted = vec![0.5 * C, 4e-3];
    let bowed_d = vec![0.6 * C, 1e-3, 0.4];
    for (d, both) in [(&tilted, false), (&bowed_d, true)] {
        let mut field = bowed(n, d.clone());
        field.ux = vec![a];
        let u = dofs(&sup, &field);
        at_rest(&mut sup, &u);
        let tip = edge_point(d, x[1], x[2], a, HALF);
        let clamp = if both { edge_point(d, x[0], x[1], a, -HALF) } else { 0.0 };
        assert!(tip > 0.0 && (!both || clamp > 0.0));
        let fn_n = K * (tip + clamp);
        let e = 0.5 * K * (tip * tip + clamp * clamp);
        let o = sup.outputs()[0];
        assert_eq!(o.kind, ContactType::Edge);
        close(o.normal_n, fn_n, 1e-9 * fn_n, &format!("F_n, both edges {both}"));
        close(o.energy_j, e, 1e-9 * e, &format!("energy, both edges {both}"));
        assert!(tube.node_x_m[sup.nodes[2]] > sup.x_m, "node 2 on the tip side");
    }
    let d = vec![1.6 * C, 1e-3, 0.4];
    let u = dofs(&sup, &bowed(n, d.clone()));
    at_rest(&mut sup, &u);
    let pen = vec![d[0] - C, d[1], d[2]];
    assert!(eval(&pen, -HALF) > 0.0 && eval(&pen, HALF) > 0.0 && (d[0] - C) - d[1] * d[1] / (4.0 * d[2]) > 0.0);
    let (fn_n, e, _) = distributed(&pen, &[(-HALF, HALF)]);
    let o = sup.outputs()[0];
    assert_eq!(o.kind, ContactType::Segment);
    close(o.normal_n, fn_n, 1e-9 * fn_n, "F_n, pressed");
    close(o.energy_j, e, 1e-9 * e, "energy, pressed");
    close(o.length_m, W, 1e-9 * W, "length, pressed");
}

/// In a drilled hole each side's normal is the direction of the tube's
/// lateral displacement at that side's support edge, `u(±w/2) / |u(±w/2)|`.
/// The tube `y = 2C + 2e-3 x + 0.3 x^2`, `z = -1.5C + 3e-3 x` (bowed, and
/// turning about the hole from one edge to the other: normals at 8 and
/// -60 deg) penetrates over the whole width: each side is loaded by
/// `F_s = K_g int (n_s . u - C) dx` along `-n_s`, the energy is
/// `K_g/2 sum int (n_s . u - C)^2 dx`, the contact length w.
#[test]
fn in_a_drilled_hole_each_side_pushes_along_its_edge_displacement() {
    let mut sup = support(
        SupportGeometry::DrilledHole { clearance_m: C },
        EdgeContact::Distributed,
        Friction::None,
    );
    // the lateral field directly in (y, z): n = e_y, t = e_z
    let field = Field {
        n: [1.0, 0.0],
        d: vec![2.0 * C, 2e-3, 0.3],
        e: vec![-1.5 * C, 3e-3],
        ux: vec![1e-6],
        rx: vec![1e-3],
    };
    let (y, z) = field.yz();
    let u = dofs(&sup, &field);
    let f = at_rest(&mut sup, &u);
    let (mut fn_n, mut e, mut want) = (0.0, 0.0, [0.0; 2]);
    for (lo, hi, xe) in [(-HALF, 0.0, -HALF), (0.0, HALF, HALF)] {
        let (ye, ze) = (eval(&y, xe), eval(&z, xe));
        let r = (ye * ye + ze * ze).sqrt();
        let ns = [ye / r, ze / r];
        let pen = add(&add(&scale(&y, ns[0]), &scale(&z, ns[1])), &[-C]);
        for i in 0..=100 {
            let x = lo + (hi - lo) * i as f64 / 100.0;
            assert!(eval(&pen, x) > 0.1 * C, "penetrates all over the side at x = {x}");
        }
        let (fs, es, _) = distributed(&pen, &[(lo, hi)]);
        fn_n += fs;
        e += es;
        want[0] -= fs * ns[0];
        want[1] -= fs * ns[1];
    }
    let o = sup.outputs()[0];
    assert_eq!(o.kind, ContactType::Segment);
    close(o.normal_n, fn_n, 1e-9 * fn_n, "F_n");
    close(o.energy_j, e, 1e-9 * e, "energy");
    close(o.length_m, W, 1e-9 * W, "length");
    let (r, _) = resultant(&sup, &f);
    for c in 0..2 {
        close(r[c], want[c], 1e-9 * fn_n, &format!("resultant[{c}]"));
    }
}

/// A spring-damper contact in adherence keeps its stretch when its load
/// centroid moves. The tube tilted by 4 mrad toward the bar and by 1 mrad
/// along its tangent (`e = 2 um + 1e-3 x`) is pressed at the PCN from
/// 1.5 C (load centroid x̄ = 4.58 mm) and enters adherence; then pushed
/// 0.3 C further along n only (x̄ = 4.33 mm), its surface point at the
/// centroid is 0.25 um further along t, but the tube did not slide: held
/// through the committed frame within the step and re-anchored at the
/// commit, it carries no friction force, before and after the commit,
/// and stores only the contact's `K_g s^2 b^3 / 6`. (Without the anchor's
/// move the spring would pull with `K_a * 0.25 um` = 25 mN.) Moved by
/// 1 um along t within the next step it is pulled back by `K_a * 1 um`
/// and stores `K_a (1 um)^2 / 2` besides.
#[test]
fn adherence_keeps_its_stretch_when_the_load_centroid_moves() {
    let (n, t) = frame();
    let ka = 1e5;
    let mut sup = support(
        bar(),
        EdgeContact::Distributed,
        Friction::SpringDamper {
            mu_static: 0.3,
            mu_dynamic: 0.3,
            stiffness_n_per_m: ka,
            damping_n_s_per_m: 0.0,
        },
    );
    let nd = sup.n_dofs();
    let v = vec![0.0; nd];
    let s = 4e-3;
    let at = |sup: &SupportContact, d0: f64, e0: f64| tilted_along_t(sup, n, s, d0, e0);
    let e0 = 2e-6;
    let ua = at(&sup, 1.5 * C, e0);
    forces(&mut sup, &ua, &v);
    sup.commit(&ua);
    assert!(sup.outputs()[0].sticking);
    let d0 = 1.8 * C;
    let ub = at(&sup, d0, e0);
    let b = HALF - (C - d0) / s;
    let contact = KG * s * s * b.powi(3) / 6.0;
    // the stretch the moved centroid would give: 1e-3 times its shift
    let shift = 1e-3 * (0.3 * C / s) / 3.0;
    let tol = 1e-6 * ka * shift;
    for (i, when) in ["within the step", "after the commit"].into_iter().enumerate() {
        let f = forces(&mut sup, &ub, &v);
        let o = sup.outputs()[0];
        assert!(o.sticking, "{when}: {o:?}");
        close(o.friction_n[0], 0.0, tol, &format!("{when}: f_t"));
        close(o.friction_n[1], 0.0, tol, &format!("{when}: f_a"));
        close(o.energy_j, contact, 1e-9 * contact, &format!("{when}: energy"));
        let (r, _) = resultant(&sup, &f);
        close(
            t[0] * r[0] + t[1] * r[1],
            0.0,
            tol,
            &format!("{when}: tangential force"),
        );
        if i == 0 {
            sup.commit(&ub);
        }
    }
    // (no commit since: a contact whose spring broke away would be
    // anchored anew there)
    let de = 1e-6;
    let uc = at(&sup, d0, e0 + de);
    let f = forces(&mut sup, &uc, &v);
    let o = sup.outputs()[0];
    assert!(o.sticking);
    close(o.friction_n[0], -ka * de, 1e-9 * ka * de, "pulled back along t");
    let (r, _) = resultant(&sup, &f);
    close(t[0] * r[0] + t[1] * r[1], -ka * de, 1e-9 * ka * de, "tangential force");
    let e = contact + 0.5 * ka * de * de;
    close(o.energy_j, e, 1e-9 * e, "energy with the stretched spring");
}

/// The root of `p` in `[a, b]` (a sign change) by bisection.
fn root(p: &[f64], mut a: f64, mut b: f64) -> f64 {
    assert!(eval(p, a) * eval(p, b) < 0.0, "a sign change in [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if eval(p, a) * eval(p, m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

/// Every node 0.9 C along the normal of the 0.6 rad bar, inside its
/// clearance, and only the PCN's slope non-zero, theta along n: between
/// the nodes the axis bulges toward the bar on one side only, by
/// `le theta H2(xi)` (H2 = xi (1 - xi)^2, theta > 0) on the tip-side
/// element and by `le theta (xi^3 - xi^2)` (theta < 0) on the clamp-side
/// one, past C inside the support (by 0.5 C and 0.6 C at the peak). The
/// load is `K_g int pen dx` over the part of the support where the bulge
/// passes C (bounded by a root found by bisection), on that side alone.
/// (A free-flight bound judging by the nodes, or by a control point of
/// the element taken on the wrong side of its node, misses it.) Then a
/// bulge that only grazes the bar, `le theta` = 0.75 C: its peak passes C
/// by 0.011 C (0.1 um), its Bezier control point next to the PCN,
/// `0.9 C + le theta / 3` = 1.15 C, by 0.15 C, so that the bound of the
/// cubic must use that control point's full value (taken as 0.36 of it,
/// as with `n_y s_y - n_z s_z` on this bar, it would skip the contact);
/// the same on a bar at 4 rad (both normal components negative). The tube
/// is moved by p C along t at the nodes besides, and the PCN's slope has a
/// part `p theta` along t (p = 2 on the first bar, -2 on the second, so
/// that the y and z components of the node's displacement and slope take
/// either sign against the normal's): only the normal components count.
#[test]
fn a_tube_bulging_toward_the_bar_between_nodes_inside_the_clearance_touches_it_on_either_side() {
    let le = canonical::hwd05_cantilever().length_m() / 30.0;
    let dn = 0.9 * C;
    // the bulge's peak, at xi = 1/3 (tip) or 2/3 (clamp), is 4/27 le theta
    let past = |peak: f64| (C - dn + peak) / (4.0 / 27.0);
    // (bar angle, side, le theta, tangential share p)
    for (a, side, lt, p) in [
        (A, "tip", past(0.5 * C), 2.0),
        (A, "clamp", past(0.6 * C), 2.0),
        (A, "tip", 0.75 * C, 2.0),
        (A, "clamp", 0.75 * C, 2.0),
        (4.0, "tip", 0.75 * C, -2.0),
        (4.0, "clamp", 0.75 * C, -2.0),
    ] {
        let (n, t) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
        let mut sup = support(
            SupportGeometry::Bars(vec![Bar {
                normal_angle_rad: a,
                clearance_m: C,
            }]),
            EdgeContact::Distributed,
            Friction::None,
        );
        let nd = sup.n_dofs();
        let theta = if side == "tip" { lt / le } else { -lt / le };
        // besides, p C along t at the nodes and a slope p theta along t at
        // the PCN (which must not count)
        let mut u = vec![0.0; nd];
        for k in 0..3 {
            u[k * DOF_PER_NODE + Dof::Uy as usize] = dn * n[0] + p * C * t[0];
            u[k * DOF_PER_NODE + Dof::Uz as usize] = dn * n[1] + p * C * t[1];
        }
        u[DOF_PER_NODE + Dof::Sy as usize] = theta * (n[0] + p * t[0]);
        u[DOF_PER_NODE + Dof::Sz as usize] = theta * (n[1] + p * t[1]);
        let f = at_rest(&mut sup, &u);
        // the penetration in the element's xi, and the loaded interval
        let (pen, set) = if side == "tip" {
            let pen = vec![dn - C, le * theta, -2.0 * le * theta, le * theta];
            (pen.clone(), (root(&pen, 0.0, 1.0 / 3.0), HALF / le))
        } else {
            let pen = vec![dn - C, 0.0, -le * theta, le * theta];
            (pen.clone(), (1.0 - HALF / le, root(&pen, 2.0 / 3.0, 1.0)))
        };
        let fn_n = KG * le * integral(&pen, set.0, set.1);
        let e = 0.5 * KG * le * integral(&mul(&pen, &pen), set.0, set.1);
        let o = sup.outputs()[0];
        assert!(fn_n > 0.0, "{side}: the bulge passes C");
        close(o.normal_n, fn_n, 1e-9 * fn_n, &format!("{side}, le theta {lt:e}: F_n"));
        close(o.energy_j, e, 1e-9 * e, &format!("{side}, le theta {lt:e}: energy"));
        assert_eq!(o.kind, ContactType::Edge, "{side}");
        let (r, _) = resultant(&sup, &f);
        for c in 0..2 {
            close(r[c], -fn_n * n[c], 1e-9 * fn_n, &format!("{side}: resultant[{c}]"));
        }
        // nothing on the node of the other side's far end
        let far = if side == "tip" { 0 } else { 2 };
        for dof in [Dof::Uy, Dof::Uz, Dof::Sy, Dof::Sz] {
            assert_eq!(f[far * DOF_PER_NODE + dof as usize], 0.0, "{side}: node {far} {dof:?}");
        }
    }
}

/// A spring-damper contact that slid and stops at a commit (its sliding
/// velocity reversed) enters adherence with its spring carrying the
/// friction force it had, `mu_d F_n` against the last sliding velocity,
/// measured through the rows of that commit, whatever its load centroid
/// did while it slid. The tilted tube of the test above (tilted by 1 mrad
/// along t too) sticks at first contact, is pulled 30 um along t (the
/// adherence spring's 30 N beyond `mu_s F_n` = 15 N: it breaks away and
/// slides at `mu_d F_n` against +t, the step flexibility being zero),
/// then pressed 0.3 C further along n (the centroid moves by -0.25 mm) and
/// reversed: at rest next, the spring pulls with `+mu_d F_n` along t,
/// `F_n = K_g s b^2 / 2` of the new position.
#[test]
fn a_contact_that_stops_sliding_holds_the_friction_force_it_had() {
    let (n, t) = frame();
    let (ka, mu_s, mu_d) = (1e6, 0.5, 0.3);
    let mut sup = support(
        bar(),
        EdgeContact::Distributed,
        Friction::SpringDamper {
            mu_static: mu_s,
            mu_dynamic: mu_d,
            stiffness_n_per_m: ka,
            damping_n_s_per_m: 0.0,
        },
    );
    let nd = sup.n_dofs();
    let s = 4e-3;
    let at = |sup: &SupportContact, d0: f64, e0: f64| tilted_along_t(sup, n, s, d0, e0);
    // a uniform velocity vt along t
    let along = |vt: f64| {
        let mut v = vec![0.0; nd];
        for k in 0..3 {
            v[k * DOF_PER_NODE + Dof::Uy as usize] = vt * t[0];
            v[k * DOF_PER_NODE + Dof::Uz as usize] = vt * t[1];
        }
        v
    };
    let fn_at = |d0: f64| {
        let b = HALF - (C - d0) / s;
        0.5 * KG * s * b * b
    };
    let vt = 1e-3;
    let ua = at(&sup, 1.5 * C, 2e-6);
    forces(&mut sup, &ua, &along(vt));
    sup.commit(&ua);
    let ub = at(&sup, 1.5 * C, 3.2e-5);
    forces(&mut sup, &ub, &along(vt));
    let o = sup.outputs()[0];
    let cap = mu_d * fn_at(1.5 * C);
    assert!(!o.sticking, "broke away: {o:?}");
    close(o.friction_n[0], -cap, 1e-9 * cap, "sliding against +t");
    sup.commit(&ub);
    let d0 = 1.8 * C;
    let uc = at(&sup, d0, 3.2e-5);
    forces(&mut sup, &uc, &along(-vt));
    let cap = mu_d * fn_at(d0);
    close(sup.outputs()[0].friction_n[0], cap, 1e-9 * cap, "sliding against -t");
    sup.commit(&uc);
    let f = forces(&mut sup, &uc, &vec![0.0; nd]);
    let o = sup.outputs()[0];
    assert!(o.sticking, "stopped: {o:?}");
    close(o.friction_n[0], cap, 1e-9 * cap, "held with the friction force it had");
    close(o.friction_n[1], 0.0, 1e-9 * cap, "nothing along the tube");
    let (r, _) = resultant(&sup, &f);
    close(t[0] * r[0] + t[1] * r[1], cap, 1e-9 * cap, "tangential force");
}

/// Force-balance friction breaks away when the friction force reaches the
/// static capacity `mu_s F_n` in length, whatever its direction: the
/// tilted tube pressed at the PCN (`F_n = K_g s b^2 / 2`) slides obliquely
/// in the bar frame, `(v_t, v_a) = (-0.8, 0.6)` mm/s at every point of the
/// support (zero step flexibility, so nothing slows it within the step):
/// the new contact is tested with `mu_s` = 0.4, reaches it and breaks
/// away, and slides at `mu_d F_n` (mu_d = 0.3) against its velocity.
#[test]
fn force_balance_friction_breaks_away_at_the_length_of_an_oblique_force() {
    let (n, t) = frame();
    let (mu_s, mu_d) = (0.4, 0.3);
    let mut sup = support(
        bar(),
        EdgeContact::Distributed,
        Friction::ForceBalance {
            mu_static: mu_s,
            mu_dynamic: mu_d,
            v0_m_per_s: 1e-5,
        },
    );
    let (d0, s) = (2.5 * C, 4e-3);
    let u = dofs(&sup, &Field::along(n, vec![d0, s]));
    let (vt, va) = (-8e-4, 6e-4);
    let mut v = vec![0.0; sup.n_dofs()];
    for k in 0..3 {
        v[k * DOF_PER_NODE + Dof::Ux as usize] = va;
        v[k * DOF_PER_NODE + Dof::Uy as usize] = vt * t[0];
        v[k * DOF_PER_NODE + Dof::Uz as usize] = vt * t[1];
    }
    forces(&mut sup, &u, &v);
    let o = sup.outputs()[0];
    let b = HALF - (C - d0) / s;
    let fn_n = 0.5 * KG * s * b * b;
    close(o.normal_n, fn_n, 1e-9 * fn_n, "F_n");
    close(o.slide_velocity[0], vt, 1e-12, "v_t");
    close(o.slide_velocity[1], va, 1e-12, "v_a");
    let speed = (vt * vt + va * va).sqrt();
    let cap = mu_d * fn_n;
    assert!(!o.sticking, "{o:?}");
    close(o.friction_n[0], -cap * vt / speed, 1e-6 * cap, "f_t");
    close(o.friction_n[1], -cap * va / speed, 1e-6 * cap, "f_a");
}
