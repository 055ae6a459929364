//! The friction part of a support's evaluation (`SupportContact::evaluate`
//! after the normal forces): the force-balance contacts' joint Coulomb
//! problem on the step flexibility `G`, its static break-away, the
//! Tikhonov split of a singular `G`, the adherence spring's stored energy,
//! and the finite-width model's free-flight bound, which skips the whole
//! evaluation (its Bezier control points, each alone past the clearance).
//!
//! Point contacts of the HWD05 cantilever at node 29 (`canonical::support`,
//! K = 1e6 N/m, outer radius R = 7.94 mm), clearance C = 10 um, pressed by
//! C into each bar they touch (F_n = K C = 10 N); the bound on a
//! finite-width support there (w = 15 mm, K_g = 2e8 N/m^2). The
//! sliding-velocity rows of a point contact on a bar of outward normal n
//! (t = e_x x n) are
//! `v_t = t . (v_y, v_z) + R w_x` and `v_a = v_x - R n . (s_y, s_z)` (the
//! tube surface at the contact point). The velocity a contact point ends
//! the step with is the rows times `v + (2/dt) G (f - f_prev)`, `f` the
//! evaluated force on the support's DOFs: the Coulomb conditions on it are
//! checked from that, independently of how the programme was formed and
//! solved (stick: end velocity zero and |f_t, f_a| < mu F_n; slip:
//! |f| = mu F_n against the end velocity).
//!
//! Scale: `(2/dt) G` of about 1e-4 m/s per N on the contact point (dt =
//! 1e-5 s, a contact point of some 0.1 kg), free velocities 0.01-1 mm/s.
//! Tolerances: the programme of these tests is solved exactly up to
//! round-off (1e-9 relative allowed, about 1e-13 expected).
#![allow(clippy::needless_range_loop)]

mod common;

use common::one_bar_width_support;
use common::poly::{add, cubic_bezier, eval, integral, Poly};
use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, Friction, SupportGeometry};
use fretsim_core::contact::SupportContact;
use fretsim_core::tube::{Dof, DOF_PER_NODE};
use std::f64::consts::{FRAC_PI_2, PI};

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const TWO_OVER_DT: f64 = 2e5; // dt = 1e-5 s
const G0: f64 = 5e-10; // m/N: (2/dt) G0 = 1e-4 m/s per N
const ND: usize = DOF_PER_NODE;

const UX: usize = Dof::Ux as usize;
const UY: usize = Dof::Uy as usize;
const UZ: usize = Dof::Uz as usize;
const RX: usize = Dof::Rx as usize;
const SY: usize = Dof::Sy as usize;
const SZ: usize = Dof::Sz as usize;

fn radius() -> f64 {
    canonical::hwd05_cantilever().outer_radius_m()
}

/// A point contact at node 29 on bars of the given normal angles, all of
/// clearance `c`.
fn point(angles: &[f64], c: f64, friction: Friction) -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        SupportGeometry::Bars(
            angles
                .iter()
                .map(|&a| Bar {
                    normal_angle_rad: a,
                    clearance_m: c,
                })
                .collect(),
        ),
        ContactModel::Point,
    );
    s.friction = friction;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn force_balance(mu_s: f64, mu_d: f64) -> Friction {
    Friction::ForceBalance {
        mu_static: mu_s,
        mu_dynamic: mu_d,
        v0_m_per_s: 1e-5,
    }
}

/// The sliding-velocity rows `[t, a]` of a point contact on the bar of
/// normal angle `angle`, times the support's DOFs `x`.
fn along(angle: f64, x: &[f64]) -> [f64; 2] {
    let (n, r) = ([angle.cos(), angle.sin()], radius());
    let t = [-n[1], n[0]];
    [
        t[0] * x[UY] + t[1] * x[UZ] + r * x[RX],
        x[UX] - r * (n[0] * x[SY] + n[1] * x[SZ]),
    ]
}

/// The rows' transpose times a friction force `[f_t, f_a]`: the
/// generalized force it puts on the DOFs.
fn on_dofs(angle: f64, force: [f64; 2]) -> [f64; ND] {
    let (n, r) = ([angle.cos(), angle.sin()], radius());
    let t = [-n[1], n[0]];
    let mut f = [0.0; ND];
    f[UY] = t[0] * force[0];
    f[UZ] = t[1] * force[0];
    f[RX] = r * force[0];
    f[UX] = force[1];
    f[SY] = -r * n[0] * force[1];
    f[SZ] = -r * n[1] * force[1];
    f
}

/// The normal force `-F_n n` of a contact pressed by `pen` into the bar.
fn normal_on_dofs(angle: f64, pen: f64) -> [f64; ND] {
    let mut f = [0.0; ND];
    f[UY] = -K * pen * angle.cos();
    f[UZ] = -K * pen * angle.sin();
    f
}

/// The DOFs' velocity at the end of the step: `v + (2/dt) G (f - f_prev)`.
fn end_velocity(g: &[f64], v: &[f64], f: &[f64], f_prev: &[f64]) -> Vec<f64> {
    (0..ND)
        .map(|i| v[i] + TWO_OVER_DT * (0..ND).map(|j| g[i * ND + j] * (f[j] - f_prev[j])).sum::<f64>())
        .collect()
}

fn evaluate(sup: &mut SupportContact, u: &[f64], v: &[f64], f_prev: &[f64]) -> Vec<f64> {
    let mut f = vec![0.0; ND];
    sup.evaluate(u, v, f_prev, TWO_OVER_DT, &mut f);
    f
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!((got - want).abs() <= tol, "{what}: {got:e} vs {want:e} (tol {tol:e})");
}

fn norm(x: [f64; 2]) -> f64 {
    (x[0] * x[0] + x[1] * x[1]).sqrt()
}

/// A symmetric positive definite step flexibility on all six DOFs of the
/// node, coupling every pair (also the two bending planes, so that the
/// programme is formed on the DOFs as a whole): `G = G0 S B B^T S`, B
/// lower triangular with unit diagonal and entries 0.3-0.5 below it,
/// `S = diag(1, 1, 1, 1/R, 1/R, 1/R)` (rotations per N m).
fn coupled_flexibility() -> Vec<f64> {
    let r = radius();
    let mut b = [[0.0; ND]; ND];
    for i in 0..ND {
        b[i][i] = 1.0;
        for j in 0..i {
            b[i][j] = 0.3 + 0.04 * ((i + 2 * j) % 5) as f64;
        }
    }
    let s = [1.0, 1.0, 1.0, 1.0 / r, 1.0 / r, 1.0 / r];
    let mut g = vec![0.0; ND * ND];
    for i in 0..ND {
        for j in 0..ND {
            let bb: f64 = (0..ND).map(|k| b[i][k] * b[j][k]).sum();
            g[i * ND + j] = G0 * s[i] * s[j] * bb;
        }
    }
    g
}

/// A diagonal flexibility on the bending DOFs alone (no axial or torsion
/// mode: the programme is formed per bending plane), `G_uy, G_uz` and the
/// slopes' `G_sy, G_sz`.
fn bending_flexibility(g_uy: f64, g_uz: f64, g_sy: f64, g_sz: f64) -> Vec<f64> {
    let mut g = vec![0.0; ND * ND];
    g[UY * ND + UY] = g_uy;
    g[UZ * ND + UZ] = g_uz;
    g[SY * ND + SY] = g_sy;
    g[SZ * ND + SZ] = g_sz;
    g
}

fn dofs(entries: &[(usize, f64)]) -> Vec<f64> {
    let mut x = vec![0.0; ND];
    for &(i, a) in entries {
        x[i] = a;
    }
    x
}

/// Two force-balance contacts at once, on bars at 0 and 90 deg (the tube
/// at (2C, 2C) presses each by C), coupled through a full step
/// flexibility (every DOF with every other), both held: the node moves at
/// `v = -(2/dt) G (P^T x - d) + v_0`, so that the friction forces
/// `x_0 = (1.2, -0.8)` N, `x_1 = (-0.9, 1.4)` N (below mu F_n = 3 N) stop
/// it, and `v_0` is a velocity no contact point sees (rows times `v_0`
/// zero: a tangential roll with the torsion, an axial motion with both
/// slopes). `d` (0.2-0.7 N on every DOF) is the previous iterate's
/// friction guess: `f_prev` is the normal forces plus `d`, so that the
/// programme's free velocity carries `(2/dt) G (f - f_prev)`. `A` is
/// positive definite, the forces that stop the contacts unique: the
/// evaluation gives `x`, each contact point ends the step at rest, and
/// the force on the DOFs is the normal forces plus `P^T x`.
#[test]
fn two_coupled_contacts_stick_with_the_forces_that_stop_them() {
    let angles = [0.0, FRAC_PI_2];
    let mu = 0.3;
    let g = coupled_flexibility();
    let mut sup = point(&angles, C, force_balance(mu, mu));
    sup.set_flexibility(&g, false);
    let r = radius();
    let u = dofs(&[(UY, 2.0 * C), (UZ, 2.0 * C)]);
    let x = [[1.2, -0.8], [-0.9, 1.4]];
    let d = dofs(&[
        (UX, 0.2),
        (UY, -0.5),
        (UZ, 0.7),
        (RX, 0.3 * r),
        (SY, -0.4 * r),
        (SZ, 0.25 * r),
    ]);
    let mut f_prev = d.clone();
    let mut friction = [0.0; ND];
    let mut normal = [0.0; ND];
    for (k, &a) in angles.iter().enumerate() {
        let (fx, fnk) = (on_dofs(a, x[k]), normal_on_dofs(a, C));
        for i in 0..ND {
            friction[i] += fx[i];
            normal[i] += fnk[i];
            f_prev[i] += fnk[i];
        }
    }
    let mut v = dofs(&[
        (UY, 3e-5 * r),
        (UZ, -3e-5 * r),
        (RX, 3e-5),
        (UX, 2e-5 * r),
        (SY, 2e-5),
        (SZ, 2e-5),
    ]);
    for k in 0..2 {
        let w = along(angles[k], &v);
        assert!(w[0].abs() < 1e-20 && w[1].abs() < 1e-20, "v_0 moves contact {k}: {w:?}");
    }
    for i in 0..ND {
        v[i] -= TWO_OVER_DT * (0..ND).map(|j| g[i * ND + j] * (friction[j] - d[j])).sum::<f64>();
    }
    let f = evaluate(&mut sup, &u, &v, &f_prev);
    let ve = end_velocity(&g, &v, &f, &f_prev);
    let vscale = 1e-4;
    for (k, &a) in angles.iter().enumerate() {
        let o = sup.outputs()[k];
        close(o.normal_n, K * C, 1e-9 * K * C, "F_n");
        assert!(o.sticking, "contact {k} sticks: {o:?}");
        let b = along(a, &v);
        assert!(norm(b) > 1e-5, "contact {k} moves at the start: {b:?}");
        for c in 0..2 {
            close(
                o.friction_n[c],
                x[k][c],
                1e-9 * K * C,
                &format!("contact {k}: friction force"),
            );
        }
        let w = along(a, &ve);
        close(w[0], 0.0, 1e-9 * vscale, &format!("contact {k}: end velocity along t"));
        close(
            w[1],
            0.0,
            1e-9 * vscale,
            &format!("contact {k}: end velocity along the tube"),
        );
    }
    for i in 0..ND {
        close(f[i], normal[i] + friction[i], 1e-9 * K * C, &format!("f[{i}]"));
    }
}

/// One force-balance contact on the bar at 90 deg, with a bending-only
/// flexibility (the programme formed per plane) that moves the contact
/// point isotropically: `A = (2/dt) diag(G_uy, R^2 G_sz) = a I` with
/// a = 1e-4 m/s per N. The free velocity b (the velocity of the contact
/// point with the forces known so far) is 0.6 mm/s, more than the
/// capacity can stop (`a mu F_n` = 0.3 mm/s): it slides at
/// `f = -mu F_n b / |b|` and ends the step at `b (1 - a mu F_n / |b|)`.
#[test]
fn a_contact_too_fast_to_stop_slides_at_its_capacity_against_its_end_velocity() {
    let angle = FRAC_PI_2;
    let mu = 0.3;
    let r = radius();
    let g = bending_flexibility(G0, 0.7 * G0, 0.4 * G0 / (r * r), G0 / (r * r));
    let mut sup = point(&[angle], C, force_balance(mu, mu));
    sup.set_flexibility(&g, false);
    let u = dofs(&[(UZ, 2.0 * C)]);
    // v_t = -v_y, v_a = -R s_z: b = (4.8, -3.6) 1e-4 m/s, |b| = 6e-4 m/s
    let v = dofs(&[(UY, -4.8e-4), (UZ, 1e-4), (SY, 2e-4 / r), (SZ, 3.6e-4 / r)]);
    let f_prev: Vec<f64> = normal_on_dofs(angle, C).to_vec();
    let f = evaluate(&mut sup, &u, &v, &f_prev);
    let o = sup.outputs()[0];
    let cap = mu * K * C;
    let b = along(angle, &v);
    close(norm(b), 6e-4, 1e-15, "|b|");
    assert!(!o.sticking, "{o:?}");
    let a = TWO_OVER_DT * G0;
    for c in 0..2 {
        close(o.friction_n[c], -cap * b[c] / norm(b), 1e-9 * cap, "friction force");
    }
    let w = along(angle, &end_velocity(&g, &v, &f, &f_prev));
    for c in 0..2 {
        close(w[c], b[c] * (1.0 - a * cap / norm(b)), 1e-9 * norm(b), "end velocity");
    }
}

/// Static break-away in the joint problem: two new force-balance contacts
/// (tested with mu_s = 0.4, sliding with mu_d = 0.3) on bars at 90 deg and
/// 0 deg, moved independently (a diagonal bending flexibility: contact 0
/// by `G_uy` and `G_sz`, contact 1 by `G_uz` and `G_sy`, each
/// isotropically, `a_0` = 1e-4 and `a_1` = 2e-4 m/s per N). Contact 0's
/// free velocity, 0.35 mm/s, needs 3.5 N to stop: more than `mu_d F_n`,
/// less than `mu_s F_n`, so it sticks at `-b_0 / a_0`. Contact 1's,
/// 1 mm/s, needs 5 N: it reaches `mu_s F_n`, breaks away and slides at
/// `mu_d F_n` against `b_1`, which the solve again with the new capacity
/// gives (a contact breaking away must not release the other).
#[test]
fn one_contact_breaks_away_and_slides_with_mu_d_while_the_other_holds_past_it() {
    let angles = [FRAC_PI_2, 0.0];
    let (mu_s, mu_d) = (0.4, 0.3);
    let r = radius();
    let (a0, a1) = (TWO_OVER_DT * G0, 2.0 * TWO_OVER_DT * G0);
    let g = bending_flexibility(G0, 2.0 * G0, 2.0 * G0 / (r * r), G0 / (r * r));
    let mut sup = point(&angles, C, force_balance(mu_s, mu_d));
    sup.set_flexibility(&g, false);
    let u = dofs(&[(UY, 2.0 * C), (UZ, 2.0 * C)]);
    // contact 0 (n = +z, t = -y): b_0 = (-v_y, -R s_z) = (2.1, 2.8) 1e-4 m/s;
    // contact 1 (n = +y, t = +z): b_1 = (v_z, -R s_y) = (-6, 8) 1e-4 m/s
    let v = dofs(&[(UY, -2.1e-4), (SZ, -2.8e-4 / r), (UZ, -6e-4), (SY, -8e-4 / r)]);
    let mut f_prev = vec![0.0; ND];
    for a in angles {
        let fn0 = normal_on_dofs(a, C);
        for i in 0..ND {
            f_prev[i] += fn0[i];
        }
    }
    let f = evaluate(&mut sup, &u, &v, &f_prev);
    let fn_n = K * C;
    let (b0, b1) = (along(angles[0], &v), along(angles[1], &v));
    close(norm(b0), 3.5e-4, 1e-15, "|b_0|");
    close(norm(b1), 1e-3, 1e-15, "|b_1|");
    let (o0, o1) = (sup.outputs()[0], sup.outputs()[1]);
    assert!(o0.sticking, "contact 0 holds: {o0:?}");
    assert!(!o1.sticking, "contact 1 broke away: {o1:?}");
    for c in 0..2 {
        close(o0.friction_n[c], -b0[c] / a0, 1e-9 * fn_n, "contact 0's force");
        close(
            o1.friction_n[c],
            -mu_d * fn_n * b1[c] / norm(b1),
            1e-9 * fn_n,
            "contact 1's force",
        );
    }
    assert!(norm(o0.friction_n) > mu_d * fn_n, "past mu_d F_n");
    let ve = end_velocity(&g, &v, &f, &f_prev);
    let (w0, w1) = (along(angles[0], &ve), along(angles[1], &ve));
    for c in 0..2 {
        close(w0[c], 0.0, 1e-9 * norm(b0), "contact 0 at rest");
        close(
            w1[c],
            b1[c] * (1.0 - a1 * mu_d * fn_n / norm(b1)),
            1e-9 * norm(b1),
            "contact 1 slides on",
        );
    }
}

/// A singular step flexibility (the retained modes cannot tell the
/// support's DOFs apart) leaves the sticking forces indeterminate; the
/// evaluation takes the split of `A + eps I`, eps = 1e-6 of A's largest
/// diagonal term, so that a sticking contact ends the step at `-eps x`
/// instead of at rest. One contact on the bar at 90 deg, anisotropic:
/// `A = (2/dt) diag(G_uy, R^2 G_sz)` = diag(1, 3) 1e-4 m/s per N (eps from
/// the second, 3e-10 m/s per N); free velocity b = (1, 1.5) 1e-4 m/s:
/// `x_i = -b_i / (A_ii + eps)`, about (-1, -0.5) N, well within
/// mu F_n = 3 N. (The flag is what the evaluation reads; the G given here
/// is regular, so the split is a closed form.)
#[test]
fn a_singular_flexibility_takes_the_regularized_split_of_the_sticking_force() {
    let angle = FRAC_PI_2;
    let mu = 0.3;
    let r = radius();
    let g = bending_flexibility(G0, 0.5 * G0, 0.5 * G0 / (r * r), 3.0 * G0 / (r * r));
    let mut sup = point(&[angle], C, force_balance(mu, mu));
    sup.set_flexibility(&g, true);
    let u = dofs(&[(UZ, 2.0 * C)]);
    let v = dofs(&[(UY, -1e-4), (SZ, -1.5e-4 / r)]);
    let f_prev: Vec<f64> = normal_on_dofs(angle, C).to_vec();
    let f = evaluate(&mut sup, &u, &v, &f_prev);
    let o = sup.outputs()[0];
    let diag = [TWO_OVER_DT * G0, 3.0 * TWO_OVER_DT * G0];
    let eps = 1e-6 * diag[1];
    let b = along(angle, &v);
    close(b[0], 1e-4, 1e-18, "b_t");
    close(b[1], 1.5e-4, 1e-18, "b_a");
    assert!(o.sticking, "{o:?}");
    let w = along(angle, &end_velocity(&g, &v, &f, &f_prev));
    for c in 0..2 {
        let x = -b[c] / (diag[c] + eps);
        // the regularization changes x by 1e-6 relative (3e-6 for the
        // first): 1e-10 relative tells it
        close(o.friction_n[c], x, 1e-10 * x.abs(), "sticking force");
        // w = b + A x = -eps x, some 1e-10 m/s
        close(w[c], -eps * x, 1e-3 * eps * x.abs(), "end velocity");
    }
}

/// A spring-damper contact held in adherence stores `K_a |d|^2 / 2`, d the
/// contact point's displacement from its anchor in both directions of the
/// bar's plane: along t and along the tube. The contact stuck at
/// `(u_x, u_y, u_z)` = (2, 3, 20) um on the bar at 90 deg (anchor
/// `(t, a)` = (-3, 2) um, t = -y) and moved by `du_y` = 1 um and
/// `du_x` = -1.5 um within the step: `d = (-1, -1.5)` um, held by
/// `f = -K_a d` (0.18 N < mu F_n = 3 N), with the contact spring's
/// `K C^2 / 2` besides.
#[test]
fn the_adherence_spring_stores_its_stretch_along_the_bar_and_the_tube() {
    let angle = FRAC_PI_2;
    let ka = 1e5;
    let mut sup = point(
        &[angle],
        C,
        Friction::SpringDamper {
            mu_static: 0.3,
            mu_dynamic: 0.3,
            stiffness_n_per_m: ka,
            damping_n_s_per_m: 0.0,
        },
    );
    let zero = vec![0.0; ND];
    let u0 = dofs(&[(UX, 2e-6), (UY, 3e-6), (UZ, 2.0 * C)]);
    evaluate(&mut sup, &u0, &zero, &zero);
    sup.commit(&u0);
    let (dx, dy) = (-1.5e-6, 1e-6);
    let u1 = dofs(&[(UX, 2e-6 + dx), (UY, 3e-6 + dy), (UZ, 2.0 * C)]);
    let f = evaluate(&mut sup, &u1, &zero, &zero);
    let o = sup.outputs()[0];
    assert!(o.sticking, "{o:?}");
    let d = [-dy, dx];
    for c in 0..2 {
        close(o.friction_n[c], -ka * d[c], 1e-9 * ka * 1e-6, "adherence force");
    }
    let want = on_dofs(angle, [-ka * d[0], -ka * d[1]]);
    let fnz = normal_on_dofs(angle, C);
    for i in 0..ND {
        close(f[i], want[i] + fnz[i], 1e-9 * K * C, &format!("f[{i}]"));
    }
    let e = 0.5 * K * C * C + 0.5 * ka * (d[0] * d[0] + d[1] * d[1]);
    close(o.energy_j, e, 1e-12 * e, "stored energy");
}

const KG: f64 = 2e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)

/// `int (pen) dxi` over the part of `[0, xi_e]` where the penetration
/// `pen` (m, a polynomial in xi that starts negative and ends positive)
/// is past the clearance, its root found by bisection.
fn past_the_clearance(pen: &Poly, xi_e: f64) -> f64 {
    assert!(eval(pen, 0.0) < 0.0 && eval(pen, xi_e) > 0.0, "the curve passes C");
    let (mut lo, mut hi) = (0.0, xi_e);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if eval(pen, mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    integral(pen, 0.5 * (lo + hi), xi_e)
}

/// The free-flight bound of the finite-width model skips a support only
/// when every Bezier control point of each side's lateral displacement,
/// `w0`, `w0 + le/3 s0`, `w1 - le/3 s1`, `w1`, is within the clearance; a
/// tube whose curve passes C with one control point alone outside must be
/// evaluated. Every node at 0.95 C along a bar's normal n but the far node
/// of one side (at 0.95 C or 0), whose slope puts that side's control
/// point next to it at 2 C (the others at 0.95 C or 0, all inside): along
/// n, from the PCN (`xi = 0`) outward, the side's displacement is the cubic
/// Bezier `(0.95, 0.95, 2, far) C`, which passes C inside the support's
/// half width (`xi_e = w / (2 le)` = 0.365) and loads the bar with
/// `K_g le int (B(xi) - C) dxi` over the part past C (root by bisection),
/// 0.1-0.4 N. Both sides (the far node's control point is the second of
/// the tip side's element and the first of the clamp side's), bars at 0,
/// 90, 180 and 270 deg (each component of the lateral displacement on its
/// own). The program integrates the polynomial exactly: 1e-9 relative.
#[test]
fn a_finite_width_tube_past_the_clearance_at_one_control_point_alone_touches() {
    let tube = canonical::hwd05_cantilever();
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let le = tube.node_x_m[node + 1] - tube.node_x_m[node];
    assert!(
        (tube.node_x_m[node] - tube.node_x_m[node - 1] - le).abs() < 1e-12,
        "a uniform mesh"
    );
    let third = le / 3.0;
    let xi_e = 0.5 * W / le;
    for angle in [0.0, FRAC_PI_2, PI, 1.5 * PI] {
        let n = [angle.cos(), angle.sin()];
        for far in [0.95 * C, 0.0] {
            let pen = add(&cubic_bezier([0.95 * C, 0.95 * C, 2.0 * C, far]), &[-C]);
            let want = KG * le * past_the_clearance(&pen, xi_e);
            for side in ["clamp", "tip"] {
                let mut sup = one_bar_width_support(&tube, node, angle, C, W, KG);
                let nd = sup.n_dofs();
                // (support-local nodes 0, 1 = PCN, 2)
                let (k_far, slope) = if side == "tip" {
                    (2, (far - 2.0 * C) / third)
                } else {
                    (0, (2.0 * C - far) / third)
                };
                let mut u = vec![0.0; nd];
                for k in 0..3 {
                    let (w, sl) = if k == k_far { (far, slope) } else { (0.95 * C, 0.0) };
                    u[k * DOF_PER_NODE + UY] = w * n[0];
                    u[k * DOF_PER_NODE + UZ] = w * n[1];
                    u[k * DOF_PER_NODE + SY] = sl * n[0];
                    u[k * DOF_PER_NODE + SZ] = sl * n[1];
                }
                let mut f = vec![0.0; nd];
                let zero = vec![0.0; nd];
                sup.evaluate(&u, &zero, &zero, TWO_OVER_DT, &mut f);
                let what = format!("bar at {angle} rad, {side} side, far node at {far:e} m");
                assert!(want > 0.05, "{what}: {want} N");
                close(sup.outputs()[0].normal_n, want, 1e-9 * want, &format!("{what}: F_n"));
                let fl: f64 = (0..3)
                    .map(|k| n[0] * f[k * DOF_PER_NODE + UY] + n[1] * f[k * DOF_PER_NODE + UZ])
                    .sum();
                close(fl, -want, 1e-9 * want, &format!("{what}: resultant along n"));
            }
        }
    }
}

/// The bound's control points are `w +- (le/3) s`, a length: with slopes of
/// `-+le/3` = -+6.9 mrad at the nodes a control point reads, it lies
/// `(le/3)^2` = 47 um from its node. A clearance of C = 30 um, the three
/// nodes within it along one component e (y or z) of the lateral
/// displacement: at `w = -(29, 25, 25)` um with slopes `(-le/3, -le/3, 0)`
/// (at the nodes the first control points `w0 + le/3 s0` read), or at `w =
/// -(25, 25, 29)` um with slopes `(0, le/3, le/3)` (the second ones', `w1 -
/// le/3 s1`), on a bar of normal `-e`. Along the normal, one side's control
/// points are, from the PCN outward, `(25 um, 25 um + (le/3)^2, 25 um, 25
/// um)`: a curve past C from `xi` of about 0.04 to beyond the half width,
/// loading the bar with `K_g le int (B - C) dxi`; the other side stays
/// within C. (A bound that added the slope to `+-le/3` would put every
/// control point within C.)
#[test]
fn control_points_a_slope_of_le_over_3_away_from_their_nodes_are_found() {
    let tube = canonical::hwd05_cantilever();
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let le = tube.node_x_m[node + 1] - tube.node_x_m[node];
    let third = le / 3.0;
    let xi_e = 0.5 * W / le;
    let c = 3e-5;
    let a = 2.5e-5;
    let pen = add(&cubic_bezier([a, a + third * third, a, a]), &[-c]);
    let want = KG * le * past_the_clearance(&pen, xi_e);
    for (comp, lat, sl) in [(0, UY, SY), (1, UZ, SZ)] {
        for first in [true, false] {
            // (the mutated bound would read `w + le/3 + s` for the first
            // control points, `w - le/3 + s` for the second)
            let (w, s, sign) = if first {
                ([-2.9e-5, -a, -a], [-third, -third, 0.0], -1.0)
            } else {
                ([-a, -a, -2.9e-5], [0.0, third, third], -1.0)
            };
            let angle = if comp == 0 { 0.0 } else { FRAC_PI_2 } + if sign < 0.0 { PI } else { 0.0 };
            let mut sup = one_bar_width_support(&tube, node, angle, c, W, KG);
            let nd = sup.n_dofs();
            let mut u = vec![0.0; nd];
            for k in 0..3 {
                u[k * DOF_PER_NODE + lat] = w[k];
                u[k * DOF_PER_NODE + sl] = s[k];
            }
            let mut f = vec![0.0; nd];
            let zero = vec![0.0; nd];
            sup.evaluate(&u, &zero, &zero, TWO_OVER_DT, &mut f);
            let what = format!(
                "component {comp}, {} control points",
                if first { "first" } else { "second" }
            );
            close(sup.outputs()[0].normal_n, want, 1e-9 * want, &format!("{what}: F_n"));
            let fl: f64 = (0..3).map(|k| f[k * DOF_PER_NODE + lat]).sum();
            close(fl, -sign * want, 1e-9 * want, &format!("{what}: resultant"));
        }
    }
}
