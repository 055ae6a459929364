//! The free-flight test of a support (`SupportContact::free_flight`, true
//! when it proves the support free; the evaluation must then load
//! nothing) at the surface of each support: a straight tube (every
//! support node at the same lateral displacement, no slope) a hair past
//! the clearance must be loaded with the closed-form force, one a hair
//! short of it must not, and the test's documented relative margin of
//! 1e-9 (a displacement within `(1 - 1e-9)` of touching, measured by the
//! Bezier control points of the element cubic over the support extent,
//! counts as free) decides which of the free states it proves free.
//!
//! Straight tube at `u` (m): the point model loads the PCN with
//! `F = K (n . u - C)` along `-n`; the distributed finite-width law
//! penetrates uniformly over the whole support width, `F = K_g w
//! (n . u - C)`; in a drilled hole `n = u / |u|`.
//!
//! Supports of the HWD05 cantilever at node 29 (`canonical::support`,
//! K = 1e6 N/m, no impact damping, no friction), width w = 15 mm,
//! K_g = 2e8 N/m^2, clearance C = 10 um: one bar at a = 0.6 rad, one at
//! 90 deg (its normal along +z), the rhomboid lattice of HWD05 (normals at
//! 30, 150, 210 and 330 deg from +y toward +z, free to 2 C along z) and a
//! drilled hole.
//!
//! Tolerances: the penetrations are 2e-10 of C (2 fm); the displacements'
//! round-off, about 1e-16 of C, is 5e-7 of that, so the forces are checked
//! to 1e-4 relative (measured: 2e-6).
#![allow(clippy::needless_range_loop)]

mod common;

use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, EdgeContact, Friction, SupportGeometry};
use fretsim_core::contact::SupportContact;
use fretsim_core::tube::{Dof, DOF_PER_NODE};

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const KG: f64 = 2e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)
const A: f64 = 0.6; // bar angle (rad)
/// The free-flight test's relative margin (contact/free_flight.rs).
const MARGIN: f64 = 1e-9;

fn bars(angles_rad: &[f64]) -> SupportGeometry {
    SupportGeometry::Bars(
        angles_rad
            .iter()
            .map(|&a| Bar {
                normal_angle_rad: a,
                clearance_m: C,
            })
            .collect(),
    )
}

fn rhomboid() -> SupportGeometry {
    canonical::rhomboid_lattice(C)
}

fn hole() -> SupportGeometry {
    SupportGeometry::DrilledHole { clearance_m: C }
}

/// A frictionless support at node 29 of the HWD05 cantilever, the point
/// model or the finite width with the distributed edge law.
fn support(geometry: SupportGeometry, width: bool) -> SupportContact {
    let model = if width {
        ContactModel::FiniteWidth {
            width_m: W,
            gap_stiffness_n_per_m2: KG,
            edge_contact: EdgeContact::Distributed,
        }
    } else {
        ContactModel::Point
    };
    let mut s = canonical::support(canonical::HWD05_CANTILEVER_SUPPORT_NODE, geometry, model);
    s.friction = Friction::None;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

/// Every support node at `(y, z)` (m), no slope: a straight tube.
fn straight(sup: &SupportContact, y: f64, z: f64) -> Vec<f64> {
    let mut u = vec![0.0; sup.n_dofs()];
    for k in 0..sup.nodes.len() {
        u[k * DOF_PER_NODE + Dof::Uy as usize] = y;
        u[k * DOF_PER_NODE + Dof::Uz as usize] = z;
    }
    u
}

/// The normal forces at `u` (at rest): whether the free-flight test left
/// the support to the evaluation (false: proven free), the resultant lateral force on the tube `(F_y, F_z)` (N,
/// summed over the nodes: the Hermite displacement functions sum to 1),
/// its moment about the PCN `(M_y, M_z)` (N m: `sum_k x_k F_k + M_k`, the
/// nodal loads' work on a rigid rotation, whose Hermite interpolation is
/// exact) and every nodal force.
fn evaluate(sup: &mut SupportContact, u: &[f64]) -> (bool, [f64; 2], [f64; 2], Vec<f64>) {
    let nd = sup.n_dofs();
    let mut f = vec![f64::NAN; nd];
    let ran = !sup.free_flight(u);
    sup.evaluate_normal(u, &vec![0.0; nd], &mut f);
    let tube = canonical::hwd05_cantilever();
    let (mut r, mut m) = ([0.0; 2], [0.0; 2]);
    for (k, &node) in sup.nodes.iter().enumerate() {
        let x = tube.node_x_m[node] - sup.x_m;
        let o = k * DOF_PER_NODE;
        r[0] += f[o + Dof::Uy as usize];
        r[1] += f[o + Dof::Uz as usize];
        m[0] += x * f[o + Dof::Uy as usize] + f[o + Dof::Sy as usize];
        m[1] += x * f[o + Dof::Uz as usize] + f[o + Dof::Sz as usize];
    }
    (ran, r, m, f)
}

/// The stiffness of the straight tube's penetration: `K` at the PCN, or
/// `K_g w` over the whole width.
fn stiffness(width: bool) -> f64 {
    if width {
        KG * W
    } else {
        K
    }
}

/// A touching direction: the tube's displacement at touching (m) and the
/// outward normals of the surfaces it touches there.
type Touch = ([f64; 2], Vec<[f64; 2]>);

/// The set-ups: a name, the support, and for each of its touching
/// directions the tube's displacement at touching `u0` (m) and the
/// outward normals `n_i` of the surfaces it then touches (`n_i . u0 = C`).
fn setups() -> Vec<(&'static str, SupportGeometry, Vec<Touch>)> {
    let n = |deg: f64| [deg.to_radians().cos(), deg.to_radians().sin()];
    let oblique = [A.cos(), A.sin()];
    let s30 = 30f64.to_radians().sin();
    let c30 = 30f64.to_radians().cos();
    vec![
        (
            "bar at 0.6 rad",
            bars(&[A]),
            vec![([C * oblique[0], C * oblique[1]], vec![oblique])],
        ),
        (
            "bar at 90 deg",
            bars(&[90f64.to_radians()]),
            vec![([0.0, C], vec![[0.0, 1.0]])],
        ),
        (
            "rhomboid lattice",
            rhomboid(),
            vec![
                // its corners along z: two bars at once, 2 C from the centre
                ([0.0, C / s30], vec![n(30.0), n(150.0)]),
                ([0.0, -C / s30], vec![n(210.0), n(330.0)]),
                // its corners along y, C / cos 30 from the centre
                ([C / c30, 0.0], vec![n(30.0), n(330.0)]),
                ([-C / c30, 0.0], vec![n(150.0), n(210.0)]),
                // the middle of a bar
                ([C * c30, C * s30], vec![n(30.0)]),
            ],
        ),
        (
            "drilled hole",
            hole(),
            // along +y and -z, and obliquely in three quadrants
            [
                [1.0, 0.0],
                [0.0, -1.0],
                [oblique[0], -oblique[1]],
                [-oblique[0], -oblique[1]],
                [-oblique[0], oblique[1]],
            ]
            .iter()
            .map(|&n| ([C * n[0], C * n[1]], vec![n]))
            .collect(),
        ),
    ]
}

/// A straight tube a hair past the clearance, by 2e-10 of it (0.2 of the
/// free-flight margin, 2 fm), touches: the point model and the finite
/// width load it with `K d` and `K_g w d` (d = 2e-10 C) along the
/// touched normals, with no moment about the PCN (the load is uniform over
/// the support), in the hole, on the oblique bar, on the bar along z and
/// in the corners of the rhomboid lattice (two bars, each `K_g w d`,
/// beyond the circle of the clearance). The free-flight test must not
/// prove any of them free.
#[test]
fn a_straight_tube_a_hair_past_the_clearance_is_loaded_by_every_surface_it_touches() {
    let d = 0.2 * MARGIN;
    for width in [false, true] {
        for (name, geometry, touches) in setups() {
            let mut sup = support(geometry, width);
            for (u0, normals) in touches {
                let u = straight(&sup, u0[0] * (1.0 + d), u0[1] * (1.0 + d));
                let what = format!("{name}, width {width}, tube at (1 + {d:e}) of touching");
                let (ran, r, m, f) = evaluate(&mut sup, &u);
                assert!(ran, "{what}: proven free, forces {f:?}");
                // each touched surface pushes with the stiffness times d C
                // (its own n . u - C), along -n
                let fk = stiffness(width) * d * C;
                let expected = normals
                    .iter()
                    .fold([0.0, 0.0], |a, n| [a[0] - fk * n[0], a[1] - fk * n[1]]);
                let size = fk * normals.len() as f64;
                for c in 0..2 {
                    assert!(
                        (r[c] - expected[c]).abs() <= 1e-4 * size,
                        "{what}: resultant {r:?} N, expected {expected:?} N"
                    );
                }
                // a uniform penetration over the support, symmetric about
                // the PCN: no moment
                for c in 0..2 {
                    assert!(m[c].abs() <= 1e-4 * size * W, "{what}: moment {m:?} N m, forces {f:?}");
                }
                let loaded = sup.outputs().iter().filter(|o| o.normal_n > 0.0).count();
                assert_eq!(loaded, normals.len(), "{what}: surfaces loaded");
                for o in sup.outputs().iter().filter(|o| o.normal_n > 0.0) {
                    assert!(
                        (o.normal_n - fk).abs() <= 1e-4 * fk,
                        "{what}: F_n {:e} N, expected {fk:e} N",
                        o.normal_n
                    );
                }
            }
        }
    }
}

/// A straight tube a hair short of the clearance touches nothing, and the
/// free-flight test's margin decides whether it is proven free: at
/// `(1 - 2e-10)` of touching (0.2 of the margin: 2 fm clear) the finite
/// width's control points and the hole's circle are within the margin of
/// touching, so the evaluation runs (and finds no force); at `(1 - 1e-8)`
/// (10 times the margin: 0.1 pm clear) every set-up is proven free. The
/// point model on bars is the evaluation's own test, `n . u <= C`, with no
/// margin: proven free at both.
#[test]
fn a_straight_tube_a_hair_short_of_the_clearance_is_proven_free_beyond_the_margin() {
    for width in [false, true] {
        for (name, geometry, touches) in setups() {
            let hole = matches!(geometry, SupportGeometry::DrilledHole { .. });
            let mut sup = support(geometry, width);
            for (u0, _) in touches {
                for (e, proven) in [(0.2 * MARGIN, !width && !hole), (10.0 * MARGIN, true)] {
                    let u = straight(&sup, u0[0] * (1.0 - e), u0[1] * (1.0 - e));
                    let what = format!("{name}, width {width}, tube at (1 - {e:e}) of touching");
                    let (ran, _, _, f) = evaluate(&mut sup, &u);
                    assert_eq!(ran, !proven, "{what}: evaluation run");
                    assert!(f.iter().all(|&x| x == 0.0), "{what}: forces {f:?}");
                    assert!(
                        sup.outputs().iter().all(|o| o.normal_n == 0.0),
                        "{what}: a surface loaded"
                    );
                }
            }
        }
    }
}
