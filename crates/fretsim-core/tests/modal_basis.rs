//! The modal basis of `fretsim_core::modal` against closed forms, on a
//! steam-generator tube at SI scale (outer diameter 19.05 mm, wall 1.09 mm,
//! E = 2e11 Pa, metal mass 8000 kg/m^3, 1 m long): the Euler-Bernoulli
//! frequencies `f = (beta L)^2 / (2 pi L^2) sqrt(E I / m)` of beams with
//! the end conditions that give one or two rigid-body modes per plane, or
//! different conditions in the two planes; the frequencies of a single
//! Hermite element; the validation of the tube; the counts of modes that
//! a group can give; the sign convention of the shapes.
//!
//! The `beta L` values are the roots of the frequency equations (computed
//! by bisection to 1e-15): cantilever `cos cosh = -1`, clamped-pinned and
//! pinned-free `tan = tanh`, clamped-guided and guided-free `tan = -tanh`,
//! free-free `cos cosh = 1`. At 40 Hermite elements the first three
//! frequencies are within 1e-6 of them; the tolerance is 1e-4.

use std::f64::consts::PI;

use fretsim_core::case::{FlexuralCount, ModeSelection};
use fretsim_core::modal::{unconstrained_modes, ModalError, Plane};
use fretsim_core::tube::{dof_index, Dof, NodeConstraint, Tube};

mod common;

use common::beam::*;

/// Clamped-pinned, and the elastic modes of pinned-free.
const TAN_EQ_TANH: [f64; 3] = [3.926_602_312_047_919, 7.068_582_745_628_731, 10.210_176_122_813_031];
/// Clamped-guided, and the elastic modes of guided-free.
const TAN_EQ_MINUS_TANH: [f64; 3] = [2.365_020_372_431_352, 5.497_803_919_000_836, 8.639_379_828_699_742];
const FREE_FREE: [f64; 2] = [4.730_040_744_862_704, 7.853_204_624_095_838];

fn is_invalid(t: &Tube) -> bool {
    matches!(
        unconstrained_modes(t, &[], &per_plane(1)),
        Err(ModalError::InvalidTube(_))
    )
}

/// The labels of the planes, used in the outputs and error messages.
#[test]
fn planes_are_labelled_as_documented() {
    for (p, s) in [
        (Plane::Y, "y"),
        (Plane::Z, "z"),
        (Plane::Axial, "axial"),
        (Plane::Torsion, "torsion"),
        (Plane::Mixed, "mixed"),
    ] {
        assert_eq!(p.as_str(), s);
        assert_eq!(p.to_string(), s);
    }
}

/// A single Hermite element clamped at one end: the 2x2 problem on the
/// free end `(w, s)` with `K = E I / L^3 [12 -6L; -6L 4L^2]` and
/// `M = m L / 420 [156 -22L; -22L 4L^2]` gives, with
/// `mu = omega^2 m L^4 / (420 E I)`, `140 mu^2 - 408 mu + 12 = 0`:
/// `omega_1 = 3.5327 sqrt(E I / (m L^4))` (0.5 % above the beam's
/// 1.8751^2 = 3.5160) and `omega_2 = 34.807 sqrt(E I / (m L^4))`.
/// Two nodes are the fewest the analysis takes; one node is refused.
#[test]
fn a_single_clamped_element_has_the_two_hermite_frequencies() {
    let t = cantilever(1);
    let b = unconstrained_modes(&t, &[], &per_plane(2)).unwrap();
    let ei = t.youngs_modulus_pa * t.section.second_moment_m4;
    let unit = (ei / (t.mass_per_length_kg_per_m * L.powi(4))).sqrt();
    let disc = (408.0f64 * 408.0 - 4.0 * 140.0 * 12.0).sqrt();
    for (i, mu) in [(408.0 - disc) / 280.0, (408.0 + disc) / 280.0].into_iter().enumerate() {
        let want = (420.0 * mu).sqrt() * unit;
        for p in [Plane::Y, Plane::Z] {
            let got = plane_freqs(&b, p)[i] * 2.0 * PI;
            assert!((got / want - 1.0).abs() < 1e-9, "{p} mode {i}: {got} vs {want} rad/s");
        }
    }
    assert!((plane_freqs(&b, Plane::Y)[0] * 2.0 * PI / unit - 3.5327).abs() < 1e-4);

    let mut one_node = free_tube(1);
    one_node.node_x_m.truncate(1);
    one_node.constraints.truncate(1);
    assert!(is_invalid(&one_node));
}

/// Every material and section property must be finite and positive; the
/// node positions finite.
#[test]
fn non_positive_or_non_finite_properties_are_refused() {
    type Field = fn(&mut Tube) -> &mut f64;
    let fields: [(&str, Field); 6] = [
        ("E", |t| &mut t.youngs_modulus_pa),
        ("m", |t| &mut t.mass_per_length_kg_per_m),
        ("I_t", |t| &mut t.torsional_inertia_kg_m),
        ("A", |t| &mut t.section.area_m2),
        ("I", |t| &mut t.section.second_moment_m4),
        ("J", |t| &mut t.section.torsion_constant_m4),
    ];
    let good = cantilever(10);
    assert!(!is_invalid(&good));
    for (name, field) in fields {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut t = good.clone();
            *field(&mut t) = bad;
            assert!(is_invalid(&t), "{name} = {bad} accepted");
        }
    }
    for bad in [f64::NAN, f64::INFINITY] {
        let mut t = good.clone();
        t.node_x_m[10] = bad;
        assert!(is_invalid(&t), "node position {bad} accepted");
    }
}

/// The Poisson ratio must lie in (-1, 0.5); inside, the torsion modes of
/// the clamped-free shaft follow `f_n = (2n - 1) / (4 L) sqrt(G J / I_t)`
/// with `G = E / (2 (1 + nu))`. Linear elements with consistent mass are
/// high by about `(k h)^2 / 24`, `k = (2n - 1) pi / (2 L)`: 6e-4 for the
/// second mode at 40 elements; the tolerance is 1e-3.
#[test]
fn poisson_ratio_must_lie_in_the_open_interval_and_sets_the_torsion_frequency() {
    let sel = ModeSelection {
        flexural: FlexuralCount::PerPlane(0),
        axial: 0,
        torsion: 2,
    };
    for nu in [-1.0, 0.5, -1.5, 0.7, f64::NAN] {
        let mut t = cantilever(N_EL);
        t.poisson_ratio = nu;
        assert!(is_invalid(&t), "nu = {nu} accepted");
    }
    for nu in [-0.99, 0.0, 0.29, 0.499] {
        let mut t = cantilever(N_EL);
        t.poisson_ratio = nu;
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        let g = E / (2.0 * (1.0 + nu));
        let c = (g * t.section.torsion_constant_m4 / t.torsional_inertia_kg_m).sqrt();
        for (i, &f) in plane_freqs(&b, Plane::Torsion).iter().enumerate() {
            let want = (2.0 * i as f64 + 1.0) / (4.0 * L) * c;
            assert!((f / want - 1.0).abs() < 1e-3, "nu = {nu}, mode {i}: {f} vs {want}");
        }
    }
}

/// One rigid-body mode per plane when the tube is held by one fixed
/// displacement (pinned-free: a rotation about the pin) or by fixed slopes
/// only (guided-free: a translation); two in a plane with nothing fixed.
/// The rigid modes are at exactly 0 Hz and are followed by the beam's
/// elastic frequencies.
#[test]
fn one_or_two_rigid_modes_follow_from_the_end_conditions() {
    let t = free_tube(N_EL);
    // Pinned at x = 0 (displacements and torsion fixed), free at x = L.
    let b = unconstrained_modes(&t, &[(0, NodeConstraint::PINNED)], &per_plane(3)).unwrap();
    for p in [Plane::Y, Plane::Z] {
        let f = plane_freqs(&b, p);
        assert_eq!(f[0], 0.0, "{p}: {f:?}");
        assert_beam_freqs("pinned-free", &t, &f[1..], &TAN_EQ_TANH[..2]);
    }
    // Slopes fixed at x = 0, displacements free: guided-free.
    let guided = fixing(&[Dof::Sy, Dof::Sz]);
    let b = unconstrained_modes(&t, &[(0, guided)], &per_plane(3)).unwrap();
    for p in [Plane::Y, Plane::Z] {
        let f = plane_freqs(&b, p);
        assert_eq!(f[0], 0.0, "{p}: {f:?}");
        assert_beam_freqs("guided-free", &t, &f[1..], &TAN_EQ_MINUS_TANH[..2]);
    }
    // Pinned in y only: pinned-free in y, free-free in z.
    let b = unconstrained_modes(&t, &[(0, fixing(&[Dof::Uy]))], &per_plane(4)).unwrap();
    let fy = plane_freqs(&b, Plane::Y);
    assert_eq!(fy[0], 0.0, "y: {fy:?}");
    assert_beam_freqs("pinned-free in y", &t, &fy[1..], &TAN_EQ_TANH);
    let fz = plane_freqs(&b, Plane::Z);
    assert_eq!(&fz[..2], &[0.0, 0.0], "z: {fz:?}");
    assert_beam_freqs("free-free in z", &t, &fz[2..], &FREE_FREE);
}

/// Different end conditions in the two planes, so that the z plane must be
/// solved on its own: a cantilever whose tip slope is held in y only
/// (clamped-guided in y, one DOF fewer than z), and one whose tip is
/// pinned in y and guided in z (the same number of free DOFs in both
/// planes, different ones).
#[test]
fn planes_with_different_tip_conditions_get_their_own_frequencies() {
    let t = cantilever(N_EL);
    let tip = N_EL;
    let b = unconstrained_modes(&t, &[(tip, fixing(&[Dof::Sy]))], &per_plane(3)).unwrap();
    assert_beam_freqs(
        "clamped-guided in y",
        &t,
        &plane_freqs(&b, Plane::Y),
        &TAN_EQ_MINUS_TANH,
    );
    assert_beam_freqs("cantilever in z", &t, &plane_freqs(&b, Plane::Z), &CANTILEVER);
    let b = unconstrained_modes(&t, &[(tip, fixing(&[Dof::Uy, Dof::Sz]))], &per_plane(3)).unwrap();
    assert_beam_freqs("clamped-pinned in y", &t, &plane_freqs(&b, Plane::Y), &TAN_EQ_TANH);
    assert_beam_freqs(
        "clamped-guided in z",
        &t,
        &plane_freqs(&b, Plane::Z),
        &TAN_EQ_MINUS_TANH,
    );
    // And the held DOFs do not move.
    for c in 0..b.n_modes() {
        assert_eq!(b.shapes[(dof_index(tip, Dof::Uy), c)], 0.0);
        assert_eq!(b.shapes[(dof_index(tip, Dof::Sz), c)], 0.0);
    }
}

/// Every mode shape is signed so that its entry of largest magnitude is
/// positive, for flexural, axial and torsion modes.
#[test]
fn the_largest_entry_of_every_shape_is_positive() {
    let t = cantilever(N_EL);
    let sel = ModeSelection {
        flexural: FlexuralCount::PerPlane(6),
        axial: 3,
        torsion: 3,
    };
    for extra in [vec![], vec![(N_EL, NodeConstraint::PINNED)]] {
        let b = unconstrained_modes(&t, &extra, &sel).unwrap();
        assert_eq!(b.n_modes(), 18);
        for c in 0..b.n_modes() {
            let col = b.shapes.column(c);
            let (mut lo, mut hi) = (0.0f64, 0.0f64);
            for &v in col.iter() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            assert!(hi > -lo, "mode {c} ({}): max {hi}, min {lo}", b.planes[c]);
        }
    }
}

/// A group gives as many modes as it has free DOFs, and no more: the
/// 10-element cantilever has 20 free DOFs per bending plane, 10 axial and
/// 10 torsion ones; all of them can be retained at once.
#[test]
fn a_group_gives_exactly_as_many_modes_as_it_has_free_dofs() {
    let t = cantilever(10);
    let all = ModeSelection {
        flexural: FlexuralCount::PerPlane(20),
        axial: 10,
        torsion: 10,
    };
    let b = unconstrained_modes(&t, &[], &all).unwrap();
    assert_eq!(b.n_modes(), 60);
    for (p, n) in [(Plane::Y, 20), (Plane::Z, 20), (Plane::Axial, 10), (Plane::Torsion, 10)] {
        assert_eq!(plane_freqs(&b, p).len(), n, "{p}");
    }
    assert_beam_freqs("10 elements", &t, &plane_freqs(&b, Plane::Y)[..2], &CANTILEVER[..2]);
    let total = ModeSelection {
        flexural: FlexuralCount::Total(40),
        axial: 0,
        torsion: 0,
    };
    let b = unconstrained_modes(&t, &[], &total).unwrap();
    assert_eq!(plane_freqs(&b, Plane::Y).len(), 20);
    assert_eq!(plane_freqs(&b, Plane::Z).len(), 20);
    for (sel, plane) in [
        (
            ModeSelection {
                flexural: FlexuralCount::PerPlane(21),
                ..all
            },
            "y",
        ),
        (ModeSelection { axial: 11, ..all }, "axial"),
        (ModeSelection { torsion: 11, ..all }, "torsion"),
        (
            ModeSelection {
                flexural: FlexuralCount::Total(41),
                ..all
            },
            "flexural",
        ),
    ] {
        match unconstrained_modes(&t, &[], &sel) {
            Err(ModalError::NotEnoughModes { plane: p, .. }) => assert_eq!(p, plane),
            other => panic!("{plane}: expected NotEnoughModes, got {other:?}"),
        }
    }
}

/// The run-time checks the basis reports are the measures of the module
/// docs, computed here from the assembled matrices on the free DOFs (node 0
/// clamped) in the coordinates scaled by `D = diag(1 / sqrt(M_ii))`:
/// the largest over the modes of `||D (K phi - lambda M phi)|| /
/// (||D K phi|| + lambda ||D M phi|| + 1e-8 lambda_max ||D M phi||)`, with
/// `lambda_max` the largest eigenvalue of the mode's group (read from a
/// basis of all the group's modes), and `max |Phi^T M Phi - I|`. Both are
/// round-off, so they are positive and small; the same products give them
/// to 1e-9 relative.
#[test]
fn the_reported_checks_are_the_documented_measures() {
    use fretsim_core::beam::assemble;
    use nalgebra::DMatrix;
    let t = cantilever(N_EL);
    let everything = ModeSelection {
        flexural: FlexuralCount::PerPlane(2 * N_EL),
        axial: N_EL,
        torsion: N_EL,
    };
    let full = unconstrained_modes(&t, &[], &everything).unwrap();
    let lambda_max = |p: Plane| {
        let f = plane_freqs(&full, p).into_iter().fold(0.0, f64::max);
        (2.0 * PI * f).powi(2)
    };
    let sel = ModeSelection {
        flexural: FlexuralCount::PerPlane(4),
        axial: 2,
        torsion: 2,
    };
    let b = unconstrained_modes(&t, &[], &sel).unwrap();
    let (k, m) = assemble(&t);
    let free: Vec<usize> = (6..t.n_dofs()).collect();
    let kf = k.select_rows(&free).select_columns(&free);
    let mf = m.select_rows(&free).select_columns(&free);
    let phi = b.shapes.select_rows(&free);
    let mphi = &mf * &phi;
    let kphi = &kf * &phi;
    let ortho = (phi.transpose() * &mphi - DMatrix::<f64>::identity(b.n_modes(), b.n_modes())).amax();
    let d: Vec<f64> = (0..free.len()).map(|i| 1.0 / mf[(i, i)].sqrt()).collect();
    let mut worst = 0.0f64;
    for c in 0..b.n_modes() {
        let lam = b.omega_rad_per_s[c].powi(2);
        let kc: Vec<f64> = (0..free.len()).map(|i| kphi[(i, c)] * d[i]).collect();
        let mc: Vec<f64> = (0..free.len()).map(|i| mphi[(i, c)] * d[i]).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let diff: Vec<f64> = kc.iter().zip(&mc).map(|(a, b)| a - lam * b).collect();
        let floor = 1e-8 * lambda_max(b.planes[c]) * norm(&mc);
        worst = worst.max(norm(&diff) / (norm(&kc) + lam * norm(&mc) + floor));
    }
    assert!(worst > 0.0 && worst < 1e-8, "residual {worst:e}");
    assert!(ortho > 0.0 && ortho < 1e-10, "orthonormality {ortho:e}");
    assert!(
        (b.max_residual / worst - 1.0).abs() < 1e-9,
        "reported residual {:e} vs {worst:e}",
        b.max_residual
    );
    assert!(
        (b.max_orthonormality_error / ortho - 1.0).abs() < 1e-9,
        "reported orthonormality {:e} vs {ortho:e}",
        b.max_orthonormality_error
    );
}
