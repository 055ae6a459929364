//! The adaptive step of `fretsim_core::wear::grow` on the two edges of its
//! rule that `tests/wear_scars.rs` does not reach, at the scale of a
//! steam-generator tube (R = 9.5 mm, a 15 mm flat bar, C0 = 0.1 mm,
//! W = 2.5 mW, Connors' coefficient):
//!
//! - a scar that stops wearing (`C_w W = 0`) under a depth bound: the step
//!   is then the time step, not the time to wear the bound, and the scar
//!   keeps its volume to the time stop;
//! - a depth bound that reaches the worn-through depth `2R` exactly from a
//!   fresh scar: the first step is the time to wear the whole tube section,
//!   `w pi R^2 / (C_w W)`, and it reports the tube worn through there.
//!
//! The expectations are the textbook circular segment
//! `V(h) = w [R^2 acos((R-h)/R) - (R-h) sqrt(2Rh - h^2)]` and `V = C_w W t`.

use fretsim_core::wear::{grow, GrowError, ScarGeometry, Scheme, Stepping, Stop, CONNORS_WEAR_COEFFICIENT_PER_PA};
use std::f64::consts::PI;

const R: f64 = 9.5e-3; // tube outer radius (m)
const W_BAR: f64 = 15e-3; // bar width (m)
const CW: f64 = CONNORS_WEAR_COEFFICIENT_PER_PA; // 40e-15 1/Pa
const YEAR: f64 = 3.156e7; // s
const C0: f64 = 1e-4; // initial clearance (m)
const W0: f64 = 2.5e-3; // work rate (W)

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn flat() -> ScarGeometry {
    ScarGeometry::FlatBar {
        tube_radius_m: R,
        width_m: W_BAR,
    }
}

/// The circular segment of depth `h` times the bar width, textbook form
/// (it cancels by a factor of about 700 at 10 um: 1e-13 relative).
fn segment_volume(h: f64) -> f64 {
    W_BAR * (R * R * ((R - h) / R).acos() - (R - h) * (2.0 * R * h - h * h).sqrt())
}

#[test]
fn a_scar_that_stops_wearing_takes_whole_time_steps_under_the_depth_bound() {
    // W = 2.5 mW below C0 + 8.5 um, 0 beyond: with a bound of 2 um the five
    // Euler steps from 0, 2, 4, 6 and 8 um each wear 2 um (the rate at a
    // step's start is W0), ending at 10 um at t5 = V(10 um) / (C_w W0), about
    // ten days; from there the rate is zero and every step is the time step,
    // half a year, to the stop at 30 years, with the volume kept
    let (b, dt, t_end) = (2e-6, 0.5 * YEAR, 30.0 * YEAR);
    let q = CW * W0;
    let work = |c: f64| Ok::<_, ()>(if c < C0 + 8.5e-6 { W0 } else { 0.0 });
    let t5 = segment_volume(5.0 * b) / q;
    assert!(t5 > 8e5 && t5 < 9e5, "{t5}");
    // 59.9 half-years after t5: 60 steps, the last one short
    let rest = ((t_end - t5) / dt).ceil() as usize;
    assert_eq!(rest, 60);
    for scheme in [Scheme::Euler, Scheme::Heun] {
        let s = Stepping {
            max_depth_step_m: Some(b),
            ..Stepping::new(dt, Stop::Time(t_end), scheme)
        };
        let points = grow(&flat(), CW, C0, work, &s).unwrap();
        let kept = 6;
        if scheme == Scheme::Euler {
            for (k, p) in points[..kept].iter().enumerate() {
                assert!(rel(p.depth_m, k as f64 * b) < 1e-9 || k == 0, "{k}: {p:?}");
                assert!(
                    rel(p.t_s, segment_volume(k as f64 * b) / q) < 1e-9 || k == 0,
                    "{k}: {p:?}"
                );
                assert_eq!(p.work_rate_w, if k < 5 { W0 } else { 0.0 }, "{k}: {p:?}");
            }
        }
        // (Heun's corrector sees the zero rate at the predicted 10 um: its
        // last wearing step ends at half the volume, 9.0 um; the steps after
        // it are the same)
        assert!(points[kept - 1].depth_m > 8.5e-6 && points[kept - 1].depth_m <= 10e-6 * (1.0 + 1e-9));
        assert_eq!(points.len(), kept + rest, "{scheme:?}");
        let worn = points[kept - 1];
        for p in points.windows(2).skip(kept - 1) {
            let step = p[1].t_s - p[0].t_s;
            if p[1].t_s < t_end {
                assert!(rel(step, dt) < 1e-12, "{scheme:?} {p:?}");
            } else {
                assert!(step > 0.0 && step < dt, "{scheme:?} {p:?}");
            }
            assert_eq!(
                (p[1].volume_m3, p[1].depth_m, p[1].clearance_m, p[1].work_rate_w),
                (worn.volume_m3, worn.depth_m, worn.clearance_m, 0.0)
            );
        }
        assert_eq!(points.last().unwrap().t_s, t_end);
    }
}

#[test]
fn a_depth_bound_reaching_the_worn_through_depth_wears_through_in_one_step() {
    // bounds of 2R exactly (the bound's depth is then the worn-through depth
    // itself), a hair below it and beyond it: from a fresh scar the first
    // step is the time to wear the whole section w pi R^2 (4.3e10 s, 1350
    // years, within the time step of 2000 years), and it wears through there
    let q = CW * W0;
    let t_through = W_BAR * PI * R * R / q;
    assert!(t_through > 1300.0 * YEAR && t_through < 1400.0 * YEAR, "{t_through}");
    for b in [2.0 * R, 2.0 * R * (1.0 - 1e-9), 3.0 * R] {
        for scheme in [Scheme::Euler, Scheme::Heun] {
            let s = Stepping {
                max_depth_step_m: Some(b),
                max_steps: 3,
                ..Stepping::new(2e3 * YEAR, Stop::Time(1e4 * YEAR), scheme)
            };
            match grow(&flat(), CW, C0, |_| Ok::<_, ()>(W0), &s) {
                Err(GrowError::WornThrough { t_s }) => assert!(rel(t_s, t_through) < 1e-12, "{b} {scheme:?} {t_s}"),
                other => panic!("{b} {scheme:?}: {other:?}"),
            }
        }
    }
    // a stop before then: one step to it, V = C_w W t
    let s = Stepping {
        max_depth_step_m: Some(2.0 * R),
        ..Stepping::new(2e3 * YEAR, Stop::Time(10.0 * YEAR), Scheme::Euler)
    };
    let points = grow(&flat(), CW, C0, |_| Ok::<_, ()>(W0), &s).unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(points[1].t_s, 10.0 * YEAR);
    assert!(rel(points[1].volume_m3, q * 10.0 * YEAR) < 1e-12);
    assert!(rel(segment_volume(points[1].depth_m), points[1].volume_m3) < 1e-9);
}
