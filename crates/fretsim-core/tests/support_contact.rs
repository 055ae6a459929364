//! One support's contact state (`SupportContact`) beyond its force laws:
//! the contact types' names and indices used by the outputs, the contact
//! type of the finite-width model, its friction memory (snapshot, restore,
//! reset, the stored adherence energy) and the frame a drilled-hole
//! contact is measured in. Supports of the HWD05 cantilever
//! (`canonical::support`, K = 1e6 N/m) at micrometre displacements.

mod common;

use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, Friction, SupportGeometry};
use fretsim_core::contact::{ContactType, SlotOutput, SupportContact};
use fretsim_core::tube::{Dof, DOF_PER_NODE};

/// The names the outputs use for the contact types, and their index in
/// `ContactType::ALL` (the order of the per-type statistics).
#[test]
fn contact_types_are_named_and_indexed_in_output_order() {
    let names: Vec<&str> = ContactType::ALL.iter().map(|t| t.as_str()).collect();
    assert_eq!(names, ["point", "segment", "edge"]);
    for (i, t) in ContactType::ALL.iter().enumerate() {
        assert_eq!(t.index(), i, "{t:?}");
    }
}

const K: f64 = 1e6; // N/m, canonical::support
const C: f64 = 1e-5; // clearance (m)
const KA: f64 = 1e5; // adherence stiffness (N/m)

/// A point contact on one bar at 90 deg (outward normal +z, tangent
/// t = e_x x n = -y) at node 29, spring-damper friction.
fn pressed_point() -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: std::f64::consts::FRAC_PI_2,
            clearance_m: C,
        }]),
        ContactModel::Point,
    );
    s.friction = Friction::SpringDamper {
        mu_static: 0.3,
        mu_dynamic: 0.3,
        stiffness_n_per_m: KA,
        damping_n_s_per_m: 0.0,
    };
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

fn at(y: f64, z: f64) -> Vec<f64> {
    let mut u = vec![0.0; DOF_PER_NODE];
    u[Dof::Uy as usize] = y;
    u[Dof::Uz as usize] = z;
    u
}

fn forces(sup: &mut SupportContact, u: &[f64]) -> Vec<f64> {
    let nd = sup.n_dofs();
    let mut f = vec![0.0; nd];
    sup.evaluate(u, &vec![0.0; nd], &vec![0.0; nd], 2e5, &mut f);
    f
}

/// The tube pressed C into the bar (Fn = K C = 10 N) touches it for the
/// first time and enters adherence there; moved by dy along y it is held
/// by the adherence spring, `f_y = -K_a dy` (|f| = 0.2 N < mu Fn = 3 N),
/// which stores `K_a dy^2 / 2` besides the contact spring's `K C^2 / 2`.
/// A snapshot of the memory put back after the contact separated (which
/// clears the memory) gives that spring back; a reset clears it, and the
/// outputs with it: at rest, with nothing pulling it along the bar, the
/// new contact carries no friction force.
#[test]
fn memory_snapshot_restores_the_adherence_and_reset_clears_it() {
    let mut sup = pressed_point();
    let (u0, dy) = (at(0.0, 2.0 * C), 2e-6);
    let u1 = at(dy, 2.0 * C);
    forces(&mut sup, &u0);
    assert!((sup.outputs()[0].normal_n - K * C).abs() < 1e-9 * K * C);
    sup.commit(&u0);
    let held = |sup: &mut SupportContact, what: &str| {
        let f = forces(sup, &u1);
        let o = sup.outputs()[0];
        assert!(o.sticking, "{what}: adherence");
        assert!(
            (f[Dof::Uy as usize] + KA * dy).abs() < 1e-9 * KA * dy,
            "{what}: f_y = {} N, want {} N",
            f[Dof::Uy as usize],
            -KA * dy
        );
        assert!((f[Dof::Uz as usize] + K * C).abs() < 1e-9 * K * C, "{what}: f_z");
        // stored: the contact spring and the adherence spring
        let e = 0.5 * K * C * C + 0.5 * KA * dy * dy;
        assert!(
            (o.energy_j - e).abs() < 1e-9 * e,
            "{what}: energy {} J vs {e} J",
            o.energy_j
        );
    };
    held(&mut sup, "held");
    let snap = sup.memory();
    // separated: the memory is cleared at the commit
    forces(&mut sup, &at(0.0, 0.0));
    assert_eq!(sup.outputs()[0].normal_n, 0.0);
    sup.commit(&at(0.0, 0.0));
    sup.set_memory(&snap);
    assert!(
        (sup.outputs()[0].normal_n - K * C).abs() < 1e-9 * K * C,
        "the outputs are part of the snapshot"
    );
    held(&mut sup, "restored");
    // a reset forgets the outputs and the adherence
    sup.reset();
    assert_eq!(sup.outputs()[0], SlotOutput::default());
    // a new contact at rest with nothing pulling it along the bar: no
    // friction force
    let f = forces(&mut sup, &u1);
    assert!(
        f[Dof::Uy as usize].abs() < 1e-9 * KA * dy,
        "after a reset the contact is new, no spring from the old anchor: f_y = {} N",
        f[Dof::Uy as usize]
    );
}

const KG: f64 = 2e8; // gap stiffness (N/m^2)
const W: f64 = 0.015; // support width (m)

/// The support nodes of a finite-width support at node 29 with the
/// straight tube `uz(x) = z0 + s (x - x_A)` (displacements and slopes).
fn straight(sup: &SupportContact, z0: f64, s: f64) -> Vec<f64> {
    let tube = canonical::hwd05_cantilever();
    let mut u = vec![0.0; sup.n_dofs()];
    for (k, &node) in sup.nodes.iter().enumerate() {
        let x = tube.node_x_m[node] - sup.x_m;
        u[k * DOF_PER_NODE + Dof::Uz as usize] = z0 + s * x;
        u[k * DOF_PER_NODE + Dof::Sz as usize] = s;
    }
    u
}

/// HWD05's contact type of a finite-width support: segment while the PCN
/// touches, edge while only the part of the support beyond it does. A
/// straight tube with the PCN moved C/2 toward the 90 deg bar (clearance
/// C) and tilted by s = 4e-3 presses it from x = C / (2 s) to the edge
/// x = w / 2: edge contact, with the distributed force
/// `K_g s (w/2 - C/(2s))^2 / 2` = 15.6 N. Translated by 2C it is a segment
/// contact of `K_g w C` = 30 N.
#[test]
fn width_support_reports_edge_contact_only_while_the_pcn_is_clear() {
    let mut sup = common::one_bar_width_support(
        &canonical::hwd05_cantilever(),
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        std::f64::consts::FRAC_PI_2,
        C,
        W,
        KG,
    );
    let slope = 4e-3;
    let u = straight(&sup, 0.5 * C, slope);
    forces(&mut sup, &u);
    let o = sup.outputs()[0];
    let want = 0.5 * KG * slope * (0.5 * W - 0.5 * C / slope).powi(2);
    assert_eq!(o.kind, ContactType::Edge, "{o:?}");
    assert!((o.normal_n - want).abs() < 1e-9 * want, "{} N vs {want} N", o.normal_n);
    let u = straight(&sup, 2.0 * C, 0.0);
    forces(&mut sup, &u);
    let o = sup.outputs()[0];
    let want = KG * W * C;
    assert_eq!(o.kind, ContactType::Segment, "{o:?}");
    assert!((o.normal_n - want).abs() < 1e-9 * want, "{} N vs {want} N", o.normal_n);
}

/// A point contact in a drilled hole of clearance C at node 29.
fn hole(friction: Friction) -> SupportContact {
    let mut s = canonical::support(
        canonical::HWD05_CANTILEVER_SUPPORT_NODE,
        SupportGeometry::DrilledHole { clearance_m: C },
        ContactModel::Point,
    );
    s.friction = friction;
    SupportContact::new(&canonical::hwd05_cantilever(), &s)
}

/// In a drilled hole the contact point follows the direction of the
/// tube's displacement, so its frame turns when the tube moves around the
/// hole. A spring-damper contact that stuck at `(2C, 0)` (normal +y,
/// tangent +z) and was moved by dz = 1 um along z within the step is held
/// where it stuck, through the frame of its last commit: the adherence
/// spring pulls it back along that tangent, `f_z = -K_a dz`, on top of
/// the normal force `-K (r - C) dz / r`. (Measured in the turned frame the
/// contact point would not have moved at all.)
#[test]
fn adherence_in_a_drilled_hole_holds_in_the_frame_it_stuck_in() {
    let mut sup = hole(Friction::SpringDamper {
        mu_static: 0.3,
        mu_dynamic: 0.3,
        stiffness_n_per_m: KA,
        damping_n_s_per_m: 0.0,
    });
    let y0 = 2.0 * C;
    forces(&mut sup, &at(y0, 0.0));
    sup.commit(&at(y0, 0.0));
    assert!(sup.outputs()[0].sticking);
    let dz = 1e-6;
    let f = forces(&mut sup, &at(y0, dz));
    let r = (y0 * y0 + dz * dz).sqrt();
    let fn_n = K * (r - C);
    let want = -fn_n * dz / r - KA * dz;
    assert!(sup.outputs()[0].sticking, "{:?}", sup.outputs()[0]);
    assert!(
        (f[Dof::Uz as usize] - want).abs() < 1e-9 * KA * dz,
        "f_z = {} N, want {want} N",
        f[Dof::Uz as usize]
    );
}

/// The sliding velocity reported for a force-balance contact is that of
/// the contact point in its current frame: the tube at 45 deg in the hole,
/// `(2C, 2C)`, moving at v_z, slides along the current tangent
/// `(-1, 1) / sqrt 2` at `v_z / sqrt 2`, even though it stuck at the last
/// commit in the frame of `(2C, 0)` (where it would read v_z).
#[test]
fn sliding_velocity_in_a_drilled_hole_is_read_in_the_current_frame() {
    let mut sup = hole(Friction::ForceBalance {
        mu_static: 0.3,
        mu_dynamic: 0.3,
        v0_m_per_s: 1e-4,
    });
    let y0 = 2.0 * C;
    forces(&mut sup, &at(y0, 0.0));
    sup.commit(&at(y0, 0.0));
    assert!(sup.outputs()[0].sticking);
    let vz = 1e-3;
    let nd = sup.n_dofs();
    let mut v = vec![0.0; nd];
    v[Dof::Uz as usize] = vz;
    let mut f = vec![0.0; nd];
    sup.evaluate(&at(y0, y0), &v, &vec![0.0; nd], 2e5, &mut f);
    let vs = sup.outputs()[0].slide_velocity;
    let want = vz / 2f64.sqrt();
    assert!(
        (vs[0] - want).abs() < 1e-12 * vz && vs[1] == 0.0,
        "sliding velocity {vs:?}, want [{want}, 0]"
    );
}
