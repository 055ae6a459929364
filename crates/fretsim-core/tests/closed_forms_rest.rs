//! What the mutation runs of the closed forms of `contact::segment` and of
//! the rest of `modal` found no test for, where the public API reaches it
//! (the segment run's one find, `ShapeIntegrals::add`, is private: its test
//! is in the module), against closed forms.
//!
//! The tests use the steam-generator tube of `modal_basis.rs`
//! (outer diameter 19.05 mm, wall 1.09 mm, E = 2e11 Pa, 8000 kg/m^3,
//! 1 m, 40 Hermite elements), whose first three Euler-Bernoulli
//! frequencies are within 1e-6 of `(beta L)^2 / (2 pi L^2) sqrt(E I / m)`;
//! the tolerance is 1e-4 (the discretisation, as there).

use std::f64::consts::PI;

use fretsim_core::case::{FlexuralCount, ModeSelection};
use fretsim_core::modal::{joint_acceptances, unconstrained_modes, Plane};
use fretsim_core::tube::{dof_index, Dof};

mod common;

use common::beam::*;

/// Pinned-guided: half of a pinned-pinned beam of length 2 L, its modes
/// symmetric about the middle, `beta L = (2 n - 1) pi / 2`.
const PINNED_GUIDED: [f64; 3] = [0.5 * PI, 1.5 * PI, 2.5 * PI];

/// The z plane is solved on its own whenever its free DOFs are not the y
/// plane's moved over by one, also when no pair of them is: a tube pinned
/// at x = 0 in y (the slope free) with its tip slope held in y, and clamped
/// at x = 0 in z with a free tip. Both planes have 2 N free DOFs, but the
/// y list starts with the slope of node 0 and the z list with the
/// displacement of node 1, so every y DOF is 4 short of its z partner.
/// y is pinned-guided (`beta L = pi/2, 3 pi/2, 5 pi/2`), z a cantilever.
#[test]
fn planes_whose_free_dofs_pair_up_nowhere_are_solved_apart() {
    let mut t = free_tube(N_EL);
    t.constraints[0] = fixing(&[Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Sz]);
    t.constraints[N_EL] = fixing(&[Dof::Sy]);
    let b = unconstrained_modes(&t, &[], &per_plane(3)).unwrap();
    assert_beam_freqs("pinned-guided in y", &t, &plane_freqs(&b, Plane::Y), &PINNED_GUIDED);
    assert_beam_freqs("cantilever in z", &t, &plane_freqs(&b, Plane::Z), &CANTILEVER);
}

/// The joint acceptance of a mode in an oblique plane (`Plane::Mixed`) is
/// taken along the mode's own direction, `sqrt(J_y^2 + J_z^2)`: the first
/// cantilever mode turned by 0.6 rad out of the y plane (its y shape times
/// cos 0.6 on the y DOFs and times sin 0.6 on the z DOFs, still mass
/// normalised) has the planar mode's classical full-span acceptance
/// `2 sigma_1 / (beta_1 L)` (sigma_1 = 0.734096), within the
/// discretisation's 1e-4; so does the planar mode itself.
#[test]
fn an_oblique_mode_takes_its_joint_acceptance_along_its_own_direction() {
    let t = cantilever(N_EL);
    let planar = unconstrained_modes(&t, &[], &per_plane(1)).unwrap();
    let y = planar.planes.iter().position(|&p| p == Plane::Y).unwrap();
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let mut oblique = planar.clone();
    oblique.frequencies_hz = vec![planar.frequencies_hz[y]];
    oblique.omega_rad_per_s = vec![planar.omega_rad_per_s[y]];
    oblique.planes = vec![Plane::Mixed];
    oblique.shapes = nalgebra::DMatrix::zeros(t.n_dofs(), 1);
    for n in 0..=N_EL {
        for (along_y, along_z) in [(Dof::Uy, Dof::Uz), (Dof::Sy, Dof::Sz)] {
            let v = planar.shapes[(dof_index(n, along_y), y)];
            oblique.shapes[(dof_index(n, along_y), 0)] = c * v;
            oblique.shapes[(dof_index(n, along_z), 0)] = s * v;
        }
    }
    let want = 2.0 * 0.734_096 / 1.875_104;
    let j_planar = joint_acceptances(&t, &planar, (0.0, L))[y].abs();
    let j_oblique = joint_acceptances(&t, &oblique, (0.0, L))[0];
    for (what, j) in [("planar", j_planar), ("oblique", j_oblique)] {
        assert!((j / want - 1.0).abs() < 1e-4, "{what}: J = {j} vs {want}");
    }
}

/// A total flexural count takes its modes from y alone when z has none to
/// give: a cantilever held in z at every node (a tube guided in a slot
/// along y) with `FlexuralCount::Total(3)` has the three lowest cantilever
/// modes in y, and no z mode.
#[test]
fn a_total_count_takes_from_y_alone_when_z_is_held_everywhere() {
    let mut t = cantilever(N_EL);
    for n in 1..=N_EL {
        t.constraints[n] = fixing(&[Dof::Uz, Dof::Sz]);
    }
    let sel = ModeSelection {
        flexural: FlexuralCount::Total(3),
        axial: 0,
        torsion: 0,
    };
    let b = unconstrained_modes(&t, &[], &sel).unwrap();
    assert_eq!(b.planes, vec![Plane::Y; 3]);
    assert_beam_freqs("cantilever in y", &t, &b.frequencies_hz, &CANTILEVER);
}
