//! The distributed segment contact of one beam element over the support
//! width (HWD05 Sect. 2.2, `contact::segment`) against closed forms.
//!
//! The tube's normal displacement is a polynomial of degree <= 3 in the
//! axial coordinate x (m), which the element's Hermite interpolation
//! reproduces exactly; its penetration `pen(x) = d(x) - C` is built from
//! chosen roots, so the contact set is known by hand. The expectations are
//! the moments `int q x^k dx` of the line force density
//! `q = K_g pen (1 + 1.5 alpha pen_dot)` over that set, integrated here in
//! monomials of x (exact polynomial antiderivatives), not in the element's
//! shape functions. The generalized forces are checked through virtual
//! work: for a cubic field w(x) with nodal values (w(0), w'(0), w(le),
//! w'(le)), the nodal forces dotted with them equal `-int q w dx`, and the
//! four monomials 1, x, x^2, x^3 fix all four forces. The physical scale is
//! that of HWD05's support: an element of 20.6 mm, a clearance of 0.1 mm,
//! K_g = 2e8 N/m^2, penetrations of microns. The tolerances are round-off:
//! the program's quadrature is exact for these polynomials; the expectations'
//! monomial antiderivatives lose digits to cancellation when the segment lies
//! near node 1 (terms of x^k at x ~ le against an integral of the small
//! product; 1.5e-12 relative measured on the energy), hence 1e-11 there and
//! 1e-12 elsewhere.
#![allow(clippy::needless_range_loop)]

mod common;

use common::poly::{deriv, eval, integral, mul, Poly};
use fretsim_core::contact::segment::{
    segment_load, segment_load_closed_form, LocalElement, SegmentLoad, AXIAL_A, LATERAL_N, LATERAL_T, TORSION_R,
};

/// Element length (m), clearance (m) and gap stiffness (N/m^2).
const LE: f64 = 0.0206;
const C: f64 = 1.0e-4;
const KG: f64 = 2.0e8;

/// int over the union of `set` of p.
fn integral_on(p: &[f64], set: &[(f64, f64)]) -> f64 {
    set.iter().map(|&(a, b)| integral(p, a, b)).sum()
}

/// `k (x - r_1) ... (x - r_m)`.
fn from_roots(k: f64, roots: &[f64]) -> Poly {
    roots.iter().fold(vec![k], |p, &r| mul(&p, &[-r, 1.0]))
}

/// Nodal values (w(0), w'(0), w(le), w'(le)) of the field w.
fn nodal(w: &[f64]) -> [f64; 4] {
    let dw = deriv(w);
    [eval(w, 0.0), eval(&dw, 0.0), eval(w, LE), eval(&dw, LE)]
}

/// Element with normal displacement `pen + C`, normal rate `rate` and
/// unrelated axial, tangential and torsion motion (which must not load).
fn element(pen: &[f64], rate: &[f64]) -> LocalElement {
    let mut d = pen.to_vec();
    d[0] += C;
    let (n, v) = (nodal(&d), nodal(rate));
    let mut q = [0.0; 12];
    let mut qdot = [0.0; 12];
    for k in 0..2 {
        q[6 * k + 1] = n[2 * k];
        q[6 * k + 4] = n[2 * k + 1];
        qdot[6 * k + 1] = v[2 * k];
        qdot[6 * k + 4] = v[2 * k + 1];
    }
    // axial, tangential, torsion and tangential slope: microns, mrad
    let other = [(0, 3.0e-6), (2, -4.0e-5), (3, 2.0e-3), (5, 1.5e-3)];
    for (i, x) in other {
        q[i] = x;
        q[i + 6] = -0.7 * x;
        qdot[i] = 0.1 * x / 1e-5;
        qdot[i + 6] = -0.3 * x / 1e-5;
    }
    LocalElement { le_m: LE, q, qdot }
}

/// What a load must be, from the density polynomial `q_el` = K_g pen on
/// the penetration set `pen_set` and the loaded density `q` (with its
/// damping factor) on the loaded set `loaded`.
struct Expected {
    pen: Poly,
    pen_set: Vec<(f64, f64)>,
    q: Poly,
    loaded: Vec<(f64, f64)>,
    rate: Poly,
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Checks `load` against the closed forms, `tol` relative to the total
/// force (round-off).
fn check(load: &SegmentLoad, ex: &Expected, tol: f64, what: &str) {
    let force = integral_on(&ex.q, &ex.loaded);
    assert!(force > 0.0, "{what}: set-up has no load");
    assert!(
        rel(load.force_n, force) <= tol,
        "{what}: force {} vs {force}",
        load.force_n
    );
    let length: f64 = ex.pen_set.iter().map(|(a, b)| b - a).sum();
    assert!(
        rel(load.length_m, length) <= tol,
        "{what}: length {} vs {length}",
        load.length_m
    );
    let energy = 0.5 * KG * integral_on(&mul(&ex.pen, &ex.pen), &ex.pen_set);
    assert!(
        rel(load.energy_j, energy) <= tol,
        "{what}: energy {} vs {energy}",
        load.energy_j
    );
    // virtual work of the normal forces on 1, x, x^2, x^3
    let idx = [1, 4, 7, 10];
    for k in 0..4 {
        let mut w = vec![0.0; k + 1];
        w[k] = 1.0;
        let wn = nodal(&w);
        let scale = LE.powi(k as i32);
        let work: f64 = (0..4).map(|j| load.nodal[idx[j]] * wn[j]).sum();
        let want = -integral_on(&mul(&ex.q, &w), &ex.loaded);
        assert!(
            (work - want).abs() <= tol * force * scale,
            "{what}: virtual work on x^{k}: {work} vs {want}"
        );
        // the bending weights are the same moments over F; the slope
        // weights those of w' = k x^(k-1)
        let wb: f64 = (0..4).map(|j| load.weights.bending[j] * wn[j]).sum();
        assert!(
            (wb + want / force).abs() <= tol * scale,
            "{what}: bending weights on x^{k}"
        );
        let ws: f64 = (0..4).map(|j| load.weights.slope[j] * wn[j]).sum();
        let want_s = integral_on(&mul(&ex.q, &deriv(&w)), &ex.loaded) / force;
        assert!(
            (ws - want_s).abs() <= tol * scale / LE,
            "{what}: slope weights on x^{k}: {ws} vs {want_s}"
        );
    }
    for i in [0, 2, 3, 5, 6, 8, 9, 11] {
        assert_eq!(load.nodal[i], 0.0, "{what}: nodal[{i}]");
    }
    // linear weights: the load centroid x_g / le
    let xg = integral_on(&mul(&ex.q, &[0.0, 1.0]), &ex.loaded) / force;
    assert!(
        (load.weights.linear[1] - xg / LE).abs() <= tol,
        "{what}: linear weights"
    );
    assert!(
        (load.weights.linear[0] - (1.0 - xg / LE)).abs() <= tol,
        "{what}: linear weights"
    );
    let prw = integral_on(&mul(&ex.q, &ex.rate), &ex.loaded) / force;
    let vscale = ex
        .rate
        .iter()
        .enumerate()
        .map(|(k, c)| (c * LE.powi(k as i32)).abs())
        .sum::<f64>();
    assert!(
        (load.penetration_rate_weighted - prw).abs() <= tol * vscale.max(1e-30),
        "{what}: penetration rate {} vs {prw}",
        load.penetration_rate_weighted
    );
}

/// The elastic expectation of a static penetration on `set`.
fn elastic(pen: Poly, set: Vec<(f64, f64)>, rate: Poly) -> Expected {
    Expected {
        q: pen.iter().map(|c| KG * c).collect(),
        pen,
        loaded: set.clone(),
        pen_set: set,
        rate,
    }
}

/// A straight tube tilted by 5 mrad meeting the bar plane at x_c = 0.35 le
/// (rising toward node 1), the support covering 0.1 le to 0.8 le: the
/// segment runs from x_c to 0.8 le, F = K_g s b^2 / 2, U = K_g s^2 b^3 / 6.
#[test]
fn tilted_straight_tube_rising_toward_node_1() {
    let s = 5.0e-3;
    let xc = 0.35 * LE;
    let pen = vec![-s * xc, s];
    let rate = vec![0.02, -1.5];
    let el = element(&pen, &rate);
    let b = 0.8 * LE - xc;
    let ex = elastic(pen, vec![(xc, 0.8 * LE)], rate);
    for (load, what) in [
        (segment_load(&el, C, KG, 0.0, 0.1, 0.8).unwrap(), "quadrature"),
        (segment_load_closed_form(&el, C, KG, 0.1, 0.8).unwrap(), "closed form"),
    ] {
        // the textbook forms of the triangle of penetration
        assert!(rel(load.force_n, 0.5 * KG * s * b * b) <= 1e-13, "{what}");
        assert!(rel(load.energy_j, KG * s * s * b.powi(3) / 6.0) <= 1e-13, "{what}");
        // resultant 2/3 of the way into the segment
        let xg = load.weights.linear[1] * LE;
        assert!((xg - (xc + 2.0 * b / 3.0)).abs() <= 1e-13 * LE, "{what}: centroid {xg}");
        check(&load, &ex, 1e-12, what);
    }
}

/// The mirror case is not the same numbers: tilted down toward node 1
/// (s = -8 mrad, meeting the plane at 0.6 le), support from 0.25 le to
/// 0.9 le: the segment runs from 0.25 le to 0.6 le, a trapezoid.
#[test]
fn tilted_straight_tube_falling_toward_node_1() {
    let s = -8.0e-3;
    let xc = 0.6 * LE;
    let pen = vec![-s * xc, s];
    let rate = vec![-0.01, 0.8];
    let el = element(&pen, &rate);
    let ex = elastic(pen, vec![(0.25 * LE, xc)], rate);
    check(
        &segment_load(&el, C, KG, 0.0, 0.25, 0.9).unwrap(),
        &ex,
        1e-12,
        "quadrature",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.25, 0.9).unwrap(),
        &ex,
        1e-12,
        "closed form",
    );
    // the same tube over a support that stops short of the contact: none
    assert!(segment_load(&el, C, KG, 0.0, 0.65, 1.0).is_none());
    assert!(segment_load_closed_form(&el, C, KG, 0.65, 1.0).is_none());
}

/// A tube bowed into the bar (a parabola, 3 um deep, crossing the plane at
/// 0.2 le and 0.7 le): both ends of the segment are inside the support
/// (0.1 le to 0.95 le); and a support starting at 0.3 le cuts one end.
#[test]
fn bowed_tube_with_both_segment_ends_inside_the_support() {
    let (r1, r2) = (0.2 * LE, 0.7 * LE);
    let depth = 3.0e-6;
    let k = -depth / (0.25 * (r2 - r1) * (r2 - r1));
    let pen = from_roots(k, &[r1, r2]);
    let rate = vec![0.05, 0.3, -40.0];
    let el = element(&pen, &rate);
    let ex = elastic(pen.clone(), vec![(r1, r2)], rate.clone());
    check(
        &segment_load(&el, C, KG, 0.0, 0.1, 0.95).unwrap(),
        &ex,
        1e-12,
        "quadrature",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.1, 0.95).unwrap(),
        &ex,
        1e-12,
        "closed form",
    );
    let ex = elastic(pen, vec![(0.3 * LE, r2)], rate.clone());
    check(
        &segment_load(&el, C, KG, 0.0, 0.3, 0.95).unwrap(),
        &ex,
        1e-12,
        "cut quadrature",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.3, 0.95).unwrap(),
        &ex,
        1e-12,
        "cut closed form",
    );
    // bowed near node 1 only (crossing at 0.6 le and 0.95 le): the nodal
    // values at both ends and the slope at node 0 all point away from the
    // bar; only the slope at node 1 shows the bulge
    let (r1, r2) = (0.6 * LE, 0.95 * LE);
    let k = -depth / (0.25 * (r2 - r1) * (r2 - r1));
    let pen = from_roots(k, &[r1, r2]);
    let el = element(&pen, &rate);
    let d = nodal(&pen);
    assert!(d[0] < 0.0 && d[2] < 0.0 && d[0] + LE / 3.0 * d[1] < 0.0);
    let ex = elastic(pen, vec![(r1, r2)], rate);
    check(
        &segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap(),
        &ex,
        1e-11,
        "near node 1",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.0, 1.0).unwrap(),
        &ex,
        1e-11,
        "near node 1 closed",
    );
}

/// A tube bowed away from the bar, pressing at both ends (two segments,
/// [0, 0.3 le] and [0.55 le, le]), and an S-shaped tube (a cubic with
/// roots 0.15 le, 0.5 le, 0.8 le: segments [0.15 le, 0.5 le], [0.8 le, le]).
#[test]
fn two_segments_on_one_element() {
    let pen = from_roots(2.0e-6 / (0.3 * 0.45 * LE * LE), &[0.3 * LE, 0.55 * LE]);
    let rate = vec![-0.03, 2.0];
    let el = element(&pen, &rate);
    let set = vec![(0.0, 0.3 * LE), (0.55 * LE, LE)];
    let ex = elastic(pen.clone(), set.clone(), rate.clone());
    check(
        &segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap(),
        &ex,
        1e-12,
        "parabola",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.0, 1.0).unwrap(),
        &ex,
        1e-12,
        "parabola closed",
    );
    // with Hunt & Crossley damping (alpha = 0.8 s/m; the factor
    // 1 + 1.2 (-0.03 + 2 x) stays positive): the density on both segments
    // carries it, the energy stays the elastic one of both
    let alpha = 0.8;
    let g = vec![1.0 + 1.5 * alpha * rate[0], 1.5 * alpha * rate[1]];
    let ex = Expected {
        q: mul(&pen, &g).iter().map(|c| KG * c).collect(),
        pen,
        pen_set: set.clone(),
        loaded: set,
        rate,
    };
    check(
        &segment_load(&el, C, KG, alpha, 0.0, 1.0).unwrap(),
        &ex,
        1e-12,
        "damped parabola",
    );

    let pen = from_roots(1.0e-4 / LE.powi(3), &[0.15 * LE, 0.5 * LE, 0.8 * LE]);
    let rate = vec![0.01, -0.5, 30.0];
    let el = element(&pen, &rate);
    let ex = elastic(pen, vec![(0.15 * LE, 0.5 * LE), (0.8 * LE, LE)], rate);
    check(&segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap(), &ex, 1e-12, "cubic");
    check(
        &segment_load_closed_form(&el, C, KG, 0.0, 1.0).unwrap(),
        &ex,
        1e-12,
        "cubic closed",
    );
}

/// Hunt & Crossley on the tilted tube of the first test, approaching at
/// 0.1 m/s and rotating: the density is `K_g pen (1 + 1.5 alpha pen_dot)`,
/// a polynomial; with a stronger rotation the factor changes sign inside
/// the segment, and the density is clipped at its root; with a fast
/// separation the whole segment is clipped (no load, but the tube still
/// penetrates: energy, length and the elastic weights remain).
#[test]
fn hunt_crossley_on_a_tilted_tube() {
    let alpha = 0.8;
    let h = 1.5 * alpha;
    let s = 5.0e-3;
    let xc = 0.35 * LE;
    let pen = vec![-s * xc, s];
    let seg = vec![(xc, 0.8 * LE)];
    let damped = |rate: &[f64]| -> Poly {
        let g: Poly = vec![1.0 + h * rate[0], h * rate[1]];
        mul(&pen, &g).iter().map(|c| KG * c).collect()
    };
    // no clipping: g = 1 + h (0.1 - 4 x) > 0 on the segment
    let rate = vec![0.1, -4.0];
    let el = element(&pen, &rate);
    let ex = Expected {
        pen: pen.clone(),
        pen_set: seg.clone(),
        q: damped(&rate),
        loaded: seg.clone(),
        rate: rate.clone(),
    };
    check(
        &segment_load(&el, C, KG, alpha, 0.1, 0.8).unwrap(),
        &ex,
        1e-12,
        "damped",
    );

    // clipped where 1 + h (v0 + w x) <= 0: separating toward node 1, the
    // factor vanishes at x_g = 0.6 le
    let w = -60.0;
    let xg = 0.6 * LE;
    let rate = vec![-1.0 / h - w * xg, w];
    let el = element(&pen, &rate);
    let ex = Expected {
        pen: pen.clone(),
        pen_set: seg.clone(),
        q: damped(&rate),
        loaded: vec![(xc, xg)],
        rate: rate.clone(),
    };
    check(
        &segment_load(&el, C, KG, alpha, 0.1, 0.8).unwrap(),
        &ex,
        1e-12,
        "clipped",
    );

    // fully clipped: separating at 1.5 / h everywhere
    let rate = vec![-1.5 / h, 0.0];
    let el = element(&pen, &rate);
    let load = segment_load(&el, C, KG, alpha, 0.1, 0.8).expect("the tube penetrates");
    assert_eq!(load.force_n, 0.0);
    assert!(load.nodal.iter().all(|&x| x == 0.0));
    let b = 0.8 * LE - xc;
    assert!(rel(load.length_m, b) <= 1e-13);
    assert!(rel(load.energy_j, KG * s * s * b.powi(3) / 6.0) <= 1e-13);
    assert!((load.weights.linear[1] * LE - (xc + 2.0 * b / 3.0)).abs() <= 1e-13 * LE);
    assert!((load.penetration_rate_weighted - rate[0]).abs() <= 1e-13 * rate[0].abs());
}

/// Quasi-static loops of the nodal DOFs through contact and out of it: the
/// segment law without damping is elastic, so the work of its nodal forces
/// around a closed loop vanishes and along an open path equals the drop of
/// its energy `energy_j`. The tube starts 10 um short of the bar and moves
/// by up to 40 um and 4 mrad (a loop of two harmonics, support 0.1 le to
/// 0.8 le). Composite Simpson on 2000 steps; the forces are C^1 in the
/// DOFs (the density vanishes where the segment ends inside the support),
/// so the rule's error is O(h^2) at the kinks of their derivative, well
/// below the 1e-6 of the gross work allowed here.
#[test]
fn elastic_work_around_a_closed_loop_vanishes() {
    use std::f64::consts::PI;
    let base = element(&[-1.0e-5], &[0.0]);
    let idx = [1, 4, 7, 10];
    // (dq, dq/dt) on the loop t in [0, 1]
    let path = |t: f64| -> ([f64; 4], [f64; 4]) {
        let (c, s) = ((2.0 * PI * t).cos(), (2.0 * PI * t).sin());
        let (c2, s2) = ((4.0 * PI * t).cos(), (4.0 * PI * t).sin());
        let w = 2.0 * PI;
        (
            [3.0e-5 * c, 2.0e-3 * s, 3.0e-5 * s + 1.0e-5, -1.5e-3 * c2],
            [-3.0e-5 * w * s, 2.0e-3 * w * c, 3.0e-5 * w * c, 1.5e-3 * 2.0 * w * s2],
        )
    };
    let at = |t: f64| -> (f64, f64, f64, f64) {
        let mut el = base;
        let (dq, v) = path(t);
        for j in 0..4 {
            el.q[idx[j]] += dq[j];
        }
        match segment_load(&el, C, KG, 0.0, 0.1, 0.8) {
            Some(l) => {
                let p: f64 = (0..4).map(|j| l.nodal[idx[j]] * v[j]).sum();
                let a: f64 = (0..4).map(|j| (l.nodal[idx[j]] * v[j]).abs()).sum();
                (l.energy_j, p, a, l.force_n)
            }
            None => (0.0, 0.0, 0.0, 0.0),
        }
    };
    let n = 2000;
    let dt = 1.0 / n as f64;
    let (mut work, mut gross, mut half) = (0.0, 0.0, 0.0);
    let (mut touched, mut free) = (false, false);
    for k in 0..=n {
        let wgt = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (_, p, a, f) = at(k as f64 * dt);
        work += wgt * p * dt / 3.0;
        gross += wgt * a * dt / 3.0;
        touched |= f > 0.0;
        free |= f == 0.0;
    }
    // the first half on its own (Simpson on 1000 steps)
    for k in 0..=n / 2 {
        let wgt = if k == 0 || k == n / 2 {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        half += wgt * at(k as f64 * dt).1 * dt / 3.0;
    }
    assert!(touched && free, "the loop must enter and leave contact");
    assert!(work.abs() <= 1e-6 * gross, "loop work {work} of {gross}");
    let drop = at(0.0).0 - at(0.5).0;
    assert!(
        drop.abs() > 1e-2 * gross,
        "the half loop must change the energy: {drop} of {gross}"
    );
    assert!(
        (half - drop).abs() <= 1e-6 * gross,
        "half-loop work {half} vs energy drop {drop}"
    );
}

/// The axial, tangential and torsion helpers read the DOFs they name (the
/// virtual work of the friction loads through the weights of the first
/// test's segment).
#[test]
fn friction_loads_through_the_weights_do_the_work_of_the_centroid() {
    let s = 5.0e-3;
    let xc = 0.35 * LE;
    let el = element(&[-s * xc, s], &[0.0]);
    let load = segment_load(&el, C, KG, 0.0, 0.1, 0.8).unwrap();
    let xg = xc + 2.0 * (0.8 * LE - xc) / 3.0;
    let xi = xg / LE;
    // a straight tangential field t(x) = t0 + t1 x: its load-weighted
    // mean is t(x_g)
    let (t0, t1) = (-4.0e-5, 2.5e-3);
    let mut el = el;
    el.q[2] = t0;
    el.q[5] = t1;
    el.q[8] = t0 + t1 * LE;
    el.q[11] = t1;
    let lat = load.weights.lateral_value(&el.q, LATERAL_T);
    assert!((lat - (t0 + t1 * xg)).abs() <= 1e-13 * t0.abs(), "{lat}");
    assert!((load.weights.slope_value(&el.q, LATERAL_T) - t1).abs() <= 1e-13 * t1);
    let a = load.weights.axial_value(&el.q, AXIAL_A);
    assert!((a - ((1.0 - xi) * el.q[0] + xi * el.q[6])).abs() <= 1e-13 * el.q[0].abs());
    let r = load.weights.axial_value(&el.q, TORSION_R);
    assert!((r - ((1.0 - xi) * el.q[3] + xi * el.q[9])).abs() <= 1e-13 * el.q[3].abs());
    let n = load.weights.lateral_value(&el.q, LATERAL_N);
    assert!((n - (C + s * (xg - xc))).abs() <= 1e-13 * C);
}

/// The contact set ignores only round-off: values within 32 eps of the
/// DOFs' scale (about 1e-18 m at C = 0.1 mm) count as zero. A uniform
/// penetration of 1e-14 m (1e-10 of the clearance, 1e4 times that noise
/// level) over 0.2 le to 0.9 le still loads the support with
/// F = K_g delta b, delta being the penetration as represented,
/// (C + delta) - C (exact by Sterbenz).
#[test]
fn a_penetration_far_below_the_clearance_still_loads() {
    let delta = 1.0e-14;
    let d = C + delta;
    let delta = d - C;
    let mut q = [0.0; 12];
    q[1] = d;
    q[7] = d;
    let el = LocalElement {
        le_m: LE,
        q,
        qdot: [0.0; 12],
    };
    let b = 0.7 * LE;
    for load in [
        segment_load(&el, C, KG, 0.0, 0.2, 0.9).expect("penetrating by 1e-14 m"),
        segment_load_closed_form(&el, C, KG, 0.2, 0.9).expect("penetrating by 1e-14 m"),
    ] {
        assert!(rel(load.force_n, KG * delta * b) <= 1e-12, "{}", load.force_n);
        assert!(rel(load.length_m, b) <= 1e-13);
    }
}

/// And below that level nothing: a tube one ulp of C (1.4e-20 m) into the
/// bar, uniformly or at one end of a tilted tube, is round-off, not
/// contact (the module's documented threshold, 32 eps of the DOFs' scale).
#[test]
fn a_penetration_of_one_ulp_is_round_off() {
    let d = C.next_up();
    assert!(d - C < 2e-20);
    let mut q = [0.0; 12];
    q[1] = d;
    q[7] = d;
    let el = LocalElement {
        le_m: LE,
        q,
        qdot: [1e-3; 12],
    };
    assert!(segment_load(&el, C, KG, 0.0, 0.0, 1.0).is_none());
    assert!(segment_load(&el, C, KG, 0.8, 0.0, 1.0).is_none());
    assert!(segment_load_closed_form(&el, C, KG, 0.0, 1.0).is_none());
    // tilted by 1 mrad, reaching one ulp past C at node 1
    let mut el = el;
    el.q[1] = d - 1e-3 * LE;
    el.q[4] = 1e-3;
    el.q[10] = 1e-3;
    assert!(segment_load(&el, C, KG, 0.0, 0.0, 1.0).is_none());
    assert!(segment_load(&el, C, KG, 0.8, 0.0, 1.0).is_none());
}

/// A tube at rest but for round-off in its rates (1e-17 m/s, 1e-15 rad/s)
/// gets the elastic load of the tilted tube of the first test with
/// damping on: the factor `1 + 1.5 alpha pen_dot` is 1 to 1e-16.
#[test]
fn damping_of_a_tube_creeping_at_round_off_rates_is_nil() {
    let s = 5.0e-3;
    let xc = 0.35 * LE;
    let pen = vec![-s * xc, s];
    let rate = vec![1.0e-17, -1.0e-15];
    let el = element(&pen, &rate);
    let b = 0.8 * LE - xc;
    let load = segment_load(&el, C, KG, 0.8, 0.1, 0.8).expect("contact");
    assert!(rel(load.force_n, 0.5 * KG * s * b * b) <= 1e-13, "{}", load.force_n);
    check(&load, &elastic(pen, vec![(xc, 0.8 * LE)], rate), 1e-12, "creeping");
}

/// A segment end close to an extremum of the penetration: roots 0.1 le,
/// 0.5 le and 0.52 le (8 um at node 1), segments [0.1 le, 0.5 le] and
/// [0.52 le, le]. On the monotone piece beyond the local minimum near
/// 0.51 le the cubic is nearly flat at the start, where a Newton step
/// leaves the bracket and the root finder must bisect. 1e-11 as near
/// node 1 above.
#[test]
fn a_segment_end_next_to_an_extremum() {
    let pen = from_roots(1.0e-4 / LE.powi(3), &[0.1 * LE, 0.5 * LE, 0.52 * LE]);
    let rate = vec![0.0];
    let el = element(&pen, &rate);
    let ex = elastic(pen, vec![(0.1 * LE, 0.5 * LE), (0.52 * LE, LE)], rate);
    check(
        &segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap(),
        &ex,
        1e-11,
        "quadrature",
    );
    check(
        &segment_load_closed_form(&el, C, KG, 0.0, 1.0).unwrap(),
        &ex,
        1e-11,
        "closed form",
    );
}

/// A segment end on the flat side of an inflection: `pen = A ((x/le -
/// 0.5)^3 + 1e-3)` with A = 64 um, one root at exactly 0.4 le (where
/// `(x/le - 0.5)^3 = -1e-3`), the segment [0.4 le, le]. The cubic's
/// slope vanishes at 0.5 le, so the first iterate of the root finder
/// (the secant of the ends, at about 0.496 le) lies where the tangent is
/// nearly flat and its Newton step leaves the bracket by some 20 le: the
/// root is found through the bisection fallback. 1e-11 as near node 1.
#[test]
fn a_segment_end_found_by_bisection_beside_an_inflection() {
    let a = 6.4e-5;
    let mut pen = from_roots(a / LE.powi(3), &[0.5 * LE; 3]);
    pen[0] += 1.0e-3 * a;
    let root = 0.4 * LE;
    // the set-up as described: the root, and a tangent at the secant point
    // whose Newton step leaves [0, le]
    assert!(eval(&pen, root).abs() <= 1e-15 * a);
    let (p0, p1) = (eval(&pen, 0.0), eval(&pen, LE));
    let xs = -p0 * LE / (p1 - p0);
    let step = eval(&pen, xs) / eval(&deriv(&pen), xs);
    assert!(
        xs > root && xs < LE && step.abs() > 10.0 * LE,
        "secant {xs}, step {step}"
    );
    let rate = vec![0.0];
    let el = element(&pen, &rate);
    let ex = elastic(pen, vec![(root, LE)], rate);
    for (load, what) in [
        (segment_load(&el, C, KG, 0.0, 0.0, 1.0).unwrap(), "quadrature"),
        (segment_load_closed_form(&el, C, KG, 0.0, 1.0).unwrap(), "closed form"),
    ] {
        assert!(
            rel(load.length_m, 0.6 * LE) <= 1e-11,
            "{what}: segment length {} vs 0.6 le",
            load.length_m
        );
        check(&load, &ex, 1e-11, what);
    }
}
