//! The Coulomb friction problem of one Newmark step, for the force-balance
//! model (HWD05 Eqs. 14-15, Tan & Rogers 1996), solved as a convex
//! quadratic programme.
//!
//! Within a step the sliding velocity of the contact points at the step's
//! end is affine in their friction forces `x` (2 components per contact,
//! `[f_t, f_a]`, N):
//!
//! `v = b + A x`, `A = (2/dt) P G P^T`,
//!
//! with `G` the step flexibility of the contact DOFs (m/N), `P` the
//! contacts' sliding-velocity rows and `b` (m/s) the velocity the contact
//! points would have with every other force of the step. `A` is symmetric
//! positive semi-definite. Coulomb's law with maximal dissipation asks, for
//! every contact `i`, either `v_i = 0` with `|x_i| <= r_i` (stick) or
//! `x_i = -r_i v_i / |v_i|` (slip), `r_i` the friction capacity `mu Fn_i`.
//! These are exactly the optimality conditions of
//!
//! `minimise 1/2 x^T A x + b^T x  subject to |x_i| <= r_i`,
//!
//! since the gradient of the objective is `v`: at the optimum `-v_i` lies in
//! the normal cone of the disc at `x_i`. The programme is convex, so it has
//! a solution, and `v` is unique. Every contact then dissipates:
//! `-x_i . v_i = r_i |v_i| >= 0`. The force balance of Eq. (14) is the
//! interior case (`v_i = 0`), and a contact whose balancing force exceeds
//! the capacity slides at the capacity against its own end-of-step sliding
//! velocity, whatever the other contacts do. Near-duplicate contact rows
//! (two contacts the modes cannot tell apart) make `A` singular, which the
//! programme tolerates: the forces may then be shared arbitrarily between
//! them but the velocities and the dissipation are unique.
//!
//! Method: block Gauss-Seidel over the contacts; each 2 x 2 block is the
//! trust-region problem `min 1/2 x^T H x + g^T x, |x| <= r`, solved exactly
//! through the eigen decomposition of `H` and Newton's method on the
//! secular equation. The sweeps are warm-started from the previous
//! iteration's forces.

// Small dense index kernels read better with explicit indices.
#![allow(clippy::needless_range_loop)]

/// Largest relative change of the forces between two sweeps at which the
/// block Gauss-Seidel iteration stops.
const SWEEP_TOLERANCE: f64 = 1e-11;
/// Sweep cap (reached only for nearly singular couplings; the result is
/// still feasible, every force within its disc, and dissipative up to the
/// unconverged residual: a sticking contact may keep an end velocity of
/// about 1e-5 of its free velocity, whose power has either sign).
const MAX_SWEEPS: usize = 2000;
/// Over-relaxation factor of the sweeps (1: plain block Gauss-Seidel).
const RELAXATION: f64 = 1.3;
/// Contacts of one Coulomb problem whose scratch lives on the stack (more
/// are solved by the sweeps alone).
const STACK_CONTACTS: usize = 8;
/// Contacts up to which [`fixed_sets`] runs (a lattice has four bars; its
/// stack scratch, zeroed at every call, grows with the square).
const FIXED_SET_CONTACTS: usize = 4;
/// Relative residual at which the active-set Newton iteration stops.
const NEWTON_TOLERANCE: f64 = 1e-11;
/// Sweeps between two active-set Newton attempts.
const SWEEPS_PER_ROUND: usize = 4;

/// Solve `min 1/2 x^T H x + g^T x, |x| <= r` for a symmetric positive
/// semi-definite 2 x 2 `H = [[h00, h01], [h01, h11]]`.
pub fn disc_block(h: [f64; 3], g: [f64; 2], r: f64) -> [f64; 2] {
    let mut mu = f64::NAN;
    disc_block_from(h, g, r, &mut mu)
}

/// [`disc_block`] with the secular equation's multiplier `mu` of a previous
/// solve as the starting guess (NaN: none); `mu` is updated (NaN when the
/// solution is interior).
pub fn disc_block_from(h: [f64; 3], g: [f64; 2], r: f64, mu_guess: &mut f64) -> [f64; 2] {
    let guess = *mu_guess;
    *mu_guess = f64::NAN;
    if r <= 0.0 {
        return [0.0, 0.0];
    }
    let (h00, h01, h11) = (h[0], h[1], h[2]);
    // eigen decomposition: H = Q diag(l1, l2) Q^T, l1 >= l2
    let tr = 0.5 * (h00 + h11);
    let dd = 0.5 * (h00 - h11);
    let disc = (dd * dd + h01 * h01).sqrt();
    let l1 = (tr + disc).max(0.0);
    let l2 = (tr - disc).max(0.0);
    // eigenvector of l1
    let (c, s) = if disc == 0.0 {
        (1.0, 0.0)
    } else if dd >= 0.0 {
        let (x, y) = (dd + disc, h01);
        let n = (x * x + y * y).sqrt();
        (x / n, y / n)
    } else {
        let (x, y) = (h01, disc - dd);
        let n = (x * x + y * y).sqrt();
        (x / n, y / n)
    };
    // g in the eigen basis
    let g1 = c * g[0] + s * g[1];
    let g2 = -s * g[0] + c * g[1];
    let scale = l1.max(f64::MIN_POSITIVE);
    let tiny = 1e-14 * scale;
    let back = |y1: f64, y2: f64| [c * y1 - s * y2, s * y1 + c * y2];
    // unconstrained minimiser, when it exists and fits
    if l2 > tiny {
        let (y1, y2) = (-g1 / l1, -g2 / l2);
        if y1 * y1 + y2 * y2 <= r * r {
            return back(y1, y2);
        }
    } else if g2.abs() <= 1e-14 * g1.abs().max(f64::MIN_POSITIVE) || g2 == 0.0 {
        // singular direction with no load along it: a 1D problem
        let y1 = if l1 > tiny {
            (-g1 / l1).clamp(-r, r)
        } else {
            -r * g1.signum()
        };
        return back(y1, 0.0);
    }
    // boundary: y(mu) = -g / (l + mu), |y(mu)| = r, mu > 0
    let gn = (g1 * g1 + g2 * g2).sqrt();
    // bracket: |y(mu_hi)| <= gn / mu_hi = r
    let mut lo = 0.0f64;
    let mut hi = gn / r;
    // Newton on phi(mu) = 1/|y| - 1/r (concave, increasing), from the
    // upper end of the bracket, safeguarded by bisection
    let mut mu = if guess > lo && guess < hi { guess } else { hi };
    for _ in 0..100 {
        let a1 = l1 + mu;
        let a2 = l2 + mu;
        if a1 <= 0.0 || a2 <= 0.0 {
            mu = 0.5 * (lo + hi);
            continue;
        }
        let y1 = g1 / a1;
        let y2 = g2 / a2;
        let n = (y1 * y1 + y2 * y2).sqrt();
        let phi = 1.0 / n - 1.0 / r;
        if phi.abs() * r <= 1e-15 {
            break;
        }
        if phi > 0.0 {
            hi = mu;
        } else {
            lo = mu;
        }
        // d|y|/dmu = -(y1^2/a1 + y2^2/a2) / n ; dphi/dmu = -(d|y|/dmu)/n^2
        let dn = -(y1 * y1 / a1 + y2 * y2 / a2) / n;
        let dphi = -dn / (n * n);
        let mut next = mu - phi / dphi;
        if !(next > lo && next < hi && next.is_finite()) {
            next = 0.5 * (lo + hi);
        }
        if hi - lo <= 1e-14 * hi {
            mu = next;
            break;
        }
        mu = next;
    }
    *mu_guess = mu;
    let y1 = -g1 / (l1 + mu);
    let y2 = -g2 / (l2 + mu);
    // land exactly on the circle
    let n = (y1 * y1 + y2 * y2).sqrt();
    let k = if n > 0.0 { r / n } else { 0.0 };
    back(y1 * k, y2 * k)
}

/// Solve the step's Coulomb programme (see the module docs) for `m`
/// contacts: `a` is `A` (2m x 2m, row major), `b` the free velocities (2m),
/// `r` the capacities (m). `x` holds the starting forces on entry (any;
/// they are clipped to the discs) and the solution on return. Returns the
/// number of block Gauss-Seidel sweeps (0 when the active-set Newton step
/// from the starting forces solved it).
///
/// First an active-set Newton solve: the contacts at their capacity in `x`
/// slide, the others stick, and the optimality conditions of that guess
/// (`v_i = 0` for sticking contacts; `v_i + l_i x_i = 0`, `|x_i| = r_i`,
/// `l_i >= 0` for sliding ones) are solved by Newton's method. When the
/// guess is right (it usually is, from the previous iteration's forces)
/// this is exact in two or three iterations. Otherwise, or when `A` is
/// singular, the sweeps solve it from there.
pub fn solve(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64]) -> usize {
    clip_to_discs(r, x);
    if all_sliding(a, b, r, x) || fixed_sets(a, b, r, x) {
        return 0;
    }
    let m = r.len();
    let mut total = 0;
    // scratch on the stack for the usual few contacts
    let mut stack = [0.0f64; 2 * STACK_CONTACTS];
    let mut heap = Vec::new();
    let trial: &mut [f64] = if m <= STACK_CONTACTS {
        &mut stack[..2 * m]
    } else {
        heap.resize(2 * m, 0.0);
        &mut heap
    };
    while total < MAX_SWEEPS {
        trial.copy_from_slice(x);
        if active_set_newton(a, b, r, trial) {
            x.copy_from_slice(trial);
            return total;
        }
        // a few sweeps bring the sticking and sliding sets closer to the
        // solution's, then Newton again
        let (n, done) = sweeps(a, b, r, x, SWEEPS_PER_ROUND);
        total += n;
        if done {
            break;
        }
    }
    total
}

/// Every contact surely slides when its free velocity exceeds what all the
/// friction capacities can change it by, `|b_i| > 4 sum_j |A_ij| r_j`; the
/// solution is then the fixed point of `x_i = -r_i v_i / |v_i|`, a
/// contraction (factor below 1/3), found in a few cheap iterations. False
/// (and `x` untouched) when the condition fails.
fn all_sliding(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64]) -> bool {
    let m = r.len();
    let n = 2 * m;
    for i in 0..m {
        let (p, q) = (2 * i, 2 * i + 1);
        let mut reach = 0.0;
        for j in 0..m {
            let (s, t) = (2 * j, 2 * j + 1);
            let blk =
                (a[p * n + s].powi(2) + a[p * n + t].powi(2) + a[q * n + s].powi(2) + a[q * n + t].powi(2)).sqrt();
            reach += blk * r[j];
        }
        if (b[p] * b[p] + b[q] * b[q]).sqrt() <= 4.0 * reach || r[i] <= 0.0 {
            return false;
        }
    }
    let rmax = r.iter().fold(0.0f64, |acc, &v| acc.max(v));
    for _ in 0..60 {
        let mut change = 0.0f64;
        for i in 0..m {
            let (p, q) = (2 * i, 2 * i + 1);
            let mut v = [b[p], b[q]];
            for j in 0..n {
                v[0] += a[p * n + j] * x[j];
                v[1] += a[q * n + j] * x[j];
            }
            let s = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let y = [-r[i] * v[0] / s, -r[i] * v[1] / s];
            change = change.max((y[0] - x[p]).abs()).max((y[1] - x[q]).abs());
            x[p] = y[0];
            x[q] = y[1];
        }
        if change <= 1e-14 * rmax {
            break;
        }
    }
    true
}

/// When the warm start has every contact sliding (each force on its
/// circle), the solution with the same sets: each force `x_i = r_i u_i`,
/// `|u_i| = 1`, the directions solved by Newton's method in their angles on
/// the conditions `v_i x u_i = 0` (the end velocity parallel to the force),
/// `m` unknowns instead of the `3 m` of the multiplier form. It is the
/// solution when every `v_i . u_i <= 0` (each contact's velocity opposes
/// its force: the KKT conditions of the convex programme, so the global
/// minimum); false, with `x` untouched, when the warm start is not all
/// sliding, Newton does not converge, or a velocity does not oppose its
/// force (a contact sticks or reverses: the general solver takes over).
fn sliding_angles(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64]) -> bool {
    let m = r.len();
    let n = 2 * m;
    if m > STACK_CONTACTS {
        return false;
    }
    let vscale = b.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    if vscale == 0.0 {
        return false;
    }
    // each force's direction u_i on the unit circle; a Newton step turns it
    // by the angle step (the retraction u <- (u + d u_perp) / |...|, which
    // keeps Newton's quadratic convergence)
    let mut u = [[0.0f64; 2]; STACK_CONTACTS];
    for i in 0..m {
        let (p, q) = (2 * i, 2 * i + 1);
        let s = (x[p] * x[p] + x[q] * x[q]).sqrt();
        if !(r[i] > 0.0 && s >= r[i] * (1.0 - 1e-9)) {
            return false;
        }
        u[i] = [x[p] / s, x[q] / s];
    }
    let mut y = [0.0f64; 2 * STACK_CONTACTS];
    let mut v = [0.0f64; 2 * STACK_CONTACTS];
    let mut jac = [0.0f64; STACK_CONTACTS * STACK_CONTACTS];
    let mut res = [0.0f64; STACK_CONTACTS];
    let mut step = [0.0f64; STACK_CONTACTS];
    for _ in 0..12 {
        for i in 0..m {
            y[2 * i] = r[i] * u[i][0];
            y[2 * i + 1] = r[i] * u[i][1];
        }
        for k in 0..n {
            v[k] = b[k] + (0..n).map(|j| a[k * n + j] * y[j]).sum::<f64>();
        }
        let mut worst = 0.0f64;
        for i in 0..m {
            res[i] = v[2 * i] * u[i][1] - v[2 * i + 1] * u[i][0];
            worst = worst.max(res[i].abs());
        }
        if worst <= NEWTON_TOLERANCE * vscale {
            // the KKT sign: every velocity opposes its force
            if (0..m).any(|i| v[2 * i] * u[i][0] + v[2 * i + 1] * u[i][1] > 0.0) {
                return false;
            }
            x[..n].copy_from_slice(&y[..n]);
            return true;
        }
        // d res_i / d th_j = (A_ij dy_j) x u_i + delta_ij (v_i . u_i),
        // dy_j = r_j (-sin th_j, cos th_j)
        for i in 0..m {
            let (p, q) = (2 * i, 2 * i + 1);
            for j in 0..m {
                let d = [-r[j] * u[j][1], r[j] * u[j][0]];
                let (s, t) = (2 * j, 2 * j + 1);
                let dv0 = a[p * n + s] * d[0] + a[p * n + t] * d[1];
                let dv1 = a[q * n + s] * d[0] + a[q * n + t] * d[1];
                let mut e = dv0 * u[i][1] - dv1 * u[i][0];
                if i == j {
                    e += v[p] * u[i][0] + v[q] * u[i][1];
                }
                jac[i * m + j] = e;
            }
        }
        if small_solve(m, &jac[..m * m], &res[..m], &mut step).is_none() {
            return false;
        }
        for i in 0..m {
            if !step[i].is_finite() {
                return false;
            }
            let d = -step[i].clamp(-0.5, 0.5);
            let w = [u[i][0] - d * u[i][1], u[i][1] + d * u[i][0]];
            let nw = (w[0] * w[0] + w[1] * w[1]).sqrt();
            u[i] = [w[0] / nw, w[1] / nw];
        }
    }
    false
}

/// The solution with the warm start's sets, sticking (force inside its
/// disc) and sliding (force on its circle), when they are right: the
/// sticking forces `x_s` make their contacts' velocities vanish,
/// `A_ss x_s = -(b_s + A_sl y)`, which leaves the sliding forces `y` the
/// all-sliding problem of the Schur complement, `v_l = b~ + A~ y` with
/// `A~ = A_ll - A_ls A_ss^-1 A_sl` and `b~ = b_l - A_ls A_ss^-1 b_s`
/// (positive semi-definite again), solved by [`sliding_angles`]. It is the
/// solution when every recovered sticking force is inside its disc (the
/// sticking test of the caller) with its velocity zero to the Newton
/// tolerance on the whole problem, and every sliding velocity opposes its
/// force (checked by [`sliding_angles`]): the KKT conditions of the convex
/// programme, so the global minimum. False, with `x` untouched, when a
/// capacity is zero, `A_ss` is singular, or the sets are wrong (the general
/// solver takes over). Mixed sets are the usual state of a tube pressed
/// into the V of a lattice, sliding on one bar while it sticks on the
/// other; this costs a fifth of the active-set Newton solve there.
fn fixed_sets(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64]) -> bool {
    let m = r.len();
    let n = 2 * m;
    if m == 0 {
        return false;
    }
    if m > FIXED_SET_CONTACTS {
        // (the all-sliding warm start alone)
        return sliding_angles(a, b, r, x);
    }
    let in_disc = |fx: f64, fy: f64, cap: f64| (fx * fx + fy * fy).sqrt() < cap * (1.0 - 1e-9);
    // the DOFs (two per contact) of the sticking and sliding contacts
    const N: usize = 2 * FIXED_SET_CONTACTS;
    let (mut ks, mut kl) = ([0usize; N], [0usize; N]);
    let (mut ns, mut nl) = (0, 0);
    let (mut rs, mut rl) = ([0.0f64; FIXED_SET_CONTACTS], [0.0f64; FIXED_SET_CONTACTS]);
    for i in 0..m {
        if r[i].is_nan() || r[i] <= 0.0 {
            return false;
        }
        if in_disc(x[2 * i], x[2 * i + 1], r[i]) {
            ks[ns..ns + 2].copy_from_slice(&[2 * i, 2 * i + 1]);
            rs[ns / 2] = r[i];
            ns += 2;
        } else {
            kl[nl..nl + 2].copy_from_slice(&[2 * i, 2 * i + 1]);
            rl[nl / 2] = r[i];
            nl += 2;
        }
    }
    if ns == 0 {
        return sliding_angles(a, b, r, x);
    }
    let (ks, kl) = (&ks[..ns], &kl[..nl]);
    let at = |i: usize, j: usize| a[i * n + j];
    // Z = A_ss^-1 [b_s, A_sl], column by column
    let mut ass = [0.0f64; N * N];
    for (p, &i) in ks.iter().enumerate() {
        for (q, &j) in ks.iter().enumerate() {
            ass[p * ns + q] = at(i, j);
        }
    }
    let mut z = [[0.0f64; N]; N + 1];
    let mut rhs = [0.0f64; N];
    for c in 0..=nl {
        for (p, &i) in ks.iter().enumerate() {
            rhs[p] = if c == 0 { b[i] } else { at(i, kl[c - 1]) };
        }
        if small_solve(ns, &ass[..ns * ns], &rhs[..ns], &mut z[c]).is_none()
            || !z[c][..ns].iter().all(|v| v.is_finite())
        {
            return false;
        }
    }
    let mut y = [0.0f64; N];
    if nl > 0 {
        let mut ar = [0.0f64; N * N];
        let mut br = [0.0f64; N];
        for (p, &i) in kl.iter().enumerate() {
            let ls = |col: &[f64; N]| ks.iter().enumerate().map(|(q, &k)| at(i, k) * col[q]).sum::<f64>();
            br[p] = b[i] - ls(&z[0]);
            for (q, &j) in kl.iter().enumerate() {
                ar[p * nl + q] = at(i, j) - ls(&z[q + 1]);
            }
        }
        // symmetric up to round-off: make it exactly so
        for p in 0..nl {
            for q in 0..p {
                let v = 0.5 * (ar[p * nl + q] + ar[q * nl + p]);
                ar[p * nl + q] = v;
                ar[q * nl + p] = v;
            }
        }
        for (p, &i) in kl.iter().enumerate() {
            y[p] = x[i];
        }
        if !sliding_angles(&ar[..nl * nl], &br[..nl], &rl[..nl / 2], &mut y[..nl]) {
            return false;
        }
    }
    // the sticking forces, each inside its disc
    let mut xs = [0.0f64; N];
    for p in 0..ns {
        xs[p] = -(z[0][p] + (0..nl).map(|q| z[q + 1][p] * y[q]).sum::<f64>());
    }
    if !(0..ns / 2).all(|c| in_disc(xs[2 * c], xs[2 * c + 1], rs[c])) {
        return false;
    }
    let mut sol = [0.0f64; N];
    for (p, &i) in ks.iter().enumerate() {
        sol[i] = xs[p];
    }
    for (p, &i) in kl.iter().enumerate() {
        sol[i] = y[p];
    }
    // the sticking velocities vanish on the whole problem too (an
    // ill-conditioned A_ss would spoil the elimination)
    let vscale = b.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    for &i in ks {
        let v = b[i] + (0..n).map(|j| at(i, j) * sol[j]).sum::<f64>();
        if v.is_nan() || v.abs() > NEWTON_TOLERANCE * vscale {
            return false;
        }
    }
    x[..n].copy_from_slice(&sol[..n]);
    true
}

fn clip_to_discs(r: &[f64], x: &mut [f64]) {
    for i in 0..r.len() {
        let (fx, fy) = (x[2 * i], x[2 * i + 1]);
        let s = (fx * fx + fy * fy).sqrt();
        if !(s.is_finite()) {
            x[2 * i] = 0.0;
            x[2 * i + 1] = 0.0;
        } else if s > r[i] {
            let k = r[i] / s;
            x[2 * i] *= k;
            x[2 * i + 1] *= k;
        }
    }
}

/// The active-set Newton solve of [`solve`]; true when it found a point
/// that satisfies all optimality conditions (to round-off). The sets are
/// updated as in a primal-dual active-set method: a sticking contact whose
/// force leaves its disc slides, a sliding one whose multiplier turns
/// negative sticks.
fn active_set_newton(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64]) -> bool {
    let m = r.len();
    let n = 2 * m;
    let vscale = b.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    if vscale == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return true;
    }
    if m > STACK_CONTACTS {
        // (more contacts than a support usually has: the sweeps)
        return false;
    }
    let mut sliding_buf = [false; STACK_CONTACTS];
    let mut lam_buf = [0.0f64; STACK_CONTACTS];
    let sliding = &mut sliding_buf[..m];
    let lam = &mut lam_buf[..m];
    for i in 0..m {
        let (p, q) = (2 * i, 2 * i + 1);
        if r[i] <= 0.0 {
            x[p] = 0.0;
            x[q] = 0.0;
            continue;
        }
        sliding[i] = (x[p] * x[p] + x[q] * x[q]).sqrt() >= r[i] * (1.0 - 1e-9);
    }
    for _round in 0..2 * m + 2 {
        // start each sliding contact from its own block's exact solution
        // with the others fixed (force and multiplier): Newton then
        // converges in one or two iterations
        for i in 0..m {
            if sliding[i] {
                let (p, q) = (2 * i, 2 * i + 1);
                let mut g = [b[p], b[q]];
                for j in 0..n {
                    if j != p && j != q {
                        g[0] += a[p * n + j] * x[j];
                        g[1] += a[q * n + j] * x[j];
                    }
                }
                let h = [a[p * n + p], 0.5 * (a[p * n + q] + a[q * n + p]), a[q * n + q]];
                let mut mu = f64::NAN;
                let y = disc_block_from(h, g, r[i], &mut mu);
                x[p] = y[0];
                x[q] = y[1];
                if mu.is_nan() {
                    // inside its disc: it sticks
                    sliding[i] = false;
                } else {
                    lam[i] = mu;
                }
            }
        }
        if !newton_on_sets(a, b, r, x, sliding, lam, vscale) {
            return false;
        }
        let mut changed = false;
        for i in 0..m {
            if r[i] <= 0.0 {
                continue;
            }
            let (p, q) = (2 * i, 2 * i + 1);
            let s = (x[p] * x[p] + x[q] * x[q]).sqrt();
            if sliding[i] && lam[i] < 0.0 {
                sliding[i] = false;
                changed = true;
            } else if !sliding[i] && s > r[i] * (1.0 + 1e-12) {
                sliding[i] = true;
                x[p] *= r[i] / s;
                x[q] *= r[i] / s;
                changed = true;
            }
        }
        if !changed {
            // the sliding forces exactly on their circles (Newton stops at
            // a relative residual of NEWTON_TOLERANCE)
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                let s = (x[p] * x[p] + x[q] * x[q]).sqrt();
                if sliding[i] && s > 0.0 {
                    x[p] *= r[i] / s;
                    x[q] *= r[i] / s;
                }
            }
            return true;
        }
    }
    false
}

/// Solve the dense `dim x dim` system `jac y = res` (row major in the
/// first `dim * dim` entries of `jac`) by LU with partial pivoting: on the
/// stack for the small sizes of the usual contact sets (the matrix padded
/// with the identity), on the heap beyond. `None` when singular.
fn small_solve(dim: usize, jac: &[f64], res: &[f64], y: &mut [f64]) -> Option<()> {
    macro_rules! fixed {
        ($d:literal) => {{
            let m = nalgebra::SMatrix::<f64, $d, $d>::from_fn(|i, j| {
                if i < dim && j < dim {
                    jac[i * dim + j]
                } else if i == j {
                    1.0
                } else {
                    0.0
                }
            });
            let r = nalgebra::SVector::<f64, $d>::from_fn(|i, _| if i < dim { res[i] } else { 0.0 });
            let sol = m.lu().solve(&r)?;
            y[..dim].copy_from_slice(&sol.as_slice()[..dim]);
            Some(())
        }};
    }
    match dim {
        0 => Some(()),
        1 => {
            if jac[0] == 0.0 {
                return None;
            }
            y[0] = res[0] / jac[0];
            Some(())
        }
        2 => {
            // Cramer's rule, refused when the determinant is round-off
            let det = jac[0] * jac[3] - jac[1] * jac[2];
            let scale = (jac[0].abs() + jac[1].abs()) * (jac[2].abs() + jac[3].abs());
            if det.is_nan() || det.abs() <= 1e-14 * scale {
                return None;
            }
            y[0] = (res[0] * jac[3] - jac[1] * res[1]) / det;
            y[1] = (jac[0] * res[1] - jac[2] * res[0]) / det;
            Some(())
        }
        // each size of the usual sets its own (padding a 5 x 5 system to
        // 6 x 6 costs a third more)
        3 => fixed!(3),
        4 => fixed!(4),
        5 => fixed!(5),
        6 => fixed!(6),
        7..=8 => fixed!(8),
        9..=12 => fixed!(12),
        _ => {
            let m = nalgebra::DMatrix::from_row_slice(dim, dim, &jac[..dim * dim]);
            let sol = m.lu().solve(&nalgebra::DVector::from_column_slice(&res[..dim]))?;
            y[..dim].copy_from_slice(sol.as_slice());
            Some(())
        }
    }
}

/// Newton's method on the optimality conditions of given sticking and
/// sliding sets; true when converged to round-off.
fn newton_on_sets(
    a: &[f64],
    b: &[f64],
    r: &[f64],
    x: &mut [f64],
    sliding: &[bool],
    lam: &mut [f64],
    vscale: f64,
) -> bool {
    let m = r.len();
    let n = 2 * m;
    let vel = |x: &[f64], i: usize| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>();
    // unknowns: x, then l of each sliding contact (column n + slot[i])
    let mut slot = [usize::MAX; STACK_CONTACTS];
    let mut ns = 0;
    for i in 0..m {
        if sliding[i] {
            slot[i] = ns;
            ns += 1;
        }
    }
    let dim = n + ns;
    // scratch on the stack up to dimension 12 (four contacts, the usual
    // lattice), zeroed only as far as used
    let mut small = [0.0f64; 12 * 12 + 2 * 12];
    let mut large = Vec::new();
    let buf: &mut [f64] = if dim <= 12 {
        &mut small[..dim * dim + 2 * dim]
    } else {
        large.resize(dim * dim + 2 * dim, 0.0);
        &mut large
    };
    let (jac, rest) = buf.split_at_mut(dim * dim);
    let (res, step) = rest.split_at_mut(dim);
    for _ in 0..10 {
        jac.iter_mut().for_each(|v| *v = 0.0);
        let mut worst = 0.0f64;
        let mut worst_norm = 0.0f64;
        for i in 0..m {
            for c in 0..2 {
                let row = 2 * i + c;
                if r[i] <= 0.0 {
                    // no capacity: x_i = 0
                    jac[row * dim + row] = 1.0;
                    res[row] = x[row];
                    continue;
                }
                let v = vel(x, row);
                jac[row * dim..row * dim + n].copy_from_slice(&a[row * n..row * n + n]);
                if sliding[i] {
                    jac[row * dim + row] += lam[i];
                    jac[row * dim + n + slot[i]] = x[row];
                    res[row] = v + lam[i] * x[row];
                } else {
                    res[row] = v;
                }
                worst = worst.max(res[row].abs());
            }
            if sliding[i] {
                let (p, q) = (2 * i, 2 * i + 1);
                let k = n + slot[i];
                jac[k * dim + p] = x[p];
                jac[k * dim + q] = x[q];
                res[k] = 0.5 * (x[p] * x[p] + x[q] * x[q] - r[i] * r[i]);
                worst_norm = worst_norm.max(res[k].abs() / (r[i] * r[i]));
            }
        }
        if worst <= NEWTON_TOLERANCE * vscale && worst_norm <= NEWTON_TOLERANCE {
            return true;
        }
        if small_solve(dim, jac, res, step).is_none() || !step.iter().all(|v| v.is_finite()) {
            return false;
        }
        for j in 0..n {
            x[j] -= step[j];
        }
        for i in 0..m {
            if sliding[i] {
                lam[i] -= step[n + slot[i]];
            }
        }
    }
    false
}

/// Projected block Gauss-Seidel sweeps of [`solve`], at most `max`;
/// returns the sweeps done and whether they converged.
fn sweeps(a: &[f64], b: &[f64], r: &[f64], x: &mut [f64], max: usize) -> (usize, bool) {
    let m = r.len();
    let n = 2 * m;
    let mut mus = [f64::NAN; 16];
    let rmax = r.iter().fold(0.0f64, |acc, &v| acc.max(v));
    let mut sweeps = 0;
    while sweeps < max {
        sweeps += 1;
        let mut change = 0.0f64;
        for i in 0..m {
            let (p, q) = (2 * i, 2 * i + 1);
            let mut g = [b[p], b[q]];
            for j in 0..n {
                if j == p || j == q {
                    continue;
                }
                g[0] += a[p * n + j] * x[j];
                g[1] += a[q * n + j] * x[j];
            }
            let h = [a[p * n + p], 0.5 * (a[p * n + q] + a[q * n + p]), a[q * n + q]];
            let mut mu = if i < mus.len() { mus[i] } else { f64::NAN };
            let y = disc_block_from(h, g, r[i], &mut mu);
            if i < mus.len() {
                mus[i] = mu;
            }
            // over-relaxed towards the block solution, then back into the
            // disc (projected successive over-relaxation)
            // (a single contact is solved exactly by its block)
            let w = if m == 1 { 1.0 } else { RELAXATION };
            let mut z = [x[p] + w * (y[0] - x[p]), x[q] + w * (y[1] - x[q])];
            let zn = (z[0] * z[0] + z[1] * z[1]).sqrt();
            if zn > r[i] {
                z = [z[0] * r[i] / zn, z[1] * r[i] / zn];
            }
            change = change.max((z[0] - x[p]).abs()).max((z[1] - x[q]).abs());
            x[p] = z[0];
            x[q] = z[1];
        }
        if m == 1 || change <= SWEEP_TOLERANCE * rmax {
            return (sweeps, true);
        }
    }
    (sweeps, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the minimum of the objective over a fine polar grid of
    /// the disc (for one block).
    fn brute(h: [f64; 3], g: [f64; 2], r: f64) -> f64 {
        let f = |x: [f64; 2]| {
            0.5 * (h[0] * x[0] * x[0] + 2.0 * h[1] * x[0] * x[1] + h[2] * x[1] * x[1]) + g[0] * x[0] + g[1] * x[1]
        };
        let mut best = f64::INFINITY;
        for i in 0..=400 {
            let rho = r * i as f64 / 400.0;
            for k in 0..720 {
                let t = k as f64 * std::f64::consts::PI / 360.0;
                best = best.min(f([rho * t.cos(), rho * t.sin()]));
            }
        }
        best
    }

    fn objective(h: [f64; 3], g: [f64; 2], x: [f64; 2]) -> f64 {
        0.5 * (h[0] * x[0] * x[0] + 2.0 * h[1] * x[0] * x[1] + h[2] * x[1] * x[1]) + g[0] * x[0] + g[1] * x[1]
    }

    #[test]
    fn disc_block_matches_brute_force_and_the_optimality_conditions() {
        // anisotropic, singular and isotropic blocks at the scale of a
        // contact point: A ~ (2/dt) G ~ 1e-3 m/s per N, v ~ 1e-3 m/s
        let cases = [
            ([2e-3, 4e-4, 1e-4], [1e-3, -2e-4], 0.03),
            ([2e-3, 4e-4, 1e-4], [1e-5, -2e-6], 0.03),
            ([1e-3, 0.0, 0.0], [-5e-4, 3e-4], 0.02),
            ([1e-3, 1e-3, 1e-3], [2e-4, -2e-4], 0.05),
            ([4e-3, 0.0, 4e-3], [1e-2, 1e-2], 0.01),
            ([0.0, 0.0, 0.0], [1e-3, 1e-3], 0.01),
        ];
        for (h, g, r) in cases {
            let x = disc_block(h, g, r);
            let n = (x[0] * x[0] + x[1] * x[1]).sqrt();
            assert!(n <= r * (1.0 + 1e-12), "{h:?} {g:?}: |x| = {n} > r = {r}");
            let fx = objective(h, g, x);
            let fb = brute(h, g, r);
            assert!(fx <= fb + 1e-9 * fb.abs().max(1e-12), "{h:?} {g:?}: {fx} vs brute {fb}");
            // the end velocity v = g + H x: zero inside, opposed to x on the circle
            let v = [g[0] + h[0] * x[0] + h[1] * x[1], g[1] + h[1] * x[0] + h[2] * x[1]];
            let vn = (v[0] * v[0] + v[1] * v[1]).sqrt();
            if n < r * (1.0 - 1e-9) {
                assert!(
                    vn <= 1e-12 * (g[0].abs() + g[1].abs()),
                    "stick must stop the contact: {v:?}"
                );
            } else {
                let cosang = -(x[0] * v[0] + x[1] * v[1]) / (n * vn.max(f64::MIN_POSITIVE));
                assert!(
                    vn == 0.0 || cosang > 1.0 - 1e-9,
                    "{h:?} {g:?}: slip force must oppose the velocity: cos = {cosang}, x {x:?} v {v:?}"
                );
            }
        }
    }

    /// A random coupling `A = 2e-3 R R^T` of `n` force components (`R`
    /// `n x (n + 1)` from `rnd`): symmetric positive definite, like
    /// `(2/dt) P G P^T`.
    fn random_coupling(rnd: &mut impl FnMut() -> f64, n: usize) -> Vec<f64> {
        let rows: Vec<f64> = (0..n * (n + 1)).map(|_| rnd()).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = 2e-3
                    * (0..n + 1)
                        .map(|k| rows[i * (n + 1) + k] * rows[j * (n + 1) + k])
                        .sum::<f64>();
            }
        }
        a
    }

    #[test]
    fn the_angle_newton_of_sliding_contacts_is_the_general_solution() {
        // random couplings of 2-4 contacts (A = P G P^T-like, SPD), free
        // velocities large enough that some or all slide; whenever the
        // angle Newton accepts, its forces are those of the active-set
        // solver, and every contact dissipates
        let mut rnd = crate::contact::test_uniform(0x2545_f491_4f6c_dd1du64);
        let mut accepted = 0;
        for case in 0..400 {
            let m = 2 + case % 3;
            let n = 2 * m;
            let a = random_coupling(&mut rnd, n);
            let scale = if case % 2 == 0 { 1e-3 } else { 2e-4 };
            let b: Vec<f64> = (0..n).map(|_| scale * rnd()).collect();
            let r: Vec<f64> = (0..m).map(|_| 0.05 + 0.1 * (rnd() + 0.5)).collect();
            // warm start on the circles, from the free velocities
            let mut x0 = vec![0.0; n];
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                let s = (b[p] * b[p] + b[q] * b[q]).sqrt();
                x0[p] = -r[i] * b[p] / s;
                x0[q] = -r[i] * b[q] / s;
            }
            let mut xa = x0.clone();
            if !sliding_angles(&a, &b, &r, &mut xa) {
                assert_eq!(xa, x0, "a refused solve leaves x untouched");
                continue;
            }
            accepted += 1;
            let mut xg = x0.clone();
            assert!(active_set_newton(&a, &b, &r, &mut xg) || sweeps(&a, &b, &r, &mut xg, MAX_SWEEPS).1);
            let vel = |x: &[f64], i: usize| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>();
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                for k in [p, q] {
                    assert!((vel(&xa, k) - vel(&xg, k)).abs() <= 1e-8 * scale, "case {case}: v[{k}]");
                }
                let power = -(xa[p] * vel(&xa, p) + xa[q] * vel(&xa, q));
                assert!(power >= 0.0, "case {case}: contact {i} puts energy in");
                assert!(((xa[p].powi(2) + xa[q].powi(2)).sqrt() - r[i]).abs() <= 1e-12 * r[i]);
            }
        }
        assert!(accepted > 100, "only {accepted} of 400 accepted");
    }

    #[test]
    fn the_fixed_set_solve_of_mixed_contacts_is_the_general_solution() {
        // random couplings of 2-4 contacts as above, free velocities such
        // that some contacts stick and others slide. Warm-started near the
        // general solution with its sets (sticking forces halved, sliding
        // ones turned along their circles), the fixed-set solve accepts
        // and gives the general solver's velocities; warm-started with
        // every set flipped it refuses, or (when the flipped sets happen to
        // be right too) still gives them.
        let mut rnd = crate::contact::test_uniform(0x9e37_79b9_7f4a_7c15u64);
        let (mut mixed, mut accepted) = (0, 0);
        for case in 0..400 {
            let m = 2 + case % 3;
            let n = 2 * m;
            let a = random_coupling(&mut rnd, n);
            let b: Vec<f64> = (0..n).map(|_| 3e-4 * rnd()).collect();
            let r: Vec<f64> = (0..m).map(|_| 0.05 + 0.1 * (rnd() + 0.5)).collect();
            let mut xg = vec![0.0; n];
            assert!(active_set_newton(&a, &b, &r, &mut xg) || sweeps(&a, &b, &r, &mut xg, MAX_SWEEPS).1);
            let norm = |x: &[f64], i: usize| (x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1]).sqrt();
            let sticks: Vec<bool> = (0..m).map(|i| norm(&xg, i) < r[i] * (1.0 - 1e-6)).collect();
            if sticks.iter().all(|&s| s) || sticks.iter().all(|&s| !s) {
                continue;
            }
            mixed += 1;
            let vel = |x: &[f64], i: usize| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>();
            let agrees = |x: &[f64]| {
                for i in 0..m {
                    let (p, q) = (2 * i, 2 * i + 1);
                    for k in [p, q] {
                        assert!((vel(x, k) - vel(&xg, k)).abs() <= 1e-9 * 3e-4, "case {case}: v[{k}]");
                    }
                    let power = -(x[p] * vel(x, p) + x[q] * vel(x, q));
                    assert!(power >= -1e-18, "case {case}: contact {i} puts energy in: {power:e}");
                    assert!(norm(x, i) <= r[i] * (1.0 + 1e-12));
                }
            };
            let mut x0 = xg.clone();
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                if sticks[i] {
                    x0[p] *= 0.5;
                    x0[q] *= 0.5;
                } else {
                    let (c, s) = (0.05f64.cos(), 0.05f64.sin());
                    (x0[p], x0[q]) = (c * x0[p] - s * x0[q], s * x0[p] + c * x0[q]);
                }
            }
            let mut x = x0.clone();
            if fixed_sets(&a, &b, &r, &mut x) {
                accepted += 1;
                agrees(&x);
            } else {
                assert_eq!(x, x0, "a refused solve leaves x untouched");
            }
            // every set flipped
            let mut flipped = xg.clone();
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                let k = if sticks[i] {
                    r[i] / norm(&xg, i).max(1e-300)
                } else {
                    0.5
                };
                flipped[p] *= k;
                flipped[q] *= k;
            }
            let mut x = flipped.clone();
            if fixed_sets(&a, &b, &r, &mut x) {
                agrees(&x);
            }
        }
        assert!(mixed > 100, "only {mixed} of 400 cases have mixed sets");
        assert!(
            accepted == mixed,
            "the right sets accepted in {accepted} of {mixed} cases"
        );
    }

    #[test]
    fn coupled_contacts_dissipate_and_the_velocities_are_unique() {
        // two nearly identical contact rows (a singular coupling) and a
        // third one; the solution must dissipate at every contact and the
        // end velocities must not depend on the starting forces
        let rows: [[f64; 3]; 6] = [
            [1.0, 0.2, 0.0],
            [0.0, 1.0, 0.3],
            [1.0, 0.2 + 1e-9, 0.0],
            [0.0, 1.0, 0.3],
            [0.3, -1.0, 0.5],
            [0.2, 0.1, 1.0],
        ];
        let n = 6;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = 1e-3 * (0..3).map(|k| rows[i][k] * rows[j][k]).sum::<f64>();
            }
        }
        let b = [2e-4, -1e-4, 2e-4, -1e-4, 5e-5, 1e-4];
        let r = [0.05, 0.03, 0.2];
        let velocities = |x0: [f64; 6]| {
            let mut x = x0;
            solve(&a, &b, &r, &mut x);
            let v: Vec<f64> = (0..n)
                .map(|i| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>())
                .collect();
            for c in 0..3 {
                let p = -(x[2 * c] * v[2 * c] + x[2 * c + 1] * v[2 * c + 1]);
                assert!(p >= -1e-15, "contact {c} puts energy in: {p}");
                assert!((x[2 * c].powi(2) + x[2 * c + 1].powi(2)).sqrt() <= r[c] * (1.0 + 1e-12));
            }
            v
        };
        let v1 = velocities([0.0; 6]);
        let v2 = velocities([0.05, 0.0, -0.03, 0.0, 0.1, 0.1]);
        for i in 0..n {
            assert!((v1[i] - v2[i]).abs() <= 1e-9 * 2e-4, "v[{i}]: {} vs {}", v1[i], v2[i]);
        }
    }

    /// Each contact's reach of the all-sliding test, `4 sum_j |A_ij|_F r_j`
    /// (`|.|_F` the Frobenius norm of the 2 x 2 block), computed here from
    /// its definition.
    fn reach(a: &[f64], r: &[f64], i: usize) -> f64 {
        let n = 2 * r.len();
        4.0 * (0..r.len())
            .map(|j| {
                let mut s = 0.0;
                for p in [2 * i, 2 * i + 1] {
                    for q in [2 * j, 2 * j + 1] {
                        s += a[p * n + q] * a[p * n + q];
                    }
                }
                s.sqrt() * r[j]
            })
            .sum::<f64>()
    }

    #[test]
    fn all_sliding_takes_exactly_the_problems_beyond_its_bound() {
        // random couplings of 1-6 contacts, free velocities 1 % above each
        // contact's reach (every contact surely slides: accepted, and the
        // forces are at their capacities against the end velocities), or
        // with one contact 1 % below (refused, x untouched), or with one
        // contact without capacity (refused)
        let mut rnd = crate::contact::test_uniform(0x6a09_e667_f3bc_c909u64);
        for case in 0..300 {
            let m = 1 + case % 6;
            let n = 2 * m;
            let a = random_coupling(&mut rnd, n);
            let mut r: Vec<f64> = (0..m).map(|_| 0.05 + 0.1 * (rnd() + 0.5)).collect();
            let kind = (case / 6) % 3;
            let low = (case / 18) % m;
            let mut b = vec![0.0; n];
            for i in 0..m {
                let th = 7.0 * rnd();
                let f = if kind == 1 && i == low {
                    0.99
                } else {
                    1.01 + 2.0 * (rnd() + 0.5) * (case % 2) as f64
                };
                let s = f * reach(&a, &r, i);
                (b[2 * i], b[2 * i + 1]) = (s * th.cos(), s * th.sin());
            }
            if kind == 2 {
                r[low] = 0.0;
            }
            let x0: Vec<f64> = (0..n)
                .map(|k| if r[k / 2] > 0.0 { 0.02 * rnd() } else { 0.0 })
                .collect();
            let mut x = x0.clone();
            let taken = all_sliding(&a, &b, &r, &mut x);
            if kind != 0 {
                assert!(
                    !taken,
                    "case {case}: taken with contact {low} below its reach or without capacity"
                );
                assert_eq!(x, x0, "case {case}: a refused solve leaves x untouched");
                continue;
            }
            assert!(taken, "case {case}: every contact beyond its reach, refused");
            let v: Vec<f64> = (0..n)
                .map(|k| b[k] + (0..n).map(|j| a[k * n + j] * x[j]).sum::<f64>())
                .collect();
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                let vn = (v[p] * v[p] + v[q] * v[q]).sqrt();
                for (f, w) in [(x[p], v[p]), (x[q], v[q])] {
                    assert!(
                        (f + r[i] * w / vn).abs() <= 1e-12 * r[i],
                        "case {case}: contact {i} not at its capacity against its velocity"
                    );
                }
            }
        }
    }

    #[test]
    fn the_angle_newton_takes_every_all_sliding_solution_from_near_it() {
        // random couplings of 1-8 contacts with free velocities large
        // enough that every contact slides at the general solution; from
        // that solution turned by 0.05 rad on each circle the angle Newton
        // accepts, with the general solver's velocities
        let mut rnd = crate::contact::test_uniform(0xbb67_ae85_84ca_a73bu64);
        let (mut all, mut accepted) = (0, 0);
        for case in 0..400 {
            let m = 1 + case % 8;
            let n = 2 * m;
            let a = random_coupling(&mut rnd, n);
            let b: Vec<f64> = (0..n).map(|_| 2e-3 * rnd()).collect();
            let r: Vec<f64> = (0..m).map(|_| 0.05 + 0.1 * (rnd() + 0.5)).collect();
            let mut xg = vec![0.0; n];
            assert!(active_set_newton(&a, &b, &r, &mut xg) || sweeps(&a, &b, &r, &mut xg, MAX_SWEEPS).1);
            let norm = |x: &[f64], i: usize| (x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1]).sqrt();
            if (0..m).any(|i| norm(&xg, i) < r[i] * (1.0 - 1e-6)) {
                continue;
            }
            all += 1;
            let mut x = xg.clone();
            let (c, s) = (0.05f64.cos(), 0.05f64.sin());
            for i in 0..m {
                let (p, q) = (2 * i, 2 * i + 1);
                (x[p], x[q]) = (c * x[p] - s * x[q], s * x[p] + c * x[q]);
            }
            if !sliding_angles(&a, &b, &r, &mut x) {
                continue;
            }
            accepted += 1;
            let vel = |x: &[f64], i: usize| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>();
            for k in 0..n {
                assert!((vel(&x, k) - vel(&xg, k)).abs() <= 1e-9 * 2e-3, "case {case}: v[{k}]");
            }
        }
        assert!(all > 100, "only {all} of 400 cases all sliding");
        assert!(accepted == all, "accepted in {accepted} of {all} cases");
    }

    #[test]
    fn solve_reports_its_sweeps_and_stops_at_the_cap() {
        // more contacts than the active-set Newton solve takes (9): the
        // sweeps solve it and solve reports how many (at least one; one
        // from the solution itself, which they leave in place)
        let mut rnd = crate::contact::test_uniform(0x3c6e_f372_fe94_f82bu64);
        let m = 9;
        let n = 2 * m;
        let a = random_coupling(&mut rnd, n);
        let b: Vec<f64> = (0..n).map(|_| 3e-4 * rnd()).collect();
        let r: Vec<f64> = (0..m).map(|_| 0.05 + 0.1 * (rnd() + 0.5)).collect();
        let mut x = vec![0.0; n];
        let k = solve(&a, &b, &r, &mut x);
        assert!((1..MAX_SWEEPS).contains(&k), "{k} sweeps");
        let x1 = x.clone();
        assert_eq!(solve(&a, &b, &r, &mut x), 1);
        for i in 0..n {
            assert!((x[i] - x1[i]).abs() <= 1e-9 * 0.2, "x[{i}] moved");
        }
        // nine contacts whose 18 rows span 3 directions, plus 1e-5 of the
        // identity (a nearly singular coupling), pushed so that they stick:
        // the sweeps do not converge; solve stops at the cap with forces
        // in their discs and the contacts nearly stopped (the solution
        // sticks them all, v = 0; 1e-5 of the free velocity is left)
        let p: Vec<f64> = (0..n * 3).map(|_| rnd()).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] =
                    2e-3 * ((0..3).map(|k| p[i * 3 + k] * p[j * 3 + k]).sum::<f64>() + if i == j { 1e-5 } else { 0.0 });
            }
        }
        let xs: Vec<f64> = (0..n).map(|_| 0.02 * rnd()).collect();
        let b: Vec<f64> = (0..n)
            .map(|i| -(0..n).map(|j| a[i * n + j] * xs[j]).sum::<f64>())
            .collect();
        let r = vec![0.1; m];
        let mut x = vec![0.0; n];
        let k = solve(&a, &b, &r, &mut x);
        assert_eq!(k, MAX_SWEEPS);
        let vmax = b.iter().fold(0.0f64, |s, w| s.max(w.abs()));
        for i in 0..m {
            let (p, q) = (2 * i, 2 * i + 1);
            assert!((x[p] * x[p] + x[q] * x[q]).sqrt() <= r[i] * (1.0 + 1e-12));
            let v = |k: usize| b[k] + (0..n).map(|j| a[k * n + j] * x[j]).sum::<f64>();
            let vn = (v(p).powi(2) + v(q).powi(2)).sqrt();
            assert!(vn <= 1e-3 * vmax, "contact {i}: |v| = {vn:e} m/s of {vmax:e}");
        }
    }

    #[test]
    fn clip_to_discs_keeps_the_forces_inside_and_scales_the_others_onto_their_circles() {
        // forces (N) inside their discs kept as they are; outside, scaled
        // onto the circle along their own direction; non-finite ones (either
        // component) zeroed; no capacity, no force
        let r = [0.2, 0.1, 0.3, 0.3, 0.05, 0.0, 0.1];
        let mut x = [
            0.1,
            -0.1, // inside
            0.3,
            0.4, // |x| = 0.5: to (0.06, 0.08)
            0.0,
            f64::NAN,
            f64::INFINITY,
            0.1,
            -0.12,
            0.05, // |x| = 0.13: to (-12, 5) / 13 * 0.05
            0.01,
            0.0,
            -0.06,
            -0.08, // on the circle
        ];
        clip_to_discs(&r, &mut x);
        let want = [
            0.1,
            -0.1,
            0.06,
            0.08,
            0.0,
            0.0,
            0.0,
            0.0,
            -0.6 / 13.0,
            0.25 / 13.0,
            0.0,
            0.0,
            -0.06,
            -0.08,
        ];
        for k in 0..x.len() {
            assert!((x[k] - want[k]).abs() <= 1e-16, "x[{k}] = {}, want {}", x[k], want[k]);
        }
    }
}
