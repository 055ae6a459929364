//! Edge (inter-nodal point) tube/support contact, HWD05 Sect. 2.1, Eqs. (1)-(9)
//! and (16)-(19), with the errata of the physics notes applied.
//!
//! # Geometry
//!
//! The element and its DOFs are those of [`LocalElement`] (bar frame: axial
//! e_x, outward bar normal n, tangent t). The support edge is the straight
//! line `{x = xi_edge le, n = C}` parallel to t (the edge of a flat bar whose
//! contact face is the plane n = C). The current tube axis is the chord from
//! the current position of node 0, `(a0, n0, t0)`, to that of node 1,
//! `(le + a1, n1, t1)` (Eqs. 1-2, 4-5). Point B is the normal projection of
//! the edge on this chord, i.e. the point of the chord closest to the edge
//! line; because the edge runs along t, the t components of Eq. (1) drop out
//! exactly and B is the projection of `(xi_edge le, C)` on the chord in the
//! (x, n) plane:
//! `eta_B = ((xi_edge le - a0) Lx + (C - n0) Ln) / (Lx^2 + Ln^2)`,
//! `Lx = le + a1 - a0`, `Ln = n1 - n0`, clamped to [0, 1]. With the linear
//! interpolation of the axial displacement the chord parameter equals the
//! material coordinate, so eta_B is also the position of the material point
//! B on the element. The penetration is `delta_B = d_n(eta_B) - C` with the
//! Hermite interpolation of Eq. (6)-(7).
//!
//! # Contact conditions (HWD05 Sect. 2.1 (i)-(iii), as implemented)
//!
//! With `outward = +1` the support extent lies at xi < xi_edge, the
//! principal contact node (PCN, A) is node 0 and the neighbouring one (NCN,
//! E) node 1; with `outward = -1` the roles swap. Edge contact requires:
//! - (i) the PCN does not penetrate: `n_PCN - C <= 0` (otherwise the contact
//!   is a segment contact, handled by [`super::segment`]);
//! - (ii) the tube axis heads into the bar beyond the edge:
//!   `n_NCN > n_PCN` (the paper's "normal component of the NCN negative" in
//!   its sign convention, read as a relative condition);
//! - (iii) `delta_B > 0` at the clamped B. The paper states (iii) as "the
//!   intersection of the tube surface with the support plane lies within
//!   the support width", which, given (i) and (ii), is the same as the axis
//!   being past the bar plane at the edge. Clamping B to the element keeps an
//!   edge that sits on a node (xi_edge = 1) in contact when the projection
//!   falls a hair outside; a clamped B is then the node itself.
//!
//! # Force
//!
//! Hunt & Crossley law (Eq. 8 corrected, the printed damping term lacks the
//! velocity): `F = max(0, K delta_B (1 + 1.5 alpha delta_B_dot))`. The
//! generalized forces on the tube are `-F d(delta_B)/dq`, the exact gradient
//! of the gap including the dependence of eta_B on the axial and lateral
//! nodal displacements, so that for alpha = 0 they are exactly `-dU/dq` with
//! `U = K delta_B^2 / 2` (conservative). Decomposed, they are
//! - the normal part `-F N_j(eta_B)` on (n0, sn0, n1, sn1): Eq. (19) with
//!   the 8th entry corrected to phi3 (node E translation), plus a
//!   second-order term `-F d_n'(eta_B) d(eta_B)/dn_{0,1}` of relative size
//!   ~ slope * (C - n0 + Ln) / le;
//! - the axial part on (a0, a1): `-F d_n'(eta_B) d(eta_B)/da_i`, which to
//!   first order is `+F s_B psi_i(eta_B)` with s_B the slope of the tube at
//!   B: the Eq. (9) term `F (n . u_ta) psi_i`, with the local slope at B in
//!   place of the chord slope (they coincide for a straight element).
//!
//! Sign of the axial part: the energy-consistent force is perpendicular to
//! the tube surface at B, so an axis rising toward the bar beyond the edge
//! is pushed outward (toward the NCN). A literal reading of Eqs. (8)-(9)
//! ("F along the support normal, then decomposed") puts the whole force
//! along n, i.e. no axial component in the bar frame; that force is not
//! conservative. We follow the gradient.
//!
//! `delta_B_dot` is the exact time derivative `d(delta_B)/dq . qdot` (it
//! includes the slip of B along the element), so that `F delta_B_dot` is the
//! power of the contact force. Friction is applied by the caller through
//! the point weights at B.

// `!(x > 0.0)` is deliberate: NaN inputs must take the no-contact branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::segment::{LoadWeights, LocalElement};
use crate::shape::{hermite, hermite_dx};

/// Result of [`edge_load`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeLoad {
    /// Generalized forces on the tube (local 12-entry order): non-zero on
    /// (a0, n0, sn0, a1, n1, sn1).
    pub nodal: [f64; 12],
    /// Contact force magnitude F >= 0 (N), Hunt & Crossley.
    pub force_n: f64,
    /// Penetration delta_B > 0 (m).
    pub penetration_m: f64,
    /// Position eta_B of point B on the element (0..1).
    pub xi_b: f64,
    /// Elastic energy K delta_B^2 / 2 (J).
    pub energy_j: f64,
    /// Point weights at B (N_j, dN_j/dx, psi_i at eta_B).
    pub weights: LoadWeights,
    /// d(delta_B)/dt (m/s).
    pub penetration_rate_m_per_s: f64,
    /// Axial (e_x) component of the contact force on the tube, the sum of the
    /// a0 and a1 entries of `nodal` (N); the Eq. (9) axial part.
    pub axial_force_n: f64,
}

/// Point B and the gap there, without any contact condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeGap {
    /// Position eta_B of B on the element, clamped to [0, 1].
    pub xi_b: f64,
    /// Whether the projection fell outside the element and was clamped.
    pub clamped: bool,
    /// delta_B = d_n(eta_B) - C (m), any sign.
    pub penetration_m: f64,
    /// d(delta_B)/dq (12 entries; zero on t, r, st).
    pub gradient: [f64; 12],
}

/// Projection of the support edge on the current chord and the gap at B
/// (see the module docs), with its exact gradient.
#[inline]
pub fn edge_gap(el: &LocalElement, clearance_m: f64, xi_edge: f64) -> EdgeGap {
    let le = el.le_m;
    let q = &el.q;
    let lx = le + q[6] - q[0];
    let ln = q[7] - q[1];
    let u = xi_edge * le - q[0];
    let w = clearance_m - q[1];
    let l2 = lx * lx + ln * ln;
    let s_raw = (u * lx + w * ln) / l2;
    let clamped = !(0.0..=1.0).contains(&s_raw);
    let s = s_raw.clamp(0.0, 1.0);
    let nj = hermite(s, le);
    let d = [q[1], q[4], q[7], q[10]];
    let delta = nj[0] * d[0] + nj[1] * d[1] + nj[2] * d[2] + nj[3] * d[3] - clearance_m;
    let mut g = [0.0; 12];
    g[1] = nj[0];
    g[4] = nj[1];
    g[7] = nj[2];
    g[10] = nj[3];
    if !clamped {
        let dn = hermite_dx(s, le);
        let ddelta_ds = le * (dn[0] * d[0] + dn[1] * d[1] + dn[2] * d[2] + dn[3] * d[3]);
        let k = ddelta_ds / l2;
        g[0] += k * (2.0 * s * lx - lx - u);
        g[6] += k * (u - 2.0 * s * lx);
        g[1] += k * (2.0 * s * ln - ln - w);
        g[7] += k * (w - 2.0 * s * ln);
    }
    EdgeGap {
        xi_b: s,
        clamped,
        penetration_m: delta,
        gradient: g,
    }
}

/// Edge contact load, or `None` when any of the conditions (i)-(iii) of the
/// module docs fails.
///
/// `xi_edge` in (0, 1] is the position of the support edge on the element;
/// `outward` is +1 when the support extent lies at xi < xi_edge, -1 when it
/// lies at xi > xi_edge. `stiffness_n_per_m` is K_spr and `alpha_s_per_m`
/// the Hunt & Crossley damping parameter.
pub fn edge_load(
    el: &LocalElement,
    clearance_m: f64,
    stiffness_n_per_m: f64,
    alpha_s_per_m: f64,
    xi_edge: f64,
    outward: f64,
) -> Option<EdgeLoad> {
    let (pcn, ncn) = if outward > 0.0 { (1, 7) } else { (7, 1) };
    // (i) the principal contact node does not penetrate
    if el.q[pcn] - clearance_m > 0.0 {
        return None;
    }
    // (ii) the axis heads into the bar beyond the edge
    if !(el.q[ncn] > el.q[pcn]) {
        return None;
    }
    // (iii) penetration at B
    let gap = edge_gap(el, clearance_m, xi_edge);
    let delta = gap.penetration_m;
    if !(delta > 0.0) {
        return None;
    }
    let rate: f64 = (0..12).map(|k| gap.gradient[k] * el.qdot[k]).sum();
    let force = (stiffness_n_per_m * delta * (1.0 + 1.5 * alpha_s_per_m * rate)).max(0.0);
    let nodal = gap.gradient.map(|g| -force * g);
    Some(EdgeLoad {
        nodal,
        force_n: force,
        penetration_m: delta,
        xi_b: gap.xi_b,
        energy_j: 0.5 * stiffness_n_per_m * delta * delta,
        weights: LoadWeights::point(gap.xi_b, el.le_m),
        penetration_rate_m_per_s: rate,
        axial_force_n: nodal[0] + nodal[6],
    })
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    const LE: f64 = 0.0206;
    const C: f64 = 1.0e-4;
    const K: f64 = 1.0e6;

    /// Rigidly rotated straight element rising toward the bar at xi = 1,
    /// with axial and tangential motion; edge at xi = 0.6, extent xi < 0.6.
    fn rigid() -> LocalElement {
        let (n0, n1) = (0.6e-4, 1.6e-4);
        let s = (n1 - n0) / LE;
        let mut q = [0.0; 12];
        q[0] = 1.0e-5;
        q[1] = n0;
        q[2] = 3.0e-5;
        q[3] = 1.0e-3;
        q[4] = s;
        q[5] = 2.0e-3;
        q[6] = -2.0e-5;
        q[7] = n1;
        q[8] = -1.0e-5;
        q[9] = -1.0e-3;
        q[10] = s;
        q[11] = 1.0e-3;
        let mut qdot = [0.0; 12];
        for (k, v) in qdot.iter_mut().enumerate() {
            *v = 0.01 * ((k as f64) * 0.7 + 0.3).sin();
        }
        LocalElement { le_m: LE, q, qdot }
    }

    /// Curved element (slopes differ from the chord).
    fn curved() -> LocalElement {
        let mut el = rigid();
        el.q[4] = 1.2e-2;
        el.q[10] = -2.0e-3;
        el.q[7] = 1.4e-4;
        el
    }

    fn energy(el: &LocalElement, xi_edge: f64) -> f64 {
        let g = edge_gap(el, C, xi_edge);
        0.5 * K * g.penetration_m * g.penetration_m
    }

    fn fd_check(el: &LocalElement, xi_edge: f64, outward: f64) -> f64 {
        let load = edge_load(el, C, K, 0.0, xi_edge, outward).expect("edge contact");
        let scale = load.nodal.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut worst: f64 = 0.0;
        for k in 0..12 {
            // lateral 1e-10 m, rotations 1e-8 rad; axial 1e-8 m because the
            // axial DOFs enter through le + a1 - a0, rounded at eps * le
            let h = if k % 6 == 1 || k % 6 == 2 { 1e-10 } else { 1e-8 };
            let mut p = *el;
            let mut m = *el;
            p.q[k] += h;
            m.q[k] -= h;
            let fd = -(energy(&p, xi_edge) - energy(&m, xi_edge)) / (2.0 * h);
            let err = (fd - load.nodal[k]).abs() / load.nodal[k].abs().max(1e-4 * scale);
            if std::env::var("EDGE_DEBUG").is_ok() {
                println!("dof {k}: fd {fd:.12e} nodal {:.12e} err {err:.2e}", load.nodal[k]);
            }
            assert!(err < 1e-6, "dof {k}: fd {fd} vs {}", load.nodal[k]);
            worst = worst.max(err);
        }
        worst
    }

    #[test]
    fn edge_forces_are_minus_energy_gradient_on_all_dofs() {
        let mut worst: f64 = 0.0;
        worst = worst.max(fd_check(&rigid(), 0.6, 1.0));
        worst = worst.max(fd_check(&curved(), 0.6, 1.0));
        worst = worst.max(fd_check(&curved(), 0.85, 1.0));
        // mirrored: extent at xi > xi_edge, PCN = node 1
        worst = worst.max(fd_check(&mirror(&curved()), 0.4, -1.0));
        println!("edge FD gradient worst relative error: {worst:.2e}");
        // the axial entries are non-trivial (Eq. 9 term) and t, r entries zero
        let load = edge_load(&rigid(), C, K, 0.0, 0.6, 1.0).unwrap();
        assert!(load.nodal[0] > 0.0 && load.nodal[6] > 0.0);
        for k in [2, 3, 5, 8, 9, 11] {
            assert_eq!(load.nodal[k], 0.0);
        }
    }

    #[test]
    fn edge_load_matches_eq9_eq19_to_first_order() {
        for el in [rigid(), curved()] {
            let load = edge_load(&el, C, K, 0.0, 0.6, 1.0).unwrap();
            let f = load.force_n;
            let q = &el.q;
            // Eq. (1)-(2), (9): u_ta from the current nodal positions
            let (lx, ln, lt) = (LE + q[6] - q[0], q[7] - q[1], q[8] - q[2]);
            let l = (lx * lx + ln * ln + lt * lt).sqrt();
            let n_dot_uta = ln / l;
            let w = load.weights;
            // Eq. (19) normal part (8th entry with phi3): -F N_j(eta_B)
            let idx = [1, 4, 7, 10];
            let mut worst_n: f64 = 0.0;
            for j in 0..4 {
                let want = -f * w.bending[j];
                worst_n = worst_n.max((load.nodal[idx[j]] - want).abs() / f);
            }
            // axial part: the local slope at B times F, distributed by psi
            let slope_b = w.slope_value(q, 1);
            let mut worst_a: f64 = 0.0;
            for i in 0..2 {
                let want = f * slope_b * w.linear[i];
                worst_a = worst_a.max((load.nodal[6 * i] - want).abs() / (f * slope_b).abs());
            }
            // with the chord slope of Eq. (9) instead (straight element only)
            let rel_chord = (load.axial_force_n - f * n_dot_uta).abs() / (f * n_dot_uta).abs();
            println!(
                "Eq.19 normal part rel {worst_n:.2e}, axial vs F s_B psi rel {worst_a:.2e}, axial vs F n.u_ta rel {rel_chord:.2e}"
            );
            // second-order terms: slope * (C - n0 + Ln)/le and (a0 - a1)/le
            let small = slope_b.abs() * (C - q[1] + ln.abs()) / LE;
            assert!(worst_n < 2.0 * small, "{worst_n} vs {small}");
            let axial_small = ((q[0] - q[6]).abs() + (C - q[1]).abs() + ln.abs()) / LE;
            assert!(worst_a < 2.0 * axial_small, "{worst_a}");
            if el == rigid() {
                assert!(rel_chord < 2.0 * axial_small, "{rel_chord}");
            }
        }
    }

    #[test]
    fn edge_point_b_and_weights() {
        let el = rigid();
        let load = edge_load(&el, C, K, 0.0, 0.6, 1.0).unwrap();
        // B is the foot of the perpendicular from the edge to the chord
        let q = &el.q;
        let a = (q[0], q[1]);
        let e = (LE + q[6], q[7]);
        let b = (a.0 + load.xi_b * (e.0 - a.0), a.1 + load.xi_b * (e.1 - a.1));
        let to_edge = (0.6 * LE - b.0, C - b.1);
        let dot = to_edge.0 * (e.0 - a.0) + to_edge.1 * (e.1 - a.1);
        assert!(dot.abs() < 1e-15 * LE * LE);
        assert!((load.xi_b - 0.6).abs() < 0.01);
        assert_eq!(load.weights, LoadWeights::point(load.xi_b, LE));
        let want = el.normal_displacement(load.xi_b) - C;
        assert!((load.penetration_m - want).abs() < 1e-20);
        assert!((load.energy_j - 0.5 * K * want * want).abs() <= 1e-15 * load.energy_j);
        assert!((load.force_n - K * want).abs() <= 1e-12 * load.force_n);
    }

    #[test]
    fn each_violated_condition_gives_none() {
        let base = rigid();
        assert!(edge_load(&base, C, K, 0.0, 0.6, 1.0).is_some());
        // (i) alone: the PCN penetrates (NCN still higher, delta_B > 0)
        let mut el = base;
        el.q[1] = C + 1e-6;
        el.q[4] = (el.q[7] - el.q[1]) / LE;
        el.q[10] = el.q[4];
        assert!(el.q[7] > el.q[1] && edge_gap(&el, C, 0.6).penetration_m > 0.0);
        assert!(edge_load(&el, C, K, 0.0, 0.6, 1.0).is_none());
        // (ii) alone: bulging element, PCN below C, NCN not higher than PCN,
        // but delta_B > 0
        let mut el = base;
        el.q[1] = C - 1e-6;
        el.q[7] = C - 1e-6;
        el.q[4] = 1e-2;
        el.q[10] = -1e-2;
        assert!(edge_gap(&el, C, 0.6).penetration_m > 0.0);
        assert!(edge_load(&el, C, K, 0.0, 0.6, 1.0).is_none());
        // (iii) alone: heading into the bar but not reaching it at the edge
        let mut el = base;
        el.q[1] = 0.0;
        el.q[7] = 1.2e-4;
        el.q[4] = el.q[7] / LE;
        el.q[10] = el.q[4];
        assert!(el.q[7] > el.q[1] && el.q[1] < C);
        assert!(edge_gap(&el, C, 0.6).penetration_m < 0.0);
        assert!(edge_load(&el, C, K, 0.0, 0.6, 1.0).is_none());
        // wrong side: the same state seen with the extent beyond the edge
        // violates (ii) (the PCN is node 1, the higher one) and (i)
        assert!(edge_load(&base, C, K, 0.0, 0.6, -1.0).is_none());
    }

    /// Condition (i) is `n_PCN - C <= 0`, closed, as the support-level test
    /// of the caller (`pcn_free`): a PCN exactly on the bar plane still
    /// gives edge contact. A straight tube from `(0, C)` rising by `h` over
    /// the element: B is the foot of the perpendicular from the edge point
    /// `(xi_e le, C)` on the chord, `eta_B = xi_e le^2 / (le^2 + h^2)`, and
    /// the axis there is `h eta_B` past the plane (the Hermite interpolation
    /// of a straight line is the line), so `F = K h eta_B`.
    #[test]
    fn a_pcn_exactly_on_the_bar_plane_still_gives_edge_contact() {
        let h = 4.0e-5;
        let xi_e = 0.5;
        let mut q = [0.0; 12];
        q[1] = C;
        q[4] = h / LE;
        q[7] = C + h;
        q[10] = h / LE;
        let el = LocalElement {
            le_m: LE,
            q,
            qdot: [0.0; 12],
        };
        assert_eq!(el.q[1] - C, 0.0);
        let load = edge_load(&el, C, K, 0.0, xi_e, 1.0).expect("edge contact with the PCN on the plane");
        let eta_b = xi_e * LE * LE / (LE * LE + h * h);
        assert!((load.xi_b - eta_b).abs() < 1e-12, "{} vs {eta_b}", load.xi_b);
        let want = K * h * eta_b;
        assert!((load.force_n - want).abs() <= 1e-9 * want, "{} vs {want}", load.force_n);
        // mirrored: the PCN is node 1, exactly on the plane
        let m = edge_load(&mirror(&el), C, K, 0.0, 1.0 - xi_e, -1.0).expect("mirrored edge contact");
        assert!((m.force_n - want).abs() <= 1e-9 * want, "{} vs {want}", m.force_n);
    }

    /// Condition (iii) is `delta_B > 0`, open: a tube that reaches the edge
    /// with zero penetration touches nothing (no contact, not a contact of
    /// zero force), as a point contact at zero gap. The edge on node 1, the
    /// NCN exactly on the bar plane and moving into it, node 1 pulled back
    /// axially so that the projection is clamped to the node: B is node 1
    /// and `delta_B = n1 - C = 0` exactly (N3(1) = 1, the others 0).
    #[test]
    fn a_tube_reaching_the_edge_with_zero_penetration_is_not_in_contact() {
        let mut el = rigid();
        el.q[0] = -2.0e-6;
        el.q[6] = -3.0e-6;
        el.q[7] = C;
        el.qdot[7] = 0.1;
        let g = edge_gap(&el, C, 1.0);
        assert!(g.clamped && g.xi_b == 1.0, "{g:?}");
        assert_eq!(g.penetration_m, 0.0);
        assert!(el.q[7] > el.q[1] && el.q[1] < C);
        assert_eq!(edge_load(&el, C, K, 0.8, 1.0, 1.0), None);
        // a hair further in: contact, F = K delta_B (1 + 1.5 alpha v)
        el.q[7] = C + 1.0e-9;
        let load = edge_load(&el, C, K, 0.8, 1.0, 1.0).expect("edge contact");
        let want = K * 1.0e-9 * (1.0 + 1.5 * 0.8 * 0.1);
        assert!((load.force_n - want).abs() <= 1e-6 * want, "{} vs {want}", load.force_n);
    }

    /// Mirror x -> le - x: swap nodes, flip a and the slopes.
    fn mirror(el: &LocalElement) -> LocalElement {
        let f = |v: &[f64; 12]| {
            let mut m = [0.0; 12];
            for node in 0..2 {
                let src = 6 * (1 - node);
                let dst = 6 * node;
                m[dst] = -v[src];
                m[dst + 1] = v[src + 1];
                m[dst + 2] = v[src + 2];
                m[dst + 3] = -v[src + 3];
                m[dst + 4] = -v[src + 4];
                m[dst + 5] = -v[src + 5];
            }
            m
        };
        LocalElement {
            le_m: el.le_m,
            q: f(&el.q),
            qdot: f(&el.qdot),
        }
    }

    #[test]
    fn mirrored_edge_gives_mirrored_load() {
        let el = curved();
        let a = edge_load(&el, C, K, 0.7, 0.6, 1.0).unwrap();
        let b = edge_load(&mirror(&el), C, K, 0.7, 0.4, -1.0).unwrap();
        assert!((a.force_n - b.force_n).abs() <= 1e-12 * a.force_n);
        assert!((a.xi_b - (1.0 - b.xi_b)).abs() < 1e-14);
        let mut back = LocalElement {
            le_m: LE,
            q: b.nodal,
            qdot: [0.0; 12],
        };
        back = mirror(&back);
        for k in 0..12 {
            assert!((back.q[k] - a.nodal[k]).abs() <= 1e-12 * a.force_n, "k {k}");
        }
    }

    #[test]
    fn hunt_crossley_edge() {
        let alpha = 0.8;
        let el = curved();
        let g = edge_gap(&el, C, 0.6);
        let load = edge_load(&el, C, K, alpha, 0.6, 1.0).unwrap();
        // the rate is the exact time derivative of delta_B
        let h = 1e-6;
        let mut p = el;
        let mut m = el;
        for k in 0..12 {
            p.q[k] += h * el.qdot[k];
            m.q[k] -= h * el.qdot[k];
        }
        let fd = (edge_gap(&p, C, 0.6).penetration_m - edge_gap(&m, C, 0.6).penetration_m) / (2.0 * h);
        let rate = load.penetration_rate_m_per_s;
        assert!((fd - rate).abs() <= 1e-7 * rate.abs(), "{fd} vs {rate}");
        let want = K * g.penetration_m * (1.0 + 1.5 * alpha * rate);
        assert!((load.force_n - want).abs() <= 1e-12 * want);
        // fast separation: clipped to zero, never negative
        let mut el2 = el;
        el2.qdot = [0.0; 12];
        el2.qdot[7] = -3.0; // NCN moving away from the bar
        let load = edge_load(&el2, C, K, alpha, 0.6, 1.0).unwrap();
        assert!(load.penetration_rate_m_per_s < -1.0 / (1.5 * alpha));
        assert_eq!(load.force_n, 0.0);
        assert!(load.nodal.iter().all(|&x| x == 0.0));
        assert!(load.energy_j > 0.0);
    }

    #[test]
    fn edge_on_a_node_is_clamped() {
        // edge at node 1 (xi_edge = 1): projection falls beyond the element
        let mut el = rigid();
        el.q[0] = -2.0e-6;
        el.q[6] = 3.0e-6; // node 1 moved outward: s slightly < 1 ...
        let g = edge_gap(&el, C, 1.0);
        // B is the foot of the perpendicular from the edge point (LE, C)
        // to the chord from (q0, n0) to (LE + q6, n1) in the (x, n) plane,
        // at s = ((LE + 2e-6)(LE + 5e-6) + 4e-5 x 1e-4) / ((LE + 5e-6)^2 +
        // 1e-4^2) = 0.999840 by hand: inside the element, not clamped
        assert!(!g.clamped && (g.xi_b - 0.99984).abs() < 1e-5, "{g:?}");
        let chord = (LE + el.q[6] - el.q[0], el.q[7] - el.q[1]);
        let b = (el.q[0] + g.xi_b * chord.0, el.q[1] + g.xi_b * chord.1);
        let to_edge = (LE - b.0, C - b.1);
        let dot = to_edge.0 * chord.0 + to_edge.1 * chord.1;
        assert!(dot.abs() <= 1e-12 * to_edge.0.hypot(to_edge.1) * chord.0.hypot(chord.1));
        el.q[6] = -3.0e-6; // ... or beyond: clamped to the NCN itself
        let g = edge_gap(&el, C, 1.0);
        assert!(g.clamped && g.xi_b == 1.0);
        let load = edge_load(&el, C, K, 0.0, 1.0, 1.0).unwrap();
        assert!((load.penetration_m - (el.q[7] - C)).abs() < 1e-20);
        assert!((load.nodal[7] + load.force_n).abs() <= 1e-15 * load.force_n);
        fd_check(&el, 1.0, 1.0);
    }
}
