//! The wear module (`fretsim_core::wear`) through its public API, against
//! expectations worked out independently of its code, at the scale of a
//! steam-generator tube: outer radius R = 9.5 mm, supports 5 to 25 mm wide,
//! scars from a picometre (a fresh scar's first step) to the worn-through
//! depth 2R.
//!
//! - Flat bar: the circular segment `w [R^2 acos((R-h)/R) - (R-h) sqrt(2Rh - h^2)]`
//!   and, where that closed form cancels (small h), the integral of its
//!   width `dV/dh = 2 w sqrt(h (2R - h))` (in `h = u^2`, a smooth integrand).
//! - Tilted bar: `V = 8 sqrt(2R)/(15 theta) [h^2.5 - (h - w theta)_+^2.5]`
//!   evaluated directly, and `dV/dh = 4 sqrt(2R)/(3 theta) [h^1.5 - (h - w theta)_+^1.5]`.
//! - Drilled hole: the disc minus the circle-circle lens, and the integral of
//!   `dA/dh = 2c`, `c` the half common chord from Heron's formula for the
//!   triangle of sides R, R_h and the centre distance `e = c_r + h`.
//! - `depth_m` against the depths the volumes were computed at.
//! - `Pchip` against the Fritsch-Butland slopes worked out by hand.
//! - `grow` against `V = C_w W t` for a constant work rate and, for a work
//!   rate that falls with the clearance, against the separable solution
//!   `t(h) = int_0^h V'(x) / (C_w W(C_0 + x)) dx` by quadrature; the stops.

use fretsim_core::wear::{
    flat_bar_small_depth_volume_m3, grow, grow_by_rate, volume_rate_m3_per_s, GrowError, Pchip, ScarGeometry, Scheme,
    Stepping, Stop, WearError, WearRate, CONNORS_WEAR_COEFFICIENT_PER_PA, MAX_GROW_STEPS,
};
use std::f64::consts::PI;

const R: f64 = 9.5e-3; // tube outer radius (m)
const CW: f64 = CONNORS_WEAR_COEFFICIENT_PER_PA; // 40e-15 1/Pa
const YEAR: f64 = 3.156e7; // s
const WIDTHS: [f64; 3] = [5e-3, 15e-3, 25e-3];

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Composite Simpson rule, `n` even.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let dx = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|i| f(a + i as f64 * dx) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * dx / 3.0
}

/// `int_0^h g(x) dx` as `int_0^sqrt(h) g(u^2) 2u du` (smooth for `g ~ sqrt(x)`).
fn integral_in_sqrt(g: impl Fn(f64) -> f64, h: f64, n: usize) -> f64 {
    simpson(|u| g(u * u) * 2.0 * u, 0.0, h.sqrt(), n)
}

/// Log-spaced depths from `lo` to `hi`, `n + 1` of them.
fn log_depths(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| lo * (hi / lo).powf(i as f64 / n as f64)).collect()
}

fn flat(w: f64) -> ScarGeometry {
    ScarGeometry::FlatBar {
        tube_radius_m: R,
        width_m: w,
    }
}

fn tilted(w: f64, tilt: f64) -> ScarGeometry {
    ScarGeometry::TiltedFlatBar {
        tube_radius_m: R,
        width_m: w,
        tilt_rad: tilt,
    }
}

fn hole(cr: f64, w: f64) -> ScarGeometry {
    ScarGeometry::DrilledHole {
        tube_radius_m: R,
        hole_radius_m: R + cr,
        width_m: w,
    }
}

/// The circular segment of depth `h` times `w`, textbook form.
fn flat_closed(w: f64, h: f64) -> f64 {
    w * (R * R * ((R - h) / R).acos() - (R - h) * (2.0 * R * h - h * h).sqrt())
}

/// The flat-bar scar width `2 sqrt(h (2R - h))` integrated over the depth, times `w`.
fn flat_quadrature(w: f64, h: f64) -> f64 {
    w * integral_in_sqrt(|x| 2.0 * (x * (2.0 * R - x)).sqrt(), h, 2000)
}

/// Half common chord of the tube (radius R) and the hole (radius R + cr) at wear depth h:
/// the height of the triangle of sides R, R + cr, e = cr + h over the side e (Heron).
fn hole_half_chord(cr: f64, h: f64) -> f64 {
    let e = cr + h;
    if e == 0.0 {
        return R; // touching at zero clearance: the whole diameter
    }
    // (R + Rh - e)(e + R - Rh)(e - R + Rh)(e + R + Rh) with Rh = R + cr
    ((2.0 * R - h) * h * (2.0 * cr + h) * (2.0 * R + 2.0 * cr + h)).sqrt() / (2.0 * e)
}

/// Tube disc outside the hole disc: pi R^2 minus the lens of the two circles.
fn hole_lens_area(cr: f64, h: f64) -> f64 {
    let (r, rh, e) = (R, R + cr, cr + h);
    let lens = r * r * ((e * e + r * r - rh * rh) / (2.0 * e * r)).clamp(-1.0, 1.0).acos()
        + rh * rh * ((e * e + rh * rh - r * r) / (2.0 * e * rh)).clamp(-1.0, 1.0).acos()
        - 0.5
            * ((-e + r + rh) * (e + r - rh) * (e - r + rh) * (e + r + rh))
                .max(0.0)
                .sqrt();
    PI * r * r - lens
}

/// `int_0^h 2c dh'`, the crescent's area by quadrature of its chord.
fn hole_quadrature_area(cr: f64, h: f64) -> f64 {
    integral_in_sqrt(|x| 2.0 * hole_half_chord(cr, x), h, 4000)
}

#[test]
fn flat_bar_volume_is_the_circular_segment_from_a_picometre_to_worn_through() {
    for w in WIDTHS {
        let g = flat(w);
        // the textbook segment where it does not cancel (h >= 10 um), up to
        // the worn-through depth, across phi = 1 (h = 2R sin^2(1/4) = 1.16 mm)
        let mut deep = log_depths(1e-5, 1e-3, 30);
        deep.extend([1.1e-3, 1.16e-3, 1.17e-3, 1.5e-3, 3e-3, R, 1.5 * R, 1.99 * R]);
        for h in deep {
            let v = g.volume_m3(h).unwrap();
            assert!(
                rel(v, flat_closed(w, h)) < 1e-9,
                "w {w} h {h}: {v} vs {}",
                flat_closed(w, h)
            );
        }
        // the width's integral down to a picometre, where the segment keeps
        // its full relative precision (a fresh scar's first step)
        for h in log_depths(1e-12, 1e-3, 27) {
            let v = g.volume_m3(h).unwrap();
            assert!(
                rel(v, flat_quadrature(w, h)) < 1e-11,
                "w {w} h {h}: {v} vs {}",
                flat_quadrature(w, h)
            );
        }
        // dV/dh = 2 w sqrt(h (2R - h)), and a central difference of V
        for h in log_depths(1e-9, 1.9 * R, 30) {
            let dv = g.volume_per_depth_m2(h).unwrap();
            assert!(rel(dv, 2.0 * w * (h * (2.0 * R - h)).sqrt()) < 1e-13, "h {h}");
            let dh = 1e-4 * h.min(2.0 * R - h);
            let fd = (g.volume_m3(h + dh).unwrap() - g.volume_m3(h - dh).unwrap()) / (2.0 * dh);
            assert!(rel(fd, dv) < 1e-6, "h {h}: {fd} vs {dv}");
        }
        assert_eq!(g.volume_m3(0.0).unwrap(), 0.0);
        assert_eq!(g.volume_per_depth_m2(0.0).unwrap(), 0.0);
        assert_eq!(g.volume_per_depth_m2(2.0 * R).unwrap(), 0.0);
        assert_eq!(g.max_depth_m(), 2.0 * R);
        assert_eq!(g.tube_radius_m(), R);
        assert!(rel(g.max_volume_m3().unwrap(), w * PI * R * R) < 1e-15);
        assert!(rel(g.volume_m3(R).unwrap(), 0.5 * w * PI * R * R) < 1e-15);
    }
}

#[test]
fn small_depth_flat_bar_volume_is_code_aster_tube_bav() {
    for w in WIDTHS {
        for h in [0.0, 1e-9, 1e-6, 1e-4, 1e-3] {
            let v = flat_bar_small_depth_volume_m3(R, w, h).unwrap();
            assert!(
                (v - 4.0 / 3.0 * w * (2.0 * R).sqrt() * h * h.sqrt()).abs() <= 1e-15 * v,
                "{h}"
            );
            if h > 0.0 {
                // relative excess over the exact segment 3h/(20R) + O((h/R)^2)
                let excess = v / flat_closed(w, h).max(flat_quadrature(w, h)) - 1.0;
                assert!(
                    (excess - 0.15 * h / R).abs() < 0.1 * (h / R).powi(2) + 1e-9,
                    "{h}: {excess}"
                );
            }
        }
    }
    assert!(flat_bar_small_depth_volume_m3(0.0, 0.01, 1e-6).is_err());
    assert!(flat_bar_small_depth_volume_m3(R, 0.0, 1e-6).is_err());
    assert!(flat_bar_small_depth_volume_m3(R, f64::INFINITY, 1e-6).is_err());
    assert!(flat_bar_small_depth_volume_m3(R, 0.01, f64::NAN).is_err());
}

#[test]
fn tilted_bar_volume_is_the_integral_of_small_depth_sections() {
    for w in WIDTHS {
        for tilt in [1e-4, 1e-3, 1e-2] {
            let g = tilted(w, tilt);
            let a = w * tilt; // depth at which the scar spans the width
            let k = (2.0 * R).sqrt() / tilt;
            let plus = |x: f64| x.max(0.0);
            let mut depths = log_depths(1e-9, 1e-3, 30);
            depths.extend([0.5 * a, a, 1.5 * a, 3.0 * a, 10.0 * a]);
            for h in depths.into_iter().filter(|&h| h <= 1e-3) {
                let v = g.volume_m3(h).unwrap();
                let closed = 8.0 / 15.0 * k * (h.powf(2.5) - plus(h - a).powf(2.5));
                assert!(rel(v, closed) < 1e-10, "w {w} tilt {tilt} h {h}: {v} vs {closed}");
                let dv = g.volume_per_depth_m2(h).unwrap();
                let dclosed = 4.0 / 3.0 * k * (h.powf(1.5) - plus(h - a).powf(1.5));
                assert!(rel(dv, dclosed) < 1e-10, "w {w} tilt {tilt} h {h}: {dv} vs {dclosed}");
                // the sections (4/3) sqrt(2R) d^1.5 with d = h - tilt x > 0,
                // integrated over the width x in [0, w] by Simpson in s = sqrt(d)
                let s_end = plus(h - a).sqrt();
                let sections = simpson(
                    |s| 4.0 / 3.0 * (2.0 * R).sqrt() * s.powi(3) * 2.0 * s / tilt,
                    s_end,
                    h.sqrt(),
                    200,
                );
                assert!(rel(v, sections) < 1e-9, "w {w} tilt {tilt} h {h}: {v} vs {sections}");
            }
            assert_eq!(g.volume_m3(0.0).unwrap(), 0.0);
            assert_eq!(g.max_depth_m(), 2.0 * R);
        }
    }
}

#[test]
fn drilled_hole_scar_is_the_tube_disc_outside_the_hole() {
    for cr in [0.0, 1e-6, 1e-4, 2.5e-4, 1e-3] {
        for w in WIDTHS {
            let g = hole(cr, w);
            // small depths: the chord's integral (the lens cancels there)
            for h in log_depths(1e-12, 1e-3, 27) {
                let v = g.volume_m3(h).unwrap();
                let quad = w * hole_quadrature_area(cr, h);
                assert!(rel(v, quad) < 1e-10, "cr {cr} w {w} h {h}: {v} vs {quad}");
            }
            // the lens where it does not cancel, to the worn-through depth
            for h in [1e-4, 3e-4, 1e-3, 3e-3, R, 1.5 * R, 1.9 * R, 1.999 * R] {
                let v = g.volume_m3(h).unwrap();
                let lens = w * hole_lens_area(cr, h);
                assert!(rel(v, lens) < 1e-9, "cr {cr} w {w} h {h}: {v} vs {lens}");
            }
            // dV/dh = 2 w c
            for h in log_depths(1e-12, 1.99 * R, 40) {
                let dv = g.volume_per_depth_m2(h).unwrap();
                assert!(rel(dv, 2.0 * w * hole_half_chord(cr, h)) < 1e-11, "cr {cr} h {h}");
            }
            assert_eq!(g.volume_m3(0.0).unwrap(), 0.0);
            // touching: no chord, but the whole diameter for a hole of the tube's size
            let chord0 = if cr == 0.0 { 2.0 * w * R } else { 0.0 };
            assert_eq!(g.volume_per_depth_m2(0.0).unwrap(), chord0);
            assert!(rel(g.max_volume_m3().unwrap(), w * PI * R * R) < 1e-14);
            assert!(g.volume_per_depth_m2(2.0 * R).unwrap() < 1e-9 * w * R);
        }
    }
    // zero clearance: two equal circles, 2 R^2 asin(h/2R) + h sqrt(R^2 - h^2/4)
    for h in log_depths(1e-9, 1.99 * R, 30) {
        let closed = 2.0 * R * R * (h / (2.0 * R)).asin() + h * (R * R - h * h / 4.0).sqrt();
        assert!(rel(hole(0.0, 0.01).volume_m3(h).unwrap(), 0.01 * closed) < 1e-13, "{h}");
    }
}

#[test]
fn depth_inverts_volume_for_every_geometry() {
    let mut cases: Vec<(ScarGeometry, f64)> = Vec::new();
    for w in WIDTHS {
        cases.push((flat(w), 2.0 * R));
        cases.push((hole(0.0, w), 2.0 * R));
        cases.push((hole(2.5e-4, w), 2.0 * R));
        cases.push((hole(1e-3, w), 2.0 * R));
        for tilt in [1e-4, 1e-3, 1e-2] {
            cases.push((tilted(w, tilt), 1e-3));
        }
    }
    for (g, deepest) in cases {
        // and up to worn through, where dV/dh vanishes and Newton overshoots
        let near_through = (1..=6).map(|k| 2.0 * R * (1.0 - 10f64.powi(-k)));
        let near_through: Vec<f64> = near_through.filter(|&h| h <= deepest).collect();
        for h in log_depths(1e-12, deepest, 40).into_iter().chain(near_through) {
            let v = g.volume_m3(h).unwrap();
            let found = g.depth_m(v).unwrap();
            assert!(rel(found, h) < 1e-12, "{g:?} h {h}: found {found}");
        }
        assert_eq!(g.depth_m(0.0).unwrap(), 0.0);
        assert_eq!(g.depth_m(g.max_volume_m3().unwrap()).unwrap(), 2.0 * R);
        let vmax = g.max_volume_m3().unwrap();
        match g.depth_m(vmax * (1.0 + 1e-12)) {
            Err(WearError::VolumeOutOfRange {
                volume_m3,
                max_volume_m3,
            }) => {
                assert_eq!((volume_m3, max_volume_m3), (vmax * (1.0 + 1e-12), vmax));
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(g.depth_m(-1e-30), Err(WearError::VolumeOutOfRange { .. })));
        assert!(matches!(g.depth_m(f64::NAN), Err(WearError::VolumeOutOfRange { .. })));
    }
}

#[test]
fn geometry_parameters_are_checked() {
    let invalid = |g: ScarGeometry| matches!(g.validate(), Err(WearError::InvalidParameter { .. }));
    assert!(flat(0.01).validate().is_ok());
    assert!(invalid(flat(0.0)));
    assert!(invalid(flat(-0.01)));
    assert!(invalid(flat(f64::NAN)));
    assert!(invalid(flat(f64::INFINITY)));
    for r in [0.0, -R, f64::NAN, f64::INFINITY] {
        assert!(invalid(ScarGeometry::FlatBar {
            tube_radius_m: r,
            width_m: 0.01
        }));
    }
    assert!(tilted(0.01, 1e-6).validate().is_ok());
    assert!(tilted(0.01, PI / 2.0 * (1.0 - 1e-12)).validate().is_ok());
    assert!(invalid(tilted(0.01, PI / 2.0)));
    assert!(invalid(tilted(0.01, 2.0)));
    assert!(invalid(tilted(0.01, 0.0)));
    assert!(invalid(tilted(0.01, -1e-3)));
    assert!(invalid(tilted(0.0, 1e-3)));
    assert!(hole(0.0, 0.01).validate().is_ok());
    assert!(hole(1e-4, 0.01).validate().is_ok());
    match hole(-1e-9, 0.01).validate() {
        Err(WearError::HoleSmallerThanTube {
            tube_radius_m,
            hole_radius_m,
        }) => assert_eq!((tube_radius_m, hole_radius_m), (R, R - 1e-9)),
        other => panic!("{other:?}"),
    }
    match tilted(0.01, 2.0).validate() {
        Err(WearError::InvalidParameter { name, value, .. }) => assert_eq!((name, value), ("tilt", 2.0)),
        other => panic!("{other:?}"),
    }
    match flat(-0.01).validate() {
        Err(WearError::InvalidParameter { name, value, .. }) => assert_eq!((name, value), ("width", -0.01)),
        other => panic!("{other:?}"),
    }
    assert!(invalid(hole(1e-4, 0.0)));
    assert!(invalid(ScarGeometry::DrilledHole {
        tube_radius_m: R,
        hole_radius_m: f64::INFINITY,
        width_m: 0.01
    }));
    // the checks guard every evaluation
    assert!(flat(0.0).volume_m3(1e-6).is_err());
    assert!(flat(0.0).volume_per_depth_m2(1e-6).is_err());
    assert!(tilted(0.01, 2.0).depth_m(1e-12).is_err());
    assert!(hole(-1e-6, 0.01).max_volume_m3().is_err());
    // depths outside [0, 2R]
    for g in [flat(0.01), tilted(0.01, 1e-3), hole(1e-4, 0.01)] {
        for h in [-1e-12, 2.0 * R * (1.0 + 1e-12), f64::NAN, f64::INFINITY] {
            match g.volume_m3(h) {
                Err(WearError::DepthOutOfRange { depth_m, max_depth_m }) => {
                    assert!(depth_m == h || h.is_nan(), "{h}");
                    assert_eq!(max_depth_m, 2.0 * R);
                }
                other => panic!("{h}: {other:?}"),
            }
        }
        assert!(g.volume_m3(2.0 * R).is_ok());
    }
    // the wear law: C_w W, both finite and >= 0
    assert_eq!(volume_rate_m3_per_s(CW, 2.5e-3), Ok(40e-15 * 2.5e-3));
    assert_eq!(volume_rate_m3_per_s(0.0, 2.5e-3), Ok(0.0));
    assert_eq!(volume_rate_m3_per_s(CW, 0.0), Ok(0.0));
    for (k, w) in [(-CW, 1e-3), (CW, -1e-3), (f64::NAN, 1e-3), (CW, f64::INFINITY)] {
        assert!(matches!(
            volume_rate_m3_per_s(k, w),
            Err(WearError::InvalidParameter { .. })
        ));
    }
}

/// Cubic Hermite value on `[x0, x1]` from end values and slopes.
fn hermite(x: f64, x0: f64, x1: f64, y: [f64; 2], d: [f64; 2]) -> f64 {
    let h = x1 - x0;
    let t = (x - x0) / h;
    let (h00, h10, h01, h11) = (
        (1.0 + 2.0 * t) * (1.0 - t).powi(2),
        t * (1.0 - t).powi(2),
        t * t * (3.0 - 2.0 * t),
        t * t * (t - 1.0),
    );
    h00 * y[0] + h10 * h * d[0] + h01 * y[1] + h11 * h * d[1]
}

/// Checks a three-point interpolant against hand-derived slopes, with clearances
/// `C = C0 + s x` (m) and work rates `W = q y` (W).
fn check_three_points(x: [f64; 3], y: [f64; 3], slopes: [f64; 3]) {
    let (c0, s, q) = (1e-4, 1e-4, 1e-3);
    let cs: Vec<f64> = x.iter().map(|x| c0 + s * x).collect();
    let ws: Vec<f64> = y.iter().map(|y| q * y).collect();
    let d: Vec<f64> = slopes.iter().map(|d| d * q / s).collect();
    let p = Pchip::new(&cs, &ws).unwrap();
    assert_eq!(p.range(), (cs[0], cs[2]));
    for k in 0..3 {
        assert!((p.eval(cs[k]).unwrap() - ws[k]).abs() <= 1e-15 * q, "node {k}");
    }
    for k in 0..2 {
        for i in 1..10 {
            let c = cs[k] + (cs[k + 1] - cs[k]) * i as f64 / 10.0;
            let expected = hermite(c, cs[k], cs[k + 1], [ws[k], ws[k + 1]], [d[k], d[k + 1]]);
            let got = p.eval(c).unwrap();
            assert!(
                (got - expected).abs() <= 1e-13 * q,
                "{x:?} {y:?} at {c}: {got} vs {expected}"
            );
        }
    }
    // the slopes themselves, by one-sided differences at the nodes
    let eps = 1e-7 * s;
    let slope_at = |k: usize| match k {
        0 => (p.eval(cs[0] + eps).unwrap() - ws[0]) / eps,
        2 => (ws[2] - p.eval(cs[2] - eps).unwrap()) / eps,
        _ => (p.eval(cs[1] + eps).unwrap() - p.eval(cs[1] - eps).unwrap()) / (2.0 * eps),
    };
    for (k, dk) in d.iter().enumerate() {
        assert!(
            (slope_at(k) - dk).abs() <= 1e-5 * q / s,
            "{x:?} {y:?} slope {k}: {} vs {dk}",
            slope_at(k),
        );
    }
}

#[test]
fn pchip_takes_the_fritsch_butland_slopes() {
    // Interior slope (Fritsch-Butland), h_k = x_{k+1} - x_k, m_k the secants:
    // d_1 = (w1 + w2) / (w1/m_0 + w2/m_1), w1 = 2 h_1 + h_0, w2 = h_1 + 2 h_0,
    // 0 where the secants differ in sign or one is zero. End slope:
    // e = ((2 h_0 + h_1) m_0 - h_0 m_1)/(h_0 + h_1); 0 if its sign is not m_0's,
    // 3 m_0 if the secants differ in sign and |e| > 3 |m_0|.
    //
    // x = (0, 1, 3), y = (0, 1, 2): m = (1, 1/2); w1 = 5, w2 = 4, d_1 = 9/13;
    // d_0 = (4 - 1/2)/3 = 7/6; d_2 from the right, h = (2, 1), m = (1/2, 1): (5/2 - 2)/3 = 1/6.
    check_three_points([0.0, 1.0, 3.0], [0.0, 1.0, 2.0], [7.0 / 6.0, 9.0 / 13.0, 1.0 / 6.0]);
    // x = (0, 2, 3), y = (3, 1, 0) (falling, as a work rate with clearance): m = (-1, -1);
    // d_1 = -1; ends e = (-5 + 2)/3 = -1 from the left and (-4 + 1)/3 = -1 from the right.
    check_three_points([0.0, 2.0, 3.0], [3.0, 1.0, 0.0], [-1.0, -1.0, -1.0]);
    // x = (0, 1, 2), y = (0, 1, -4): m = (1, -5), d_1 = 0 (a peak); d_0: e = (3 + 5)/2 = 4 >
    // 3 m_0, clipped to 3; d_2: e = (-15 - 1)/2 = -8, |e| < 15, kept.
    check_three_points([0.0, 1.0, 2.0], [0.0, 1.0, -4.0], [3.0, 0.0, -8.0]);
    // x = (0, 1, 2), y = (0, 1, 6): m = (1, 5), d_1 = 6/(3 + 3/5) = 5/3; d_0: e = (3 - 5)/2 = -1,
    // the wrong sign, 0; d_2: e = (15 - 1)/2 = 7.
    check_three_points([0.0, 1.0, 2.0], [0.0, 1.0, 6.0], [0.0, 5.0 / 3.0, 7.0]);
    // x = (0, 1, 2), y = (1, 1, 3): m = (0, 2), d_1 = 0; d_0: e = -1, 0; d_2: e = (6 - 0)/2 = 3.
    check_three_points([0.0, 1.0, 2.0], [1.0, 1.0, 3.0], [0.0, 0.0, 3.0]);
    // x = (0, 1, 2), y = (2, 2, 0): m = (0, -2); d_0: e = 1 with m_0 = 0, 0; d_2: e = -3.
    check_three_points([0.0, 1.0, 2.0], [2.0, 2.0, 0.0], [0.0, 0.0, -3.0]);
}

#[test]
fn pchip_is_exact_on_lines_monotone_on_monotone_data_and_bounded_by_its_data() {
    // a work rate linear in the clearance on uneven points: exact everywhere
    let line = |c: f64| 3e-3 - 5.0 * c;
    let cs = [1e-4, 1.3e-4, 2e-4, 2.2e-4, 4e-4];
    let p = Pchip::new(&cs, &cs.map(line)).unwrap();
    for i in 0..=300 {
        let c = 1e-4 + 3e-4 * i as f64 / 300.0;
        assert!((p.eval(c.min(4e-4)).unwrap() - line(c.min(4e-4))).abs() < 1e-15, "{c}");
    }
    // two points: the straight line
    let two = Pchip::new(&[1e-4, 3e-4], &[2e-3, 1e-3]).unwrap();
    assert!((two.eval(2.5e-4).unwrap() - 1.25e-3).abs() < 1e-17);
    assert!((two.eval(1.5e-4).unwrap() - 1.75e-3).abs() < 1e-17);
    // monotone data (a measured-like work rate falling with clearance): monotone,
    // between its end values, through every point
    let cs = [5e-5, 1e-4, 1.2e-4, 2.5e-4, 4e-4, 1e-3];
    let ws = [8e-3, 7.9e-3, 4e-3, 3.9e-3, 1e-4, 0.0];
    let p = Pchip::new(&cs, &ws).unwrap();
    let mut previous = f64::INFINITY;
    for i in 0..=5000 {
        let c = (5e-5 + (1e-3 - 5e-5) * i as f64 / 5000.0).min(1e-3);
        let v = p.eval(c).unwrap();
        assert!(v <= previous && (0.0..=8e-3).contains(&v), "{c}: {v}");
        previous = v;
    }
    for (c, w) in cs.iter().zip(&ws) {
        assert_eq!(p.eval(*c).unwrap(), *w);
    }
    // data with a peak: between its neighbours' values on each interval
    let peak = Pchip::new(&[1e-4, 2e-4, 3e-4, 5e-4], &[1e-3, 4e-3, 2e-3, 3e-3]).unwrap();
    for (a, b, lo, hi) in [
        (1e-4, 2e-4, 1e-3, 4e-3),
        (2e-4, 3e-4, 2e-3, 4e-3),
        (3e-4, 5e-4, 2e-3, 3e-3),
    ] {
        for i in 0..=100 {
            let v = peak.eval(a + (b - a) * i as f64 / 100.0).unwrap();
            assert!(v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12), "{v}");
        }
    }
}

#[test]
fn pchip_refuses_to_extrapolate_and_bad_tables() {
    let p = Pchip::new(&[1e-4, 2e-4, 4e-4], &[3e-3, 2e-3, 0.0]).unwrap();
    assert_eq!(p.eval(1e-4).unwrap(), 3e-3);
    assert_eq!(p.eval(4e-4).unwrap(), 0.0);
    for c in [1e-4 * (1.0 - 1e-12), 4e-4 * (1.0 + 1e-12), 0.0, f64::NAN, f64::INFINITY] {
        let e = p.eval(c).unwrap_err();
        assert_eq!((e.min_m, e.max_m), (1e-4, 4e-4));
        assert!(e.clearance_m == c || c.is_nan());
    }
    let bad = [
        (vec![1e-4], vec![1e-3]),
        (vec![], vec![]),
        (vec![1e-4, 2e-4, 3e-4], vec![1e-3, 2e-3]),
        (vec![1e-4, 2e-4], vec![1e-3, 2e-3, 3e-3]),
        (vec![1e-4, f64::NAN], vec![1e-3, 2e-3]),
        (vec![1e-4, 2e-4], vec![1e-3, f64::INFINITY]),
        (vec![1e-4, 2e-4, 2e-4], vec![1e-3, 2e-3, 3e-3]),
        (vec![1e-4, 3e-4, 2e-4], vec![1e-3, 2e-3, 3e-3]),
    ];
    for (x, y) in bad {
        assert!(Pchip::new(&x, &y).is_err(), "{x:?} {y:?}");
    }
}

/// Time at which the flat-bar scar reaches depth h with the work rate `w(C)`:
/// `t(h) = int_0^h 2 w_b sqrt(x (2R - x)) / (C_w W(C_0 + x)) dx` (separable ODE).
fn flat_time_to_depth(wb: f64, c0: f64, w: impl Fn(f64) -> f64, h: f64) -> f64 {
    integral_in_sqrt(|x| 2.0 * wb * (x * (2.0 * R - x)).sqrt() / (CW * w(c0 + x)), h, 4000)
}

#[test]
fn constant_work_rate_wears_c_w_w_t() {
    // W = 2.5 mW on a 15 mm bar, C0 = 0.1 mm, 40 years in steps of 0.7 year:
    // V = C_w W t exactly at every step, with either scheme
    let (g, w0, c0, t_end) = (flat(0.015), 2.5e-3, 1e-4, 40.0 * YEAR);
    for scheme in [Scheme::Euler, Scheme::Heun] {
        let points = grow(
            &g,
            CW,
            c0,
            |_| Ok::<_, ()>(w0),
            &Stepping::new(0.7 * YEAR, Stop::Time(t_end), scheme),
        )
        .unwrap();
        // 57 full steps of 0.7 year and a last one of 0.1 year
        assert_eq!(points.len(), 59);
        assert_eq!(points[0].t_s, 0.0);
        assert_eq!(
            (points[0].depth_m, points[0].volume_m3, points[0].clearance_m),
            (0.0, 0.0, c0)
        );
        for (i, p) in points.iter().enumerate().take(58) {
            assert!(rel(p.t_s, i as f64 * 0.7 * YEAR) < 1e-14 || i == 0);
        }
        assert_eq!(points[58].t_s, t_end);
        for p in &points[1..] {
            let v = CW * w0 * p.t_s;
            assert!(rel(p.volume_m3, v) < 1e-12, "{p:?}");
            assert!(rel(p.volume_m3, flat_closed(0.015, p.depth_m)) < 1e-9, "{p:?}");
            assert_eq!(p.clearance_m, c0 + p.depth_m);
            assert_eq!(p.work_rate_w, w0);
        }
    }
    // 40 years of 2.5 mW at Connors' coefficient: 1.26e-7 m^3, 1.3 mm deep
    let last = *grow(
        &g,
        CW,
        c0,
        |_| Ok::<_, ()>(w0),
        &Stepping::new(YEAR, Stop::Time(t_end), Scheme::Euler),
    )
    .unwrap()
    .last()
    .unwrap();
    assert!(rel(last.volume_m3, 40e-15 * 2.5e-3 * 40.0 * YEAR) < 1e-12);
    assert!(last.depth_m > 1.2e-3 && last.depth_m < 1.4e-3, "{last:?}");
}

#[test]
fn a_work_rate_falling_with_clearance_follows_the_separable_solution() {
    // W(C) = W0 (C0 / C)^2: dV/dt = C_w W(C0 + h(V)); each point (t, h) against
    // the quadrature t(h). Heun converges at about dt^(5/3) here (h ~ V^(2/3));
    // 4000 steps over 40 years
    let (wb, w0, c0) = (0.015, 2.5e-3, 1e-4);
    let work = move |c: f64| w0 * (c0 / c).powi(2);
    let g = flat(wb);
    let t_end = 40.0 * YEAR;
    let mut errors = Vec::new();
    for n in [1000, 4000] {
        let s = Stepping::new(t_end / n as f64, Stop::Time(t_end), Scheme::Heun);
        let points = grow(&g, CW, c0, |c| Ok::<_, ()>(work(c)), &s).unwrap();
        assert_eq!(points.len(), n + 1);
        let mut worst = 0.0f64;
        for p in points.iter().skip(n / 10) {
            worst = worst.max(rel(flat_time_to_depth(wb, c0, work, p.depth_m), p.t_s));
            assert_eq!(p.work_rate_w, work(p.clearance_m));
        }
        errors.push(worst);
    }
    assert!(errors[1] < 1e-4, "{errors:?}");
    // 4^(5/3) = 10.1
    assert!(
        errors[0] / errors[1] > 7.0 && errors[0] / errors[1] < 14.0,
        "{errors:?}"
    );
    // the same with a work-rate table linear in the clearance (Pchip exact on it),
    // stopped at a depth: Euler, first order, and the stop met exactly
    let line = |c: f64| 3e-3 - 5.0 * c;
    let table = Pchip::new(&[1e-4, 2e-4, 3e-4, 6e-4], &[1e-4, 2e-4, 3e-4, 6e-4].map(line)).unwrap();
    let h_stop = 1.5e-4;
    let t_exact = flat_time_to_depth(wb, c0, line, h_stop);
    let mut errors = Vec::new();
    for dt in [0.1 * YEAR, 0.05 * YEAR] {
        let points = grow(
            &g,
            CW,
            c0,
            |c| table.eval(c),
            &Stepping::new(dt, Stop::Depth(h_stop), Scheme::Euler),
        )
        .unwrap();
        let last = points.last().unwrap();
        assert_eq!((last.depth_m, last.clearance_m), (h_stop, c0 + h_stop));
        assert!(rel(last.work_rate_w, line(c0 + h_stop)) < 1e-12);
        errors.push(rel(last.t_s, t_exact));
    }
    assert!(errors[1] < 1e-2, "{errors:?}");
    assert!(rel(errors[0] / errors[1], 2.0) < 0.1, "{errors:?}");
    // a table that does not reach the clearance: the work-rate function's error
    let short = Pchip::new(&[1e-4, 1.2e-4], &[2e-3, 1e-3]).unwrap();
    let r = grow(
        &g,
        CW,
        c0,
        |c| short.eval(c),
        &Stepping::new(YEAR, Stop::Time(t_end), Scheme::Euler),
    );
    match r {
        Err(GrowError::WorkRate { clearance_m, error }) => {
            assert!(clearance_m > 1.2e-4);
            assert_eq!(error.clearance_m, clearance_m);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn time_stops_end_exactly_on_time() {
    let (g, w0, c0) = (flat(0.015), 2.5e-3, 1e-4);
    let run = |dt: f64, t: f64| {
        grow(
            &g,
            CW,
            c0,
            |_| Ok::<_, ()>(w0),
            &Stepping::new(dt, Stop::Time(t), Scheme::Euler),
        )
        .unwrap()
    };
    // T/dt a hair above an integer: no sliver of a step at the end
    for n in [1usize, 3, 10, 100] {
        let t = 10.0 * YEAR;
        let points = run(t / n as f64 * (1.0 - 1e-12), t);
        assert_eq!(points.len(), n + 1, "{n}");
        assert_eq!(points[n].t_s, t);
        let points = run(t / n as f64 * (1.0 + 1e-12), t);
        assert_eq!(points.len(), n + 1, "{n}");
        assert_eq!(points[n].t_s, t);
        // a tenth of a step more: one more, short step
        let points = run(t / (n as f64 + 0.1), t);
        assert_eq!(points.len(), n + 2, "{n}");
        assert_eq!(points[n + 1].t_s, t);
    }
    // a stop before the first step ends: one step, to the stop
    let points = run(YEAR, 0.25 * YEAR);
    assert_eq!(points.len(), 2);
    assert_eq!(points[1].t_s, 0.25 * YEAR);
    assert!(rel(points[1].volume_m3, CW * w0 * 0.25 * YEAR) < 1e-14);
    // no wear: the scar stays empty to the time stop
    let points = grow(
        &g,
        0.0,
        c0,
        |_| Ok::<_, ()>(w0),
        &Stepping::new(YEAR, Stop::Time(5.0 * YEAR), Scheme::Heun),
    )
    .unwrap();
    assert_eq!(points.len(), 6);
    assert!(points
        .iter()
        .all(|p| p.volume_m3 == 0.0 && p.clearance_m == c0 && p.work_rate_w == w0));
}

#[test]
fn clearance_and_depth_stops_are_met_at_the_closed_form_time() {
    let (w0, c0) = (2.5e-3, 1e-4);
    for g in [flat(0.015), tilted(0.015, 1e-3), hole(c0, 0.015)] {
        for scheme in [Scheme::Euler, Scheme::Heun] {
            // a clearance stop C is the depth C - C0 (3.000000000000001e-5 here)
            for (stop, h) in [
                (Stop::Depth(3e-5), 3e-5),
                (Stop::Clearance(c0 + 3e-5), (c0 + 3e-5) - c0),
                (Stop::Depth(7e-6), 7e-6),
            ] {
                let s = Stepping::new(0.3 * YEAR, stop, scheme);
                let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s).unwrap();
                let last = points.last().unwrap();
                assert_eq!((last.depth_m, last.clearance_m), (h, c0 + h));
                assert_eq!(last.volume_m3, g.volume_m3(h).unwrap());
                assert!(
                    rel(last.t_s, g.volume_m3(h).unwrap() / (CW * w0)) < 1e-12,
                    "{g:?} {last:?}"
                );
                // the points before the stop are whole steps, all shallower
                for (i, p) in points[..points.len() - 1].iter().enumerate() {
                    assert!(rel(p.t_s, i as f64 * 0.3 * YEAR) < 1e-12 || i == 0);
                    assert!(p.depth_m < h);
                }
            }
        }
    }
    // the worn-through depth itself is a valid stop
    let g = flat(0.015);
    let s = Stepping::new(1e3 * YEAR, Stop::Depth(2.0 * R), Scheme::Euler);
    let last = *grow(&g, CW, c0, |_| Ok::<_, ()>(1.0), &s).unwrap().last().unwrap();
    assert_eq!(last.depth_m, 2.0 * R);
    assert!(rel(last.t_s, 0.015 * PI * R * R / CW) < 1e-12, "{last:?}");
    // a stop at or below the start, or beyond worn through, is refused
    for stop in [
        Stop::Depth(0.0),
        Stop::Depth(-1e-6),
        Stop::Depth(2.0 * R * (1.0 + 1e-12)),
        Stop::Clearance(c0),
        Stop::Clearance(0.5 * c0),
        Stop::Time(0.0),
        Stop::Time(f64::NAN),
    ] {
        let r = grow(
            &g,
            CW,
            c0,
            |_| Ok::<_, ()>(w0),
            &Stepping::new(YEAR, stop, Scheme::Euler),
        );
        assert!(matches!(r, Err(GrowError::Wear(_))), "{stop:?}");
    }
}

#[test]
fn growth_reports_its_errors() {
    let (g, w0, c0) = (flat(0.015), 2.5e-3, 1e-4);
    let steps = |dt: f64, stop: Stop, scheme: Scheme| Stepping::new(dt, stop, scheme);
    let ok = |w: f64| move |_: f64| Ok::<_, ()>(w);
    // bad settings
    assert!(matches!(
        grow(&g, -CW, c0, ok(w0), &steps(YEAR, Stop::Time(YEAR), Scheme::Euler)),
        Err(GrowError::Wear(_))
    ));
    assert!(matches!(
        grow(&g, CW, -1e-6, ok(w0), &steps(YEAR, Stop::Time(YEAR), Scheme::Euler)),
        Err(GrowError::Wear(_))
    ));
    assert!(grow(&g, CW, 0.0, ok(w0), &steps(YEAR, Stop::Time(YEAR), Scheme::Euler)).is_ok());
    assert!(matches!(
        grow(
            &flat(0.0),
            CW,
            c0,
            ok(w0),
            &steps(YEAR, Stop::Time(YEAR), Scheme::Euler)
        ),
        Err(GrowError::Wear(_))
    ));
    for dt in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            grow(&g, CW, c0, ok(w0), &steps(dt, Stop::Time(YEAR), Scheme::Euler)),
            Err(GrowError::Wear(_))
        ));
    }
    // no wear before a clearance or depth stop: never reached, at t = 0
    for (k, w) in [(CW, 0.0), (0.0, w0)] {
        match grow(&g, k, c0, ok(w), &steps(YEAR, Stop::Depth(1e-5), Scheme::Heun)) {
            Err(GrowError::NeverReaches { t_s, clearance_m }) => assert_eq!((t_s, clearance_m), (0.0, c0)),
            other => panic!("{other:?}"),
        }
    }
    // a work rate that drops to zero on the way: never reached, where it stopped
    let r = grow(
        &g,
        CW,
        c0,
        |c: f64| Ok::<_, ()>(if c < c0 + 1e-5 { w0 } else { 0.0 }),
        &steps(0.1 * YEAR, Stop::Depth(5e-5), Scheme::Euler),
    );
    match r {
        Err(GrowError::NeverReaches { t_s, clearance_m }) => assert!(t_s > 0.0 && clearance_m >= c0 + 1e-5),
        other => panic!("{other:?}"),
    }
    // bad work rates, first at the start, then on the way
    for w in [-1e-9, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            grow(&g, CW, c0, ok(w), &steps(YEAR, Stop::Time(YEAR), Scheme::Euler)),
            Err(GrowError::BadWorkRate { clearance_m, .. }) if clearance_m == c0
        ));
    }
    let r = grow(
        &g,
        CW,
        c0,
        |c: f64| Ok::<_, ()>(if c < c0 + 1e-6 { w0 } else { -w0 }),
        &steps(YEAR, Stop::Time(40.0 * YEAR), Scheme::Euler),
    );
    assert!(matches!(r, Err(GrowError::BadWorkRate { clearance_m, .. }) if clearance_m > c0));
    // step counts: 10 steps allowed with 10, refused with 9 (before any step)
    let mut s = steps(YEAR, Stop::Time(10.0 * YEAR), Scheme::Euler);
    s.max_steps = 10;
    assert_eq!(grow(&g, CW, c0, ok(w0), &s).unwrap().len(), 11);
    s.max_steps = 9;
    match grow(&g, CW, c0, ok(w0), &s) {
        Err(GrowError::TooManySteps {
            max_steps,
            t_s,
            depth_m,
        }) => assert_eq!((max_steps, t_s, depth_m), (9, 0.0, 0.0)),
        other => panic!("{other:?}"),
    }
    assert_eq!(steps(YEAR, Stop::Time(YEAR), Scheme::Euler).max_steps, MAX_GROW_STEPS);
    assert_eq!(steps(YEAR, Stop::Time(YEAR), Scheme::Euler).max_depth_step_m, None);
    // a depth stop reached in the 5th step: 5 allowed, 4 not (after 4 steps)
    let t5 = g.volume_m3(3e-5).unwrap() / (CW * w0); // within the 5th of 5 steps
    let mut s = steps(t5 / 4.5, Stop::Depth(3e-5), Scheme::Euler);
    s.max_steps = 5;
    assert_eq!(grow(&g, CW, c0, ok(w0), &s).unwrap().len(), 6);
    s.max_steps = 4;
    match grow(&g, CW, c0, ok(w0), &s) {
        Err(GrowError::TooManySteps {
            max_steps,
            t_s,
            depth_m,
        }) => {
            assert_eq!(max_steps, 4);
            assert!(rel(t_s, 4.0 * t5 / 4.5) < 1e-12);
            assert!(rel(depth_m, g.depth_m(CW * w0 * t_s).unwrap()) < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    // worn through before a time stop, with either scheme (Heun's predictor
    // beyond the tube is capped, not an error of the depth)
    let vmax = 0.015 * PI * R * R;
    for scheme in [Scheme::Euler, Scheme::Heun] {
        let dt = 0.3 * vmax / (CW * 1.0);
        match grow(&g, CW, c0, ok(1.0), &steps(dt, Stop::Time(100.0 * dt), scheme)) {
            Err(GrowError::WornThrough { t_s }) => assert!(rel(t_s, 4.0 * dt) < 1e-12, "{scheme:?} {t_s}"),
            other => panic!("{scheme:?}: {other:?}"),
        }
    }
}

#[test]
fn a_volume_rate_drives_the_scar_and_is_checked() {
    // impact and sliding parts with their own coefficients:
    // q = 20e-15 x 1e-3 + 50e-15 x 2e-3 m^3/s, W_N = 3e-3 W reported
    let (g, c0) = (hole(1e-4, 0.015), 1e-4);
    let q = 20e-15 * 1e-3 + 50e-15 * 2e-3;
    let rate = |_: f64| {
        Ok::<_, ()>(WearRate {
            volume_rate_m3_per_s: q,
            work_rate_w: 3e-3,
        })
    };
    let points = grow_by_rate(
        &g,
        c0,
        rate,
        &Stepping::new(YEAR, Stop::Time(20.0 * YEAR), Scheme::Heun),
    )
    .unwrap();
    assert_eq!(points.len(), 21);
    for p in &points[1..] {
        assert!(rel(p.volume_m3, q * p.t_s) < 1e-12);
        assert!(
            rel(p.volume_m3, 0.015 * hole_lens_area(1e-4, p.depth_m)) < 1e-8,
            "{p:?}"
        );
        assert_eq!(p.work_rate_w, 3e-3);
    }
    let bad = |q: f64, w: f64| {
        grow_by_rate(
            &g,
            c0,
            move |_| {
                Ok::<_, ()>(WearRate {
                    volume_rate_m3_per_s: q,
                    work_rate_w: w,
                })
            },
            &Stepping::new(YEAR, Stop::Time(YEAR), Scheme::Euler),
        )
    };
    assert!(matches!(bad(-q, 3e-3), Err(GrowError::BadVolumeRate { .. })));
    assert!(matches!(bad(f64::NAN, 3e-3), Err(GrowError::BadVolumeRate { .. })));
    assert!(matches!(bad(f64::INFINITY, 3e-3), Err(GrowError::BadVolumeRate { .. })));
    assert!(matches!(bad(q, -3e-3), Err(GrowError::BadWorkRate { .. })));
    assert!(bad(0.0, 0.0).is_ok());
    assert!(bad(q, 0.0).is_ok());
}

#[test]
fn adaptive_steps_wear_the_depth_bound_per_step() {
    // constant rate: each Euler step while the bound is active wears exactly b,
    // so the k-th point is at depth k b and time V(k b)/q
    let (g, w0, c0, b) = (flat(0.015), 2.5e-3, 1e-4, 5e-6);
    let q = CW * w0;
    for scheme in [Scheme::Euler, Scheme::Heun] {
        let s = Stepping {
            max_depth_step_m: Some(b),
            ..Stepping::new(1e3 * YEAR, Stop::Time(20.0 * YEAR), scheme)
        };
        let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s).unwrap();
        let last = points.last().unwrap();
        assert_eq!(last.t_s, 20.0 * YEAR);
        assert!(rel(last.volume_m3, q * 20.0 * YEAR) < 1e-12);
        for (k, p) in points[..points.len() - 1].iter().enumerate().skip(1) {
            assert!(rel(p.depth_m, k as f64 * b) < 1e-9, "{scheme:?} {k}: {p:?}");
            assert!(rel(p.t_s, g.volume_m3(k as f64 * b).unwrap() / q) < 1e-9, "{k}: {p:?}");
        }
        assert!(last.depth_m - points[points.len() - 2].depth_m <= b * (1.0 + 1e-9));
    }
    // the time step caps the adaptive step: steps of 2e6 s once the bound allows more
    // (the first, 3.1e5 s, wears 5 um)
    let s = Stepping {
        max_depth_step_m: Some(b),
        ..Stepping::new(2e6, Stop::Time(20.0 * YEAR), Scheme::Euler)
    };
    let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s).unwrap();
    let t_b = g.volume_m3(b).unwrap() / q;
    assert!(t_b < 2e6);
    assert!(rel(points[1].t_s, t_b) < 1e-12);
    let dts: Vec<f64> = points.windows(2).map(|p| p[1].t_s - p[0].t_s).collect();
    assert!(dts.iter().all(|&dt| dt <= 2e6 * (1.0 + 1e-12)));
    assert!(dts[dts.len() - 2] == 2e6, "{dts:?}");
    for (p, dt) in points.windows(2).zip(&dts) {
        // each step is the shorter of 2e6 s and the time to wear b more
        let to_b = (g.volume_m3(p[0].depth_m + b).unwrap() - p[0].volume_m3) / q;
        assert!(rel(*dt, to_b.min(2e6)) < 1e-9 || p[1].t_s == 20.0 * YEAR, "{p:?}");
    }
    // the cap active throughout (a bound of 1 mm): the stop a hair before or after
    // ten steps ends the tenth, no sliver of a step is added and none overshoots
    for te in [10e6 * (1.0 - 1e-12), 10e6 * (1.0 + 1e-12), 10e6] {
        let s = Stepping {
            max_depth_step_m: Some(1e-3),
            ..Stepping::new(1e6, Stop::Time(te), Scheme::Euler)
        };
        let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s).unwrap();
        assert_eq!(points.len(), 11, "{te}");
        assert_eq!(points[10].t_s, te);
        assert!(points.windows(2).all(|p| p[1].t_s > p[0].t_s));
        assert!(rel(points[10].volume_m3, q * te) < 1e-12);
    }
    // a depth stop with the bound
    let s = Stepping {
        max_depth_step_m: Some(b),
        ..Stepping::new(1e3 * YEAR, Stop::Depth(23e-6), Scheme::Euler)
    };
    let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s).unwrap();
    assert_eq!(points.len(), 6); // 0, 5, 10, 15, 20 um and the stop at 23 um
    assert_eq!(points[5].depth_m, 23e-6);
    // a bad bound
    for b in [0.0, -1e-6, f64::NAN] {
        let s = Stepping {
            max_depth_step_m: Some(b),
            ..Stepping::new(YEAR, Stop::Time(YEAR), Scheme::Euler)
        };
        assert!(matches!(
            grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s),
            Err(GrowError::Wear(_))
        ));
    }
    // worn through under the depth bound before a time stop: the step the
    // bound takes to the worn-through volume reports it (at V_max / q with
    // a constant rate), for a rate that falls with the clearance too (Heun
    // then ends its steps short of V_max and closes the gap in a few), not
    // zero-length steps up to the cap
    let vmax = g.max_volume_m3().unwrap();
    for scheme in [Scheme::Euler, Scheme::Heun] {
        let s = Stepping {
            max_depth_step_m: Some(1.5 * R),
            max_steps: 100,
            ..Stepping::new(1e6 * YEAR, Stop::Time(1e6 * YEAR), scheme)
        };
        match grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s) {
            Err(GrowError::WornThrough { t_s }) => assert!(rel(t_s, vmax / q) < 1e-12, "{scheme:?} {t_s}"),
            other => panic!("{scheme:?}: {other:?}"),
        }
        let falling = |c: f64| Ok::<_, ()>(w0 * c0 / c);
        match grow(&g, CW, c0, falling, &s) {
            Err(GrowError::WornThrough { t_s }) => assert!(t_s > vmax / q && t_s.is_finite(), "{scheme:?} {t_s}"),
            other => panic!("{scheme:?}: {other:?}"),
        }
    }
    // too many adaptive steps
    let s = Stepping {
        max_depth_step_m: Some(1e-7),
        max_steps: 50,
        ..Stepping::new(1e3 * YEAR, Stop::Time(20.0 * YEAR), Scheme::Euler)
    };
    match grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &s) {
        Err(GrowError::TooManySteps { max_steps, depth_m, .. }) => {
            assert_eq!(max_steps, 50);
            assert!(rel(depth_m, 50.0 * 1e-7) < 1e-9);
        }
        other => panic!("{other:?}"),
    }
}
