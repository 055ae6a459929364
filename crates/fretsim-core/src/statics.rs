//! Static equilibrium of the supported tube: the initial state of the
//! nonlinear run under a static load that presses the tube onto its
//! supports.
//!
//! The free tube's static deflection under the mean forcing,
//! `q_i = Q_mean,i / omega_i^2`, is where the support-inactive run starts.
//! Where the static drag presses the tube onto a support, it lies far
//! inside the support (the HWD05 cantilever's drag deflection at the
//! lattice, 91 um with Cd = 1, is 37 times the clearance of the pressed
//! benchmark, 2.43e-6 m), and a run
//! started there begins with a violent release of that penetration. The
//! nonlinear run starts instead from the equilibrium of the modal
//! stiffness, the mean forcing and the supports' normal forces at rest:
//!
//! `omega_i^2 q_i = Q_mean,i + phi_c,i^T f_c`,  `f_c = N(Phi_c q)`,
//!
//! condensed on the contact DOFs with the static flexibility
//! `G_s = Phi_c diag(1 / omega_i^2) Phi_c^T` (elastic modes):
//! `R(f) = N(u_0 + G_s f) - f = 0`, `u_0 = Phi_c q_free`, where `N` are the
//! normal forces of the supports' contact law at zero velocity (no damping
//! term, no friction: the tube is taken as seated without friction, the
//! state a tube settles to under vibration). The solve is Newton's method
//! on `R` with a forward-difference Jacobian over the DOFs some mode moves
//! and a backtracking line search on `|R|`, to `|R| <= 1e-10 |f|`. A
//! contact law with a force jump (the `"hwd05"` edge switch) may have no
//! exact equilibrium; the caller then keeps the free deflection and warns.

use crate::contact::SupportContact;

/// Relative force residual the static equilibrium is solved to.
pub const STATIC_TOLERANCE: f64 = 1e-10;
/// Newton iteration cap of the static solve.
pub const STATIC_MAX_ITER: u32 = 60;

/// The static equilibrium of [`supported_static_deflection`].
#[derive(Debug, Clone)]
pub struct StaticEquilibrium {
    /// Modal displacements at equilibrium.
    pub q: Vec<f64>,
    /// The supports' normal forces there, per contact DOF (N or N m).
    pub force: Vec<f64>,
    /// Newton iterations (0 when no support touches the free deflection).
    pub iterations: u32,
    /// `|R| / |f|` at the end.
    pub relative_residual: f64,
    /// `relative_residual <= STATIC_TOLERANCE`.
    pub converged: bool,
}

impl StaticEquilibrium {
    /// The tube resting where `q` puts it with no support force on any of
    /// its `n_contact_dofs` contact DOFs: the free deflection, reached
    /// without iterating.
    pub fn unsupported(q: Vec<f64>, n_contact_dofs: usize) -> StaticEquilibrium {
        StaticEquilibrium {
            q,
            force: vec![0.0; n_contact_dofs],
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        }
    }
}

/// Normal forces of every support at the contact DOFs `u`, at rest.
fn normal_forces(supports: &mut [SupportContact], offsets: &[usize], u: &[f64], f: &mut [f64]) {
    let zero = vec![0.0; u.len()];
    for (k, s) in supports.iter_mut().enumerate() {
        let (a, b) = (offsets[k], offsets[k + 1]);
        s.evaluate_normal(&u[a..b], &zero[a..b], &mut f[a..b]);
    }
}

/// The static equilibrium of the tube on its supports from the free
/// tube's static deflection `q_free` (module docs): `omega` the modes'
/// circular frequencies (rad/s), `shapes` the mode shapes at the contact
/// DOFs (row major, `n_c x n_modes`), `offsets` each support's first
/// contact DOF (and the total last), as the integrator takes them. The
/// supports' outputs are those of the last evaluation on return; their
/// friction memory is untouched.
pub fn supported_static_deflection(
    omega: &[f64],
    shapes: &[f64],
    offsets: &[usize],
    q_free: &[f64],
    supports: &mut [SupportContact],
) -> StaticEquilibrium {
    let nm = omega.len();
    let nc = *offsets.last().unwrap_or(&0);
    assert_eq!(shapes.len(), nc * nm, "contact shapes are n_c x n_modes");
    assert_eq!(q_free.len(), nm);
    let row = |c: usize| &shapes[c * nm..(c + 1) * nm];
    let elastic = |i: usize| omega[i] > 0.0;
    let u0: Vec<f64> = (0..nc)
        .map(|c| row(c).iter().zip(q_free).map(|(p, q)| p * q).sum())
        .collect();
    let mut f_eval = vec![0.0; nc];
    normal_forces(supports, offsets, &u0, &mut f_eval);
    let mut result = StaticEquilibrium::unsupported(q_free.to_vec(), nc);
    if f_eval.iter().all(|&x| x == 0.0) {
        return result;
    }
    // the DOFs some elastic mode moves, and G_s over them
    let active: Vec<usize> = (0..nc)
        .filter(|&c| (0..nm).any(|i| elastic(i) && row(c)[i] != 0.0))
        .collect();
    let na = active.len();
    let gs = nalgebra::DMatrix::from_fn(na, na, |i, j| {
        let (a, b) = (row(active[i]), row(active[j]));
        (0..nm)
            .filter(|&k| elastic(k))
            .map(|k| a[k] * b[k] / (omega[k] * omega[k]))
            .sum::<f64>()
    });
    let mut u = vec![0.0; nc];
    // R(f) and |R|^2, |N|^2 for the force f over the active DOFs
    let mut residual = |f: &[f64], supports: &mut [SupportContact], n_out: &mut [f64]| -> (f64, f64) {
        u.copy_from_slice(&u0);
        for (i, &a) in active.iter().enumerate() {
            u[a] += (0..na).map(|j| gs[(i, j)] * f[j]).sum::<f64>();
        }
        normal_forces(supports, offsets, &u, n_out);
        let mut r2 = 0.0;
        let mut n2 = 0.0;
        for (i, &a) in active.iter().enumerate() {
            r2 += (n_out[a] - f[i]).powi(2);
            n2 += n_out[a].powi(2);
        }
        (r2, n2)
    };
    let mut f = vec![0.0; na];
    let mut n_f = vec![0.0; nc];
    let (mut r2, mut n2) = residual(&f, supports, &mut n_f);
    let mut trial = vec![0.0; na];
    let mut n_trial = vec![0.0; nc];
    let mut it = 0;
    let tol2 = |n2: f64| STATIC_TOLERANCE * STATIC_TOLERANCE * n2;
    while r2 > tol2(n2) && it < STATIC_MAX_ITER {
        it += 1;
        let fmax = f
            .iter()
            .chain(active.iter().map(|&a| &n_f[a]))
            .fold(0.0f64, |m, x| m.max(x.abs()));
        // J = I - dN/df by forward differences
        let mut jac = nalgebra::DMatrix::<f64>::identity(na, na);
        for j in 0..na {
            let h = 1e-7 * f[j].abs().max(1e-4 * fmax).max(1e-300);
            trial.copy_from_slice(&f);
            trial[j] += h;
            residual(&trial, supports, &mut n_trial);
            for (i, &a) in active.iter().enumerate() {
                jac[(i, j)] -= (n_trial[a] - n_f[a]) / h;
            }
        }
        let rhs = nalgebra::DVector::from_fn(na, |i, _| n_f[active[i]] - f[i]);
        let Some(step) = jac.lu().solve(&rhs) else {
            break;
        };
        let r0 = r2.sqrt();
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            for i in 0..na {
                trial[i] = f[i] + alpha * step[i];
            }
            let (rt, nt) = residual(&trial, supports, &mut n_trial);
            if rt.sqrt() <= (1.0 - 1e-4 * alpha) * r0 || rt <= tol2(nt) {
                f.copy_from_slice(&trial);
                n_f.copy_from_slice(&n_trial);
                (r2, n2) = (rt, nt);
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    // the supports' outputs of the accepted iterate
    residual(&f, supports, &mut n_f);
    result.iterations = it;
    result.relative_residual = if n2 > 0.0 { (r2 / n2).sqrt() } else { 0.0 };
    result.converged = r2 <= tol2(n2);
    for (i, &a) in active.iter().enumerate() {
        result.force[a] = f[i];
    }
    for (k, q) in result.q.iter_mut().enumerate() {
        if elastic(k) {
            let gen: f64 = active.iter().zip(&f).map(|(&a, fa)| row(a)[k] * fa).sum();
            *q += gen / (omega[k] * omega[k]);
        }
    }
    result
}
