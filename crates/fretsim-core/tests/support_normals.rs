//! The normal force of the point model (`SupportContact` on one node) and
//! the sliding-velocity rows it sets up for friction, against closed forms:
//! a spring along the surface's outward normal, `F_n = K (n . u - C)`
//! (times `1 + 1.5 alpha n . v` with impact damping), energy
//! `K (n . u - C)^2 / 2`, on a bar at angle `a` (n = (cos a, sin a), from
//! +y toward +z) or in a drilled hole (n = u / |u|). Supports of the HWD05
//! cantilever (`canonical::support`, K = 1e6 N/m) at node 29, displaced by
//! tens of micrometres, in set-ups that are not mirror-symmetric.

use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, Friction, SupportGeometry};
use fretsim_core::contact::{ContactType, SupportContact};
use fretsim_core::tube::{Dof, DOF_PER_NODE};

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const A: f64 = 0.6; // bar angle (rad), n = (cos a, sin a)

fn bars(bars: Vec<Bar>, alpha: f64, friction: Friction) -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        SupportGeometry::Bars(bars),
        ContactModel::Point,
    );
    s.damping_alpha_s_per_m = alpha;
    s.friction = friction;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn bar(angle: f64) -> Bar {
    Bar {
        normal_angle_rad: angle,
        clearance_m: C,
    }
}

fn hole() -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        SupportGeometry::DrilledHole { clearance_m: C },
        ContactModel::Point,
    );
    s.friction = Friction::None;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn at(y: f64, z: f64) -> Vec<f64> {
    let mut u = vec![0.0; DOF_PER_NODE];
    u[Dof::Uy as usize] = y;
    u[Dof::Uz as usize] = z;
    u
}

/// The normal forces alone at `u`, `v`.
fn normal(sup: &mut SupportContact, u: &[f64], v: &[f64]) -> Vec<f64> {
    let mut f = vec![0.0; sup.n_dofs()];
    sup.evaluate_normal(u, v, &mut f);
    f
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!((got - want).abs() <= tol, "{what}: {got} vs {want} (tol {tol})");
}

/// A bar at a = 0.6 rad and the tube at (22, 9) um, off the normal: the
/// overlap is `d = n . u - C` = 13.2 um, the force on the tube
/// `-K d n` (13.2 N), the stored energy `K d^2 / 2`; nothing on the
/// axial, torsion and slope DOFs. Moved along the tangent to where
/// `n . u < C` it is free.
#[test]
fn point_contact_on_an_oblique_bar_is_a_spring_along_its_normal() {
    let mut sup = bars(vec![bar(A)], 0.0, Friction::None);
    let n = [A.cos(), A.sin()];
    let (y, z) = (2.2e-5, 0.9e-5);
    let d = n[0] * y + n[1] * z - C;
    assert!(d > 1e-5);
    let f = normal(&mut sup, &at(y, z), &[0.0; DOF_PER_NODE]);
    let o = sup.outputs()[0];
    let tol = 1e-9 * K * d;
    close(o.normal_n, K * d, tol, "F_n");
    close(f[Dof::Uy as usize], -K * d * n[0], tol, "f_y");
    close(f[Dof::Uz as usize], -K * d * n[1], tol, "f_z");
    for dof in [Dof::Ux, Dof::Rx, Dof::Sy, Dof::Sz] {
        assert_eq!(f[dof as usize], 0.0, "{dof:?}");
    }
    close(o.energy_j, 0.5 * K * d * d, 1e-9 * 0.5 * K * d * d, "energy");
    assert_eq!(o.kind, ContactType::Point);
    assert_eq!(o.length_m, 0.0);
    assert!(!o.sticking);
    // 30 um along the tangent t = (-sin a, cos a) and 0.5 C along n:
    // outside the clearance circle, but clear of this bar
    let (y, z) = (0.5 * C * n[0] - 3e-5 * n[1], 0.5 * C * n[1] + 3e-5 * n[0]);
    let f = normal(&mut sup, &at(y, z), &[0.0; DOF_PER_NODE]);
    assert!(f.iter().all(|&x| x == 0.0), "{f:?}");
    assert_eq!(sup.outputs()[0].normal_n, 0.0);
}

/// Impact damping: `F_n = K d (1 + 1.5 alpha n . v)` with alpha = 0.5 s/m,
/// for a tube approaching the bar at n . v = 0.2 m/s (factor 1.15) and
/// leaving it at 0.4 m/s (factor 0.7), with a tangential velocity that
/// must not count; at 2 m/s away the force would be negative and is 0.
/// The stored energy is the spring's alone, `K d^2 / 2`.
#[test]
fn impact_damping_scales_the_point_force_by_the_normal_velocity() {
    let alpha = 0.5;
    let mut sup = bars(vec![bar(A)], alpha, Friction::None);
    let n = [A.cos(), A.sin()];
    let t = [-n[1], n[0]];
    let d = 7e-6;
    let u = at((C + d) * n[0] + 4e-6 * t[0], (C + d) * n[1] + 4e-6 * t[1]);
    for rate in [0.2, -0.4, -2.0] {
        let mut v = vec![0.0; DOF_PER_NODE];
        v[Dof::Uy as usize] = rate * n[0] + 0.3 * t[0];
        v[Dof::Uz as usize] = rate * n[1] + 0.3 * t[1];
        let f = normal(&mut sup, &u, &v);
        let want = (K * d * (1.0 + 1.5 * alpha * rate)).max(0.0);
        let tol = 1e-9 * K * d;
        let o = sup.outputs()[0];
        close(o.normal_n, want, tol, &format!("F_n at {rate} m/s"));
        close(f[Dof::Uy as usize], -want * n[0], tol, &format!("f_y at {rate} m/s"));
        close(f[Dof::Uz as usize], -want * n[1], tol, &format!("f_z at {rate} m/s"));
        close(o.energy_j, 0.5 * K * d * d, 1e-9 * 0.5 * K * d * d, "energy");
    }
}

/// Two bars at 0.6 rad and 2.2 rad (not mirror images about either axis):
/// the tube at (-3, 30) um presses both, each with its own `K (n_i . u - C)`
/// along its own normal; the forces add.
#[test]
fn two_bars_each_push_along_their_own_normal() {
    let angles = [A, 2.2];
    let mut sup = bars(angles.iter().map(|&a| bar(a)).collect(), 0.0, Friction::None);
    let (y, z) = (-3e-6, 3e-5);
    let f = normal(&mut sup, &at(y, z), &[0.0; DOF_PER_NODE]);
    let mut want = [0.0; 2];
    for (s, &a) in angles.iter().enumerate() {
        let n = [a.cos(), a.sin()];
        let d = n[0] * y + n[1] * z - C;
        assert!(d > 2e-6, "bar {s} pressed");
        close(
            sup.outputs()[s].normal_n,
            K * d,
            1e-9 * K * d,
            &format!("F_n of bar {s}"),
        );
        want[0] -= K * d * n[0];
        want[1] -= K * d * n[1];
    }
    close(f[Dof::Uy as usize], want[0], 1e-9 * K * C, "f_y");
    close(f[Dof::Uz as usize], want[1], 1e-9 * K * C, "f_z");
}

/// In a drilled hole the normal is the direction of the displacement:
/// the tube at (15, -25) um, r = 29.2 um, is pushed back toward the centre
/// by `K (r - C)` along `-u / r`; inside the clearance it is free.
#[test]
fn drilled_hole_pushes_the_tube_back_toward_its_centre() {
    let mut sup = hole();
    let (y, z): (f64, f64) = (1.5e-5, -2.5e-5);
    let r = (y * y + z * z).sqrt();
    let fn_n = K * (r - C);
    let f = normal(&mut sup, &at(y, z), &[0.0; DOF_PER_NODE]);
    let tol = 1e-9 * fn_n;
    close(sup.outputs()[0].normal_n, fn_n, tol, "F_n");
    close(f[Dof::Uy as usize], -fn_n * y / r, tol, "f_y");
    close(f[Dof::Uz as usize], -fn_n * z / r, tol, "f_z");
    let e = 0.5 * K * (r - C) * (r - C);
    close(sup.outputs()[0].energy_j, e, 1e-9 * e, "energy");
    let f = normal(&mut sup, &at(0.6 * C, -0.7 * C), &[0.0; DOF_PER_NODE]);
    assert!(f.iter().all(|&x| x == 0.0), "{f:?}");
}

/// The sliding velocity of a point contact is that of the tube's surface
/// point at `R n` (R the outer radius): along the tangent t = e_x x n,
/// `v_t = t . v + R omega_x`; along the tube, `v_a = v_x - R n . s'` (the
/// surface point of a bent section moves axially by `-R n . s`). Its
/// friction force `[f_t, f_a]` acts there too: on the torsion DOF
/// `R f_t`, on the slopes `-R f_a n`, on `u_x` `f_a`. The rows are set
/// up anew at each evaluation (evaluated twice, the same).
#[test]
fn point_friction_acts_at_the_tube_surface_in_the_bar_frame() {
    let mut sup = bars(
        vec![bar(A)],
        0.0,
        Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        },
    );
    let rr = canonical::HWD05_OD_M / 2.0;
    let n = [A.cos(), A.sin()];
    let t = [-n[1], n[0]];
    let d = 1.2e-5;
    let u = at((C + d) * n[0], (C + d) * n[1]);
    let mut v = vec![0.0; DOF_PER_NODE];
    v[Dof::Ux as usize] = 2e-4;
    v[Dof::Uy as usize] = 3e-4;
    v[Dof::Uz as usize] = -5e-4;
    v[Dof::Rx as usize] = 0.02;
    v[Dof::Sy as usize] = 0.03;
    v[Dof::Sz as usize] = -0.01;
    let vt = t[0] * v[Dof::Uy as usize] + t[1] * v[Dof::Uz as usize] + rr * v[Dof::Rx as usize];
    let va = v[Dof::Ux as usize] - rr * (n[0] * v[Dof::Sy as usize] + n[1] * v[Dof::Sz as usize]);
    for pass in 0..2 {
        let nd = sup.n_dofs();
        let mut f = vec![0.0; nd];
        sup.evaluate(&u, &v, &vec![0.0; nd], 2e5, &mut f);
        let o = sup.outputs()[0];
        close(o.normal_n, K * d, 1e-9 * K * d, "F_n");
        let vs = o.slide_velocity;
        close(vs[0], vt, 1e-12, &format!("v_t, pass {pass}"));
        close(vs[1], va, 1e-12, &format!("v_a, pass {pass}"));
        let ff = o.friction_n;
        assert!(ff[0] != 0.0 && ff[1] != 0.0, "{ff:?}");
        let tol = 1e-12 * K * d;
        close(f[Dof::Rx as usize], rr * ff[0], tol, "torsion");
        close(f[Dof::Ux as usize], ff[1], tol, "axial");
        close(f[Dof::Sy as usize], -rr * ff[1] * n[0], tol, "s_y");
        close(f[Dof::Sz as usize], -rr * ff[1] * n[1], tol, "s_z");
        close(f[Dof::Uy as usize], -K * d * n[0] + ff[0] * t[0], tol, "f_y");
        close(f[Dof::Uz as usize], -K * d * n[1] + ff[0] * t[1], tol, "f_z");
    }
}
