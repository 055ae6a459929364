//! Fretting wear of the tube: work-rate wear law, scar geometries and the growth of the clearance.
//!
//! Pure physics, SI units (m, m^2, m^3, s, W, Pa). The support is not worn (tube-only wear).
//!
//! # Wear law
//! HWD05 (Hassan, Weaver & Dokainish 2005, J. Fluids Struct. 21, 561-577), Sect. 4, Eq. (31): the
//! work-rate (Archard) law
//!
//! `dV/dt = C_w W_N`, with `V` the volume removed from the tube (m^3), `W_N` the normal work rate
//! (W, see [`crate::stats`]) and `C_w` the wear coefficient (1/Pa = m^3/J). The default is Connors'
//! (1981) value used by HWD05, [`CONNORS_WEAR_COEFFICIENT_PER_PA`] = 40e-15 1/Pa.
//!
//! # Scar geometries, `V(h)` with `h` the radial wear depth (m)
//! - [`ScarGeometry::FlatBar`] (HWD05's flat bar, scar uniform along the bar width `w`): the
//!   circular segment of depth `h` times `w`,
//!   `V = w [R^2 acos((R-h)/R) - (R-h) sqrt(2Rh - h^2)] = w R^2 (phi - sin phi)/2`,
//!   `phi = 4 asin(sqrt(h/(2R)))`, exact for `0 <= h <= 2R` (`phi - sin phi` by its series for
//!   small `phi`, so no cancellation). `dV/dh = 2 w sqrt(h (2R - h))`. The small-depth limit
//!   `V ~ (4/3) w sqrt(2R) h^1.5 (1 - 3h/(20R))` is Code_Aster's POST_USURE `TUBE_BAV` formula
//!   ([`flat_bar_small_depth_volume_m3`]).
//! - [`ScarGeometry::TiltedFlatBar`] (Code_Aster's tilted bar, small tilt `theta` > 0): the local
//!   depth is `d(x) = h - theta x` along the width, `x` in `[0, w]`, and each section loses the
//!   small-depth segment `(4/3) sqrt(2R) d^1.5` where `d > 0`; integrating over `x`,
//!   `V = 8 sqrt(2R)/(15 theta) [h^2.5 - (h - w theta)_+^2.5]` (`(u)_+ = max(u, 0)`), so
//!   `V = 8 sqrt(2R) h^2.5/(15 theta)` while `h <= w theta`. Valid for `h << R`, `theta << 1`.
//!   The difference of powers is evaluated as `a (h^4 + h^3 d + ... + d^4)/(h^2.5 + d^2.5)`,
//!   `a = w theta`, `d = h - a`, free of cancellation.
//! - [`ScarGeometry::DrilledHole`] (hole radius `R_h = R + c_r`, land length `w`): the tube centre
//!   is at `e = c_r + h` from the hole centre and the scar is the crescent of the tube disc lying
//!   outside the hole disc, `A = pi R^2 - lens(R, R_h, e)`, `V = w A`. With the common chord at
//!   `x_i = R_h - h_2` from the hole centre, `h_2 = h (2R - h)/(2e)`, half-chord
//!   `c = sqrt(h_2 (2 R_h - h_2))`, hole half-angle `beta = atan2(c, x_i)` and
//!   `delta = atan2(2 c e, R^2 + R_h^2 - e^2)` (tube minus hole half-angle),
//!   `A = R^2 delta + c e - c_r (2R + c_r) beta` (exact circle-circle geometry). When both arcs are
//!   minor and `c <= R/2` the same area is summed from the cancellation-free series
//!   `A = R^2 sum_k b_k s^(2k+3) (1 - (R/R_h)^(2k+1))`, `s = c/R`,
//!   `b_k = 2 binom(2k, k) 4^-k/(2k + 3)` (the segment `r^2 (asin s - s sqrt(1 - s^2))` expanded).
//!   `dA/dh = 2c`. Valid for `0 <= h <= 2R`; `c_r = 0` gives the crescent of two equal circles.
//!
//! Every `V(h)` is increasing on `[0, 2R]` (the tube is worn through at `h = 2R`,
//! [`ScarGeometry::max_depth_m`]); its inverse [`ScarGeometry::depth_m`] is exact, found by a
//! bracketed Newton iteration with bisection fallback (relative tolerance 1e-14, at most 200
//! iterations).
//!
//! # Clearance growth
//! HWD05 Eqs. (31)-(33), [`grow`]: `V_{n+1} = V_n + C_w W(C_n) dt` (explicit Euler, as HWD05),
//! `h_{n+1} = h(V_{n+1})`, `C_{n+1} = C_0 + h_{n+1}`, with the work rate `W(C)` supplied by the
//! caller (e.g. from simulations at a few clearances). [`Scheme::Heun`] is the second-order
//! predictor-corrector `V_{n+1} = V_n + C_w dt (W(C_n) + W(C_pred))/2`. [`grow_by_rate`] takes the
//! volume rate itself, e.g. `K_i W_impact + K_s W_sliding` with separate impact and sliding
//! coefficients, in place of `C_w W`. With
//! [`Stepping::max_depth_step_m`] the step adapts so that a step deepens the scar by at most a bound.
use serde::Serialize;
use std::f64::consts::PI;

/// Connors' (1981) wear coefficient, as used by HWD05 (1/Pa = m^3/J).
pub const CONNORS_WEAR_COEFFICIENT_PER_PA: f64 = 40e-15;

/// Default bound on the number of steps of [`grow`].
pub const MAX_GROW_STEPS: usize = 1_000_000;

const DEPTH_REL_TOL: f64 = 1e-14;
const MAX_SOLVER_ITERATIONS: usize = 200;

/// Errors of the wear law and the scar geometries.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WearError {
    /// A scalar input violates its requirement.
    #[error("{name} = {value} must be {requirement}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is required.
        requirement: &'static str,
    },
    /// The hole is smaller than the tube.
    #[error("hole radius {hole_radius_m} m is smaller than the tube radius {tube_radius_m} m")]
    HoleSmallerThanTube {
        /// Tube radius (m).
        tube_radius_m: f64,
        /// Hole radius (m).
        hole_radius_m: f64,
    },
    /// A wear depth outside `[0, max_depth_m]`.
    #[error("wear depth {depth_m} m outside [0, {max_depth_m}] m")]
    DepthOutOfRange {
        /// Depth given (m).
        depth_m: f64,
        /// Largest depth of the geometry (m).
        max_depth_m: f64,
    },
    /// A wear volume outside `[0, max_volume_m3]`.
    #[error("wear volume {volume_m3} m^3 outside [0, {max_volume_m3}] m^3")]
    VolumeOutOfRange {
        /// Volume given (m^3).
        volume_m3: f64,
        /// Volume at the largest depth (m^3).
        max_volume_m3: f64,
    },
}

fn invalid(name: &'static str, value: f64, requirement: &'static str) -> WearError {
    WearError::InvalidParameter {
        name,
        value,
        requirement,
    }
}

fn check(name: &'static str, value: f64, positive: bool) -> Result<f64, WearError> {
    let ok = value.is_finite() && (value > 0.0 || (!positive && value == 0.0));
    let requirement = if positive { "finite and > 0" } else { "finite and >= 0" };
    ok.then_some(value).ok_or(invalid(name, value, requirement))
}

/// Work-rate wear law, HWD05 Eq. (31): volume rate `C_w W_N` (m^3/s) from the wear coefficient
/// (1/Pa) and the normal work rate (W), both finite and non-negative.
pub fn volume_rate_m3_per_s(wear_coefficient_per_pa: f64, work_rate_w: f64) -> Result<f64, WearError> {
    Ok(check("wear coefficient", wear_coefficient_per_pa, false)? * check("work rate", work_rate_w, false)?)
}

/// Small-depth flat-bar volume `(4/3) w sqrt(2R) h^1.5` (m^3), Code_Aster's `TUBE_BAV` formula;
/// relative excess over the exact [`ScarGeometry::FlatBar`] volume `3h/(20R) + O((h/R)^2)`.
pub fn flat_bar_small_depth_volume_m3(tube_radius_m: f64, width_m: f64, depth_m: f64) -> Result<f64, WearError> {
    let r = check("tube radius", tube_radius_m, true)?;
    let w = check("width", width_m, true)?;
    Ok(4.0 / 3.0 * w * (2.0 * r).sqrt() * check("depth", depth_m, false)?.powf(1.5))
}

/// Shape of the wear scar on the tube (all lengths in m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum ScarGeometry {
    /// Flat bar, scar uniform along the bar width (HWD05).
    FlatBar {
        /// Tube outer radius `R` (m).
        tube_radius_m: f64,
        /// Bar width `w` along the tube axis (m).
        width_m: f64,
    },
    /// Flat bar whose face is inclined to the tube axis by a small angle, in the plane of the axis
    /// and the contact normal: the depth falls linearly across the width (Code_Aster).
    TiltedFlatBar {
        /// Tube outer radius `R` (m).
        tube_radius_m: f64,
        /// Bar width `w` along the tube axis (m).
        width_m: f64,
        /// Tilt `theta` (rad), in `(0, pi/2)`, meant small.
        tilt_rad: f64,
    },
    /// Drilled hole of radius `R + c_r`; the scar is the crescent outside the hole.
    DrilledHole {
        /// Tube outer radius `R` (m).
        tube_radius_m: f64,
        /// Hole radius `R_h >= R` (m).
        hole_radius_m: f64,
        /// Scar length along the tube, the hole land length (m).
        width_m: f64,
    },
}

impl ScarGeometry {
    /// `(R, w, extra)`: `extra` is the tilt, the hole radius, or 0 for the flat bar.
    fn parts(&self) -> (f64, f64, f64) {
        match *self {
            Self::FlatBar { tube_radius_m, width_m } => (tube_radius_m, width_m, 0.0),
            Self::TiltedFlatBar {
                tube_radius_m: r,
                width_m: w,
                tilt_rad,
            } => (r, w, tilt_rad),
            Self::DrilledHole {
                tube_radius_m: r,
                width_m: w,
                hole_radius_m,
            } => (r, w, hole_radius_m),
        }
    }

    /// Checks the parameters: radii and widths finite and > 0, tilt in `(0, pi/2)`, hole >= tube.
    pub fn validate(&self) -> Result<(), WearError> {
        let (r, w, extra) = self.parts();
        check("tube radius", r, true)?;
        check("width", w, true)?;
        match self {
            Self::FlatBar { .. } => {}
            Self::TiltedFlatBar { .. } => {
                if check("tilt", extra, true)? >= PI / 2.0 {
                    return Err(invalid("tilt", extra, "in (0, pi/2)"));
                }
            }
            Self::DrilledHole { .. } => {
                if check("hole radius", extra, true)? < r {
                    return Err(WearError::HoleSmallerThanTube {
                        tube_radius_m: r,
                        hole_radius_m: extra,
                    });
                }
            }
        }
        Ok(())
    }

    /// Tube outer radius (m).
    pub fn tube_radius_m(&self) -> f64 {
        self.parts().0
    }

    /// Largest wear depth, `2R`, where the tube is worn through (m). For the tilted bar the
    /// formula is only meaningful for `h << R`.
    pub fn max_depth_m(&self) -> f64 {
        2.0 * self.tube_radius_m()
    }

    /// Volume at the largest depth (m^3).
    pub fn max_volume_m3(&self) -> Result<f64, WearError> {
        self.volume_m3(self.max_depth_m())
    }

    /// Volume removed from the tube (m^3) at wear depth `depth_m` in `[0, max_depth_m]`.
    pub fn volume_m3(&self, depth_m: f64) -> Result<f64, WearError> {
        Ok(self.volume_and_rate(depth_m)?.0)
    }

    /// `dV/dh` (m^2), the projected scar area, at wear depth `depth_m` in `[0, max_depth_m]`.
    pub fn volume_per_depth_m2(&self, depth_m: f64) -> Result<f64, WearError> {
        Ok(self.volume_and_rate(depth_m)?.1)
    }

    fn volume_and_rate(&self, h: f64) -> Result<(f64, f64), WearError> {
        self.validate()?;
        let (r, w, extra) = self.parts();
        if !(0.0..=2.0 * r).contains(&h) {
            return Err(WearError::DepthOutOfRange {
                depth_m: h,
                max_depth_m: 2.0 * r,
            });
        }
        Ok(match self {
            Self::FlatBar { .. } => (w * segment_area(r, h), 2.0 * w * (h * (2.0 * r - h)).sqrt()),
            Self::TiltedFlatBar { .. } => tilted(r, w, extra, h),
            Self::DrilledHole { .. } => {
                let (area, half_chord) = hole_area(r, extra, h);
                (w * area, 2.0 * w * half_chord)
            }
        })
    }

    /// Wear depth (m) at which the removed volume is `volume_m3` in `[0, max_volume_m3]`: the exact
    /// inverse of [`Self::volume_m3`] to a relative 1e-14 (limited by the rounding of `V`).
    pub fn depth_m(&self, volume_m3: f64) -> Result<f64, WearError> {
        let max_volume_m3 = self.max_volume_m3()?;
        if !(0.0..=max_volume_m3).contains(&volume_m3) {
            return Err(WearError::VolumeOutOfRange {
                volume_m3,
                max_volume_m3,
            });
        }
        let (r, w, tilt) = self.parts();
        let (mut lo, mut hi) = (0.0, 2.0 * r);
        if volume_m3 == 0.0 || volume_m3 == max_volume_m3 {
            return Ok(if volume_m3 == 0.0 { lo } else { hi });
        }
        // Start from the small-depth flat-bar inverse; the tilted bar has bounds in closed form.
        let flat = (3.0 * volume_m3 / (4.0 * w * (2.0 * r).sqrt())).powf(2.0 / 3.0);
        if let Self::TiltedFlatBar { .. } = self {
            lo = (15.0 * tilt * volume_m3 / (8.0 * (2.0 * r).sqrt())).powf(0.4).min(hi);
            hi = (w * tilt + flat).min(hi);
        }
        let mut x = flat.clamp(lo, hi);
        for _ in 0..MAX_SOLVER_ITERATIONS {
            let (v, dv) = self.volume_and_rate(x)?;
            let residual = v - volume_m3;
            if residual == 0.0 {
                return Ok(x);
            }
            *(if residual < 0.0 { &mut lo } else { &mut hi }) = x;
            let newton = x - residual / dv;
            let ok = dv > 0.0 && newton > lo && newton < hi;
            let next = if ok { newton } else { 0.5 * (lo + hi) };
            if (next - x).abs() <= DEPTH_REL_TOL * next || hi - lo <= DEPTH_REL_TOL * hi {
                return Ok(next);
            }
            x = next;
        }
        Ok(x)
    }
}

/// `phi - sin(phi)`, by its alternating series below 1 (no cancellation).
fn phi_minus_sin(phi: f64) -> f64 {
    if phi >= 1.0 {
        return phi - phi.sin();
    }
    let (mut term, mut sum) = (phi * phi * phi / 6.0, 0.0);
    for k in 1..30 {
        sum += term;
        if term.abs() <= 1e-17 * sum {
            break;
        }
        term *= -phi * phi / ((2 * k + 2) as f64 * (2 * k + 3) as f64);
    }
    sum
}

/// Area of the circular segment of depth `t` in `[0, 2r]` of a disc of radius `r`.
fn segment_area(r: f64, t: f64) -> f64 {
    let phi = 4.0 * (t / (2.0 * r)).sqrt().min(1.0).asin();
    0.5 * r * r * phi_minus_sin(phi)
}

/// Tilted-bar volume and its depth derivative.
fn tilted(r: f64, w: f64, th: f64, h: f64) -> (f64, f64) {
    let k = (2.0 * r).sqrt() / th;
    let a = w * th;
    if h <= a {
        return (8.0 / 15.0 * k * h.powf(2.5), 4.0 / 3.0 * k * h.powf(1.5));
    }
    // h^2.5 - d^2.5 = (h^5 - d^5)/(h^2.5 + d^2.5), h^5 - d^5 = a (h^4 + h^3 d + ... + d^4).
    let d = h - a;
    let p5 = a * (h.powi(4) + h.powi(3) * d + h * h * d * d + h * d.powi(3) + d.powi(4));
    let p3 = a * (h * h + h * d + d * d);
    (
        8.0 / 15.0 * k * p5 / (h.powf(2.5) + d.powf(2.5)),
        4.0 / 3.0 * k * p3 / (h.powf(1.5) + d.powf(1.5)),
    )
}

/// Area of the tube disc (radius `r`) outside the hole disc (radius `rh >= r`) after wear `h`
/// beyond touching, and the half-chord `c` of the intersection (`dA/dh = 2c`).
fn hole_area(r: f64, rh: f64, h: f64) -> (f64, f64) {
    let cr = rh - r;
    if h == 0.0 {
        return (0.0, if cr == 0.0 { r } else { 0.0 });
    }
    let e = cr + h;
    let h2 = h * (2.0 * r - h) / (2.0 * e);
    let xi = rh - h2;
    let c = (h2 * (2.0 * rh - h2)).max(0.0).sqrt();
    let s = c / r;
    if xi >= e && s <= 0.5 {
        // Both arcs minor: sum of positive terms.
        let ln_q = -(cr / r).ln_1p();
        let (mut g, mut p, mut sum) = (1.0, s * s * s, 0.0);
        for k in 0..200 {
            let term = 2.0 * g / (2 * k + 3) as f64 * p * -(((2 * k + 1) as f64) * ln_q).exp_m1();
            sum += term;
            if term <= 1e-17 * sum {
                break;
            }
            g *= (2 * k + 1) as f64 / (2 * k + 2) as f64;
            p *= s * s;
        }
        return (r * r * sum, c);
    }
    let beta = c.atan2(xi);
    let delta = (2.0 * c * e).atan2(r * r + rh * rh - e * e);
    (r * r * delta + c * e - cr * (2.0 * r + cr) * beta, c)
}

/// A work rate tabulated against clearance, interpolated by the monotone
/// piecewise-cubic Hermite interpolant (PCHIP, Fritsch & Carlson 1980, with
/// the slopes of Fritsch & Butland 1984 as in SciPy's `PchipInterpolator`):
/// on each interval the curve is monotone between its end values, so it
/// never overshoots the data (a non-negative table gives a non-negative
/// work rate) and passes through every point. Two points give the straight
/// line. Outside `[clearance_m[0], clearance_m[n-1]]` it is an error, not
/// an extrapolation.
#[derive(Debug, Clone, PartialEq)]
pub struct Pchip {
    x: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
}

/// A clearance outside the tabulated range of a [`Pchip`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("clearance {clearance_m} m is outside the tabulated range [{min_m}, {max_m}] m (no extrapolation)")]
pub struct OutOfRange {
    /// Clearance asked for (m).
    pub clearance_m: f64,
    /// Smallest tabulated clearance (m).
    pub min_m: f64,
    /// Largest tabulated clearance (m).
    pub max_m: f64,
}

impl Pchip {
    /// Interpolant through `(x[i], y[i])`: at least two points, `x` finite
    /// and strictly increasing, `y` finite.
    pub fn new(x: &[f64], y: &[f64]) -> Result<Pchip, String> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return Err(format!(
                "{n} clearances and {} values: need two or more of each, as many",
                y.len()
            ));
        }
        if let Some(i) = (0..n).find(|&i| !x[i].is_finite() || !y[i].is_finite()) {
            return Err(format!("point {i} ({}, {}) is not finite", x[i], y[i]));
        }
        if let Some(i) = (1..n).find(|&i| x[i] <= x[i - 1]) {
            return Err(format!(
                "clearances not strictly increasing at point {i} ({} after {})",
                x[i],
                x[i - 1]
            ));
        }
        let h: Vec<f64> = (0..n - 1).map(|k| x[k + 1] - x[k]).collect();
        let del: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
        let mut d = vec![0.0; n];
        if n == 2 {
            d = vec![del[0]; 2];
        } else {
            for k in 1..n - 1 {
                if del[k - 1] * del[k] > 0.0 {
                    let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
                    d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
                }
            }
            let end = |h0: f64, h1: f64, m0: f64, m1: f64| {
                let e = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
                if e.signum() != m0.signum() || m0 == 0.0 {
                    0.0
                } else if m0.signum() != m1.signum() && e.abs() > 3.0 * m0.abs() {
                    3.0 * m0
                } else {
                    e
                }
            };
            d[0] = end(h[0], h[1], del[0], del[1]);
            d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
        }
        Ok(Pchip {
            x: x.to_vec(),
            y: y.to_vec(),
            d,
        })
    }

    /// The tabulated range `[x_0, x_{n-1}]` (m).
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// Value at `x` within the range.
    pub fn eval(&self, x: f64) -> Result<f64, OutOfRange> {
        let (lo, hi) = self.range();
        if !(lo..=hi).contains(&x) {
            return Err(OutOfRange {
                clearance_m: x,
                min_m: lo,
                max_m: hi,
            });
        }
        let k = self.x.partition_point(|&xi| xi <= x).clamp(1, self.x.len() - 1) - 1;
        let h = self.x[k + 1] - self.x[k];
        let t = (x - self.x[k]) / h;
        let (t2, t3) = (t * t, t * t * t);
        Ok((2.0 * t3 - 3.0 * t2 + 1.0) * self.y[k]
            + (t3 - 2.0 * t2 + t) * h * self.d[k]
            + (-2.0 * t3 + 3.0 * t2) * self.y[k + 1]
            + (t3 - t2) * h * self.d[k + 1])
    }
}

/// When [`grow`] stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// At this time (s), > 0.
    Time(f64),
    /// When the clearance reaches this value (m), above the initial clearance.
    Clearance(f64),
    /// When the wear depth reaches this value (m), > 0.
    Depth(f64),
}

/// Time-integration scheme of [`grow`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// Explicit Euler, `W` at the start of the step (HWD05); first order.
    #[default]
    Euler,
    /// Heun predictor-corrector, `W` averaged over the Euler predictor; second order where `h(V)` is
    /// smooth. The `h ~ V^(2/3)` start of a fresh flat-bar scar lowers it to about 5/3 (tests).
    Heun,
}

/// Stepping settings of [`grow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stepping {
    /// Time step (s), > 0; the last step ends exactly at the stop (see [`grow`]).
    pub time_step_s: f64,
    /// When to stop.
    pub stop: Stop,
    /// Integration scheme.
    pub scheme: Scheme,
    /// Bound on the number of steps (error when exceeded).
    pub max_steps: usize,
    /// Adaptive stepping: when set (m, > 0), each step is the shorter of
    /// `time_step_s` and the time in which the volume rate at the start of
    /// the step wears this much more depth, `(V(h + b) - V(h)) / (C_w W)`.
    /// An Euler step then deepens the scar by at most `b` (exactly `b` when
    /// the bound is active); a Heun step by about `b`.
    pub max_depth_step_m: Option<f64>,
}

impl Stepping {
    /// Settings with [`MAX_GROW_STEPS`].
    pub fn new(time_step_s: f64, stop: Stop, scheme: Scheme) -> Self {
        let max_steps = MAX_GROW_STEPS;
        Self {
            time_step_s,
            stop,
            scheme,
            max_steps,
            max_depth_step_m: None,
        }
    }
}

/// One point of the clearance history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WearPoint {
    /// Time (s).
    pub t_s: f64,
    /// Clearance `C_0 + h` (m).
    pub clearance_m: f64,
    /// Wear depth `h` (m).
    pub depth_m: f64,
    /// Worn volume (m^3).
    pub volume_m3: f64,
    /// Work rate at this clearance (W).
    pub work_rate_w: f64,
}

/// Errors of [`grow`]; `E` is the error of the caller's work-rate function.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum GrowError<E> {
    /// Invalid geometry or setting.
    #[error(transparent)]
    Wear(#[from] WearError),
    /// The work-rate function failed.
    #[error("work rate at clearance {clearance_m} m: {error}")]
    WorkRate {
        /// Clearance asked for (m).
        clearance_m: f64,
        /// The function's error.
        error: E,
    },
    /// The work-rate function returned a negative or non-finite value.
    #[error("work rate {work_rate_w} W at clearance {clearance_m} m must be finite and >= 0")]
    BadWorkRate {
        /// Clearance asked for (m).
        clearance_m: f64,
        /// Value returned (W).
        work_rate_w: f64,
    },
    /// The volume-rate function of [`grow_by_rate`] returned a negative or non-finite volume rate.
    #[error("volume rate {volume_rate_m3_per_s} m^3/s at clearance {clearance_m} m must be finite and >= 0")]
    BadVolumeRate {
        /// Clearance asked for (m).
        clearance_m: f64,
        /// Value returned (m^3/s).
        volume_rate_m3_per_s: f64,
    },
    /// Zero wear rate before a clearance or depth stop: the clearance would stay constant.
    #[error("zero wear rate at clearance {clearance_m} m (t = {t_s} s): the wear never reaches the stop")]
    NeverReaches {
        /// Time (s).
        t_s: f64,
        /// Clearance (m).
        clearance_m: f64,
    },
    /// The stop needs more than `max_steps` steps.
    #[error("more than {max_steps} steps needed (t = {t_s} s, depth {depth_m} m); increase the time step")]
    TooManySteps {
        /// The bound.
        max_steps: usize,
        /// Time reached (s).
        t_s: f64,
        /// Depth reached (m).
        depth_m: f64,
    },
    /// The tube is worn through (`h > 2R`) before a time stop.
    #[error("the tube is worn through by t = {t_s} s")]
    WornThrough {
        /// End of the step where it happened (s).
        t_s: f64,
    },
}

/// The wear rates at one clearance: what drives the scar and what is
/// reported beside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearRate {
    /// Volume removed per second (m^3/s): `C_w W_N`, or `K_i W_impact +
    /// K_s W_sliding` with separate impact and sliding coefficients.
    pub volume_rate_m3_per_s: f64,
    /// The normal work rate W_N (W), reported in [`WearPoint::work_rate_w`].
    pub work_rate_w: f64,
}

fn rate<E>(f: &mut impl FnMut(f64) -> Result<WearRate, E>, clearance_m: f64) -> Result<WearRate, GrowError<E>> {
    let r = f(clearance_m).map_err(|error| GrowError::WorkRate { clearance_m, error })?;
    let ok = |x: f64| x.is_finite() && x >= 0.0;
    if !ok(r.work_rate_w) {
        return Err(GrowError::BadWorkRate {
            clearance_m,
            work_rate_w: r.work_rate_w,
        });
    }
    if !ok(r.volume_rate_m3_per_s) {
        return Err(GrowError::BadVolumeRate {
            clearance_m,
            volume_rate_m3_per_s: r.volume_rate_m3_per_s,
        });
    }
    Ok(r)
}

fn point(t_s: f64, c0: f64, depth_m: f64, volume_m3: f64, work_rate_w: f64) -> WearPoint {
    let clearance_m = c0 + depth_m;
    WearPoint {
        t_s,
        clearance_m,
        depth_m,
        volume_m3,
        work_rate_w,
    }
}

/// Grows the clearance from `initial_clearance_m` (HWD05 Eqs. 31-33): each step
/// `V += C_w W(C) dt` ([`Scheme`]), `h = geometry.depth_m(V)`, `C = C_0 + h`, with the work rate
/// `W(C)` (W, finite, >= 0) given by `work_rate`. Returns the points from `t = 0` to the stop,
/// which is met exactly: a time stop shortens the last step (a remainder below 1e-9 dt is
/// absorbed in it); a clearance or depth stop interpolates the last step linearly in volume
/// (exact on the Euler polygon). The Heun predictor volume is capped at the worn-through volume.
/// For a drilled hole `C_0` is normally `hole_radius - tube_radius`; the two are not tied here.
pub fn grow<E, F>(
    geometry: &ScarGeometry,
    wear_coefficient_per_pa: f64,
    initial_clearance_m: f64,
    mut work_rate: F,
    stepping: &Stepping,
) -> Result<Vec<WearPoint>, GrowError<E>>
where
    F: FnMut(f64) -> Result<f64, E>,
{
    let cw = check("wear coefficient", wear_coefficient_per_pa, false)?;
    grow_by_rate(
        geometry,
        initial_clearance_m,
        |c| {
            work_rate(c).map(|w| WearRate {
                volume_rate_m3_per_s: cw * w,
                work_rate_w: w,
            })
        },
        stepping,
    )
}

/// [`grow`] with the volume rate given by the caller beside the work rate
/// ([`WearRate`]): `V += q(C) dt`, e.g. `q = K_i W_impact(C) + K_s
/// W_sliding(C)` with separate impact and sliding wear coefficients. The
/// stepping, the stops and the adaptive step are those of [`grow`], with
/// `q` in place of `C_w W`.
pub fn grow_by_rate<E, F>(
    geometry: &ScarGeometry,
    initial_clearance_m: f64,
    mut wear_rate: F,
    stepping: &Stepping,
) -> Result<Vec<WearPoint>, GrowError<E>>
where
    F: FnMut(f64) -> Result<WearRate, E>,
{
    geometry.validate()?;
    let c0 = check("initial clearance", initial_clearance_m, false)?;
    let dt = check("time step", stepping.time_step_s, true)?;
    let (max_depth_m, v_max, max_steps) = (geometry.max_depth_m(), geometry.max_volume_m3()?, stepping.max_steps);
    let target = |depth_m: f64| match depth_m > 0.0 && depth_m <= max_depth_m {
        true => Ok((depth_m, geometry.volume_m3(depth_m)?)),
        false => Err(WearError::DepthOutOfRange { depth_m, max_depth_m }),
    };
    let (end_time, target) = match stepping.stop {
        Stop::Time(t) => (Some(check("stop time", t, true)?), None),
        Stop::Clearance(c) => (None, Some(target(c - c0)?)),
        Stop::Depth(h) => (None, Some(target(h)?)),
    };
    let adaptive = match stepping.max_depth_step_m {
        Some(b) => Some(check("depth step bound", b, true)?),
        None => None,
    };
    let time_steps = end_time.filter(|_| adaptive.is_none()).map(|t| {
        let q = t / dt;
        let n = if (q - q.round()).abs() <= 1e-9 * q {
            q.round()
        } else {
            q.ceil()
        };
        n.max(1.0)
    });
    if time_steps.is_some_and(|n| n > max_steps as f64) {
        return Err(GrowError::TooManySteps {
            max_steps,
            t_s: 0.0,
            depth_m: 0.0,
        });
    }
    let (mut t, mut v, mut h, mut r) = (0.0, 0.0, 0.0, rate(&mut wear_rate, c0)?);
    let mut points = vec![point(t, c0, h, v, r.work_rate_w)];
    for n in 1..=max_steps {
        let (t_next, last) = match adaptive {
            None => {
                let last = time_steps.is_some_and(|m| n as f64 >= m);
                (end_time.filter(|_| last).unwrap_or(n as f64 * dt), last)
            }
            Some(b) => {
                let mut step = dt;
                let q = r.volume_rate_m3_per_s;
                if q > 0.0 {
                    let v_b = if h + b < max_depth_m {
                        geometry.volume_m3(h + b)?
                    } else {
                        v_max
                    };
                    step = step.min((v_b - v) / q);
                }
                match end_time {
                    Some(te) if t + step >= te - 1e-9 * step => (te, true),
                    _ => (t + step, false),
                }
            }
        };
        let step = t_next - t;
        let q = r.volume_rate_m3_per_s;
        if target.is_some() && q == 0.0 {
            return Err(GrowError::NeverReaches {
                t_s: t,
                clearance_m: c0 + h,
            });
        }
        let predictor = v + q * step;
        let v_next = match stepping.scheme {
            Scheme::Euler => predictor,
            Scheme::Heun => {
                let qp = rate(&mut wear_rate, c0 + geometry.depth_m(predictor.min(v_max))?)?.volume_rate_m3_per_s;
                v + 0.5 * step * (q + qp)
            }
        };
        if let Some((h_end, v_end)) = target.filter(|&(_, v_end)| v_next >= v_end) {
            let t_end = t + step * (v_end - v) / (v_next - v);
            let w_end = rate(&mut wear_rate, c0 + h_end)?.work_rate_w;
            points.push(point(t_end, c0, h_end, v_end, w_end));
            return Ok(points);
        }
        // (reaching the worn-through volume is wearing through: the adaptive
        // step that the depth bound takes to it ends on it, and a Heun step
        // there ends just short of it, whose next steps close the gap
        // geometrically; without the round-off margin they would go on
        // with zero-length steps up to the step cap)
        if v_next >= v_max * (1.0 - 1e-12) {
            return Err(GrowError::WornThrough { t_s: t_next });
        }
        (t, v, h) = (t_next, v_next, geometry.depth_m(v_next)?);
        r = rate(&mut wear_rate, c0 + h)?;
        points.push(point(t, c0, h, v, r.work_rate_w));
        if last {
            return Ok(points);
        }
    }
    Err(GrowError::TooManySteps {
        max_steps,
        t_s: t,
        depth_m: h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 7.94e-3;
    const CW: f64 = CONNORS_WEAR_COEFFICIENT_PER_PA;
    const YEAR: f64 = 3.156e7;

    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let dx = (b - a) / n as f64;
        let weight = |i: usize| if i % 2 == 1 { 4.0 } else { 2.0 };
        let inner: f64 = (1..n).map(|i| f(a + i as f64 * dx) * weight(i)).sum();
        (f(a) + f(b) + inner) * dx / 3.0
    }
    /// 25 log-spaced depths from 1e-7 to 4e-4 m.
    fn depths() -> impl Iterator<Item = f64> {
        (0..=24).map(|i| 1e-7 * 4000f64.powf(i as f64 / 24.0))
    }
    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }
    /// Name of the error variant, "Ok" for a success.
    fn kind<T, E: std::fmt::Debug>(r: Result<T, E>) -> String {
        r.err().map_or("Ok".into(), |e| {
            format!("{e:?}").split([' ', '(', '{']).next().unwrap().into()
        })
    }
    fn flat(w: f64) -> ScarGeometry {
        ScarGeometry::FlatBar {
            tube_radius_m: R,
            width_m: w,
        }
    }
    fn hole(cr: f64, w: f64) -> ScarGeometry {
        ScarGeometry::DrilledHole {
            tube_radius_m: R,
            hole_radius_m: R + cr,
            width_m: w,
        }
    }
    fn tilted(w: f64, th: f64) -> ScarGeometry {
        ScarGeometry::TiltedFlatBar {
            tube_radius_m: R,
            width_m: w,
            tilt_rad: th,
        }
    }
    /// Tube area beyond the line at depth h: the chord `h - R (1 - cos psi)` integrated over
    /// `y = R sin psi` up to the edge of the scar.
    fn flat_area_quadrature(h: f64) -> f64 {
        let psi_c = ((h * (2.0 * R - h)).sqrt() / R).asin();
        let chord = |p: f64| (h - 2.0 * R * (0.5 * p).sin().powi(2)) * R * p.cos();
        2.0 * simpson(chord, 0.0, psi_c, 2000)
    }
    /// Tube area (centre at `e = cr + h`) outside the hole disc (centre 0): at each `y = R sin psi`
    /// the length of the tube chord `[e - a, e + a]` beyond the hole chord `[-b, b]`, split at the
    /// intersection height.
    fn hole_area_quadrature(cr: f64, h: f64) -> f64 {
        let (rh, e, rh2_r2) = (R + cr, cr + h, cr * (2.0 * R + cr));
        let xi = (e * e + rh2_r2) / (2.0 * e);
        let psi_c = ((rh * rh - xi * xi).max(0.0).sqrt() / R).min(1.0).asin();
        let len = |p: f64| {
            let (a, b) = (R * p.cos(), (rh * rh - (R * p.sin()).powi(2)).sqrt());
            let beyond = (e - rh2_r2 / (a + b)).max(0.0);
            R * p.cos() * if e - a >= b { 2.0 * a } else { beyond }
        };
        2.0 * (simpson(len, 0.0, psi_c, 4000) + simpson(len, psi_c, PI / 2.0, 4000))
    }

    #[test]
    fn flat_volume_matches_quadrature_and_small_depth_limit() {
        let mut worst = 0.0f64;
        for w in [0.010, 0.025] {
            for h in depths() {
                worst = worst.max(rel(flat(w).volume_m3(h).unwrap(), w * flat_area_quadrature(h)));
            }
        }
        eprintln!("flat bar vs quadrature: max rel err {worst:.2e}");
        assert!(worst <= 1e-9);
        for h in [1e-6, 1e-5, 1e-4, 4e-4] {
            let d = 1.0 - flat(0.02).volume_m3(h).unwrap() / flat_bar_small_depth_volume_m3(R, 0.02, h).unwrap();
            let x = h / R;
            eprintln!(
                "flat small-depth h/R {x:.1e}: 1 - V/V_small = {d:.3e} = {:.4} h/R",
                d / x
            );
            assert!(d > 0.01 * x && d < x);
            assert!((d - 0.15 * x).abs() < 0.1 * x * x);
        }
    }

    #[test]
    fn tilted_volume_matches_quadrature_and_limits() {
        let (w, th) = (0.02, 1e-3);
        let g = tilted(w, th);
        // The small-depth section (area of the parabolic chord d - y^2/(2R), by Simpson over y)
        // integrated over the bar width in s = sqrt(d), where the integrand is smooth.
        let section = |d: f64| {
            let y = (2.0 * R * d).sqrt();
            simpson(|y: f64| d - y * y / (2.0 * R), -y, y, 8)
        };
        let (mut worst, mut worst_exact) = (0.0f64, 0.0f64);
        for h in depths() {
            let s_end = (h - w * th).max(0.0).sqrt();
            let over_width = |area: &dyn Fn(f64) -> f64| simpson(|s| area(s * s) * 2.0 * s / th, s_end, h.sqrt(), 2000);
            let v = g.volume_m3(h).unwrap();
            worst = worst.max(rel(v, over_width(&section)));
            // Exact circular sections: the small-depth volume exceeds them by ~ 3h/(20R) at most.
            let excess = v / over_width(&|d| segment_area(R, d)) - 1.0;
            worst_exact = worst_exact.max(excess / (h / R));
            assert!(excess > 0.0 && excess < 0.16 * h / R);
        }
        eprintln!("tilted vs quadrature: max rel err {worst:.2e}; (V/V_exact - 1)/(h/R) <= {worst_exact:.3}");
        assert!(worst <= 1e-8);
        // Continuity of V and dV/dh at h = w theta.
        let a = w * th;
        let (below, above) = (a * (1.0 - 1e-12), a * (1.0 + 1e-12));
        assert!(rel(g.volume_m3(above).unwrap(), g.volume_m3(below).unwrap()) < 1e-11);
        let (d_below, d_above) = (
            g.volume_per_depth_m2(below).unwrap(),
            g.volume_per_depth_m2(above).unwrap(),
        );
        assert!(rel(d_above, d_below) < 1e-11);
        // Deep scar: the untilted small-depth volume at the mean depth m = h - a/2, excess (a/m)^2/32.
        for m in [10.0 * a, 20.0 * a] {
            let excess = g.volume_m3(m + 0.5 * a).unwrap() / flat_bar_small_depth_volume_m3(R, w, m).unwrap() - 1.0;
            let expected = (a / m).powi(2) / 32.0;
            eprintln!("tilted at mean depth {m:.1e}: excess {excess:.4e}, (a/m)^2/32 = {expected:.4e}");
            assert!(rel(excess, expected) < 0.02);
        }
    }

    #[test]
    fn hole_volume_matches_quadrature_and_limits() {
        let mut worst = 0.0f64;
        for cr in [0.0, 1e-6, 1e-4, 2.5e-4, 1e-3] {
            let g = hole(cr, 0.02);
            let mut previous = 0.0;
            for h in depths().chain([1e-3, 4e-3, 8e-3, 1.2e-2]) {
                let v = g.volume_m3(h).unwrap();
                worst = worst.max(rel(v, 0.02 * hole_area_quadrature(cr, h)));
                assert!(v > previous);
                previous = v;
            }
            assert!(rel(g.max_volume_m3().unwrap(), 0.02 * PI * R * R) < 1e-15);
        }
        eprintln!("drilled hole vs quadrature: max rel err {worst:.2e}");
        assert!(worst <= 1e-9);
        // Zero clearance: two equal circles, 2 R^2 asin(h/2R) + h sqrt(R^2 - h^2/4) ~ 2 R h.
        for h in depths() {
            let closed = 2.0 * R * R * (h / (2.0 * R)).asin() + h * (R * R - h * h / 4.0).sqrt();
            assert!(rel(hole(0.0, 1.0).volume_m3(h).unwrap(), closed) < 1e-14);
        }
        // A very large hole approaches the flat bar, from above.
        for h in depths() {
            let d = hole(1e4 * R, 1.0).volume_m3(h).unwrap() / segment_area(R, h) - 1.0;
            assert!(d > 0.0 && d < 2e-4, "h {h}: {d}");
        }
    }

    #[test]
    fn depth_inverts_volume() {
        let geometries = [
            flat(0.01),
            flat(0.025),
            tilted(0.02, 1e-3),
            tilted(0.02, 1e-5),
            hole(0.0, 0.02),
            hole(1e-6, 0.02),
            hole(2.5e-4, 0.02),
        ];
        for g in geometries {
            let mut worst = 0.0f64;
            for h in depths().chain([1e-3, 4e-3]) {
                worst = worst.max(rel(g.depth_m(g.volume_m3(h).unwrap()).unwrap(), h));
            }
            eprintln!("{g:?}: max rel err of h(V(h)) {worst:.2e}");
            assert!(worst <= 1e-12);
        }
    }

    #[test]
    fn constant_work_rate_gives_closed_form() {
        let (g, w0, c0) = (flat(0.02), 1e-6, 2.5e-4);
        for scheme in [Scheme::Euler, Scheme::Heun] {
            let stepping = Stepping::new(0.37 * YEAR, Stop::Time(10.0 * YEAR), scheme);
            let points = grow(&g, CW, c0, |_| Ok::<_, ()>(w0), &stepping).unwrap();
            assert_eq!(points.last().unwrap().t_s, 10.0 * YEAR);
            let mut worst = 0.0f64;
            for p in &points[1..] {
                let v = CW * w0 * p.t_s;
                worst = worst
                    .max(rel(p.volume_m3, v))
                    .max(rel(p.depth_m, g.depth_m(v).unwrap()));
                assert!(rel(p.clearance_m - c0, p.depth_m) < 1e-9);
            }
            eprintln!(
                "{scheme:?}, constant W: max rel err {worst:.2e} over {} points",
                points.len()
            );
            assert!(worst <= 1e-12);
        }
        // Clearance and depth stops are met exactly, at the closed-form time.
        for (stop, c, h) in [
            (Stop::Clearance(c0 + 1e-6), c0 + 1e-6, c0 + 1e-6 - c0),
            (Stop::Depth(1e-6), c0 + 1e-6, 1e-6),
        ] {
            let points = grow(
                &g,
                CW,
                c0,
                |_| Ok::<_, ()>(w0),
                &Stepping::new(0.37 * YEAR, stop, Scheme::Euler),
            );
            let last = *points.unwrap().last().unwrap();
            assert_eq!((last.clearance_m, last.depth_m), (c, h));
            assert!(rel(last.t_s, g.volume_m3(h).unwrap() / (CW * w0)) < 1e-12);
        }
    }

    /// Relative error of the depth at the stop time with `W = W0 (C0/C)^p` (W0 = 1e-6 W, 40 years),
    /// for dt = T/n, against dt = T/2^14.
    fn step_errors(g: &ScarGeometry, c0: f64, p: i32, scheme: Scheme, ns: &[usize]) -> Vec<f64> {
        let run = |n: usize| {
            let stepping = Stepping::new(40.0 * YEAR / n as f64, Stop::Time(40.0 * YEAR), scheme);
            let points = grow(g, CW, c0, |c| Ok::<_, ()>(1e-6 * (c0 / c).powi(p)), &stepping).unwrap();
            points.last().unwrap().depth_m
        };
        let reference = run(1 << 14);
        ns.iter().map(|&n| (run(n) - reference).abs() / reference).collect()
    }

    #[test]
    fn time_step_convergence() {
        // The depth reaches about 0.3 C0 (flat bar, C0 = 20 um) and 0.5 C0 (tight hole, C0 = 0.2 um).
        // h(V) is smooth at V = 0 only for the zero-clearance hole (V ~ 2 R w h); there, with h ~ V
        // and p = 1, Heun's leading error term f f'^2/6 - f^2 f''/12 vanishes (third order), so
        // p = 2 shows its generic second order. The flat bar's h ~ V^(2/3) lowers Heun to 5/3.
        for (g, c0, p, scheme, order) in [
            (flat(0.02), 2e-5, 1, Scheme::Euler, 1.0),
            (hole(0.0, 0.02), 2e-7, 1, Scheme::Euler, 1.0),
            (hole(0.0, 0.02), 2e-7, 2, Scheme::Heun, 2.0),
            (flat(0.02), 2e-5, 1, Scheme::Heun, 5.0 / 3.0),
        ] {
            let e = step_errors(&g, c0, p, scheme, &[64, 128, 256]);
            let ratios = [e[0] / e[1], e[1] / e[2]];
            eprintln!("{scheme:?} p = {p} {g:?}: errors {e:?}, ratios {ratios:?}");
            assert!(ratios.iter().all(|&q| rel(q, 2f64.powf(order)) < 0.08), "{ratios:?}");
        }
    }

    #[test]
    fn adaptive_step_bounds_the_depth_per_step_and_converges() {
        // W = W0 (C0/C): the scar deepens by at most the bound per Euler
        // step, the step grows as the scar widens, and the depth at the stop
        // converges at first order in the bound to the fine fixed-step one
        let (g, c0) = (flat(0.02), 2e-5);
        let w = |c: f64| Ok::<_, ()>(1e-6 * c0 / c);
        let reference = {
            let s = Stepping::new(40.0 * YEAR / 16384.0, Stop::Time(40.0 * YEAR), Scheme::Euler);
            grow(&g, CW, c0, w, &s).unwrap().last().unwrap().depth_m
        };
        let mut errors = Vec::new();
        // the cap of the step (40 years) never binds: the bound sets every
        // step but the last
        for b in [2e-7, 1e-7, 5e-8] {
            let s = Stepping {
                max_depth_step_m: Some(b),
                ..Stepping::new(40.0 * YEAR, Stop::Time(40.0 * YEAR), Scheme::Euler)
            };
            let points = grow(&g, CW, c0, w, &s).unwrap();
            assert_eq!(points.last().unwrap().t_s, 40.0 * YEAR);
            let mut steps = Vec::new();
            for p in points.windows(2) {
                assert!(p[1].depth_m - p[0].depth_m <= b * (1.0 + 1e-9), "{p:?}");
                steps.push(p[1].t_s - p[0].t_s);
            }
            // the bound is active from the start (the first step is the
            // closed-form time to wear b) and the steps lengthen
            assert!(rel(steps[0], g.volume_m3(b).unwrap() / (CW * 1e-6)) < 1e-12);
            assert!(steps[steps.len() - 2] > steps[0]);
            let e = (points.last().unwrap().depth_m - reference).abs() / reference;
            eprintln!("adaptive b = {b:e} m: {} steps, depth error {e:.3e}", points.len() - 1);
            errors.push(e);
        }
        assert!(errors.windows(2).all(|e| rel(e[0] / e[1], 2.0) < 0.15), "{errors:?}");
    }

    #[test]
    fn pchip_interpolates_monotonically_and_refuses_to_extrapolate() {
        // through the points, monotone between them, exact for a line
        let x = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4];
        let y = [4e-6, 3e-6, 2.9e-6, 1e-6, 0.0];
        let p = Pchip::new(&x, &y).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert_eq!(p.eval(*a).unwrap(), *b);
        }
        let mut previous = f64::INFINITY;
        for i in 0..=1000 {
            let c = 1e-5 + (2e-4 - 1e-5) * i as f64 / 1000.0;
            let v = p.eval(c.min(2e-4)).unwrap();
            assert!(v <= previous && v >= 0.0, "{c}: {v}");
            previous = v;
        }
        let line = Pchip::new(&[0.0, 1.0, 3.0], &[1.0, 3.0, 7.0]).unwrap();
        assert!((line.eval(2.2).unwrap() - 5.4).abs() < 1e-14);
        // a local extremum stays flat (no overshoot above the data)
        let bump = Pchip::new(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0]).unwrap();
        assert!((0..=200).all(|i| bump.eval(i as f64 / 100.0).unwrap() <= 1.0));
        let out = p.eval(2.5e-4).unwrap_err();
        assert_eq!((out.min_m, out.max_m), (1e-5, 2e-4));
        assert!(p.eval(9e-6).is_err());
        assert!(Pchip::new(&[1.0], &[1.0]).is_err());
        assert!(Pchip::new(&[1.0, 1.0], &[1.0, 2.0]).is_err());
        assert!(Pchip::new(&[1.0, 2.0], &[1.0, f64::NAN]).is_err());
    }

    #[test]
    fn bad_inputs_give_errors() {
        let g = flat(0.02);
        assert_eq!(kind(g.volume_m3(-1e-9)), "DepthOutOfRange");
        assert_eq!(kind(g.volume_m3(2.0 * R * (1.0 + 1e-12))), "DepthOutOfRange");
        assert_eq!(kind(g.volume_m3(f64::NAN)), "DepthOutOfRange");
        assert_eq!(kind(g.depth_m(-1e-20)), "VolumeOutOfRange");
        assert_eq!(kind(g.depth_m(1.0)), "VolumeOutOfRange");
        let no_tube = ScarGeometry::FlatBar {
            tube_radius_m: 0.0,
            width_m: 0.02,
        };
        assert_eq!(kind(no_tube.volume_m3(0.0)), "InvalidParameter");
        assert_eq!(kind(flat(-1.0).volume_m3(0.0)), "InvalidParameter");
        assert_eq!(kind(tilted(0.02, 0.0).volume_m3(1e-6)), "InvalidParameter");
        assert_eq!(kind(tilted(0.02, 2.0).volume_m3(1e-6)), "InvalidParameter");
        assert_eq!(kind(hole(-1e-6, 0.02).validate()), "HoleSmallerThanTube");
        assert_eq!(kind(hole(1e-4, 0.0).depth_m(0.0)), "InvalidParameter");
        assert_eq!(kind(volume_rate_m3_per_s(-1e-15, 1e-6)), "InvalidParameter");
        assert_eq!(kind(volume_rate_m3_per_s(CW, f64::NAN)), "InvalidParameter");
        assert_eq!(kind(flat_bar_small_depth_volume_m3(R, 0.02, -1.0)), "InvalidParameter");
        assert_eq!(volume_rate_m3_per_s(CW, 1e-6), Ok(4e-20));

        let euler = |dt: f64, stop: Stop| Stepping::new(dt, stop, Scheme::Euler);
        let run = |w: f64, stop: Stop, dt: f64| kind(grow(&g, CW, 2.5e-4, |_| Ok::<_, ()>(w), &euler(dt, stop)));
        assert_eq!(run(-1e-6, Stop::Time(1e7), 1e6), "BadWorkRate");
        assert_eq!(run(f64::INFINITY, Stop::Time(1e7), 1e6), "BadWorkRate");
        assert_eq!(run(0.0, Stop::Clearance(3e-4), 1e6), "NeverReaches");
        assert_eq!(run(0.0, Stop::Depth(1e-6), 1e6), "NeverReaches");
        assert_eq!(run(0.0, Stop::Time(1e7), 1e6), "Ok");
        assert_eq!(run(1e-6, Stop::Time(1e7), 1.0), "TooManySteps");
        assert_eq!(run(1e-6, Stop::Time(1e7), 0.0), "Wear");
        assert_eq!(run(1e-6, Stop::Clearance(2e-4), 1e6), "Wear");
        assert_eq!(run(1e-6, Stop::Depth(3.0 * R), 1e6), "Wear");
        assert_eq!(run(1e-6, Stop::Time(-1.0), 1e6), "Wear");
        assert_eq!(run(1.0, Stop::Time(1e30), 1e25), "WornThrough");
        let failing = grow(
            &g,
            CW,
            2.5e-4,
            |_| Err::<f64, _>("no data"),
            &euler(1e6, Stop::Time(1e7)),
        );
        assert!(matches!(failing, Err(GrowError::WorkRate { error: "no data", .. })));
        let failing: Box<dyn std::error::Error> = Box::new(failing.unwrap_err());
        assert_eq!(failing.to_string(), "work rate at clearance 0.00025 m: no data");
        let few = Stepping {
            max_steps: 10,
            ..Stepping::new(1e6, Stop::Depth(1e-6), Scheme::Heun)
        };
        let slow = grow(&g, CW, 2.5e-4, |_| Ok::<_, ()>(1e-6), &few);
        assert!(matches!(slow, Err(GrowError::TooManySteps { max_steps: 10, .. })));
    }

    #[test]
    fn a_given_volume_rate_drives_the_scar_and_the_work_rate_is_reported() {
        // q = K_i W_i + K_s W_s = 20e-15 x 1e-6 + 50e-15 x 3e-6 = 1.7e-19
        // m^3/s with W_N = 4e-6 W: after t, V = q t and h = h(V), at each
        // of 100 steps of 1e6 s, with Euler and Heun alike (q constant);
        // a clearance stop interpolates to the exact depth
        let g = flat(0.02);
        let q = 20e-15 * 1e-6 + 50e-15 * 3e-6;
        let rate = |_: f64| {
            Ok::<_, ()>(WearRate {
                volume_rate_m3_per_s: q,
                work_rate_w: 4e-6,
            })
        };
        for scheme in [Scheme::Euler, Scheme::Heun] {
            let points = grow_by_rate(&g, 2.5e-4, rate, &Stepping::new(1e6, Stop::Time(1e8), scheme)).unwrap();
            assert_eq!(points.len(), 101);
            for p in &points[1..] {
                assert!(rel(p.volume_m3, q * p.t_s) < 1e-12, "{p:?}");
                assert!(rel(p.depth_m, g.depth_m(q * p.t_s).unwrap()) < 1e-12, "{p:?}");
                assert_eq!(p.work_rate_w, 4e-6);
            }
        }
        let h = 1e-6;
        let points = grow_by_rate(&g, 2.5e-4, rate, &Stepping::new(1e6, Stop::Depth(h), Scheme::Euler)).unwrap();
        let last = points.last().unwrap();
        assert_eq!(last.depth_m, h);
        assert!(rel(last.t_s, g.volume_m3(h).unwrap() / q) < 1e-12, "{last:?}");
        // a negative volume rate is an error naming it, not a shrinking scar
        let bad = grow_by_rate(
            &g,
            2.5e-4,
            |_| {
                Ok::<_, ()>(WearRate {
                    volume_rate_m3_per_s: -q,
                    work_rate_w: 4e-6,
                })
            },
            &Stepping::new(1e6, Stop::Time(1e8), Scheme::Euler),
        );
        assert_eq!(kind(bad), "BadVolumeRate");
    }
}
