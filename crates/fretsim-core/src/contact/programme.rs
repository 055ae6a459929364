//! The data of a support's Coulomb programme ([`super::coulomb`]): the
//! free velocities `b = P vel` and the coupling `A = (2/dt) P G P^T` of the
//! force-balance contacts, `P` their sliding-velocity rows over the moving
//! DOFs and `G` the step flexibility there (m/N), `vel = v + (2/dt) G df`
//! the velocity the DOFs would have with the forces known so far (m/s).
//!
//! The products run on arrays of fixed size, so that the compiler keeps
//! them in registers and vectorises them: the moving DOFs padded with zeros
//! to one of [`PADDED_DOFS`] (which adds exact zeros to every sum), or, when
//! `G` couples no DOF of one bending plane with one of the other (flexural
//! modes grouped by plane), each plane's `(u, s)` DOFs on their own, at half
//! the flops.

use super::{dot, MAX_SUPPORT_DOFS};

/// Padded DOF counts of the Coulomb programme's dense kernels: a support's
/// moving DOFs, padded with zeros to the next of these, run in
/// fixed-length loops on registers (the compiler vectorises them).
pub(super) const PADDED_DOFS: [usize; 5] = [4, 8, 12, 16, MAX_SUPPORT_DOFS];

/// The smallest of [`PADDED_DOFS`] that holds `n` DOFs.
pub(super) fn padded_dofs(n: usize) -> usize {
    PADDED_DOFS.into_iter().find(|&p| p >= n).unwrap_or(MAX_SUPPORT_DOFS)
}

/// The data of a support's Coulomb programme ([`super::coulomb`]) on its moving
/// DOFs, padded with zeros to `N` (one of [`PADDED_DOFS`]): the step
/// flexibility `g` (`N x N`), the contacts' sliding-velocity rows `P`
/// (`nn x N`), the force change `df` of this evaluation and the
/// velocities `v`.
pub(super) struct CoulombTerms<'a> {
    pub(super) g: &'a [f64],
    pub(super) rows: &'a [f64],
    pub(super) df: &'a [f64],
    pub(super) v: &'a [f64],
    pub(super) two_over_dt: f64,
}

impl CoulombTerms<'_> {
    /// `A = (2/dt) P G P^T` into `a` (`nn x nn`) and `b = P vel` into `b`,
    /// with `vel = v + (2/dt) G df` the velocity the DOFs would have with
    /// the forces known so far. (The zero padding adds exact zeros to
    /// every sum: the numbers are those of the unpadded products.)
    #[inline(always)]
    pub(super) fn form<const N: usize>(&self, a: &mut [f64], b: &mut [f64]) {
        let nn = b.len();
        let g = self.g[..N * N].as_chunks::<N>().0;
        let rows = self.rows[..nn * N].as_chunks::<N>().0;
        // G df by columns (G is symmetric): independent lanes, no long
        // dependency chain of a row dot product
        let mut v: [f64; N] = sym_times(g, &self.df[..N]);
        for (x, &vk) in v.iter_mut().zip(&self.v[..N]) {
            *x = vk + self.two_over_dt * *x;
        }
        for (jb, rb) in rows.iter().enumerate() {
            let gr: [f64; N] = sym_times(g, rb);
            // A is symmetric: the upper triangle, mirrored
            for ia in 0..=jb {
                let x = self.two_over_dt * dot(&rows[ia], &gr);
                a[ia * nn + jb] = x;
                a[jb * nn + ia] = x;
            }
            b[jb] = dot(rb, &v);
        }
    }

    /// [`CoulombTerms::form`] for moving DOFs split into the two bending
    /// planes, `H` each, `G` block diagonal (`g` its two `H x H` blocks):
    /// every product is the sum of the planes' own.
    #[inline(always)]
    pub(super) fn form_planes<const H: usize>(&self, a: &mut [f64], b: &mut [f64]) {
        let nn = b.len();
        let gy = self.g[..H * H].as_chunks::<H>().0;
        let gz = self.g[H * H..2 * H * H].as_chunks::<H>().0;
        let rows = self.rows[..nn * 2 * H].as_chunks::<H>().0;
        let (ry, rz) = (|k: usize| &rows[2 * k], |k: usize| &rows[2 * k + 1]);
        let mut vy: [f64; H] = sym_times(gy, &self.df[..H]);
        let mut vz: [f64; H] = sym_times(gz, &self.df[H..2 * H]);
        for (x, &vk) in vy.iter_mut().chain(vz.iter_mut()).zip(&self.v[..2 * H]) {
            *x = vk + self.two_over_dt * *x;
        }
        for jb in 0..nn {
            let gry: [f64; H] = sym_times(gy, ry(jb));
            let grz: [f64; H] = sym_times(gz, rz(jb));
            // A is symmetric: the upper triangle, mirrored
            for ia in 0..=jb {
                let x = self.two_over_dt * (dot(ry(ia), &gry) + dot(rz(ia), &grz));
                a[ia * nn + jb] = x;
                a[jb * nn + ia] = x;
            }
            b[jb] = dot(ry(jb), &vy) + dot(rz(jb), &vz);
        }
    }
}

/// `G x` for a symmetric `G` (`N` rows), as a sum of scaled columns
/// skipping the zero entries of `x`.
#[inline(always)]
fn sym_times<const N: usize>(g: &[[f64; N]], x: &[f64]) -> [f64; N] {
    let mut out = [0.0; N];
    for (gj, &c) in g.iter().zip(x) {
        if c != 0.0 {
            for (o, &gji) in out.iter_mut().zip(gj) {
                *o += gji * c;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-plane products of the Coulomb programme equal the full ones
    /// when `G` couples no DOF of one bending plane with one of the other:
    /// a random block-diagonal `G` of SI scale (m/N) over three nodes'
    /// `(u_y, s_y)` and `(u_z, s_z)`, two contacts' rows, force changes and
    /// velocities, through both.
    #[test]
    fn per_plane_products_equal_the_full_ones() {
        const H: usize = 6;
        let mut rnd = super::super::test_uniform(0x853c_49e6_748f_ea9bu64);
        // symmetric blocks B B^T, 1e-9 m/N
        let mut block = || {
            let m: Vec<f64> = (0..H * H).map(|_| rnd()).collect();
            let mut g = vec![0.0; H * H];
            for i in 0..H {
                for j in 0..H {
                    g[i * H + j] = 1e-9 * (0..H).map(|k| m[i * H + k] * m[j * H + k]).sum::<f64>();
                }
            }
            g
        };
        let (gy, gz) = (block(), block());
        let mut full = vec![0.0; 4 * H * H];
        for i in 0..H {
            for j in 0..H {
                full[i * 2 * H + j] = gy[i * H + j];
                full[(H + i) * 2 * H + H + j] = gz[i * H + j];
            }
        }
        let packed: Vec<f64> = gy.iter().chain(&gz).copied().collect();
        let nn = 4;
        let rows: Vec<f64> = (0..nn * 2 * H).map(|_| rnd()).collect();
        let df: Vec<f64> = (0..2 * H).map(|_| 0.1 * rnd()).collect();
        let v: Vec<f64> = (0..2 * H).map(|_| 1e-3 * rnd()).collect();
        let terms = |g| CoulombTerms {
            g,
            rows: &rows,
            df: &df,
            v: &v,
            two_over_dt: 8e4,
        };
        let (mut a1, mut b1) = (vec![0.0; nn * nn], vec![0.0; nn]);
        let (mut a2, mut b2) = (vec![0.0; nn * nn], vec![0.0; nn]);
        terms(&full[..]).form::<{ 2 * H }>(&mut a1, &mut b1);
        terms(&packed[..]).form_planes::<H>(&mut a2, &mut b2);
        let amax = a1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let bmax = b1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(amax > 0.0 && bmax > 0.0);
        for (x, y) in a1.iter().zip(&a2) {
            assert!((x - y).abs() <= 1e-13 * amax, "A: {x:e} vs {y:e}");
        }
        for (x, y) in b1.iter().zip(&b2) {
            assert!((x - y).abs() <= 1e-13 * bmax, "b: {x:e} vs {y:e}");
        }
        // and A is (2/dt) P G P^T by its definition
        for i in 0..nn {
            for j in 0..nn {
                let gp: Vec<f64> = (0..2 * H)
                    .map(|r| (0..2 * H).map(|c| full[r * 2 * H + c] * rows[j * 2 * H + c]).sum())
                    .collect();
                let want = 8e4 * (0..2 * H).map(|r| rows[i * 2 * H + r] * gp[r]).sum::<f64>();
                assert!((a2[i * nn + j] - want).abs() <= 1e-12 * amax, "A[{i}][{j}]");
            }
        }
    }
}
