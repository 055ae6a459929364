//! The steam-generator tube of the modal tests at SI scale (outer diameter
//! 19.05 mm, wall 1.09 mm, E = 2e11 Pa, metal mass 8000 kg/m^3, 1 m, 40
//! Hermite elements) and the Euler-Bernoulli frequencies
//! `f = (beta L)^2 / (2 pi L^2) sqrt(E I / m)` its modes are checked
//! against (tolerance 1e-4: the discretisation).

use std::f64::consts::PI;

use fretsim_core::case::{FlexuralCount, ModeSelection};
use fretsim_core::modal::{ModalBasis, Plane};
use fretsim_core::tube::{Dof, NodeConstraint, Section, Tube};

pub const E: f64 = 2.0e11;
pub const RHO: f64 = 8000.0;
pub const OD: f64 = 0.01905;
pub const WALL: f64 = 0.00109;
pub const L: f64 = 1.0;
pub const N_EL: usize = 40;

/// Cantilever `cos cosh = -1`, by bisection to 1e-15.
pub const CANTILEVER: [f64; 3] = [1.875_104_068_711_961, 4.694_091_132_974_174, 7.854_757_438_237_613];

pub fn free_tube(n_el: usize) -> Tube {
    let section = Section::circular_tube(OD, WALL);
    let m = RHO * section.area_m2;
    Tube::uniform(L, n_el, section, E, m)
}

pub fn cantilever(n_el: usize) -> Tube {
    let mut t = free_tube(n_el);
    t.constraints[0] = NodeConstraint::CLAMPED;
    t
}

pub fn per_plane(n: usize) -> ModeSelection {
    ModeSelection {
        flexural: FlexuralCount::PerPlane(n),
        axial: 0,
        torsion: 0,
    }
}

/// A constraint fixing only the listed DOFs.
pub fn fixing(dofs: &[Dof]) -> NodeConstraint {
    let mut c = NodeConstraint::FREE;
    for &d in dofs {
        c.fixed[d as usize] = true;
    }
    c
}

pub fn euler_bernoulli_hz(t: &Tube, beta_l: f64) -> f64 {
    let ei = t.youngs_modulus_pa * t.section.second_moment_m4;
    beta_l * beta_l / (2.0 * PI * L * L) * (ei / t.mass_per_length_kg_per_m).sqrt()
}

pub fn plane_freqs(b: &ModalBasis, p: Plane) -> Vec<f64> {
    b.frequencies_hz
        .iter()
        .zip(&b.planes)
        .filter(|(_, &q)| q == p)
        .map(|(&f, _)| f)
        .collect()
}

/// `got` (Hz) against the Euler-Bernoulli frequencies of `betas`, relative.
pub fn assert_beam_freqs(label: &str, t: &Tube, got: &[f64], betas: &[f64]) {
    assert_eq!(got.len(), betas.len(), "{label}: {got:?}");
    for (g, &bl) in got.iter().zip(betas) {
        let want = euler_bernoulli_hz(t, bl);
        assert!(
            (g / want - 1.0).abs() < 1e-4,
            "{label}: {g} Hz vs {want} Hz (beta L {bl})"
        );
    }
}
