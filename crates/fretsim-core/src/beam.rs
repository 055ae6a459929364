//! 3D Euler-Bernoulli beam elements for a straight tube along x: element
//! matrices, assembly and consistent line loads.
//!
//! # Element
//!
//! Element `e` joins nodes `e` (A) and `e + 1` (E), length `Le = x_E - x_A`
//! (m). Its twelve local DOFs are node A's six followed by node E's six, in the
//! global layout order of [`crate::tube`]: `ux, uy, uz, rx, sy, sz`.
//! Bending uses the slopes `sy = duy/dx`, `sz = duz/dx`, so the two bending
//! planes `(uy, sy)` and `(uz, sz)` use the same Hermite matrices with no sign
//! change (see [`crate::shape`]).
//!
//! Stiffness (N/m on translations, N on slope/translation couplings, N m on
//! slopes and torsion):
//! - axial, DOFs `(ux_A, ux_E)`: `E A / Le [1 -1; -1 1]`;
//! - torsion, `(rx_A, rx_E)`: `G J / Le [1 -1; -1 1]`, `G = E / (2 (1 + nu))`,
//!   `J` = [`crate::tube::Section::torsion_constant_m4`];
//! - bending, each plane `(w_A, s_A, w_E, s_E)`:
//!   `E I / Le^3 [12 6Le -12 6Le; 6Le 4Le^2 -6Le 2Le^2;
//!   -12 -6Le 12 -6Le; 6Le 2Le^2 -6Le 4Le^2]`,
//!   which is `int E I N_i'' N_j'' dx` for the Hermite functions `N`.
//!
//! Consistent mass (kg on translations, kg m on couplings, kg m^2 on slopes
//! and torsion), `m` = [`Tube::mass_per_length_kg_per_m`] (kg/m),
//! `I_t` = [`Tube::torsional_inertia_kg_m`] (kg m):
//! - axial: `m Le / 6 [2 1; 1 2]`; torsion: `I_t Le / 6 [2 1; 1 2]`;
//! - bending, each plane: `m Le / 420 [156 22Le 54 -13Le;
//!   22Le 4Le^2 13Le -3Le^2; 54 13Le 156 -22Le; -13Le -3Le^2 -22Le 4Le^2]`,
//!   which is `int m N_i N_j dx`.
//!
//! # Line loads
//!
//! [`line_load_vector`] gives the consistent nodal load `f_i = int N_i q dx`
//! of a unit load per unit length `q = 1` (N/m for forces, N m/m for
//! distributed torques/moments) over a sub-interval `[x0, x1]` of the tube, so
//! that `f . u` is the work of the load on any interpolated displacement `u`.
//! Partial elements are integrated exactly by 4-point Gauss-Legendre on the
//! covered sub-interval (the integrands are at most cubic).

use nalgebra::{DMatrix, DVector};

use crate::shape;
use crate::tube::{Dof, Tube, DOF_PER_NODE};

/// Local DOFs of the y bending plane `(uy_A, sy_A, uy_E, sy_E)`.
const BEND_Y: [usize; 4] = [1, 4, 7, 10];
/// Local DOFs of the z bending plane `(uz_A, sz_A, uz_E, sz_E)`.
const BEND_Z: [usize; 4] = [2, 5, 8, 11];
/// Local axial DOFs `(ux_A, ux_E)`.
const AXIAL: [usize; 2] = [0, 6];
/// Local torsion DOFs `(rx_A, rx_E)`.
const TORSION: [usize; 2] = [3, 9];

/// Length of element `e` (m). Panics when `e` is not an element of the tube.
fn element_length(tube: &Tube, e: usize) -> f64 {
    assert!(
        e + 1 < tube.n_nodes(),
        "element {e} out of range: the tube has {} elements",
        tube.n_elements()
    );
    tube.node_x_m[e + 1] - tube.node_x_m[e]
}

/// Hermite bending stiffness without the `E I` factor (1/m^3 .. 1/m).
fn hermite_stiffness(l: f64) -> [[f64; 4]; 4] {
    let l2 = l * l;
    let c = 1.0 / (l2 * l);
    [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, 4.0 * l2 * c, -6.0 * l * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, 2.0 * l2 * c, -6.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Hermite consistent mass without the `m` factor (m .. m^3).
fn hermite_mass(l: f64) -> [[f64; 4]; 4] {
    let l2 = l * l;
    let c = l / 420.0;
    [
        [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
        [22.0 * l * c, 4.0 * l2 * c, 13.0 * l * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
        [-13.0 * l * c, -3.0 * l2 * c, -22.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Adds `factor * block` at local indices `idx` of a 12x12 element matrix.
fn scatter<const N: usize>(out: &mut [[f64; 12]; 12], idx: [usize; N], block: &[[f64; N]; N], factor: f64) {
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            out[i][j] += factor * block[a][b];
        }
    }
}

/// Stiffness matrix (SI) of element `e` (nodes `e`, `e + 1`), local DOF order
/// node `e`'s six DOFs then node `e + 1`'s (see the module docs).
///
/// # Panics
/// When `e >= tube.n_elements()`.
pub fn element_stiffness(tube: &Tube, e: usize) -> [[f64; 12]; 12] {
    let l = element_length(tube, e);
    let ea = tube.youngs_modulus_pa * tube.section.area_m2;
    let ei = tube.youngs_modulus_pa * tube.section.second_moment_m4;
    let g = tube.youngs_modulus_pa / (2.0 * (1.0 + tube.poisson_ratio));
    let gj = g * tube.section.torsion_constant_m4;
    let bar = [[1.0, -1.0], [-1.0, 1.0]];
    let hk = hermite_stiffness(l);
    let mut k = [[0.0; 12]; 12];
    scatter(&mut k, AXIAL, &bar, ea / l);
    scatter(&mut k, TORSION, &bar, gj / l);
    scatter(&mut k, BEND_Y, &hk, ei);
    scatter(&mut k, BEND_Z, &hk, ei);
    k
}

/// Consistent mass matrix (SI) of element `e`, same DOF order as
/// [`element_stiffness`].
///
/// # Panics
/// When `e >= tube.n_elements()`.
pub fn element_mass(tube: &Tube, e: usize) -> [[f64; 12]; 12] {
    let l = element_length(tube, e);
    let m = tube.mass_per_length_kg_per_m;
    let it = tube.torsional_inertia_kg_m;
    let bar = [[2.0, 1.0], [1.0, 2.0]];
    let hm = hermite_mass(l);
    let mut out = [[0.0; 12]; 12];
    scatter(&mut out, AXIAL, &bar, m * l / 6.0);
    scatter(&mut out, TORSION, &bar, it * l / 6.0);
    scatter(&mut out, BEND_Y, &hm, m);
    scatter(&mut out, BEND_Z, &hm, m);
    out
}

/// Assembled global stiffness and mass matrices `(K, M)`, each
/// `n_dofs x n_dofs` (dense), with no constraint applied.
pub fn assemble(tube: &Tube) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = tube.n_dofs();
    let mut k = DMatrix::zeros(n, n);
    let mut m = DMatrix::zeros(n, n);
    for e in 0..tube.n_elements() {
        let ke = element_stiffness(tube, e);
        let me = element_mass(tube, e);
        let base = DOF_PER_NODE * e;
        for i in 0..12 {
            for j in 0..12 {
                k[(base + i, base + j)] += ke[i][j];
                m[(base + i, base + j)] += me[i][j];
            }
        }
    }
    (k, m)
}

/// Consistent nodal load vector (length `n_dofs`) of a unit distributed load
/// over `[x0, x1]`, clipped to the tube.
///
/// `dof` selects the load:
/// - [`Dof::Uy`] / [`Dof::Uz`]: a force of 1 N/m along y / z; loads the
///   `(uy, sy)` / `(uz, sz)` DOFs through the Hermite functions;
/// - [`Dof::Ux`]: an axial force of 1 N/m (linear functions on `ux`);
/// - [`Dof::Rx`]: a torque of 1 N m/m (linear functions on `rx`);
/// - [`Dof::Sy`] / [`Dof::Sz`]: a distributed moment of 1 N m/m conjugate to
///   the slope, `f_i = int N_i' dx` on the `(uy, sy)` / `(uz, sz)` DOFs.
///
/// An empty interval (`x1 <= x0` after clipping, or a NaN bound) gives the
/// zero vector.
pub fn line_load_vector(tube: &Tube, x0: f64, x1: f64, dof: Dof) -> DVector<f64> {
    let mut f = DVector::zeros(tube.n_dofs());
    if x0.is_nan() || x1.is_nan() {
        return f;
    }
    for e in 0..tube.n_elements() {
        let xa = tube.node_x_m[e];
        let xb = tube.node_x_m[e + 1];
        let a = x0.max(xa);
        let b = x1.min(xb);
        if b <= a {
            continue;
        }
        let le = xb - xa;
        let (xi_a, xi_b) = ((a - xa) / le, (b - xa) / le);
        let mid = 0.5 * (xi_a + xi_b);
        let half = 0.5 * (xi_b - xi_a);
        let base = DOF_PER_NODE * e;
        let mut acc = [0.0; 12];
        for (g, w) in shape::GAUSS4_X.iter().zip(shape::GAUSS4_W) {
            let xi = mid + half * g;
            // dx = Le dxi, and dxi = half dg on [-1, 1].
            let wx = w * half * le;
            match dof {
                Dof::Uy | Dof::Uz => {
                    let n = shape::hermite(xi, le);
                    let idx = if dof == Dof::Uy { BEND_Y } else { BEND_Z };
                    for (k, &i) in idx.iter().enumerate() {
                        acc[i] += wx * n[k];
                    }
                }
                Dof::Sy | Dof::Sz => {
                    let n = shape::hermite_dx(xi, le);
                    let idx = if dof == Dof::Sy { BEND_Y } else { BEND_Z };
                    for (k, &i) in idx.iter().enumerate() {
                        acc[i] += wx * n[k];
                    }
                }
                Dof::Ux | Dof::Rx => {
                    let n = shape::linear(xi);
                    let idx = if dof == Dof::Ux { AXIAL } else { TORSION };
                    for (k, &i) in idx.iter().enumerate() {
                        acc[i] += wx * n[k];
                    }
                }
            }
        }
        for (i, v) in acc.iter().enumerate() {
            f[base + i] += v;
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tube::{dof_index, Section};

    fn paper_tube(n_el: usize) -> Tube {
        Tube::uniform(0.617, n_el, Section::circular_tube(0.01588, 0.0008), 106e9, 0.32)
    }

    /// A tube with unequal elements, to exercise per-element lengths.
    fn graded_tube() -> Tube {
        let mut t = paper_tube(5);
        t.node_x_m = vec![0.0, 0.07, 0.2, 0.31, 0.5, 0.617];
        t
    }

    fn max_abs(m: &[[f64; 12]; 12]) -> f64 {
        m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()))
    }

    #[test]
    fn element_matrices_are_symmetric() {
        let t = graded_tube();
        for e in 0..t.n_elements() {
            for mat in [element_stiffness(&t, e), element_mass(&t, e)] {
                let scale = max_abs(&mat);
                for (i, row) in mat.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        // Exact symmetry is expected (same products).
                        assert_eq!(*v, mat[j][i], "e={e} ({i},{j})");
                    }
                }
                assert!(scale > 0.0);
            }
        }
    }

    /// Rigid-body motions of a free element: three translations, torsion
    /// rotation, rotations about z (uy = theta x, sy = theta) and about y
    /// (uz = theta x, sz = theta). K u must vanish to round-off.
    #[test]
    fn rigid_body_modes_give_zero_force() {
        let t = graded_tube();
        let e = 2;
        let k = element_stiffness(&t, e);
        let (xa, xb) = (t.node_x_m[e], t.node_x_m[e + 1]);
        let scale = max_abs(&k);
        let mut modes: Vec<[f64; 12]> = Vec::new();
        for d in [0usize, 1, 2, 3] {
            let mut u = [0.0; 12];
            u[d] = 1.0;
            u[6 + d] = 1.0;
            modes.push(u);
        }
        for (w, s) in [(1usize, 4usize), (2, 5)] {
            let mut u = [0.0; 12];
            u[w] = xa;
            u[s] = 1.0;
            u[6 + w] = xb;
            u[6 + s] = 1.0;
            modes.push(u);
        }
        for u in &modes {
            for row in &k {
                let f: f64 = row.iter().zip(u).map(|(a, b)| a * b).sum();
                // |u| ~ 1, so round-off is ~1e-16 * scale.
                assert!(f.abs() < 1e-12 * scale, "force {f} vs scale {scale}");
            }
        }
        // A uniform-curvature deformation (s_A = -s_E) gives the end moment
        // E I / Le (4 s_A + 2 s_E) = -0.02 E I / Le: the test can fail.
        let mut u = [0.0; 12];
        u[4] = -0.01;
        u[10] = 0.01;
        let f: f64 = k[4].iter().zip(&u).map(|(a, b)| a * b).sum();
        let ei = t.youngs_modulus_pa * t.section.second_moment_m4;
        let want = -0.02 * ei / (xb - xa);
        assert!((f - want).abs() < 1e-12 * want.abs(), "{f} vs {want}");
    }

    /// Element stiffness has rank 6 (exactly six zero-energy modes).
    #[test]
    fn free_element_stiffness_has_six_zero_eigenvalues() {
        let t = graded_tube();
        let k = element_stiffness(&t, 1);
        let km = DMatrix::from_fn(12, 12, |i, j| k[i][j]);
        let ev = km.symmetric_eigenvalues();
        let max = ev.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let n_zero = ev.iter().filter(|v| v.abs() < 1e-10 * max).count();
        assert_eq!(n_zero, 6, "eigenvalues {ev}");
        assert!(ev.iter().all(|&v| v > -1e-10 * max));
    }

    /// Rigid translation of the mass matrix gives the element mass m Le;
    /// rigid rotation about x gives I_t Le; uniform rotation about z gives
    /// m int x^2 dx about the element start.
    #[test]
    fn element_mass_reproduces_rigid_inertia() {
        let t = graded_tube();
        let e = 3;
        let le = t.node_x_m[e + 1] - t.node_x_m[e];
        let m = element_mass(&t, e);
        let quad = |u: &[f64; 12]| -> f64 {
            let mut s = 0.0;
            for i in 0..12 {
                for j in 0..12 {
                    s += u[i] * m[i][j] * u[j];
                }
            }
            s
        };
        for d in 0..3 {
            let mut u = [0.0; 12];
            u[d] = 1.0;
            u[6 + d] = 1.0;
            let got = quad(&u);
            let want = t.mass_per_length_kg_per_m * le;
            assert!((got - want).abs() < 1e-13 * want, "d={d}: {got} vs {want}");
        }
        let mut u = [0.0; 12];
        u[3] = 1.0;
        u[9] = 1.0;
        let want = t.torsional_inertia_kg_m * le;
        assert!((quad(&u) - want).abs() < 1e-13 * want);
        // w = x (local), s = 1: int m x^2 dx = m Le^3 / 3.
        let mut u = [0.0; 12];
        u[4] = 1.0;
        u[7] = le;
        u[10] = 1.0;
        let want = t.mass_per_length_kg_per_m * le.powi(3) / 3.0;
        assert!((quad(&u) - want).abs() < 1e-12 * want);
    }

    #[test]
    fn assembled_matrices_are_symmetric_and_conserve_mass() {
        let t = graded_tube();
        let (k, m) = assemble(&t);
        assert_eq!(k.nrows(), t.n_dofs());
        assert_eq!((&k - k.transpose()).amax(), 0.0);
        assert_eq!((&m - m.transpose()).amax(), 0.0);
        // Rigid y translation: u^T M u = m L.
        let mut u = DVector::zeros(t.n_dofs());
        for n in 0..t.n_nodes() {
            u[dof_index(n, Dof::Uy)] = 1.0;
        }
        let want = t.mass_per_length_kg_per_m * t.length_m();
        let got = u.dot(&(&m * &u));
        assert!((got - want).abs() < 1e-13 * want);
        assert!((&k * &u).amax() < 1e-12 * k.amax());
    }

    /// Total of translational entries = x1 - x0 and first moment
    /// sum(x_n F_n + M_n) = int x dx, for a span cutting elements mid-way.
    #[test]
    fn line_load_total_and_moment() {
        let t = graded_tube();
        let (x0, x1) = (0.123, 0.4567);
        for (dof, w, s) in [(Dof::Uy, Dof::Uy, Dof::Sy), (Dof::Uz, Dof::Uz, Dof::Sz)] {
            let f = line_load_vector(&t, x0, x1, dof);
            let total: f64 = (0..t.n_nodes()).map(|n| f[dof_index(n, w)]).sum();
            assert!((total - (x1 - x0)).abs() < 1e-15, "total {total}");
            let moment: f64 = (0..t.n_nodes())
                .map(|n| t.node_x_m[n] * f[dof_index(n, w)] + f[dof_index(n, s)])
                .sum();
            let want = 0.5 * (x1 * x1 - x0 * x0);
            assert!((moment - want).abs() < 1e-15, "moment {moment} vs {want}");
            // Nothing on the other directions.
            let other: f64 = (0..t.n_nodes())
                .flat_map(|n| Dof::ALL.into_iter().map(move |d| (n, d)))
                .filter(|&(_, d)| d != w && d != s)
                .map(|(n, d)| f[dof_index(n, d)].abs())
                .sum();
            assert_eq!(other, 0.0);
        }
        // Axial and torsion: total and first moment with linear functions.
        for dof in [Dof::Ux, Dof::Rx] {
            let f = line_load_vector(&t, x0, x1, dof);
            let total: f64 = (0..t.n_nodes()).map(|n| f[dof_index(n, dof)]).sum();
            let moment: f64 = (0..t.n_nodes()).map(|n| t.node_x_m[n] * f[dof_index(n, dof)]).sum();
            assert!((total - (x1 - x0)).abs() < 1e-15);
            assert!((moment - 0.5 * (x1 * x1 - x0 * x0)).abs() < 1e-15);
        }
    }

    /// Full-element uniform load: the textbook q Le/2 and q Le^2/12 end
    /// values; partial element against closed-form integrals of the cubics.
    #[test]
    fn line_load_matches_closed_form() {
        let t = graded_tube();
        let e = 1;
        let (xa, xb) = (t.node_x_m[e], t.node_x_m[e + 1]);
        let le = xb - xa;
        let f = line_load_vector(&t, xa, xb, Dof::Uy);
        let want = [le / 2.0, le * le / 12.0, le / 2.0, -le * le / 12.0];
        let got = [
            f[dof_index(e, Dof::Uy)],
            f[dof_index(e, Dof::Sy)],
            f[dof_index(e + 1, Dof::Uy)],
            f[dof_index(e + 1, Dof::Sy)],
        ];
        for k in 0..4 {
            assert!((got[k] - want[k]).abs() < 1e-15, "k={k}");
        }
        // Partial: xi in [a, b] inside one element, antiderivatives of N_k.
        let (a, b) = (0.21, 0.83);
        let f = line_load_vector(&t, xa + a * le, xa + b * le, Dof::Uz);
        let p = |xi: f64| {
            let (x2, x3, x4) = (xi * xi, xi.powi(3), xi.powi(4));
            [
                le * (xi - x3 + 0.5 * x4),
                le * le * (0.5 * x2 - 2.0 * x3 / 3.0 + 0.25 * x4),
                le * (x3 - 0.5 * x4),
                le * le * (-x3 / 3.0 + 0.25 * x4),
            ]
        };
        let (pa, pb) = (p(a), p(b));
        let got = [
            f[dof_index(e, Dof::Uz)],
            f[dof_index(e, Dof::Sz)],
            f[dof_index(e + 1, Dof::Uz)],
            f[dof_index(e + 1, Dof::Sz)],
        ];
        for k in 0..4 {
            let want = pb[k] - pa[k];
            assert!((got[k] - want).abs() < 1e-14 * le, "k={k}: {} vs {want}", got[k]);
        }
        // Distributed moment: int N' dx = N(b) - N(a).
        let f = line_load_vector(&t, xa + a * le, xa + b * le, Dof::Sy);
        let (na, nb) = (shape::hermite(a, le), shape::hermite(b, le));
        let got = [
            f[dof_index(e, Dof::Uy)],
            f[dof_index(e, Dof::Sy)],
            f[dof_index(e + 1, Dof::Uy)],
            f[dof_index(e + 1, Dof::Sy)],
        ];
        for k in 0..4 {
            assert!((got[k] - (nb[k] - na[k])).abs() < 1e-14);
        }
    }

    #[test]
    fn line_load_is_clipped_and_empty_spans_are_zero() {
        let t = graded_tube();
        let full = line_load_vector(&t, 0.0, t.length_m(), Dof::Uy);
        let wide = line_load_vector(&t, -5.0, 5.0, Dof::Uy);
        assert!((&full - &wide).amax() < 1e-18);
        let total: f64 = (0..t.n_nodes()).map(|n| full[dof_index(n, Dof::Uy)]).sum();
        assert!((total - t.length_m()).abs() < 1e-15);
        assert_eq!(line_load_vector(&t, 0.4, 0.3, Dof::Uy).amax(), 0.0);
        assert_eq!(line_load_vector(&t, 1.0, 2.0, Dof::Uy).amax(), 0.0);
        assert_eq!(line_load_vector(&t, f64::NAN, 0.3, Dof::Uy).amax(), 0.0);
    }
}
