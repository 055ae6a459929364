//! Segment (distributed) tube/support contact, HWD05 Sect. 2.2, Eqs. (20)-(28)
//! and Appendix A, with the errata of the physics notes applied.
//!
//! # Kinematics and conventions
//!
//! One beam element runs from local node 0 (xi = 0) to node 1 (xi = 1), length
//! `le`. Its 12 nodal DOFs have been projected by the caller on one bar frame
//! ([`LocalElement`]): per node `[a, n, t, r, sn, st]`, a = axial displacement,
//! n / t = lateral displacement along the outward bar normal n / the bar
//! tangent t = e_x x n, r = torsion, sn / st = bending slopes dn/dx, dt/dx.
//! The normal displacement along the element is the Hermite interpolation
//! `d_n(xi) = N1 n0 + N2 sn0 + N3 n1 + N4 sn1` ([`crate::shape::hermite`]) and
//! the penetration is `pen(xi) = d_n(xi) - C`, C the radial clearance.
//!
//! # Contact law
//!
//! A distributed gap stiffness `K_g` (N/m^2) acts on the part of the support
//! extent `[xi_lo, xi_hi]` (clipped to the element by the caller) where
//! `pen > 0`. The line force density on the tube (pushing toward -n) is the
//! Hunt & Crossley law applied pointwise,
//! `q(xi) = max(0, K_g pen(xi) (1 + 1.5 alpha pen_dot(xi)))`,
//! which for `alpha = 0` is the pure spring of Eq. (20) with strain energy
//! `U_g = K_g le / 2 * int pen^2 dxi` over the contact set. The generalized
//! forces on the tube are `-int q N_j dx` on (n0, sn0, n1, sn1) and equal
//! `-dU_g/dq` for `alpha = 0` (Eq. 22 corrected: the forces are dU/dq, every
//! diagonal term carries the factor 2, in particular `2 Le^2 H6`, and the
//! right-hand vector must include the clearance as a fifth entry).
//!
//! # Modelling choices (for docs/theory.md)
//!
//! - Contact set: the real roots of the cubic `pen` split `[xi_lo, xi_hi]`
//!   into at most two sub-intervals where `pen > 0`; the overlap need not start
//!   at a node. The roots are found on the monotone pieces of the cubic (split
//!   at the real roots of `pen'`) by safeguarded Newton iteration to full
//!   precision, which handles the degenerate cubic / quadratic / linear /
//!   constant cases uniformly. Values `|pen| <= 32 eps * (|n0| + le |sn0| +
//!   |n1| + le |sn1| + C)` at a breakpoint (interval end or extremum) are
//!   treated as exactly zero, so a double root (tangency) gives no spurious
//!   sliver of contact and a tangency from above merges the two sides into one
//!   interval. Penetrations below that threshold (~1e-18 m at C = 1e-4 m) are
//!   ignored.
//! - Hunt & Crossley clipping is exact: each penetration sub-interval is split
//!   again at the real roots of the cubic `1 + 1.5 alpha pen_dot(xi)`, and
//!   only the part where it is positive carries load. The integrands are then
//!   polynomials on every piece: degree <= 6 for `alpha = 0` (4-point Gauss is
//!   exact) and <= 9 with damping (5-point Gauss, [`GAUSS5_X`], is exact).
//! - `energy_j` is always the elastic strain energy `U_g` of the penetration
//!   set, whatever the damping. `length_m` is `le` times the measure of the
//!   penetration set (geometric contact length b of Eq. 34), not of the
//!   possibly smaller loaded set.
//! - When damping clips the whole load (fast separation) the function still
//!   returns `Some` with `force_n = 0` and zero `nodal`, because the tube does
//!   penetrate; its `weights` and `penetration_rate_weighted` are then those
//!   of the elastic density `K_g pen` (still meaningful for the caller, which
//!   multiplies them by a zero force anyway).
//! - The friction matrices of Eqs. (25) and (27) are regenerated as
//!   `Ha_ij = int psi_i n_j dxi`, `Ht_ij = int n_i n_j dxi` with
//!   `n = (N1, N2/le, N3, N4/le, -1)`; they multiply
//!   `(d_A, le theta_A, d_E, le theta_E, C)`. Both rows and columns of `Ht` are
//!   dimensionless: rows 2 and 4 times `le` are the moments on the slope DOFs.
//!   The friction load through the [`LoadWeights`] is the same thing.
//! - [`segment_load_closed_form`] writes the penetration in the Hermite basis
//!   of the nodal penetrations,
//!   `pen = N1 (d_A - C) + N2 th_A + N3 (d_E - C) + N4 th_E`
//!   (partition of unity N1 + N3 = 1), which is Eq. (21) with the
//!   clearance column folded in and less cancellation. It agrees with the
//!   quadrature to round-off (measured <= 3e-13 relative; the residual is the
//!   conditioning of the quadratic form when pen is much smaller than the
//!   nodal values). The quadrature is the default: it is also faster.
//! - The closed forms are evaluated as differences of the antiderivative
//!   polynomials, `xi2^k - xi1^k = (xi2 - xi1) sum_m xi2^m xi1^(k-1-m)`,
//!   which has no cancellation for a short interval. Their coefficient tables
//!   are generated at compile time from the integer coefficients of the shape
//!   functions (nothing is copied from the paper).

// `!(x > 0.0)` is deliberate: NaN inputs must take the no-contact branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Small fixed-size index kernels read better with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::shape::{hermite, hermite_dx, linear, GAUSS4_W, GAUSS4_X};

/// Gauss-Legendre abscissae on [-1, 1], 5 points (exact to degree 9).
pub const GAUSS5_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
/// Gauss-Legendre weights on [-1, 1], 5 points.
pub const GAUSS5_W: [f64; 5] = [
    0.236_926_885_056_189_08,
    0.478_628_670_499_366_47,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_47,
    0.236_926_885_056_189_08,
];

/// Component index of the lateral displacement along the bar normal n.
pub const LATERAL_N: usize = 1;
/// Component index of the lateral displacement along the bar tangent t.
pub const LATERAL_T: usize = 2;
/// Component index of the axial displacement a.
pub const AXIAL_A: usize = 0;
/// Component index of the torsion rotation r.
pub const TORSION_R: usize = 3;

/// Element kinematics projected on one bar frame.
///
/// `q` and `qdot` hold per node `[a, n, t, r, sn, st]`, node 0 then node 1
/// (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalElement {
    /// Undeformed element length (m).
    pub le_m: f64,
    /// Nodal displacements (m) and rotations / slopes (rad).
    pub q: [f64; 12],
    /// Nodal velocities (time derivatives of `q`).
    pub qdot: [f64; 12],
}

impl LocalElement {
    /// Normal bending DOFs (n0, sn0, n1, sn1).
    #[inline]
    pub fn normal_dofs(&self) -> [f64; 4] {
        [self.q[1], self.q[4], self.q[7], self.q[10]]
    }

    /// Rates of the normal bending DOFs.
    #[inline]
    pub fn normal_rates(&self) -> [f64; 4] {
        [self.qdot[1], self.qdot[4], self.qdot[7], self.qdot[10]]
    }

    /// Normal displacement d_n(xi) (m).
    #[inline]
    pub fn normal_displacement(&self, xi: f64) -> f64 {
        dot4(&hermite(xi, self.le_m), &self.normal_dofs())
    }

    /// Penetration pen(xi) = d_n(xi) - C (m).
    #[inline]
    pub fn penetration(&self, xi: f64, clearance_m: f64) -> f64 {
        self.normal_displacement(xi) - clearance_m
    }

    /// Penetration rate pen_dot(xi) at the material point xi (m/s).
    #[inline]
    pub fn penetration_rate(&self, xi: f64) -> f64 {
        dot4(&hermite(xi, self.le_m), &self.normal_rates())
    }
}

/// Load distribution weights of a normal line force density q(x) >= 0 over
/// the contact set S, total F = int_S q dx > 0 (or of a point force).
///
/// The caller applies e.g. a friction force F_t along t as `F_t * bending[j]`
/// on (t0, st0, t1, st1) and reads the velocity of the load centroid as the
/// same weights dotted with the nodal rates (the helpers below do both).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadWeights {
    /// int q N_j dx / F for j = 1..4 (N1..N4 of shape::hermite; entries 2 and
    /// 4 in m): applied to the lateral DOFs (n or t, slopes sn or st) of nodes
    /// 0 and 1.
    pub bending: [f64; 4],
    /// int q dN_j/dx dx / F (j = 1..4; entries 1 and 3 in 1/m): distribution
    /// of a concentrated moment conjugate to the slope.
    pub slope: [f64; 4],
    /// int q psi_i dx / F (psi = shape::linear): axial and torsion DOFs of
    /// nodes 0 and 1.
    pub linear: [f64; 2],
}

#[inline]
fn lateral_indices(lateral: usize) -> [usize; 4] {
    debug_assert!(
        lateral == LATERAL_N || lateral == LATERAL_T,
        "lateral must be 1 (n) or 2 (t)"
    );
    [lateral, lateral + 3, lateral + 6, lateral + 9]
}

#[inline]
fn axial_indices(comp: usize) -> [usize; 2] {
    debug_assert!(comp == AXIAL_A || comp == TORSION_R, "comp must be 0 (a) or 3 (r)");
    [comp, comp + 6]
}

impl LoadWeights {
    /// Weights of a concentrated force at `xi`: N_j(xi), dN_j/dx(xi), psi_i(xi).
    #[inline]
    pub fn point(xi: f64, le_m: f64) -> Self {
        Self {
            bending: hermite(xi, le_m),
            slope: hermite_dx(xi, le_m),
            linear: linear(xi),
        }
    }

    /// Load-weighted mean of a lateral field (`lateral` = 1 for n, 2 for t):
    /// sum of the bending weights times the nodal values of that component
    /// and its slope. With `q = qdot` it is the velocity of the load centroid.
    #[inline]
    pub fn lateral_value(&self, q: &[f64; 12], lateral: usize) -> f64 {
        let k = lateral_indices(lateral);
        (0..4).map(|j| self.bending[j] * q[k[j]]).sum()
    }

    /// Load-weighted mean slope d(lateral)/dx (`lateral` = 1 for n, 2 for t).
    #[inline]
    pub fn slope_value(&self, q: &[f64; 12], lateral: usize) -> f64 {
        let k = lateral_indices(lateral);
        (0..4).map(|j| self.slope[j] * q[k[j]]).sum()
    }

    /// Load-weighted mean of an axial field (`comp` = 0 for a, 3 for r).
    #[inline]
    pub fn axial_value(&self, q: &[f64; 12], comp: usize) -> f64 {
        let k = axial_indices(comp);
        self.linear[0] * q[k[0]] + self.linear[1] * q[k[1]]
    }

    /// Adds the consistent load of a lateral force `f` (N, along n for
    /// `lateral` = 1, t for 2) distributed like q.
    #[inline]
    pub fn add_lateral_force(&self, f: f64, lateral: usize, out: &mut [f64; 12]) {
        let k = lateral_indices(lateral);
        for j in 0..4 {
            out[k[j]] += f * self.bending[j];
        }
    }

    /// Adds the consistent load of an axial force (`comp` = 0, N) or a torsion
    /// moment (`comp` = 3, N m) distributed like q.
    #[inline]
    pub fn add_axial_force(&self, f: f64, comp: usize, out: &mut [f64; 12]) {
        let k = axial_indices(comp);
        out[k[0]] += f * self.linear[0];
        out[k[1]] += f * self.linear[1];
    }

    /// Adds the consistent load of a bending moment `m` (N m) conjugate to the
    /// slope of `lateral` (1: sn, 2: st), distributed like q.
    #[inline]
    pub fn add_moment_on_slope(&self, m: f64, lateral: usize, out: &mut [f64; 12]) {
        let k = lateral_indices(lateral);
        for j in 0..4 {
            out[k[j]] += m * self.slope[j];
        }
    }
}

/// Result of [`segment_load`] / [`segment_load_closed_form`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentLoad {
    /// Generalized forces on the tube (local 12-entry order); only the n and
    /// sn entries (1, 4, 7, 10) are non-zero.
    pub nodal: [f64; 12],
    /// Total normal force F = int q dx >= 0 (N).
    pub force_n: f64,
    /// Contact length b = le * measure of the penetration set (m).
    pub length_m: f64,
    /// Elastic strain energy U_g = K_g le / 2 int pen^2 dxi (J).
    pub energy_j: f64,
    /// Load distribution weights of q.
    pub weights: LoadWeights,
    /// Load-weighted penetration rate int q pen_dot dx / F (m/s).
    pub penetration_rate_weighted: f64,
}

// ---------------------------------------------------------------------------
// Cubic sign intervals

/// At most two sub-intervals (enough for the positive set of a cubic).
#[derive(Clone, Copy)]
struct Ivs {
    iv: [(f64, f64); 2],
    len: usize,
}

impl Ivs {
    #[inline]
    fn new() -> Self {
        Self {
            iv: [(0.0, 0.0); 2],
            len: 0,
        }
    }

    /// Appends [a, b], merging with the previous interval when they touch.
    #[inline]
    fn push(&mut self, a: f64, b: f64) {
        if b <= a {
            return;
        }
        if self.len > 0 && self.iv[self.len - 1].1 >= a {
            self.iv[self.len - 1].1 = b;
        } else if self.len < 2 {
            self.iv[self.len] = (a, b);
            self.len += 1;
        } else {
            // Unreachable in exact arithmetic (a cubic has at most two
            // positive sub-intervals); keep the union conservative.
            self.iv[1].1 = b;
        }
    }
}

/// Monomial coefficients of the Hermite cubic with nodal values d0, d1 and
/// dimensionless end slopes S0 = le s0, S1 = le s1.
#[inline]
fn hermite_monomials(d0: f64, s0: f64, d1: f64, s1: f64) -> [f64; 4] {
    [
        d0,
        s0,
        -3.0 * d0 - 2.0 * s0 + 3.0 * d1 - s1,
        2.0 * d0 + s0 - 2.0 * d1 + s1,
    ]
}

/// Value and derivative of the cubic with monomial coefficients `c`.
#[inline]
fn horner(c: &[f64; 4], x: f64) -> (f64, f64) {
    let v = ((c[3] * x + c[2]) * x + c[1]) * x + c[0];
    let d = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
    (v, d)
}

/// Root of the cubic on [a, b] where it is monotone with a sign change
/// (`fa` = value at a, of the opposite sign to the value at b):
/// Newton iteration safeguarded by bisection, to full precision.
fn bracketed_root(c: &[f64; 4], mut a: f64, mut b: f64, mut fa: f64, fb: f64) -> f64 {
    // secant start
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    for _ in 0..100 {
        let (f, df) = horner(c, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == (fa < 0.0) {
            a = x;
            fa = f;
        } else {
            b = x;
        }
        let step = f / df;
        let xn = x - step;
        if !(xn > a && xn < b) {
            x = 0.5 * (a + b);
            if b - a <= 4.0 * f64::EPSILON {
                return x;
            }
            continue;
        }
        // Newton error after this step ~ |f'' / (2 f')| step^2
        let d2 = 6.0 * c[3] * x + 2.0 * c[2];
        if step.abs() <= 1e-15 || (d2 * step * step).abs() <= 1e-16 * (df + df).abs() {
            return xn;
        }
        x = xn;
    }
    x
}

/// Sub-intervals of [lo, hi] subset of [0, 1] where the cubic `c` exceeds the
/// noise threshold `thr` (values within `thr` of zero at a breakpoint count
/// as zero).
fn positive_intervals(c: &[f64; 4], thr: f64, lo: f64, hi: f64) -> Ivs {
    let mut out = Ivs::new();
    if !(hi > lo) {
        return out;
    }
    // Bernstein coefficients on [lo, hi]: the cubic lies within their hull.
    let (plo, dlo) = horner(c, lo);
    let (phi, dhi) = horner(c, hi);
    let h3 = (hi - lo) / 3.0;
    let (b1, b2) = (plo + h3 * dlo, phi - h3 * dhi);
    if plo.max(b1).max(b2).max(phi) <= thr {
        return out;
    }
    if plo.min(b1).min(b2).min(phi) > thr {
        out.push(lo, hi);
        return out;
    }
    // Breakpoints: ends and the real critical points strictly inside.
    let mut x = [lo, 0.0, 0.0, hi];
    let mut v = [plo, 0.0, 0.0, phi];
    let mut nx = 1;
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut crit = [f64::NAN; 2];
    if qa == 0.0 {
        if qb != 0.0 {
            crit[0] = -qc / qb;
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc == 0.0 {
            crit[0] = -qb / (2.0 * qa);
        } else if disc > 0.0 {
            let q = -0.5 * (qb + disc.sqrt().copysign(qb));
            crit[0] = q / qa;
            if q != 0.0 {
                crit[1] = qc / q;
            }
        }
    }
    if crit[1] < crit[0] {
        crit.swap(0, 1);
    }
    for &xc in &crit {
        if xc > lo && xc < hi {
            x[nx] = xc;
            v[nx] = horner(c, xc).0;
            nx += 1;
        }
    }
    x[nx] = hi;
    v[nx] = phi;
    nx += 1;
    for vk in &mut v[..nx] {
        if vk.abs() <= thr {
            *vk = 0.0;
        }
    }
    for k in 0..nx - 1 {
        let (u, w, vu, vw) = (x[k], x[k + 1], v[k], v[k + 1]);
        match (vu > 0.0, vw > 0.0) {
            (true, true) => out.push(u, w),
            (false, false) => {}
            (false, true) => {
                let r = if vu == 0.0 { u } else { bracketed_root(c, u, w, vu, vw) };
                out.push(r, w);
            }
            (true, false) => {
                let r = if vw == 0.0 { w } else { bracketed_root(c, u, w, vu, vw) };
                out.push(u, r);
            }
        }
    }
    out
}

/// Noise threshold for a cubic built from values of magnitude `scale`.
#[inline]
fn noise(scale: f64) -> f64 {
    32.0 * f64::EPSILON * scale
}

#[inline]
fn penetration_cubic(el: &LocalElement, clearance_m: f64) -> ([f64; 4], f64) {
    let le = el.le_m;
    let (d0, s0, d1, s1) = (el.q[1], le * el.q[4], el.q[7], le * el.q[10]);
    let mut c = hermite_monomials(d0, s0, d1, s1);
    c[0] -= clearance_m;
    let scale = d0.abs() + s0.abs() + d1.abs() + s1.abs() + clearance_m.abs();
    (c, noise(scale))
}

/// Sub-intervals of `[xi_lo, xi_hi]` (clipped to [0, 1]) where the
/// penetration `pen(xi)` is positive, from the real roots of the cubic: at
/// most two, returned in increasing order with their count.
#[inline]
pub fn penetration_intervals(el: &LocalElement, clearance_m: f64, xi_lo: f64, xi_hi: f64) -> ([(f64, f64); 2], usize) {
    // cheap rejection: Bernstein hull of d_n on the whole element
    let le3 = el.le_m / 3.0;
    let (d0, d1) = (el.q[1], el.q[7]);
    if d0.max(d1).max(d0 + le3 * el.q[4]).max(d1 - le3 * el.q[10]) < clearance_m {
        return ([(0.0, 0.0); 2], 0);
    }
    let (c, thr) = penetration_cubic(el, clearance_m);
    let r = positive_intervals(&c, thr, xi_lo.max(0.0), xi_hi.min(1.0));
    (r.iv, r.len)
}

// ---------------------------------------------------------------------------
// Quadrature

#[derive(Clone, Copy, Default)]
struct Acc {
    /// int f dxi, f = pen (1 + hc pen_dot) the load density / K_g
    f: f64,
    /// int f n_j dxi, n = (N1, N2/le, N3, N4/le)
    f_n: [f64; 4],
    /// int f dn_j/dxi dxi
    f_dn: [f64; 4],
    /// int f xi dxi (psi_2; psi_1 = 1 - xi)
    f_x: f64,
    /// int f pen_dot dxi
    f_rate: f64,
    /// int pen^2 dxi
    pen2: f64,
}

/// Nodal penetrations and rates in the dimensionless Hermite basis
/// n = (N1, N2/le, N3, N4/le): pen = n . w (N1 + N3 = 1 absorbs C).
#[inline]
fn nodal_pen(el: &LocalElement, clearance_m: f64) -> ([f64; 4], [f64; 4]) {
    let le = el.le_m;
    let (q, v) = (&el.q, &el.qdot);
    (
        [q[1] - clearance_m, le * q[4], q[7] - clearance_m, le * q[10]],
        [v[1], le * v[4], v[7], le * v[10]],
    )
}

/// Dimensionless Hermite functions n and their xi-derivatives at `x`.
#[inline]
fn hermite_unit(x: f64) -> ([f64; 4], [f64; 4]) {
    let x2 = x * x;
    let x3 = x2 * x;
    let n3 = 3.0 * x2 - 2.0 * x3;
    let t = 6.0 * (x - x2);
    (
        [1.0 - n3, x - 2.0 * x2 + x3, n3, x3 - x2],
        [-t, 1.0 - 4.0 * x + 3.0 * x2, t, 3.0 * x2 - 2.0 * x],
    )
}

/// Gauss rule `(x, w)` on [a, b] accumulating the load integrals with the
/// damping factor `1 + hc pen_dot` (hc = 1.5 alpha).
#[inline]
fn integrate<const NP: usize>(
    (w_pen, w_rate): (&[f64; 4], &[f64; 4]),
    a: f64,
    b: f64,
    (gx, gw): (&[f64; NP], &[f64; NP]),
    hc: f64,
    acc: &mut Acc,
) {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    for k in 0..NP {
        let xi = mid + half * gx[k];
        let w = gw[k] * half;
        let (n, dn) = hermite_unit(xi);
        let pen = dot4(&n, w_pen);
        let f = if hc == 0.0 {
            pen * w
        } else {
            pen * (1.0 + hc * dot4(&n, w_rate)) * w
        };
        acc.f += f;
        for j in 0..4 {
            acc.f_n[j] += f * n[j];
            acc.f_dn[j] += f * dn[j];
        }
        acc.f_x += f * xi;
        acc.f_rate += f * dot4(&n, w_rate);
        acc.pen2 += pen * pen * w;
    }
}

/// `int pen^2 dxi` on [a, b] (degree 6: 4-point Gauss is exact).
#[inline]
fn pen2_integral(w_pen: &[f64; 4], a: f64, b: f64) -> f64 {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut s = 0.0;
    for k in 0..4 {
        let pen = dot4(&hermite_unit(mid + half * GAUSS4_X[k]).0, w_pen);
        s += GAUSS4_W[k] * pen * pen;
    }
    s * half
}

fn finish(el: &LocalElement, kg: f64, acc: &Acc, measure: f64, energy_int: f64) -> SegmentLoad {
    let le = el.le_m;
    let kl = kg * le;
    let inv = 1.0 / acc.f;
    // back to the dimensional N_j (N2 = le n2, N4 = le n4) and d/dx
    let f_n = [acc.f_n[0], le * acc.f_n[1], acc.f_n[2], le * acc.f_n[3]];
    let f_dn = [acc.f_dn[0] / le, acc.f_dn[1], acc.f_dn[2] / le, acc.f_dn[3]];
    let mut nodal = [0.0; 12];
    nodal[1] = -kl * f_n[0];
    nodal[4] = -kl * f_n[1];
    nodal[7] = -kl * f_n[2];
    nodal[10] = -kl * f_n[3];
    SegmentLoad {
        nodal,
        force_n: kl * acc.f,
        length_m: le * measure,
        energy_j: 0.5 * kl * energy_int,
        weights: LoadWeights {
            bending: f_n.map(|x| x * inv),
            slope: f_dn.map(|x| x * inv),
            linear: [(acc.f - acc.f_x) * inv, acc.f_x * inv],
        },
        penetration_rate_weighted: acc.f_rate * inv,
    }
}

/// Segment contact load by Gauss-Legendre quadrature on each penetration
/// sub-interval (exact; see the module docs). `None` when the tube does not
/// penetrate the bar inside `[xi_lo, xi_hi]`.
///
/// `gap_stiffness_n_per_m2` is K_g, `alpha_s_per_m` the Hunt & Crossley
/// damping parameter (0 for the pure spring).
pub fn segment_load(
    el: &LocalElement,
    clearance_m: f64,
    gap_stiffness_n_per_m2: f64,
    alpha_s_per_m: f64,
    xi_lo: f64,
    xi_hi: f64,
) -> Option<SegmentLoad> {
    let (iv, cnt) = penetration_intervals(el, clearance_m, xi_lo, xi_hi);
    if cnt == 0 {
        return None;
    }
    let hc = 1.5 * alpha_s_per_m;
    let (wp, wr) = nodal_pen(el, clearance_m);
    let ws = (&wp, &wr);
    let mut acc = Acc::default();
    let mut measure = 0.0;
    let energy_int;
    if hc == 0.0 || wr == [0.0; 4] {
        for &(a, b) in &iv[..cnt] {
            measure += b - a;
            integrate(ws, a, b, (&GAUSS4_X, &GAUSS4_W), 0.0, &mut acc);
        }
        energy_int = acc.pen2;
    } else {
        // damping factor g(xi) = 1 + hc pen_dot(xi): clip where g <= 0
        let mut g = hermite_monomials(wr[0], wr[1], wr[2], wr[3]);
        for x in &mut g {
            *x *= hc;
        }
        g[0] += 1.0;
        let gthr = noise(1.0 + hc.abs() * (wr[0].abs() + wr[1].abs() + wr[2].abs() + wr[3].abs()));
        let mut e = 0.0;
        for &(a, b) in &iv[..cnt] {
            measure += b - a;
            let pieces = positive_intervals(&g, gthr, a, b);
            if pieces.len == 1 && pieces.iv[0] == (a, b) {
                let before = acc.pen2;
                integrate(ws, a, b, (&GAUSS5_X, &GAUSS5_W), hc, &mut acc);
                e += acc.pen2 - before;
            } else {
                e += pen2_integral(&wp, a, b);
                for &(u, w) in &pieces.iv[..pieces.len] {
                    integrate(ws, u, w, (&GAUSS5_X, &GAUSS5_W), hc, &mut acc);
                }
            }
        }
        energy_int = e;
        if !(acc.f > 0.0) {
            // fully clipped: zero load, elastic weights
            let mut el_acc = Acc::default();
            for &(a, b) in &iv[..cnt] {
                integrate(ws, a, b, (&GAUSS4_X, &GAUSS4_W), 0.0, &mut el_acc);
            }
            if !(el_acc.f > 0.0) {
                return None;
            }
            let mut r = finish(el, gap_stiffness_n_per_m2, &el_acc, measure, energy_int);
            r.nodal = [0.0; 12];
            r.force_n = 0.0;
            return Some(r);
        }
    }
    if !(acc.f > 0.0) {
        return None;
    }
    Some(finish(el, gap_stiffness_n_per_m2, &acc, measure, energy_int))
}

// ---------------------------------------------------------------------------
// Closed forms

/// Monomial coefficients (increasing powers) of n = (N1, N2/le, N3, N4/le).
const N_POLY: [[i64; 4]; 4] = [[1, 0, -3, 2], [0, 1, -2, 1], [0, 0, 3, -2], [0, 0, -1, 1]];
/// Monomial coefficients of dn_j/dxi.
const DN_POLY: [[i64; 3]; 4] = [[0, -6, 6], [1, -4, 3], [0, 6, -6], [0, -2, 3]];
/// Monomial coefficients of psi_1 = 1 - xi, psi_2 = xi.
const PSI_POLY: [[i64; 2]; 2] = [[1, -1], [0, 1]];

/// Products of two families of polynomials (monomial coefficients,
/// increasing powers): `p[i][j] = x_i * y_j`, of degree `M - 1 = A + B - 2`.
const fn poly_products<const I: usize, const A: usize, const J: usize, const B: usize, const M: usize>(
    x: &[[i64; A]; I],
    y: &[[i64; B]; J],
) -> [[[i64; M]; J]; I] {
    let mut p = [[[0i64; M]; J]; I];
    let mut i = 0;
    while i < I {
        let mut j = 0;
        while j < J {
            let mut a = 0;
            while a < A {
                let mut b = 0;
                while b < B {
                    p[i][j][a + b] += x[i][a] * y[j][b];
                    b += 1;
                }
                a += 1;
            }
            j += 1;
        }
        i += 1;
    }
    p
}

/// Antiderivative tables: `A[..][m]` is the coefficient of xi^(m+1) in
/// int_0^xi of the product (integer coefficient / (m + 1)).
const fn antiderivative<const I: usize, const J: usize, const M: usize>(p: [[[i64; M]; J]; I]) -> [[[f64; M]; J]; I] {
    let mut a = [[[0.0; M]; J]; I];
    let mut i = 0;
    while i < I {
        let mut j = 0;
        while j < J {
            let mut m = 0;
            while m < M {
                a[i][j][m] = p[i][j][m] as f64 / (m + 1) as f64;
                m += 1;
            }
            j += 1;
        }
        i += 1;
    }
    a
}

const A_NN: [[[f64; 7]; 4]; 4] = antiderivative(poly_products(&N_POLY, &N_POLY));
const A_N_DN: [[[f64; 6]; 4]; 4] = antiderivative(poly_products(&N_POLY, &DN_POLY));
const A_PSI_N: [[[f64; 5]; 4]; 2] = antiderivative(poly_products(&PSI_POLY, &N_POLY));

const A_N: [[f64; 4]; 4] = {
    let mut a = [[0.0; 4]; 4];
    let mut i = 0;
    while i < 4 {
        let mut m = 0;
        while m < 4 {
            a[i][m] = N_POLY[i][m] as f64 / (m + 1) as f64;
            m += 1;
        }
        i += 1;
    }
    a
};

const A_PSI: [[f64; 2]; 2] = {
    let mut a = [[0.0; 2]; 2];
    let mut i = 0;
    while i < 2 {
        let mut m = 0;
        while m < 2 {
            a[i][m] = PSI_POLY[i][m] as f64 / (m + 1) as f64;
            m += 1;
        }
        i += 1;
    }
    a
};

/// Closed-form integrals over [xi1, xi2] of the dimensionless shape functions
/// n = (N1, N2/le, N3, N4/le) and psi = (1 - xi, xi).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShapeIntegrals {
    /// int n_i n_j dxi (symmetric).
    pub nn: [[f64; 4]; 4],
    /// int n_i dxi.
    pub n: [f64; 4],
    /// int psi_i n_j dxi.
    pub psi_n: [[f64; 4]; 2],
    /// int psi_i dxi.
    pub psi: [f64; 2],
    /// int n_i dn_j/dxi dxi.
    pub n_dn: [[f64; 4]; 4],
}

impl ShapeIntegrals {
    #[inline]
    fn add(&mut self, o: &Self) {
        for i in 0..4 {
            for j in 0..4 {
                self.nn[i][j] += o.nn[i][j];
                self.n_dn[i][j] += o.n_dn[i][j];
            }
            self.n[i] += o.n[i];
            self.psi_n[0][i] += o.psi_n[0][i];
            self.psi_n[1][i] += o.psi_n[1][i];
        }
        self.psi[0] += o.psi[0];
        self.psi[1] += o.psi[1];
    }
}

/// Evaluates the antiderivative polynomials between `xi1` and `xi2`:
/// `int_{xi1}^{xi2} n_i n_j dxi`, `int n_i dxi`, `int psi_i n_j dxi`,
/// `int psi_i dxi`, `int n_i dn_j/dxi dxi` (see [`ShapeIntegrals`]).
pub fn shape_integrals(xi1: f64, xi2: f64) -> ShapeIntegrals {
    // e[k] = xi2^(k+1) - xi1^(k+1) = (xi2 - xi1) S_k, S_k = sum_m xi2^m xi1^(k-m)
    let h = xi2 - xi1;
    let mut e = [0.0; 7];
    let mut s = 1.0;
    let mut p2 = 1.0;
    e[0] = h;
    for ek in e.iter_mut().skip(1) {
        p2 *= xi2;
        s = xi1 * s + p2;
        *ek = h * s;
    }
    let mut r = ShapeIntegrals::default();
    for i in 0..4 {
        for j in i..4 {
            let v: f64 = (0..7).map(|m| A_NN[i][j][m] * e[m]).sum();
            r.nn[i][j] = v;
            r.nn[j][i] = v;
        }
        for j in 0..4 {
            r.n_dn[i][j] = (0..6).map(|m| A_N_DN[i][j][m] * e[m]).sum();
        }
        r.n[i] = (0..4).map(|m| A_N[i][m] * e[m]).sum();
    }
    for i in 0..2 {
        for j in 0..4 {
            r.psi_n[i][j] = (0..5).map(|m| A_PSI_N[i][j][m] * e[m]).sum();
        }
        r.psi[i] = A_PSI[i][0] * e[0] + A_PSI[i][1] * e[1];
    }
    r
}

/// The corrected Appendix-A polynomials H1..H15 of Eqs. (21)-(22) for the
/// overlap [0, eta], from the general closed form. In
///
/// ```text
/// U_g = K_g le / 2 * ( d_A^2 H1 + le d_A th_A H2 + d_A d_E H3 + le d_A th_E H4
///     + d_A C H5 + le^2 th_A^2 H6 + le th_A d_E H7 + le^2 th_A th_E H8
///     + le th_A C H9 + d_E^2 H10 + le d_E th_E H11 + d_E C H12
///     + le^2 th_E^2 H13 + le th_E C H14 + C^2 H15 )
/// ```
///
/// they are H = (I11, 2 I12, 2 I13, 2 I14, -2 J1, I22, 2 I23, 2 I24, -2 J2,
/// I33, 2 I34, -2 J3, I44, -2 J4, eta) with I_ij = int_0^eta n_i n_j and
/// J_i = int_0^eta n_i ([`shape_integrals`]).
pub fn h_polynomials(eta: f64) -> [f64; 15] {
    let s = shape_integrals(0.0, eta);
    let (i, j) = (&s.nn, &s.n);
    [
        i[0][0],
        2.0 * i[0][1],
        2.0 * i[0][2],
        2.0 * i[0][3],
        -2.0 * j[0],
        i[1][1],
        2.0 * i[1][2],
        2.0 * i[1][3],
        -2.0 * j[1],
        i[2][2],
        2.0 * i[2][3],
        -2.0 * j[2],
        i[3][3],
        -2.0 * j[3],
        eta,
    ]
}

/// Corrected Eq. (25): `Ha_ij = int_{xi1}^{xi2} psi_i n_j dxi` with
/// n = (N1, N2/le, N3, N4/le, -1); multiplies (d_A, le th_A, d_E, le th_E, C).
pub fn friction_axial_matrix(xi1: f64, xi2: f64) -> [[f64; 5]; 2] {
    let s = shape_integrals(xi1, xi2);
    let row = |i: usize| [s.psi_n[i][0], s.psi_n[i][1], s.psi_n[i][2], s.psi_n[i][3], -s.psi[i]];
    [row(0), row(1)]
}

/// Corrected Eq. (27): `Ht_ij = int_{xi1}^{xi2} n_i n_j dxi` with
/// n = (N1, N2/le, N3, N4/le, -1) (rows and columns dimensionless; rows 2
/// and 4 times `le` give the loads on the slope DOFs).
pub fn friction_tangential_matrix(xi1: f64, xi2: f64) -> [[f64; 5]; 4] {
    let s = shape_integrals(xi1, xi2);
    let row = |i: usize| [s.nn[i][0], s.nn[i][1], s.nn[i][2], s.nn[i][3], -s.n[i]];
    [row(0), row(1), row(2), row(3)]
}

/// Segment contact load of the pure spring (alpha = 0) from the closed-form
/// integrals (same result as [`segment_load`] with alpha = 0, to round-off).
pub fn segment_load_closed_form(
    el: &LocalElement,
    clearance_m: f64,
    gap_stiffness_n_per_m2: f64,
    xi_lo: f64,
    xi_hi: f64,
) -> Option<SegmentLoad> {
    let (iv, cnt) = penetration_intervals(el, clearance_m, xi_lo, xi_hi);
    if cnt == 0 {
        return None;
    }
    let le = el.le_m;
    let mut s = shape_integrals(iv[0].0, iv[0].1);
    let mut measure = iv[0].1 - iv[0].0;
    for &(a, b) in &iv[1..cnt] {
        s.add(&shape_integrals(a, b));
        measure += b - a;
    }
    // N1 + N3 = 1, so pen is the Hermite cubic of the nodal penetrations:
    // pen = n . w with w = (d_A - C, le th_A, d_E - C, le th_E). Same as the
    // (d_A, le th_A, d_E, le th_E, C) form with the N5 = -1 column, without
    // its cancellation.
    let d = el.normal_dofs();
    let w = [d[0] - clearance_m, le * d[1], d[2] - clearance_m, le * d[3]];
    let r = el.normal_rates();
    let vd = [r[0], le * r[1], r[2], le * r[3]];
    let ipen = dot4(&s.n, &w);
    if !(ipen > 0.0) {
        return None;
    }
    let mut ipen_n = [0.0; 4];
    let mut ipen_dn = [0.0; 4];
    for j in 0..4 {
        ipen_n[j] = dot4(&s.nn[j], &w);
        ipen_dn[j] = (0..4).map(|k| s.n_dn[k][j] * w[k]).sum::<f64>();
    }
    let ipen2 = dot4(&ipen_n, &w);
    let ipen_psi = [dot4(&s.psi_n[0], &w), dot4(&s.psi_n[1], &w)];
    let ipen_rate = dot4(&ipen_n, &vd);
    // back to the dimensional N_j: N2 = le n2, N4 = le n4; dN_j/dx = dN_j/dxi / le
    let unit = [1.0, le, 1.0, le];
    let kl = gap_stiffness_n_per_m2 * le;
    let inv = 1.0 / ipen;
    let mut nodal = [0.0; 12];
    let mut bending = [0.0; 4];
    let mut slope = [0.0; 4];
    for j in 0..4 {
        let fn_j = ipen_n[j] * unit[j];
        nodal[1 + 3 * j] = -kl * fn_j;
        bending[j] = fn_j * inv;
        slope[j] = ipen_dn[j] * unit[j] / le * inv;
    }
    Some(SegmentLoad {
        nodal,
        force_n: kl * ipen,
        length_m: le * measure,
        energy_j: 0.5 * kl * ipen2,
        weights: LoadWeights {
            bending,
            slope,
            linear: [ipen_psi[0] * inv, ipen_psi[1] * inv],
        },
        penetration_rate_weighted: ipen_rate * inv,
    })
}

#[inline]
fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

#[cfg(test)]
mod tests {
    use super::*;

    const LE: f64 = 0.0206;
    const C: f64 = 1.0e-4;
    const KG: f64 = 2.0e8;

    /// Element whose penetration pen(xi) = p(xi) for the cubic p given by
    /// value and derivative (d/dxi).
    fn el_from_pen(p: impl Fn(f64) -> (f64, f64), c: f64) -> LocalElement {
        let (p0, dp0) = p(0.0);
        let (p1, dp1) = p(1.0);
        let mut q = [0.0; 12];
        q[1] = p0 + c;
        q[4] = dp0 / LE;
        q[7] = p1 + c;
        q[10] = dp1 / LE;
        LocalElement {
            le_m: LE,
            q,
            qdot: [0.0; 12],
        }
    }

    /// k (xi - r1)(xi - r2)(xi - r3) with its derivative.
    fn roots3(k: f64, r: [f64; 3]) -> impl Fn(f64) -> (f64, f64) {
        move |x| {
            let (a, b, c) = (x - r[0], x - r[1], x - r[2]);
            (k * a * b * c, k * (b * c + a * c + a * b))
        }
    }

    fn check_intervals(got: ([(f64, f64); 2], usize), want: &[(f64, f64)]) {
        assert_eq!(got.1, want.len(), "count: got {:?}, want {want:?}", got);
        for (g, w) in got.0[..got.1].iter().zip(want) {
            assert!(
                (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12,
                "got {:?}, want {want:?}",
                got
            );
        }
    }

    fn sample_element() -> LocalElement {
        // curved, physical scale; penetration crosses zero inside
        let mut q = [0.0; 12];
        q[0] = 2.0e-5;
        q[1] = 0.8e-4;
        q[2] = -3.0e-5;
        q[3] = 1.0e-3;
        q[4] = 1.5e-2;
        q[5] = 4.0e-3;
        q[6] = -1.0e-5;
        q[7] = 1.3e-4;
        q[8] = 2.0e-5;
        q[9] = -2.0e-3;
        q[10] = -6.0e-3;
        q[11] = 1.0e-3;
        let mut qdot = [0.0; 12];
        for (k, v) in qdot.iter_mut().enumerate() {
            *v = 0.01 * ((k as f64) * 0.7).sin();
        }
        LocalElement { le_m: LE, q, qdot }
    }

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    fn assert_loads_close(a: &SegmentLoad, b: &SegmentLoad, tol: f64) {
        let s = max_abs(&a.nodal);
        for k in 0..12 {
            assert!(
                (a.nodal[k] - b.nodal[k]).abs() <= tol * s,
                "nodal[{k}] {} vs {}",
                a.nodal[k],
                b.nodal[k]
            );
        }
        let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
        assert!(rel(a.force_n, b.force_n) <= tol, "force");
        assert!(
            rel(a.energy_j, b.energy_j) <= tol,
            "energy {} {}",
            a.energy_j,
            b.energy_j
        );
        assert!(rel(a.length_m, b.length_m) <= tol, "length");
        let wa = a.weights;
        let wb = b.weights;
        for j in 0..4 {
            assert!((wa.bending[j] - wb.bending[j]).abs() <= tol * max_abs(&wa.bending));
            assert!((wa.slope[j] - wb.slope[j]).abs() <= tol * max_abs(&wa.slope));
        }
        for i in 0..2 {
            assert!((wa.linear[i] - wb.linear[i]).abs() <= tol);
        }
        assert!(
            (a.penetration_rate_weighted - b.penetration_rate_weighted).abs()
                <= tol * a.penetration_rate_weighted.abs().max(1e-30)
        );
    }

    #[test]
    fn gauss5_integrates_degree_nine_exactly() {
        for p in 0..=9 {
            let s: f64 = GAUSS5_X.iter().zip(GAUSS5_W).map(|(x, w)| w * x.powi(p)).sum();
            let exact = if p % 2 == 0 { 2.0 / (p as f64 + 1.0) } else { 0.0 };
            assert!((s - exact).abs() < 2e-16, "degree {p}: {s} vs {exact}");
        }
    }

    #[test]
    fn intervals_three_roots_in_range() {
        let k = 1e-3;
        let r = [0.1, 0.45, 0.85];
        let el = el_from_pen(roots3(k, r), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.1, 0.45), (0.85, 1.0)]);
        let el = el_from_pen(roots3(-k, r), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.0, 0.1), (0.45, 0.85)]);
        // restricted range cutting through the positive parts
        check_intervals(penetration_intervals(&el, C, 0.05, 0.6), &[(0.05, 0.1), (0.45, 0.6)]);
    }

    #[test]
    fn intervals_two_and_one_roots_in_range() {
        let el = el_from_pen(roots3(1e-3, [0.2, 0.7, 1.5]), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.2, 0.7)]);
        // one real root, complex pair: (xi - 0.3)(xi^2 + 1)
        let el = el_from_pen(
            |x: f64| {
                let k = 2e-4;
                (k * (x - 0.3) * (x * x + 1.0), k * ((x * x + 1.0) + 2.0 * x * (x - 0.3)))
            },
            C,
        );
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.3, 1.0)]);
        check_intervals(penetration_intervals(&el, C, 0.4, 0.9), &[(0.4, 0.9)]);
        check_intervals(penetration_intervals(&el, C, 0.0, 0.25), &[]);
    }

    #[test]
    fn intervals_double_root() {
        // tangency from below at 0.3: no sliver, contact only beyond 0.8
        let k = 1e-4;
        let below = |x: f64| {
            let (a, b) = (x - 0.3, x - 0.8);
            (k * a * a * b, k * (2.0 * a * b + a * a))
        };
        let el = el_from_pen(below, C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.8, 1.0)]);
        // tangency from above at 0.3: one merged interval [0, 0.8]
        let above = |x: f64| {
            let (v, d) = below(x);
            (-v, -d)
        };
        let el = el_from_pen(above, C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.0, 0.8)]);
        // double root of a quadratic touching zero from below: nothing
        let el = el_from_pen(|x: f64| (-k * (x - 0.5).powi(2), -2.0 * k * (x - 0.5)), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[]);
    }

    #[test]
    fn intervals_root_exactly_at_range_ends() {
        let el = el_from_pen(roots3(1e-3, [0.2, 0.5, 0.9]), C);
        check_intervals(penetration_intervals(&el, C, 0.2, 1.0), &[(0.2, 0.5), (0.9, 1.0)]);
        // root at xi_lo with the cubic decreasing there: no sliver
        let el = el_from_pen(roots3(-1e-3, [0.2, 0.5, 0.9]), C);
        check_intervals(penetration_intervals(&el, C, 0.2, 1.0), &[(0.5, 0.9)]);
        // root at xi_hi
        check_intervals(penetration_intervals(&el, C, 0.0, 0.9), &[(0.0, 0.2), (0.5, 0.9)]);
        check_intervals(penetration_intervals(&el, C, 0.0, 0.5), &[(0.0, 0.2)]);
    }

    #[test]
    fn intervals_degenerate_polynomials() {
        let k = 1e-4;
        // quadratic (c3 = 0), positive between its roots
        let el = el_from_pen(|x: f64| (-k * (x - 0.25) * (x - 0.75), -k * (2.0 * x - 1.0)), C);
        assert!(hermite_monomials(el.q[1], LE * el.q[4], el.q[7], LE * el.q[10])[3].abs() < 1e-18);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.25, 0.75)]);
        // linear
        let el = el_from_pen(|x: f64| (k * (x - 0.4), k), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[(0.4, 1.0)]);
        let el = el_from_pen(|x: f64| (-k * (x - 0.4), -k), C);
        check_intervals(penetration_intervals(&el, C, 0.1, 1.0), &[(0.1, 0.4)]);
        // constants
        let el = el_from_pen(|_| (1e-6, 0.0), C);
        check_intervals(penetration_intervals(&el, C, 0.3, 0.7), &[(0.3, 0.7)]);
        let el = el_from_pen(|_| (-1e-6, 0.0), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[]);
        let el = el_from_pen(|_| (0.0, 0.0), C);
        check_intervals(penetration_intervals(&el, C, 0.0, 1.0), &[]);
        // empty range
        let el = el_from_pen(|_| (1e-6, 0.0), C);
        check_intervals(penetration_intervals(&el, C, 0.5, 0.5), &[]);
    }

    /// Test-side quadrature of a function over [a, b], composite 4-point
    /// Gauss on 8 panels.
    fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let m = 8;
        let h = (b - a) / m as f64;
        let mut s = 0.0;
        for p in 0..m {
            let (u, w) = (a + p as f64 * h, a + (p + 1) as f64 * h);
            for k in 0..4 {
                let x = 0.5 * (u + w) + 0.5 * (w - u) * GAUSS4_X[k];
                s += 0.5 * (w - u) * GAUSS4_W[k] * f(x);
            }
        }
        s
    }

    #[test]
    fn friction_matrices_closed_form_match_quadrature() {
        for &(a, b) in &[(0.0, 0.37), (0.58, 1.0), (0.21, 0.74), (0.0, 1.0), (0.9, 0.9001)] {
            let ha = friction_axial_matrix(a, b);
            let ht = friction_tangential_matrix(a, b);
            let nfun = |x: f64, j: usize| {
                if j == 4 {
                    -1.0
                } else {
                    hermite(x, 1.0)[j]
                }
            };
            for j in 0..5 {
                for i in 0..2 {
                    let want = quad(|x| linear(x)[i] * nfun(x, j), a, b);
                    assert!(
                        (ha[i][j] - want).abs() <= 1e-12 * want.abs().max(1e-3 * (b - a)),
                        "Ha[{i}][{j}] on [{a},{b}]: {} vs {want}",
                        ha[i][j]
                    );
                }
                for i in 0..4 {
                    let want = quad(|x| nfun(x, i) * nfun(x, j), a, b);
                    assert!(
                        (ht[i][j] - want).abs() <= 1e-12 * want.abs().max(1e-3 * (b - a)),
                        "Ht[{i}][{j}] on [{a},{b}]: {} vs {want}",
                        ht[i][j]
                    );
                }
            }
            // and the n_i dn_j/dxi table
            let s = shape_integrals(a, b);
            for i in 0..4 {
                for j in 0..4 {
                    let want = quad(|x| hermite(x, 1.0)[i] * hermite_dx(x, 1.0)[j], a, b);
                    assert!(
                        (s.n_dn[i][j] - want).abs() <= 1e-12 * want.abs().max(1e-3 * (b - a)),
                        "n_dn[{i}][{j}] on [{a},{b}]: {} vs {want}",
                        s.n_dn[i][j]
                    );
                }
            }
        }
    }

    #[test]
    fn closed_form_matches_quadrature_to_round_off() {
        let mut worst: f64 = 0.0;
        let cases: Vec<(LocalElement, f64, f64)> = vec![
            // overlap starting at node 0 (pen > 0 at node 0, root inside)
            (el_from_pen(roots3(-1e-3, [0.4, 1.3, 2.0]), C), 0.0, 1.0),
            // overlap ending at node 1
            (el_from_pen(roots3(1e-3, [0.35, 1.4, 2.2]), C), 0.0, 1.0),
            // strictly inside the element: extent [0.2, 0.85], full penetration
            (sample_element(), 0.2, 0.85),
            // strictly inside: both ends of the contact are roots
            (el_from_pen(roots3(-1e-3, [0.15, 0.7, 1.8]), C), 0.05, 0.95),
            // two sub-intervals
            (el_from_pen(roots3(2e-3, [0.1, 0.45, 0.85]), C), 0.0, 1.0),
            // whole element
            (sample_element(), 0.0, 1.0),
        ];
        for (mut el, lo, hi) in cases {
            for k in 0..12 {
                el.qdot[k] = 0.02 * ((k as f64) * 1.3).cos();
            }
            let a = segment_load(&el, C, KG, 0.0, lo, hi).expect("contact");
            let b = segment_load_closed_form(&el, C, KG, lo, hi).expect("contact");
            assert_loads_close(&a, &b, 1e-12);
            let s = max_abs(&a.nodal);
            for k in 0..12 {
                worst = worst.max((a.nodal[k] - b.nodal[k]).abs() / s);
            }
            let de = (a.energy_j - b.energy_j).abs() / a.energy_j;
            let dw = (0..4)
                .map(|j| (a.weights.slope[j] - b.weights.slope[j]).abs() / max_abs(&a.weights.slope))
                .fold(0.0, f64::max);
            println!("case [{lo}, {hi}]: energy {de:.1e}, slope weights {dw:.1e}");
            worst = worst.max(de);
        }
        println!("closed form vs quadrature worst relative difference: {worst:.2e}");
    }

    /// Corrected Appendix-A polynomials as listed in physics.md, typed in
    /// independently.
    fn h_notes(e: f64) -> [f64; 15] {
        let p = |k: i32| e.powi(k);
        [
            4. / 7. * p(7) - 2. * p(6) + 9. / 5. * p(5) + p(4) - 2. * p(3) + e,
            4. / 7. * p(7) - 7. / 3. * p(6) + 16. / 5. * p(5) - p(4) - 4. / 3. * p(3) + p(2),
            -8. / 7. * p(7) + 4. * p(6) - 18. / 5. * p(5) - p(4) + 2. * p(3),
            4. / 7. * p(7) - 5. / 3. * p(6) + 6. / 5. * p(5) + 0.5 * p(4) - 2. / 3. * p(3),
            -p(4) + 2. * p(3) - 2. * e,
            1. / 7. * p(7) - 2. / 3. * p(6) + 6. / 5. * p(5) - p(4) + 1. / 3. * p(3),
            -4. / 7. * p(7) + 7. / 3. * p(6) - 16. / 5. * p(5) + 1.5 * p(4),
            2. / 7. * p(7) - p(6) + 6. / 5. * p(5) - 0.5 * p(4),
            -0.5 * p(4) + 4. / 3. * p(3) - p(2),
            4. / 7. * p(7) - 2. * p(6) + 9. / 5. * p(5),
            -4. / 7. * p(7) + 5. / 3. * p(6) - 6. / 5. * p(5),
            p(4) - 2. * p(3),
            1. / 7. * p(7) - 1. / 3. * p(6) + 1. / 5. * p(5),
            -0.5 * p(4) + 2. / 3. * p(3),
            e,
        ]
    }

    /// H polynomials exactly as printed in the paper's Appendix A.
    fn h_printed(e: f64) -> [f64; 15] {
        let mut h = h_notes(e);
        let p = |k: i32| e.powi(k);
        h[6] = -4. / 7. * p(7) + 7. / 3. * p(6) + 16. / 5. * p(5) + 1.5 * p(4);
        h[7] = 2. / 7. * p(7) - p(6) + 6. / 5. * p(5) - p(4);
        h[10] = -4. / 7. * p(7) - 5. / 3. * p(6) - 6. / 5. * p(5);
        h[13] = -0.5 * p(4) + 2. / 3. * p(6);
        h
    }

    #[test]
    fn h_polynomials_are_the_corrected_ones() {
        let printed_ok = [0, 1, 2, 3, 4, 5, 8, 9, 11, 12, 14];
        let printed_wrong = [6, 7, 10, 13];
        let mut max_wrong = [0.0f64; 4];
        for k in 1..=20 {
            let eta = k as f64 / 20.0;
            let h = h_polynomials(eta);
            let notes = h_notes(eta);
            let printed = h_printed(eta);
            // the general closed form on [0, eta]
            // the general closed form on [0, eta] (Ht with its N5 = -1 column)
            let t = friction_tangential_matrix(0.0, eta);
            let general = [
                t[0][0],
                2.0 * t[0][1],
                2.0 * t[0][2],
                2.0 * t[0][3],
                2.0 * t[0][4],
                t[1][1],
                2.0 * t[1][2],
                2.0 * t[1][3],
                2.0 * t[1][4],
                t[2][2],
                2.0 * t[2][3],
                2.0 * t[2][4],
                t[3][3],
                2.0 * t[3][4],
                eta,
            ];
            for m in 0..15 {
                assert!((h[m] - general[m]).abs() < 1e-15, "H{} vs general", m + 1);
            }
            for m in 0..15 {
                assert!((h[m] - notes[m]).abs() < 1e-14, "H{} at {eta}", m + 1);
            }
            for &m in &printed_ok {
                assert!((h[m] - printed[m]).abs() < 1e-14, "printed H{}", m + 1);
            }
            for (w, &m) in printed_wrong.iter().enumerate() {
                max_wrong[w] = max_wrong[w].max((h[m] - printed[m]).abs());
            }
            // Eq. (21) with these H equals the quadrature energy on [0, eta]
            let el = sample_element();
            let (da, ta, de, te) = (el.q[1], el.q[4], el.q[7], el.q[10]);
            let u21 = KG * LE / 2.0
                * (da * da * h[0]
                    + LE * da * ta * h[1]
                    + da * de * h[2]
                    + LE * da * te * h[3]
                    + da * C * h[4]
                    + LE * LE * ta * ta * h[5]
                    + LE * ta * de * h[6]
                    + LE * LE * ta * te * h[7]
                    + LE * ta * C * h[8]
                    + de * de * h[9]
                    + LE * de * te * h[10]
                    + de * C * h[11]
                    + LE * LE * te * te * h[12]
                    + LE * te * C * h[13]
                    + C * C * h[14]);
            let uq = 0.5 * KG * LE * quad(|x| el.penetration(x, C).powi(2), 0.0, eta);
            assert!((u21 - uq).abs() <= 1e-11 * uq, "Eq. 21 at {eta}: {u21} vs {uq}");
        }
        for (w, &m) in printed_wrong.iter().enumerate() {
            assert!(
                max_wrong[w] > 1e-2,
                "printed H{} should differ, max diff {}",
                m + 1,
                max_wrong[w]
            );
        }
    }

    #[test]
    fn corrected_eq22_gives_the_nodal_forces() {
        // overlap [0, eta]: sample element penetrates over the whole element
        let el = sample_element();
        let c = 0.5e-4;
        let (iv, n) = penetration_intervals(&el, c, 0.0, 0.6);
        assert_eq!((n, iv[0]), (1, (0.0, 0.6)));
        let eta = 0.6;
        let h = h_polynomials(eta);
        let l = LE;
        let m = [
            [2. * h[0], l * h[1], h[2], l * h[3], h[4]],
            [l * h[1], 2. * l * l * h[5], l * h[6], l * l * h[7], l * h[8]],
            [h[2], l * h[6], 2. * h[9], l * h[10], h[11]],
            [l * h[3], l * l * h[7], l * h[10], 2. * l * l * h[12], l * h[13]],
        ];
        let x = [el.q[1], el.q[4], el.q[7], el.q[10], c];
        let load = segment_load(&el, c, KG, 0.0, 0.0, 0.6).unwrap();
        let idx = [1, 4, 7, 10];
        for r in 0..4 {
            let du: f64 = KG * LE / 2.0 * (0..5).map(|k| m[r][k] * x[k]).sum::<f64>();
            assert!(
                (du + load.nodal[idx[r]]).abs() <= 1e-12 * load.nodal[idx[r]].abs(),
                "row {r}: {du} vs {}",
                -load.nodal[idx[r]]
            );
        }
        // the printed (2,2) entry Le^2 H6 (without the factor 2) is wrong
        let printed_row2: f64 = KG * LE / 2.0
            * (l * h[1] * x[0] + l * l * h[5] * x[1] + l * h[6] * x[2] + l * l * h[7] * x[3] + l * h[8] * x[4]);
        assert!((printed_row2 + load.nodal[4]).abs() > 1e-3 * load.nodal[4].abs());
    }

    fn segment_energy(el: &LocalElement, lo: f64, hi: f64) -> f64 {
        segment_load(el, C, KG, 0.0, lo, hi).map_or(0.0, |s| s.energy_j)
    }

    #[test]
    fn segment_forces_are_minus_energy_gradient() {
        let interior = {
            // contact set boundary strictly inside the extent
            let mut el = el_from_pen(roots3(-1e-3, [0.3, 0.75, 1.6]), C);
            el.q[0] = 1e-5;
            el
        };
        let two = el_from_pen(roots3(2e-3, [0.1, 0.45, 0.85]), C);
        let cases = [
            (sample_element(), 0.1, 0.9),
            (interior, 0.0, 1.0),
            (interior, 0.2, 0.6),
            (two, 0.0, 1.0),
        ];
        let idx = [1, 4, 7, 10];
        let steps = [1e-10, 1e-8, 1e-10, 1e-8];
        let mut worst: f64 = 0.0;
        for (el, lo, hi) in cases {
            let (_, n) = penetration_intervals(&el, C, lo, hi);
            assert!(n >= 1);
            let load = segment_load(&el, C, KG, 0.0, lo, hi).unwrap();
            let scale = max_abs(&load.nodal);
            for (k, &i) in idx.iter().enumerate() {
                let mut p = el;
                let mut m = el;
                p.q[i] += steps[k];
                m.q[i] -= steps[k];
                let fd = -(segment_energy(&p, lo, hi) - segment_energy(&m, lo, hi)) / (2.0 * steps[k]);
                let err = (fd - load.nodal[i]).abs() / load.nodal[i].abs().max(1e-3 * scale);
                worst = worst.max(err);
                assert!(err < 1e-6, "dof {i}: fd {fd} vs {}", load.nodal[i]);
            }
        }
        println!("segment FD gradient worst relative error: {worst:.2e}");
    }

    #[test]
    fn weights_of_a_uniform_penetration() {
        let delta = 2.0e-5;
        let (lo, hi) = (0.2, 0.9);
        let vdot = 0.03;
        let mut q = [0.0; 12];
        q[1] = C + delta;
        q[7] = C + delta;
        let mut qdot = [0.0; 12];
        qdot[1] = vdot;
        qdot[7] = vdot;
        let el = LocalElement { le_m: LE, q, qdot };
        let b = LE * (hi - lo);
        // independent antiderivatives of N_j (xi units)
        let anti = |x: f64| {
            [
                x - x.powi(3) + 0.5 * x.powi(4),
                LE * (0.5 * x * x - 2. / 3. * x.powi(3) + 0.25 * x.powi(4)),
                x.powi(3) - 0.5 * x.powi(4),
                LE * (-x.powi(3) / 3. + 0.25 * x.powi(4)),
            ]
        };
        for load in [
            segment_load(&el, C, KG, 0.0, lo, hi).unwrap(),
            segment_load_closed_form(&el, C, KG, lo, hi).unwrap(),
        ] {
            assert!((load.force_n - KG * delta * b).abs() <= 1e-12 * load.force_n);
            assert!((load.length_m - b).abs() <= 1e-15);
            assert!((load.energy_j - 0.5 * KG * delta * delta * b).abs() <= 1e-12 * load.energy_j);
            let mid = 0.5 * (lo + hi);
            assert!((load.weights.linear[0] - (1.0 - mid)).abs() < 1e-12);
            assert!((load.weights.linear[1] - mid).abs() < 1e-12);
            let (ah, al) = (anti(hi), anti(lo));
            let (nh, nl) = (hermite(hi, LE), hermite(lo, LE));
            for j in 0..4 {
                let consistent = LE * (ah[j] - al[j]) / b;
                assert!((load.weights.bending[j] - consistent).abs() <= 1e-12 * consistent.abs());
                let sl = (nh[j] - nl[j]) / b;
                assert!((load.weights.slope[j] - sl).abs() <= 1e-12 * sl.abs());
            }
            // centroid velocity / position through the helpers
            assert!((load.weights.lateral_value(&el.qdot, LATERAL_N) - vdot).abs() < 1e-14);
            assert!((load.weights.lateral_value(&el.q, LATERAL_N) - (C + delta)).abs() < 1e-17);
            assert!(load.weights.slope_value(&el.q, LATERAL_N).abs() < 1e-15);
            assert!((load.penetration_rate_weighted - vdot).abs() < 1e-14);
            // the normal forces are the consistent load of the uniform q
            let mut f = [0.0; 12];
            load.weights.add_lateral_force(-load.force_n, LATERAL_N, &mut f);
            for k in 0..12 {
                assert!((f[k] - load.nodal[k]).abs() <= 1e-12 * load.force_n);
            }
        }
    }

    #[test]
    fn friction_through_weights_equals_corrected_eq25_eq27() {
        let el = el_from_pen(roots3(2e-3, [0.1, 0.45, 0.85]), C);
        for &(lo, hi) in &[(0.0, 1.0), (0.3, 0.95), (0.05, 0.4)] {
            let load = segment_load(&el, C, KG, 0.0, lo, hi).unwrap();
            let (iv, n) = penetration_intervals(&el, C, lo, hi);
            let x = [el.q[1], LE * el.q[4], el.q[7], LE * el.q[10], C];
            let mut ha_x = [0.0; 2];
            let mut ht_x = [0.0; 4];
            for &(a, b) in &iv[..n] {
                let ha = friction_axial_matrix(a, b);
                let ht = friction_tangential_matrix(a, b);
                for i in 0..2 {
                    ha_x[i] += (0..5).map(|k| ha[i][k] * x[k]).sum::<f64>();
                }
                for i in 0..4 {
                    ht_x[i] += (0..5).map(|k| ht[i][k] * x[k]).sum::<f64>();
                }
            }
            let mu = 0.1;
            let fa = mu * load.force_n; // axial friction force magnitude
            let mut out = [0.0; 12];
            load.weights.add_axial_force(fa, AXIAL_A, &mut out);
            load.weights.add_lateral_force(fa, LATERAL_T, &mut out);
            let unit = [1.0, LE, 1.0, LE];
            for i in 0..2 {
                let want = mu * KG * LE * ha_x[i];
                assert!((out[6 * i] - want).abs() <= 1e-12 * fa, "axial {i}");
            }
            let tidx = [2, 5, 8, 11];
            for j in 0..4 {
                let want = mu * KG * LE * ht_x[j] * unit[j];
                assert!((out[tidx[j]] - want).abs() <= 1e-12 * fa, "tangential {j}");
            }
            // normal load: Ht * x is also int pen n_j, the normal force
            for j in 0..4 {
                let want = -KG * LE * ht_x[j] * unit[j];
                assert!((load.nodal[1 + 3 * j] - want).abs() <= 1e-12 * load.force_n);
            }
        }
    }

    /// Brute force: midpoint rule with max(0, .) clipping.
    fn brute(el: &LocalElement, alpha: f64, lo: f64, hi: f64, n: usize) -> (f64, [f64; 4]) {
        let h = (hi - lo) / n as f64;
        let mut f = 0.0;
        let mut fj = [0.0; 4];
        for k in 0..n {
            let x = lo + (k as f64 + 0.5) * h;
            let pen = el.penetration(x, C);
            if pen <= 0.0 {
                continue;
            }
            let qd = (KG * pen * (1.0 + 1.5 * alpha * el.penetration_rate(x))).max(0.0);
            f += qd * LE * h;
            let nj = hermite(x, LE);
            for j in 0..4 {
                fj[j] -= qd * nj[j] * LE * h;
            }
        }
        (f, fj)
    }

    #[test]
    fn hunt_crossley_uniform_and_damped_exactness() {
        let alpha = 0.8;
        let delta = 2.0e-5;
        let mut el = LocalElement {
            le_m: LE,
            q: [0.0; 12],
            qdot: [0.0; 12],
        };
        el.q[1] = C + delta;
        el.q[7] = C + delta;
        // approaching
        el.qdot[1] = 0.2;
        el.qdot[7] = 0.2;
        let load = segment_load(&el, C, KG, alpha, 0.1, 0.7).unwrap();
        let b = 0.6 * LE;
        let want = KG * delta * b * (1.0 + 1.5 * alpha * 0.2);
        assert!((load.force_n - want).abs() <= 1e-12 * want);
        // general damped state without clipping: 5-point Gauss is exact
        let mut el = sample_element();
        for k in 0..12 {
            el.qdot[k] = 0.05 * ((k as f64) * 0.9).sin();
        }
        let load = segment_load(&el, C, KG, alpha, 0.0, 1.0).unwrap();
        let (iv, n) = penetration_intervals(&el, C, 0.0, 1.0);
        let mut f = 0.0;
        for &(a, b) in &iv[..n] {
            f += quad(
                |x| KG * LE * el.penetration(x, C) * (1.0 + 1.5 * alpha * el.penetration_rate(x)),
                a,
                b,
            );
        }
        assert!((load.force_n - f).abs() <= 1e-12 * f, "{} vs {f}", load.force_n);
        // the degree-9 moments: nodal forces and the rate-weighted penetration
        let idx = [1, 4, 7, 10];
        let qdens = |x: f64| KG * LE * el.penetration(x, C) * (1.0 + 1.5 * alpha * el.penetration_rate(x));
        let mut fr = 0.0;
        for j in 0..4 {
            let mut fj = 0.0;
            for &(a, b) in &iv[..n] {
                fj -= quad(|x| qdens(x) * hermite(x, LE)[j], a, b);
                if j == 0 {
                    fr += quad(|x| qdens(x) * el.penetration_rate(x), a, b);
                }
            }
            assert!((load.nodal[idx[j]] - fj).abs() <= 1e-12 * f, "nodal {j}");
        }
        assert!(
            // relative to the pen_dot scale (0.05 m/s): the mean has cancellation
            (load.penetration_rate_weighted - fr / f).abs() <= 1e-12 * 0.05,
            "{} vs {}",
            load.penetration_rate_weighted,
            fr / f
        );
        // energy is the elastic one
        let e0 = segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap().energy_j;
        assert!((load.energy_j - e0).abs() <= 1e-12 * e0);
    }

    #[test]
    fn hunt_crossley_clips_pointwise_never_negative() {
        let alpha = 0.8;
        let delta = 2.0e-5;
        let mut el = LocalElement {
            le_m: LE,
            q: [0.0; 12],
            qdot: [0.0; 12],
        };
        el.q[1] = C + delta;
        el.q[7] = C + delta;
        // fast uniform separation: 1 + 1.5 alpha pen_dot = -1 everywhere
        el.qdot[1] = -2.0 / (1.5 * alpha);
        el.qdot[7] = el.qdot[1];
        let load = segment_load(&el, C, KG, alpha, 0.0, 1.0).expect("penetrating");
        assert_eq!(load.force_n, 0.0);
        assert!(load.nodal.iter().all(|&x| x == 0.0));
        assert!((load.weights.linear[0] - 0.5).abs() < 1e-12);
        assert!(load.energy_j > 0.0);
        // partial clipping: pen_dot varies from -2/(1.5 alpha) to +1 along the element
        el.qdot[1] = -2.0 / (1.5 * alpha);
        el.qdot[7] = 1.0;
        el.qdot[4] = 0.0;
        el.qdot[10] = 0.0;
        let load = segment_load(&el, C, KG, alpha, 0.0, 1.0).unwrap();
        let (f, fj) = brute(&el, alpha, 0.0, 1.0, 200_000);
        assert!(load.force_n > 0.0);
        assert!((load.force_n - f).abs() <= 1e-8 * f, "{} vs {f}", load.force_n);
        let idx = [1, 4, 7, 10];
        for j in 0..4 {
            assert!((load.nodal[idx[j]] - fj[j]).abs() <= 1e-7 * load.force_n, "j {j}");
        }
        // without clipping the integral would be smaller (negative density)
        let unclipped = quad(
            |x| KG * LE * el.penetration(x, C) * (1.0 + 1.5 * alpha * el.penetration_rate(x)),
            0.0,
            1.0,
        );
        assert!(unclipped < load.force_n - 1e-3 * load.force_n);
    }

    #[test]
    fn no_penetration_gives_none() {
        let mut el = sample_element();
        el.q[1] = 0.5e-4;
        el.q[7] = 0.5e-4;
        el.q[4] = 1e-3;
        el.q[10] = -1e-3;
        assert!(segment_load(&el, C, KG, 0.5, 0.0, 1.0).is_none());
        assert!(segment_load_closed_form(&el, C, KG, 0.0, 1.0).is_none());
        // penetration only outside the support extent
        let el = el_from_pen(roots3(-1e-3, [0.6, 1.5, 2.0]), C);
        assert!(segment_load(&el, C, KG, 0.0, 0.7, 1.0).is_none());
        assert!(segment_load(&el, C, KG, 0.0, 0.0, 0.7).is_some());
    }

    #[test]
    fn load_weight_helpers() {
        let w = LoadWeights::point(0.3, LE);
        let el = sample_element();
        assert!((w.lateral_value(&el.q, LATERAL_N) - el.normal_displacement(0.3)).abs() < 1e-18);
        let t = [el.q[2], el.q[5], el.q[8], el.q[11]];
        assert!((w.lateral_value(&el.q, LATERAL_T) - dot4(&hermite(0.3, LE), &t)).abs() < 1e-18);
        let slope = dot4(&hermite_dx(0.3, LE), &t);
        assert!((w.slope_value(&el.q, LATERAL_T) - slope).abs() < 1e-16);
        assert!((w.axial_value(&el.q, AXIAL_A) - (0.7 * el.q[0] + 0.3 * el.q[6])).abs() < 1e-18);
        assert!((w.axial_value(&el.q, TORSION_R) - (0.7 * el.q[3] + 0.3 * el.q[9])).abs() < 1e-18);
        // virtual work: generalized loads dotted with q give force times value
        let mut out = [0.0; 12];
        w.add_lateral_force(2.0, LATERAL_T, &mut out);
        w.add_axial_force(3.0, AXIAL_A, &mut out);
        w.add_moment_on_slope(0.5, LATERAL_N, &mut out);
        let work: f64 = (0..12).map(|k| out[k] * el.q[k]).sum();
        let want = 2.0 * w.lateral_value(&el.q, LATERAL_T)
            + 3.0 * w.axial_value(&el.q, AXIAL_A)
            + 0.5 * w.slope_value(&el.q, LATERAL_N);
        assert!((work - want).abs() < 1e-16);
        assert_eq!(out[3], 0.0);
        assert_eq!(out[9], 0.0);
    }

    /// The closed forms of two disjoint intervals added (`ShapeIntegrals::add`,
    /// as for a load of two segments) are the integrals over their union in
    /// every table, the linear `psi` ones too, which the segment load does
    /// not read: [0.1, 0.35] and [0.6, 0.95] against the test-side
    /// quadrature (exact for these polynomials of degree <= 6), round-off
    /// relative to the larger of the value and 1e-3 of the union's length.
    #[test]
    fn shape_integrals_of_two_intervals_add_in_every_table() {
        let (a, b) = ((0.1, 0.35), (0.6, 0.95));
        let mut s = shape_integrals(a.0, a.1);
        s.add(&shape_integrals(b.0, b.1));
        let union = |f: &dyn Fn(f64) -> f64| quad(f, a.0, a.1) + quad(f, b.0, b.1);
        let close = |got: f64, want: f64, what: &str| {
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-3 * 0.6),
                "{what}: {got} vs {want}"
            );
        };
        for i in 0..4 {
            for j in 0..4 {
                let nn = union(&|x| hermite(x, 1.0)[i] * hermite(x, 1.0)[j]);
                close(s.nn[i][j], nn, &format!("nn[{i}][{j}]"));
                let n_dn = union(&|x| hermite(x, 1.0)[i] * hermite_dx(x, 1.0)[j]);
                close(s.n_dn[i][j], n_dn, &format!("n_dn[{i}][{j}]"));
            }
            close(s.n[i], union(&|x| hermite(x, 1.0)[i]), &format!("n[{i}]"));
            for k in 0..2 {
                let psi_n = union(&|x| linear(x)[k] * hermite(x, 1.0)[i]);
                close(s.psi_n[k][i], psi_n, &format!("psi_n[{k}][{i}]"));
            }
        }
        for k in 0..2 {
            close(s.psi[k], union(&|x| linear(x)[k]), &format!("psi[{k}]"));
        }
    }
}
