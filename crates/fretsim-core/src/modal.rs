//! Unconstrained modes of the tube (loose supports inactive), mass
//! normalised and checked at run time.
//!
//! # Method
//!
//! The assembled beam matrices of [`crate::beam`] are reduced to the free
//! DOFs (tube constraints plus any extra ones). A straight beam along x
//! decouples exactly into four DOF groups, solved separately:
//! bending in y `{uy, sy}`, bending in z `{uz, sz}`, axial `{ux}` and torsion
//! `{rx}`. Solving them separately keeps every mode in one plane: for a round
//! tube the y and z frequencies are degenerate and a joint solve would return
//! arbitrary mixtures of the two planes.
//!
//! Each group solves `K phi = lambda M phi`, `lambda = omega^2` (rad^2/s^2):
//! 1. diagonal scaling `D = diag(1 / sqrt(M_ii))`, `Ks = D K D`,
//!    `Ms = D M D` (unit diagonal), which makes translations (m) and slopes
//!    (rad) commensurate;
//! 2. Cholesky `Ms = L L^T`, symmetric standard problem
//!    `L^-1 Ks L^-T y = lambda y` (nalgebra `SymmetricEigen`);
//! 3. back-substitution `phi = D L^-T y`, so that `phi^T M phi = y^T y = 1`.
//!
//! Rigid-body modes (their number follows from the constraints: up to two
//! per bending plane, one axial, one torsion) have their round-off
//! eigenvalues checked to be tiny and set to exactly 0.
//!
//! The z bending matrices equal the y ones entry for entry, so when both
//! planes have the same constraint pattern the y solution is reused for z
//! (identical to a separate solve); otherwise z is solved on its own.
//!
//! Signs are fixed so that the entry of largest magnitude of each shape is
//! positive.
//!
//! Cost and accuracy: dense solves, O(n^3) in the free DOFs of a group. The
//! absolute eigenvalue error of a dense solve is `~1e-16 lambda_max`, so the
//! relative accuracy of the lowest modes degrades as the fourth power of the
//! element count (harmless at 30-200 elements; about 1e-5 on f_1 of the
//! cantilever at 400 elements).
//!
//! # Run-time checks
//!
//! On the selected set, with the full free-DOF matrices in the scaled
//! coordinates of step 1:
//! - relative residual `||K phi - lambda M phi|| / (||K phi|| +
//!   lambda ||M phi|| + tiny)` per mode, with the noise floor
//!   `tiny = 1e-8 lambda_max ||M phi||`, `lambda_max` the largest eigenvalue
//!   of the mode's group. Without it the measure could not pass on fine
//!   meshes: rounding in `K phi` alone is `~1e-16 lambda_max ||M phi||`, so
//!   the plain ratio of a mode grows like `1e-16 lambda_max / lambda`
//!   (`lambda_max / lambda_1` grows as the fourth power of the element
//!   count: `6e6` at 30 elements, where the floor changes the measure of
//!   mode 1 by under 3 %, `7e8` at 100). For a rigid-body mode
//!   (`lambda = 0`) it reduces to `~ ||K phi|| / (1e-8 lambda_max ||M phi||)`,
//!   the normwise backward error over 1e-8;
//! - mass orthonormality `max |Phi^T M Phi - I|`.
//!
//! Limits: [`RESIDUAL_LIMIT`], [`ORTHONORMALITY_LIMIT`].
//!
//! # Joint acceptance and turbulence input power
//!
//! [`joint_acceptances`] uses the normalisation `int_0^L phi~^2 dx = L` of the
//! transverse displacement of each mode in its own plane, and
//! `J_i = (1/L) int_span phi~_i dx` for forcing fully correlated over the
//! span. With a one-sided force-per-unit-length PSD `S_FF(f)` per Hz
//! ((N/m)^2/Hz), the turbulence input power is
//! `W_tur = sum_i S_FF(f_i) J_i^2 L / (4 m)` (W), `m` the equivalent mass per
//! unit length (kg/m).

use std::fmt;

use nalgebra::{Cholesky, DMatrix, DVector, SymmetricEigen};

use crate::beam;
use crate::case::{FlexuralCount, ModeSelection};
use crate::tube::{Dof, NodeConstraint, Tube, DOF_PER_NODE};

/// Largest accepted relative residual of a selected mode.
pub const RESIDUAL_LIMIT: f64 = 1e-6;
/// Largest accepted entry of `|Phi^T M Phi - I|` over the selected modes.
pub const ORTHONORMALITY_LIMIT: f64 = 1e-8;
/// Largest accepted `|lambda| / lambda_max` of a rigid-body eigenvalue
/// before it is set to 0.
const RIGID_EIGENVALUE_LIMIT: f64 = 1e-9;
/// Noise floor of the residual measure, relative to `lambda_max ||M phi||`.
const RESIDUAL_FLOOR: f64 = 1e-8;

/// The DOF group (motion type) of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Bending in the x-y plane (`uy`, `sy`).
    Y,
    /// Bending in the x-z plane (`uz`, `sz`).
    Z,
    /// Axial (`ux`).
    Axial,
    /// Torsion (`rx`).
    Torsion,
    /// Several groups at once (not produced by [`unconstrained_modes`],
    /// whose groups decouple exactly; kept for bases built elsewhere).
    Mixed,
}

impl Plane {
    /// Lower-case label: "y", "z", "axial", "torsion", "mixed".
    pub fn as_str(&self) -> &'static str {
        match self {
            Plane::Y => "y",
            Plane::Z => "z",
            Plane::Axial => "axial",
            Plane::Torsion => "torsion",
            Plane::Mixed => "mixed",
        }
    }

    /// The nodal DOFs of a decoupled group (empty for `Mixed`).
    fn dofs(&self) -> &'static [Dof] {
        match self {
            Plane::Y => &[Dof::Uy, Dof::Sy],
            Plane::Z => &[Dof::Uz, Dof::Sz],
            Plane::Axial => &[Dof::Ux],
            Plane::Torsion => &[Dof::Rx],
            Plane::Mixed => &[],
        }
    }
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A retained set of unconstrained modes.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalBasis {
    /// Natural frequencies f_i (Hz), ascending.
    pub frequencies_hz: Vec<f64>,
    /// Circular frequencies omega_i = 2 pi f_i (rad/s).
    pub omega_rad_per_s: Vec<f64>,
    /// DOF group of each mode.
    pub planes: Vec<Plane>,
    /// Mode shapes, `n_dofs x n_modes` over the full DOF vector (constrained
    /// DOFs are 0), mass normalised: `Phi^T M Phi = I` (translations in
    /// m/sqrt(kg), slopes and torsion in rad/sqrt(kg), per unit modal
    /// coordinate).
    pub shapes: DMatrix<f64>,
    /// Largest relative residual over the retained modes (see module docs).
    pub max_residual: f64,
    /// Largest entry of `|Phi^T M Phi - I|` over the retained modes.
    pub max_orthonormality_error: f64,
}

impl ModalBasis {
    /// Number of retained modes.
    pub fn n_modes(&self) -> usize {
        self.frequencies_hz.len()
    }

    /// Modal mass (kg) of mode `i` rescaled to a unit peak nodal
    /// displacement: `1 / max|phi_i|^2` over the translational entries
    /// (`ux`, `uy`, `uz`) of all nodes. For a torsion mode (no translation)
    /// the peak is taken over the `rx` entries instead and the result is a
    /// modal inertia (kg m^2). Infinite for an all-zero shape.
    ///
    /// # Panics
    /// When `i >= self.n_modes()`.
    pub fn modal_mass_unit_peak(&self, i: usize) -> f64 {
        let col = self.shapes.column(i);
        let n_nodes = col.len() / DOF_PER_NODE;
        let peak_of = |dofs: &[Dof]| -> f64 {
            (0..n_nodes)
                .flat_map(|n| dofs.iter().map(move |&d| DOF_PER_NODE * n + d as usize))
                .fold(0.0f64, |a, k| a.max(col[k].abs()))
        };
        let mut peak = peak_of(&[Dof::Ux, Dof::Uy, Dof::Uz]);
        if peak == 0.0 {
            peak = peak_of(&[Dof::Rx]);
        }
        1.0 / (peak * peak)
    }
}

/// Failure of the modal analysis.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ModalError {
    /// The tube description is unusable (message says why).
    #[error("invalid tube: {0}")]
    InvalidTube(String),
    /// An extra constraint names a node the tube does not have.
    #[error("constraint on node {node}, but the tube has only {n_nodes} nodes")]
    ConstraintNodeOutOfRange {
        /// Requested node.
        node: usize,
        /// Number of nodes of the tube.
        n_nodes: usize,
    },
    /// A DOF group has fewer free modes than requested.
    #[error(
        "{requested} {plane} modes requested but only {available} exist \
         (free DOFs of that group); refine the mesh or retain fewer modes"
    )]
    NotEnoughModes {
        /// Group label ("y", "z", "flexural" for a total count, "axial",
        /// "torsion").
        plane: &'static str,
        /// Requested count.
        requested: usize,
        /// Free DOFs of the group.
        available: usize,
    },
    /// The reduced mass matrix of a group is not positive definite.
    #[error("mass matrix of the {plane} group is not positive definite")]
    MassNotPositiveDefinite {
        /// Group label.
        plane: &'static str,
    },
    /// The symmetric eigensolver did not converge.
    #[error("eigensolver did not converge for the {plane} group")]
    EigenSolverFailed {
        /// Group label.
        plane: &'static str,
    },
    /// A run-time check of the modes failed.
    #[error("modal check failed: {what} = {value:e} exceeds the limit {limit:e}")]
    CheckFailed {
        /// What was checked.
        what: &'static str,
        /// Measured value.
        value: f64,
        /// Limit.
        limit: f64,
    },
}

/// Eigen-solution of one DOF group, ascending.
struct GroupModes {
    plane: Plane,
    /// Free global DOFs of the group.
    free: Vec<usize>,
    /// Eigenvalues lambda = omega^2, ascending, rigid ones set to 0.
    lambdas: Vec<f64>,
    /// Number of rigid-body modes (the first ones).
    n_rigid: usize,
    /// Largest eigenvalue of the group.
    lambda_max: f64,
    /// Mass-normalised shapes on the free DOFs, one column per eigenvalue.
    vectors: DMatrix<f64>,
}

fn validate(tube: &Tube) -> Result<(), ModalError> {
    let bad = |s: String| Err(ModalError::InvalidTube(s));
    let n = tube.n_nodes();
    if n < 2 {
        return bad(format!("{n} nodes, at least 2 needed"));
    }
    if tube.constraints.len() != n {
        return bad(format!("{} constraints for {n} nodes", tube.constraints.len()));
    }
    if tube.node_x_m.iter().any(|x| !x.is_finite()) {
        return bad("non-finite node position".into());
    }
    if let Some(i) = tube.node_x_m.windows(2).position(|w| w[1] <= w[0]) {
        return bad(format!("node positions not strictly increasing at node {}", i + 1));
    }
    let positive = [
        ("Young's modulus", tube.youngs_modulus_pa),
        ("mass per length", tube.mass_per_length_kg_per_m),
        ("torsional inertia", tube.torsional_inertia_kg_m),
        ("section area", tube.section.area_m2),
        ("second moment of area", tube.section.second_moment_m4),
        ("torsion constant", tube.section.torsion_constant_m4),
    ];
    for (name, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return bad(format!("{name} must be finite and > 0, got {v}"));
        }
    }
    let nu = tube.poisson_ratio;
    if !(nu > -1.0 && nu < 0.5) {
        return bad(format!("Poisson ratio must be in (-1, 0.5), got {nu}"));
    }
    Ok(())
}

/// Number of rigid-body modes of a group given the node constraints.
fn rigid_count(plane: Plane, constraints: &[NodeConstraint]) -> usize {
    let fixed = |d: Dof| -> Vec<usize> {
        (0..constraints.len())
            .filter(|&n| constraints[n].fixed[d as usize])
            .collect()
    };
    match plane {
        Plane::Y | Plane::Z => {
            let (w, s) = if plane == Plane::Y {
                (Dof::Uy, Dof::Sy)
            } else {
                (Dof::Uz, Dof::Sz)
            };
            // Rigid motions w = a + b x; a fixed w removes one combination,
            // a second fixed w (another node) or any fixed slope a second.
            let nw = fixed(w).len();
            let ns = fixed(s).len();
            let rank = match (nw, ns) {
                (0, 0) => 0,
                (0, _) | (1, 0) => 1,
                _ => 2,
            };
            2 - rank
        }
        Plane::Axial => usize::from(fixed(Dof::Ux).is_empty()),
        Plane::Torsion => usize::from(fixed(Dof::Rx).is_empty()),
        Plane::Mixed => 0,
    }
}

/// Diagonal scaling 1/sqrt(M_ii) of a (sub)matrix.
fn mass_scaling(m: &DMatrix<f64>, plane: Plane) -> Result<DVector<f64>, ModalError> {
    let d = m.diagonal();
    if d.iter().any(|&v| !(v.is_finite() && v > 0.0)) {
        return Err(ModalError::MassNotPositiveDefinite { plane: plane.as_str() });
    }
    Ok(d.map(|v| 1.0 / v.sqrt()))
}

fn scaled(a: &DMatrix<f64>, d: &DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[i] * d[j])
}

fn solve_group(
    plane: Plane,
    free: Vec<usize>,
    n_rigid: usize,
    k: &DMatrix<f64>,
    m: &DMatrix<f64>,
) -> Result<GroupModes, ModalError> {
    let name = plane.as_str();
    let n = free.len();
    if n == 0 {
        return Ok(GroupModes {
            plane,
            free,
            lambdas: Vec::new(),
            n_rigid: 0,
            lambda_max: 0.0,
            vectors: DMatrix::zeros(0, 0),
        });
    }
    let kf = k.select_rows(&free).select_columns(&free);
    let mf = m.select_rows(&free).select_columns(&free);
    let d = mass_scaling(&mf, plane)?;
    let ks = scaled(&kf, &d);
    let ms = scaled(&mf, &d);
    let chol = Cholesky::new(ms).ok_or(ModalError::MassNotPositiveDefinite { plane: name })?;
    let l = chol.l();
    let not_pd = ModalError::MassNotPositiveDefinite { plane: name };
    // A = L^-1 Ks L^-T = L^-1 (L^-1 Ks)^T since Ks is symmetric.
    let x = l.solve_lower_triangular(&ks).ok_or(not_pd)?;
    let mut a = l
        .solve_lower_triangular(&x.transpose())
        .ok_or(ModalError::MassNotPositiveDefinite { plane: name })?;
    a = 0.5 * (&a + a.transpose());
    if a.iter().any(|v| !v.is_finite()) {
        return Err(ModalError::EigenSolverFailed { plane: name });
    }
    let eig = SymmetricEigen::try_new(a, f64::EPSILON, 1000 * n.max(10))
        .ok_or(ModalError::EigenSolverFailed { plane: name })?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let mut lambdas: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let lambda_max = lambdas[n - 1].abs();
    let n_rigid = n_rigid.min(n);
    for lam in lambdas.iter_mut().take(n_rigid) {
        let rel = lam.abs() / lambda_max.max(f64::MIN_POSITIVE);
        if rel.is_nan() || rel > RIGID_EIGENVALUE_LIMIT {
            return Err(ModalError::CheckFailed {
                what: "rigid-body eigenvalue / largest eigenvalue",
                value: rel,
                limit: RIGID_EIGENVALUE_LIMIT,
            });
        }
        *lam = 0.0;
    }
    if let Some(&lam) = lambdas.get(n_rigid) {
        if lam.is_nan() || lam <= 0.0 {
            return Err(ModalError::CheckFailed {
                what: "negative lowest elastic eigenvalue",
                value: -lam,
                limit: 0.0,
            });
        }
    }
    let y = DMatrix::from_fn(n, n, |r, c| eig.eigenvectors[(r, order[c])]);
    // phi_s = L^-T y, phi = D phi_s.
    let mut vectors = l
        .tr_solve_lower_triangular(&y)
        .ok_or(ModalError::MassNotPositiveDefinite { plane: name })?;
    for mut col in vectors.column_iter_mut() {
        for (v, s) in col.iter_mut().zip(d.iter()) {
            *v *= s;
        }
        // Deterministic sign: largest-magnitude entry positive.
        let imax = col.iamax();
        if col[imax] < 0.0 {
            col.neg_mut();
        }
    }
    Ok(GroupModes {
        plane,
        free,
        lambdas,
        n_rigid,
        lambda_max,
        vectors,
    })
}

/// Unconstrained modes of `tube` (loose supports inactive).
///
/// Constraints are `tube.constraints` united node by node with
/// `extra_constraints` (e.g. a support treated as pinned or clamped). Each
/// DOF group is solved separately (see the module docs) and the retained
/// modes follow `selection`:
/// - [`FlexuralCount::PerPlane`]`(n)`: the lowest `n` of y and the lowest `n`
///   of z;
/// - [`FlexuralCount::Total`]`(n)`: the lowest `n` over both planes (ties: y
///   before z);
/// - plus the lowest `selection.axial` axial and `selection.torsion` torsion
///   modes.
///
/// The basis is sorted by ascending frequency (ties in the order y, z, axial,
/// torsion) and checked (residual, mass orthonormality).
///
/// # Errors
/// [`ModalError::InvalidTube`], [`ModalError::ConstraintNodeOutOfRange`],
/// [`ModalError::NotEnoughModes`] when a group has fewer free DOFs than
/// requested, [`ModalError::MassNotPositiveDefinite`],
/// [`ModalError::EigenSolverFailed`], [`ModalError::CheckFailed`].
pub fn unconstrained_modes(
    tube: &Tube,
    extra_constraints: &[(usize, NodeConstraint)],
    selection: &ModeSelection,
) -> Result<ModalBasis, ModalError> {
    validate(tube)?;
    let n_nodes = tube.n_nodes();
    let mut constraints = tube.constraints.clone();
    for &(node, c) in extra_constraints {
        if node >= n_nodes {
            return Err(ModalError::ConstraintNodeOutOfRange { node, n_nodes });
        }
        constraints[node] = constraints[node].union(c);
    }
    let free_of = |plane: Plane| -> Vec<usize> {
        let mut v = Vec::new();
        for (n, c) in constraints.iter().enumerate() {
            for &d in plane.dofs() {
                if !c.fixed[d as usize] {
                    v.push(DOF_PER_NODE * n + d as usize);
                }
            }
        }
        v.sort_unstable();
        v
    };
    let groups = [Plane::Y, Plane::Z, Plane::Axial, Plane::Torsion];
    let frees: Vec<Vec<usize>> = groups.iter().map(|&p| free_of(p)).collect();

    // Requested counts per group, checked before any solve.
    let (want_y, want_z, total) = match selection.flexural {
        FlexuralCount::PerPlane(n) => (n, n, None),
        FlexuralCount::Total(n) => (n.min(frees[0].len()), n.min(frees[1].len()), Some(n)),
    };
    if let Some(n) = total {
        let available = frees[0].len() + frees[1].len();
        if n > available {
            return Err(ModalError::NotEnoughModes {
                plane: "flexural",
                requested: n,
                available,
            });
        }
    }
    let wanted = [want_y, want_z, selection.axial, selection.torsion];
    for (g, &plane) in groups.iter().enumerate() {
        if wanted[g] > frees[g].len() {
            return Err(ModalError::NotEnoughModes {
                plane: plane.as_str(),
                requested: wanted[g],
                available: frees[g].len(),
            });
        }
    }

    let (k, m) = beam::assemble(tube);
    let mut solved: Vec<GroupModes> = Vec::with_capacity(4);
    for (g, &plane) in groups.iter().enumerate() {
        let free = if wanted[g] > 0 { frees[g].clone() } else { Vec::new() };
        // The z bending matrices equal the y ones entry for entry (same EI,
        // m and Hermite matrices, DOF indices shifted by one), so with the
        // same constraint pattern the z solution is the y one moved over:
        // identical to a separate solve, at half the cost.
        if plane == Plane::Z && !free.is_empty() {
            let y = &solved[0];
            if y.free.len() == free.len() && y.free.iter().zip(&free).all(|(a, b)| a + 1 == *b) {
                let z = GroupModes {
                    plane: Plane::Z,
                    free,
                    lambdas: y.lambdas.clone(),
                    n_rigid: y.n_rigid,
                    lambda_max: y.lambda_max,
                    vectors: y.vectors.clone(),
                };
                solved.push(z);
                continue;
            }
        }
        let n_rigid = rigid_count(plane, &constraints);
        solved.push(solve_group(plane, free, n_rigid, &k, &m)?);
    }

    // Selection: (group, index in group), concatenated y, z, axial, torsion.
    let mut picked: Vec<(usize, usize)> = Vec::new();
    match total {
        None => {
            for (g, &w) in wanted.iter().enumerate().take(2) {
                picked.extend((0..w).map(|i| (g, i)));
            }
        }
        Some(n) => {
            // Merge the two sorted planes, y first on ties.
            let (mut iy, mut iz) = (0, 0);
            let (ly, lz) = (&solved[0].lambdas, &solved[1].lambdas);
            while iy + iz < n {
                let take_y = match (ly.get(iy), lz.get(iz)) {
                    (Some(a), Some(b)) => a <= b,
                    (Some(_), None) => true,
                    _ => false,
                };
                if take_y {
                    picked.push((0, iy));
                    iy += 1;
                } else {
                    picked.push((1, iz));
                    iz += 1;
                }
            }
        }
    }
    for (g, &w) in wanted.iter().enumerate().skip(2) {
        picked.extend((0..w).map(|i| (g, i)));
    }
    // Stable sort keeps the y, z, axial, torsion order on ties.
    picked.sort_by(|a, b| solved[a.0].lambdas[a.1].total_cmp(&solved[b.0].lambdas[b.1]));

    let n_dofs = tube.n_dofs();
    let n_modes = picked.len();
    let mut shapes = DMatrix::zeros(n_dofs, n_modes);
    let mut planes = Vec::with_capacity(n_modes);
    let mut lambdas = Vec::with_capacity(n_modes);
    for (c, &(g, i)) in picked.iter().enumerate() {
        let grp = &solved[g];
        for (r, &dof) in grp.free.iter().enumerate() {
            shapes[(dof, c)] = grp.vectors[(r, i)];
        }
        planes.push(grp.plane);
        lambdas.push(grp.lambdas[i]);
    }

    // Checks on the full free-DOF system (all groups), scaled coordinates.
    let mut all_free: Vec<usize> = frees.concat();
    all_free.sort_unstable();
    let (max_residual, max_orthonormality_error) = if n_modes == 0 {
        (0.0, 0.0)
    } else {
        let kf = k.select_rows(&all_free).select_columns(&all_free);
        let mf = m.select_rows(&all_free).select_columns(&all_free);
        let d = mass_scaling(&mf, Plane::Mixed)?;
        let phi = shapes.select_rows(&all_free);
        let mut kphi = &kf * &phi;
        let mut mphi = &mf * &phi;
        let gram = phi.transpose() * &mphi;
        let ortho = (gram - DMatrix::<f64>::identity(n_modes, n_modes)).amax();
        for (mut kc, mut mc) in kphi.column_iter_mut().zip(mphi.column_iter_mut()) {
            kc.component_mul_assign(&d);
            mc.component_mul_assign(&d);
        }
        let mut res = 0.0f64;
        for (c, &(g, _)) in picked.iter().enumerate() {
            let lam = lambdas[c];
            let kc = kphi.column(c);
            let mc = mphi.column(c);
            let tiny = RESIDUAL_FLOOR * solved[g].lambda_max * mc.norm() + f64::MIN_POSITIVE;
            let r = (kc - mc * lam).norm() / (kc.norm() + lam * mc.norm() + tiny);
            // NaN propagates to the check below.
            res = if r.is_nan() { f64::NAN } else { res.max(r) };
        }
        (res, ortho)
    };
    if max_residual.is_nan() || max_residual > RESIDUAL_LIMIT {
        return Err(ModalError::CheckFailed {
            what: "relative eigen residual",
            value: max_residual,
            limit: RESIDUAL_LIMIT,
        });
    }
    if max_orthonormality_error.is_nan() || max_orthonormality_error > ORTHONORMALITY_LIMIT {
        return Err(ModalError::CheckFailed {
            what: "mass orthonormality error",
            value: max_orthonormality_error,
            limit: ORTHONORMALITY_LIMIT,
        });
    }

    let omega_rad_per_s: Vec<f64> = lambdas.iter().map(|l| l.sqrt()).collect();
    let frequencies_hz = omega_rad_per_s
        .iter()
        .map(|w| w / (2.0 * std::f64::consts::PI))
        .collect();
    Ok(ModalBasis {
        frequencies_hz,
        omega_rad_per_s,
        planes,
        shapes,
        max_residual,
        max_orthonormality_error,
    })
}

/// Generalised (modal) forces `Phi^T load`, one per mode: with `load` in
/// SI nodal units (N on translations, N m on slopes and torsion) the result
/// is in N m/sqrt(kg). With a unit line load vector it is `int_span phi dx`.
///
/// # Panics
/// When `load.len()` differs from the number of rows of `basis.shapes`.
pub fn modal_participation(basis: &ModalBasis, load: &DVector<f64>) -> Vec<f64> {
    assert_eq!(
        load.len(),
        basis.shapes.nrows(),
        "load vector length must equal the number of DOFs"
    );
    (basis.shapes.transpose() * load).iter().copied().collect()
}

/// Joint acceptances `J_i` (dimensionless) of fully correlated forcing over
/// `span = (x0, x1)` (m), one per mode.
///
/// `J_i = (1/L) int_span phi~_i dx` with `phi~_i` the transverse displacement
/// of mode `i` in its own plane, normalised so that `int_0^L phi~_i^2 dx = L`
/// (`L` the tube length). For a mass-normalised shape with the consistent
/// mass of a uniform tube (`m` kg/m), `phi~ = phi sqrt(m L)`, so
/// `J_i = sqrt(m L) / L * (phi_i . f_span)` with `f_span` the unit line load
/// vector ([`beam::line_load_vector`]) along y or z. Axial and torsion modes
/// give 0; a [`Plane::Mixed`] mode gives `sqrt(J_y^2 + J_z^2)` (forcing along
/// the direction of a planar oblique mode).
///
/// Turbulence input power (one-sided PSD per Hz):
/// `W_tur = sum_i S_FF(f_i) J_i^2 L / (4 m)`.
///
/// # Panics
/// When the basis was not built for `tube` (DOF count mismatch).
pub fn joint_acceptances(tube: &Tube, basis: &ModalBasis, span: (f64, f64)) -> Vec<f64> {
    let l = tube.length_m();
    let c = (tube.mass_per_length_kg_per_m * l).sqrt() / l;
    let fy = beam::line_load_vector(tube, span.0, span.1, Dof::Uy);
    let fz = beam::line_load_vector(tube, span.0, span.1, Dof::Uz);
    let py = modal_participation(basis, &fy);
    let pz = modal_participation(basis, &fz);
    basis
        .planes
        .iter()
        .enumerate()
        .map(|(i, p)| match p {
            Plane::Y => c * py[i],
            Plane::Z => c * pz[i],
            Plane::Axial | Plane::Torsion => 0.0,
            Plane::Mixed => c * py[i].hypot(pz[i]),
        })
        .collect()
}

/// Default time step (s): a tenth of the period of the highest retained mode,
/// `dt = 0.1 / f_max` (HWD05 Sect. 2.3). Infinite when no retained mode has a
/// positive frequency.
pub fn default_time_step(basis: &ModalBasis) -> f64 {
    let f_max = basis.frequencies_hz.iter().fold(0.0f64, |a, &f| a.max(f));
    if f_max > 0.0 {
        0.1 / f_max
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tube::{dof_index, Section};
    use std::f64::consts::PI;

    const E: f64 = 106e9;
    const M: f64 = 0.32;

    fn section() -> Section {
        Section::circular_tube(0.01588, 0.0008)
    }

    fn tube(length: f64, n_el: usize) -> Tube {
        Tube::uniform(length, n_el, section(), E, M)
    }

    fn cantilever(length: f64, n_el: usize) -> Tube {
        let mut t = tube(length, n_el);
        t.constraints[0] = NodeConstraint::CLAMPED;
        t
    }

    fn per_plane(n: usize) -> ModeSelection {
        ModeSelection {
            flexural: FlexuralCount::PerPlane(n),
            axial: 0,
            torsion: 0,
        }
    }

    fn plane_freqs(b: &ModalBasis, p: Plane) -> Vec<f64> {
        b.frequencies_hz
            .iter()
            .zip(&b.planes)
            .filter(|(_, &q)| q == p)
            .map(|(&f, _)| f)
            .collect()
    }

    fn analytic(beta_l: f64, length: f64) -> f64 {
        let ei = E * section().second_moment_m4;
        beta_l * beta_l / (2.0 * PI * length * length) * (ei / M).sqrt()
    }

    /// Worst relative error of `got` against `want`, asserted below `tol`.
    fn check_rel(label: &str, got: &[f64], want: &[f64], tol: f64) -> f64 {
        assert!(got.len() >= want.len(), "{label}: {got:?}");
        let worst = got
            .iter()
            .zip(want)
            .map(|(g, w)| ((g - w) / w).abs())
            .fold(0.0f64, f64::max);
        println!("{label}: got {got:?}, want {want:?}, worst rel err {worst:.3e}");
        assert!(worst < tol, "{label}: worst {worst:e} >= {tol:e}");
        worst
    }

    #[test]
    fn section_second_moment() {
        let i = section().second_moment_m4;
        let rel = (i / 1.0804e-9 - 1.0).abs();
        println!("I = {i:e}, rel {rel:e}");
        assert!(rel < 1e-4);
    }

    #[test]
    fn analytic_beta_l_first_four_modes() {
        let l = 0.617;
        type Case = (&'static str, Vec<(usize, NodeConstraint)>, [f64; 4]);
        let cases: [Case; 3] = [
            ("cantilever", vec![], [1.8751, 4.6941, 7.8548, 10.9955]),
            (
                "clamped-clamped",
                vec![(30, NodeConstraint::CLAMPED)],
                [4.7300, 7.8532, 10.9956, 14.1372],
            ),
            (
                "clamped-pinned",
                vec![(30, NodeConstraint::PINNED)],
                [3.9266, 7.0686, 10.2102, 13.3518],
            ),
        ];
        for (label, extra, betas) in cases {
            let b = unconstrained_modes(&cantilever(l, 30), &extra, &per_plane(4)).unwrap();
            let want: Vec<f64> = betas.iter().map(|&bl| analytic(bl, l)).collect();
            let fy = plane_freqs(&b, Plane::Y);
            let fz = plane_freqs(&b, Plane::Z);
            check_rel(label, &fy, &want, 1e-3);
            assert_eq!(fy, fz, "{label}: y and z must be identical");
        }
    }

    #[test]
    fn paper_tube_frequencies() {
        let t = cantilever(0.617, 30);
        let node = 29; // 0.0206 m from the tip (node 30 in 1-based numbering)
        assert!((t.length_m() - t.node_x_m[node] - 0.0206).abs() < 1e-4);
        let sel = per_plane(4);
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        check_rel(
            "paper, supports inactive",
            &plane_freqs(&b, Plane::Y),
            &[27.8, 174.3, 488.0, 956.2],
            5e-3,
        );
        let b = unconstrained_modes(&t, &[(node, NodeConstraint::PINNED)], &sel).unwrap();
        check_rel(
            "paper, pinned at node 30",
            &plane_freqs(&b, Plane::Y),
            &[130.5, 422.6, 881.1],
            5e-3,
        );
        let b = unconstrained_modes(&t, &[(node, NodeConstraint::CLAMPED)], &sel).unwrap();
        check_rel(
            "paper, clamped at node 30",
            &plane_freqs(&b, Plane::Y),
            &[189.4, 522.0],
            5e-3,
        );
    }

    #[test]
    fn two_span_tube_frequencies() {
        let mut t = tube(1.19, 30);
        t.constraints[0] = NodeConstraint::CLAMPED;
        t.constraints[30] = NodeConstraint::CLAMPED;
        let sel = per_plane(4);
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        check_rel(
            "two-span, inactive",
            &plane_freqs(&b, Plane::Y),
            &[47.6, 131.1, 257.1, 424.9],
            5e-3,
        );
        let b = unconstrained_modes(&t, &[(15, NodeConstraint::PINNED)], &sel).unwrap();
        check_rel(
            "two-span, pinned mid span",
            &plane_freqs(&b, Plane::Y),
            &[131.1, 190.3, 424.9],
            5e-3,
        );
    }

    #[test]
    fn planes_identical_labels_right_and_orthonormal() {
        let t = cantilever(0.617, 30);
        let b = unconstrained_modes(&t, &[], &per_plane(24)).unwrap();
        assert_eq!(b.n_modes(), 48);
        // Sorted, pairs (y, z) with identical frequencies.
        for w in b.frequencies_hz.windows(2) {
            assert!(w[0] <= w[1]);
        }
        for p in 0..24 {
            assert_eq!(b.planes[2 * p], Plane::Y);
            assert_eq!(b.planes[2 * p + 1], Plane::Z);
            assert_eq!(b.frequencies_hz[2 * p], b.frequencies_hz[2 * p + 1]);
        }
        // Labels: a y mode moves only uy, sy; a z mode only uz, sz.
        for (c, p) in b.planes.iter().enumerate() {
            let allowed: &[Dof] = match p {
                Plane::Y => &[Dof::Uy, Dof::Sy],
                Plane::Z => &[Dof::Uz, Dof::Sz],
                _ => unreachable!(),
            };
            for n in 0..t.n_nodes() {
                for d in Dof::ALL {
                    if !allowed.contains(&d) {
                        assert_eq!(b.shapes[(dof_index(n, d), c)], 0.0);
                    }
                }
            }
            // Constrained DOFs are zero.
            for d in Dof::ALL {
                assert_eq!(b.shapes[(dof_index(0, d), c)], 0.0);
            }
        }
        // Independent orthonormality with the assembled M.
        let (k, m) = beam::assemble(&t);
        let g = b.shapes.transpose() * &m * &b.shapes;
        let err = (g - DMatrix::<f64>::identity(48, 48)).amax();
        println!(
            "orthonormality max |Phi^T M Phi - I| = {err:e}, stored {:e}",
            b.max_orthonormality_error
        );
        assert!(err < 1e-10);
        // Independent SI residual on the free rows (node 0 clamped).
        let free: Vec<usize> = (DOF_PER_NODE..t.n_dofs()).collect();
        let mut worst = 0.0f64;
        for c in 0..48 {
            let lam = b.omega_rad_per_s[c].powi(2);
            let phi = b.shapes.column(c);
            let kp = (&k * phi).select_rows(&free);
            let mp = (&m * phi).select_rows(&free);
            let r = (&kp - &mp * lam).norm() / (kp.norm() + lam * mp.norm());
            worst = worst.max(r);
        }
        println!("SI residual worst {worst:e}, stored {:e}", b.max_residual);
        assert!(worst < 1e-8);
        assert!(b.max_residual < 1e-8);
    }

    #[test]
    fn too_many_modes_is_an_error() {
        let t = cantilever(0.617, 30);
        match unconstrained_modes(&t, &[], &per_plane(100)) {
            Err(ModalError::NotEnoughModes {
                plane,
                requested,
                available,
            }) => {
                assert_eq!((plane, requested, available), ("y", 100, 60));
            }
            other => panic!("expected NotEnoughModes, got {other:?}"),
        }
        let sel = ModeSelection {
            flexural: FlexuralCount::Total(121),
            axial: 0,
            torsion: 0,
        };
        assert!(matches!(
            unconstrained_modes(&t, &[], &sel),
            Err(ModalError::NotEnoughModes { plane: "flexural", .. })
        ));
        let sel = ModeSelection {
            flexural: FlexuralCount::PerPlane(1),
            axial: 31,
            torsion: 0,
        };
        assert!(matches!(
            unconstrained_modes(&t, &[], &sel),
            Err(ModalError::NotEnoughModes { plane: "axial", .. })
        ));
    }

    #[test]
    fn corrupted_tubes_are_errors_not_panics() {
        let good = cantilever(0.617, 30);
        let mut t = good.clone();
        t.youngs_modulus_pa = -1.0;
        assert!(matches!(
            unconstrained_modes(&t, &[], &per_plane(2)),
            Err(ModalError::InvalidTube(_))
        ));
        let mut t = good.clone();
        t.mass_per_length_kg_per_m = f64::NAN;
        assert!(matches!(
            unconstrained_modes(&t, &[], &per_plane(2)),
            Err(ModalError::InvalidTube(_))
        ));
        let mut t = good.clone();
        t.node_x_m[5] = t.node_x_m[4];
        assert!(matches!(
            unconstrained_modes(&t, &[], &per_plane(2)),
            Err(ModalError::InvalidTube(_))
        ));
        let mut t = good.clone();
        t.constraints.pop();
        assert!(matches!(
            unconstrained_modes(&t, &[], &per_plane(2)),
            Err(ModalError::InvalidTube(_))
        ));
        let e = unconstrained_modes(&good, &[(31, NodeConstraint::PINNED)], &per_plane(2)).unwrap_err();
        assert!(matches!(
            e,
            ModalError::ConstraintNodeOutOfRange { node: 31, n_nodes: 31 }
        ));
        println!("{e}");
    }

    #[test]
    fn total_count_merges_planes_y_first() {
        let t = cantilever(0.617, 30);
        let sel = ModeSelection {
            flexural: FlexuralCount::Total(3),
            axial: 0,
            torsion: 0,
        };
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        assert_eq!(b.planes, vec![Plane::Y, Plane::Z, Plane::Y]);
        assert_eq!(b.frequencies_hz[0], b.frequencies_hz[1]);
        assert!(b.frequencies_hz[2] > 6.0 * b.frequencies_hz[0]);
        // Extra constraint united with the clamp changes nothing.
        let b2 = unconstrained_modes(&t, &[(0, NodeConstraint::PINNED)], &sel).unwrap();
        assert_eq!(b.frequencies_hz, b2.frequencies_hz);
    }

    /// A constraint acting in y only: the z plane is solved on its own and
    /// keeps the cantilever frequencies while y becomes clamped-pinned.
    #[test]
    fn planes_with_different_constraints_are_solved_separately() {
        let t = cantilever(0.617, 30);
        let mut y_only = NodeConstraint::FREE;
        y_only.fixed[Dof::Uy as usize] = true;
        let b = unconstrained_modes(&t, &[(30, y_only)], &per_plane(3)).unwrap();
        let fy = plane_freqs(&b, Plane::Y);
        let fz = plane_freqs(&b, Plane::Z);
        let l = 0.617;
        check_rel(
            "y pinned at tip",
            &fy,
            &[3.9266, 7.0686, 10.2102].map(|bl| analytic(bl, l)),
            1e-3,
        );
        check_rel(
            "z free at tip",
            &fz,
            &[1.8751, 4.6941, 7.8548].map(|bl| analytic(bl, l)),
            1e-3,
        );
    }

    /// Free-free tube: two rigid modes per plane at exactly 0 Hz, then the
    /// free-free beta L = 4.7300, 7.8532; rigid axial and torsion modes too.
    #[test]
    fn free_free_tube_has_rigid_modes() {
        let t = tube(0.617, 30);
        let sel = ModeSelection {
            flexural: FlexuralCount::PerPlane(4),
            axial: 2,
            torsion: 2,
        };
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        let fy = plane_freqs(&b, Plane::Y);
        assert_eq!(&fy[..2], &[0.0, 0.0]);
        check_rel(
            "free-free",
            &fy[2..],
            &[analytic(4.7300, 0.617), analytic(7.8532, 0.617)],
            1e-3,
        );
        assert_eq!(plane_freqs(&b, Plane::Axial)[0], 0.0);
        assert_eq!(plane_freqs(&b, Plane::Torsion)[0], 0.0);
        println!(
            "free-free residual {:e}, ortho {:e}",
            b.max_residual, b.max_orthonormality_error
        );
        assert!(default_time_step(&b).is_finite());
    }

    #[test]
    fn axial_and_torsion_modes_of_clamped_free_rod() {
        let l = 0.617;
        let t = cantilever(l, 30);
        let sel = ModeSelection {
            flexural: FlexuralCount::PerPlane(0),
            axial: 2,
            torsion: 2,
        };
        let b = unconstrained_modes(&t, &[], &sel).unwrap();
        let s = section();
        let c_ax = (E * s.area_m2 / M).sqrt();
        let g = E / (2.0 * (1.0 + t.poisson_ratio));
        let c_t = (g * s.torsion_constant_m4 / t.torsional_inertia_kg_m).sqrt();
        let f = |n: f64, c: f64| (2.0 * n - 1.0) / (4.0 * l) * c;
        check_rel(
            "axial",
            &plane_freqs(&b, Plane::Axial),
            &[f(1.0, c_ax), f(2.0, c_ax)],
            5e-3,
        );
        check_rel(
            "torsion",
            &plane_freqs(&b, Plane::Torsion),
            &[f(1.0, c_t), f(2.0, c_t)],
            5e-3,
        );
        // Axial mode moves only ux, torsion only rx.
        for (c, p) in b.planes.iter().enumerate() {
            let d = if *p == Plane::Axial { Dof::Ux } else { Dof::Rx };
            for n in 0..t.n_nodes() {
                for other in Dof::ALL {
                    if other != d {
                        assert_eq!(b.shapes[(dof_index(n, other), c)], 0.0);
                    }
                }
            }
        }
        // Joint acceptances of axial / torsion modes are 0.
        assert!(joint_acceptances(&t, &b, (0.0, l)).iter().all(|&j| j == 0.0));
        // Unit-peak modal mass of the first clamped-free rod mode
        // sin(pi x / 2L): m L / 2 (axial, kg) and I_t L / 2 (torsion, kg m^2).
        for (c, p) in b.planes.iter().enumerate().filter(|(c, _)| *c < 2) {
            let want = match p {
                Plane::Axial => M * l / 2.0,
                _ => t.torsional_inertia_kg_m * l / 2.0,
            };
            let got = b.modal_mass_unit_peak(c);
            let rel = (got / want - 1.0).abs();
            println!("{p} unit-peak modal mass {got:e} vs {want:e}: rel {rel:e}");
            assert!(rel < 1e-3);
        }
    }

    /// 3-point Gauss on 8 sub-intervals per element (a rule independent of
    /// the 4-point one in `line_load_vector`) of the Hermite interpolant.
    fn integrate_mode(t: &Tube, b: &ModalBasis, c: usize, x0: f64, x1: f64, square: bool) -> f64 {
        let g3 = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let w3 = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
        let (w, s) = match b.planes[c] {
            Plane::Y => (Dof::Uy, Dof::Sy),
            _ => (Dof::Uz, Dof::Sz),
        };
        let mut sum = 0.0;
        for e in 0..t.n_elements() {
            let (xa, xb) = (t.node_x_m[e], t.node_x_m[e + 1]);
            let le = xb - xa;
            let q = [
                b.shapes[(dof_index(e, w), c)],
                b.shapes[(dof_index(e, s), c)],
                b.shapes[(dof_index(e + 1, w), c)],
                b.shapes[(dof_index(e + 1, s), c)],
            ];
            for sub in 0..8 {
                let sa = xa + le * sub as f64 / 8.0;
                let sb = xa + le * (sub + 1) as f64 / 8.0;
                let (a, bb) = (sa.max(x0), sb.min(x1));
                if bb <= a {
                    continue;
                }
                for (gx, gw) in g3.iter().zip(w3) {
                    let x = 0.5 * (a + bb) + 0.5 * (bb - a) * gx;
                    let n = crate::shape::hermite((x - xa) / le, le);
                    let v: f64 = n.iter().zip(q).map(|(n, q)| n * q).sum();
                    sum += 0.5 * (bb - a) * gw * if square { v * v } else { v };
                }
            }
        }
        sum
    }

    #[test]
    fn joint_acceptance_matches_direct_integration() {
        let l = 0.617;
        let t = cantilever(l, 30);
        let b = unconstrained_modes(&t, &[], &per_plane(3)).unwrap();
        let mut worst = 0.0f64;
        for span in [(0.0, l), (0.1234, 0.4321), (0.3, 0.9)] {
            let j = joint_acceptances(&t, &b, span);
            for (c, &jc) in j.iter().enumerate() {
                let norm = integrate_mode(&t, &b, c, 0.0, l, true);
                let direct = integrate_mode(&t, &b, c, span.0, span.1.min(l), false) * (l / norm).sqrt() / l;
                let rel = ((jc - direct) / direct).abs();
                worst = worst.max(rel);
                assert!(rel < 1e-10, "span {span:?} mode {c}: {jc} vs {direct}");
            }
        }
        println!("joint acceptance vs direct integration: worst rel {worst:e}");
        // Classical cantilever values for the full span: 2 sigma_n / beta_n L.
        let j = joint_acceptances(&t, &b, (0.0, l));
        let want = [2.0 * 0.734_096 / 1.875_104, 2.0 * 1.018_466 / 4.694_091];
        let rel1 = (j[0].abs() / want[0] - 1.0).abs();
        let rel2 = (j[2].abs() / want[1] - 1.0).abs();
        println!(
            "J1 {} (want {}), J2 {} (want {}); rel {rel1:e} {rel2:e}",
            j[0], want[0], j[2], want[1]
        );
        assert!(rel1 < 1e-4 && rel2 < 1e-4);
        assert_eq!(j[0], j[1]);
    }

    #[test]
    fn participation_time_step_and_modal_mass() {
        let l = 0.617;
        let t = cantilever(l, 30);
        let b = unconstrained_modes(&t, &[], &per_plane(4)).unwrap();
        let f_hi = *b.frequencies_hz.last().unwrap();
        assert!((default_time_step(&b) - 0.1 / f_hi).abs() < 1e-18);
        // Participation of a tip force along y: phi_i(tip) for y modes only.
        let mut load = DVector::zeros(t.n_dofs());
        load[dof_index(30, Dof::Uy)] = 1.0;
        let p = modal_participation(&b, &load);
        for (c, &pc) in p.iter().enumerate() {
            let want = if b.planes[c] == Plane::Y {
                b.shapes[(dof_index(30, Dof::Uy), c)]
            } else {
                0.0
            };
            assert_eq!(pc, want);
        }
        // Cantilever mode 1 normalised to unit tip displacement has modal
        // mass m L / 4.
        let mm = b.modal_mass_unit_peak(0);
        let rel = (mm / (M * l / 4.0) - 1.0).abs();
        println!("unit-peak modal mass {mm} vs m L/4 {}: rel {rel:e}", M * l / 4.0);
        assert!(rel < 1e-4);
    }

    #[test]
    fn performance_30_elements() {
        let t = cantilever(0.617, 30);
        let sel = ModeSelection {
            flexural: FlexuralCount::PerPlane(10),
            axial: 2,
            torsion: 2,
        };
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t0 = std::time::Instant::now();
            let b = unconstrained_modes(&t, &[(29, NodeConstraint::PINNED)], &sel).unwrap();
            best = best.min(t0.elapsed().as_secs_f64());
            assert_eq!(b.n_modes(), 24);
        }
        println!("unconstrained_modes, 30 elements: {:.3} ms", best * 1e3);
        assert!(best < 0.05);
    }
}
