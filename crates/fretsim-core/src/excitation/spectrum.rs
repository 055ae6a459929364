//! The turbulence spectra ([`Spectrum::psd`], [`Spectrum::variance`]): the
//! normalised forms scaled by the flow, the dimensional ones, and the
//! quadrature of the smooth spectrum's variance (module docs of
//! [`super`]).

use std::f64::consts::PI;

use super::{CompensatedSum, ExcitationError};
use crate::case::{FlowConditions, Spectrum};

/// Relative tolerance of the adaptive quadrature of [`Spectrum::variance`].
const QUAD_REL_TOL: f64 = 1e-13;

/// Dynamic-pressure force scale q = 0.5 rho U^2 D (N/m).
fn force_scale(flow: &FlowConditions) -> f64 {
    0.5 * flow.density_kg_per_m3 * flow.velocity_m_per_s * flow.velocity_m_per_s * flow.diameter_m
}

/// Integral of `c s^-beta` over `[a, b]`, `0 < a <= b` (b may be infinite),
/// without cancellation near `beta = 1`.
fn power_integral(c: f64, beta: f64, a: f64, b: f64) -> f64 {
    if b <= a || c == 0.0 {
        return 0.0;
    }
    let gamma = 1.0 - beta;
    if b.is_infinite() {
        return if gamma < 0.0 {
            c * a.powf(gamma) / -gamma
        } else {
            f64::INFINITY
        };
    }
    let l = (b / a).ln();
    if gamma == 0.0 {
        c * l
    } else {
        c * a.powf(gamma) * (gamma * l).exp_m1() / gamma
    }
}

/// Integral of `u^a` over `[1, r]`, `r >= 1`.
fn unit_power_integral(a: f64, r: f64) -> f64 {
    let g = a + 1.0;
    let l = r.ln();
    if g == 0.0 {
        l
    } else {
        (g * l).exp_m1() / g
    }
}

/// Simpson rule on `[a, b]` with `2 m` intervals.
fn composite_simpson<G: Fn(f64) -> f64>(g: &G, a: f64, b: f64, m: usize) -> f64 {
    let n = 2 * m;
    let h = (b - a) / n as f64;
    let mut s = g(a) + g(b);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += w * g(a + i as f64 * h);
    }
    s * h / 3.0
}

#[allow(clippy::too_many_arguments)]
fn simpson_recursive<G: Fn(f64) -> f64>(
    g: &G,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let lm = 0.5 * (a + m);
    let rm = 0.5 * (m + b);
    if !(a < lm && lm < m && m < rm && rm < b) {
        return whole;
    }
    let flm = g(lm);
    let frm = g(rm);
    let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    let delta = left + right - whole;
    if depth == 0 || delta.abs() <= 15.0 * tol || !delta.is_finite() {
        return left + right + delta / 15.0;
    }
    simpson_recursive(g, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1)
        + simpson_recursive(g, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1)
}

/// Adaptive Simpson quadrature of a bounded `g` over consecutive panels
/// `[edges[i], edges[i+1]]`, to a relative tolerance of the total.
pub(super) fn integrate_panels<G: Fn(f64) -> f64>(g: &G, edges: &[f64], rel_tol: f64) -> f64 {
    if edges.len() < 2 {
        return 0.0;
    }
    let n_panels = edges.len() - 1;
    let rough: f64 = edges
        .windows(2)
        .map(|w| composite_simpson(g, w[0], w[1], 8).abs())
        .sum();
    if !rough.is_finite() {
        return rough;
    }
    let tol = (rel_tol * rough).max(f64::MIN_POSITIVE) / n_panels as f64;
    let mut total = CompensatedSum::default();
    for w in edges.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let fa = g(a);
        let fb = g(b);
        let fm = g(0.5 * (a + b));
        let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        total.add(simpson_recursive(g, a, b, fa, fm, fb, whole, tol, 48));
    }
    total.value()
}

/// Panel edges 0, 2^-30, 2^-29, ..., (powers of two below x), x.
fn dyadic_edges(x: f64) -> Vec<f64> {
    let mut edges = vec![0.0];
    let mut e = 2f64.powi(-30);
    while e < x {
        edges.push(e);
        e *= 2.0;
    }
    edges.push(x);
    edges
}

/// `integral_0^x dt / (1 + t^beta)`.
fn smooth_reduced_integral(beta: f64, x: f64) -> f64 {
    if x.is_nan() || beta.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if x.is_infinite() {
        return if beta > 1.0 {
            (PI / beta) / (PI / beta).sin()
        } else {
            f64::INFINITY
        };
    }
    let g = |t: f64| 1.0 / (1.0 + t.powf(beta));
    integrate_panels(&g, &dyadic_edges(x), QUAD_REL_TOL)
}

impl Spectrum {
    /// One-sided force-per-unit-length PSD S_F(f) ((N/m)^2/Hz) at `f_hz`
    /// (Hz); 0 for `f_hz <= 0` (and for NaN). The normalised spectra use
    /// `flow`; FlatBand and Tabulated ignore it.
    pub fn psd(&self, f_hz: f64, flow: &FlowConditions) -> f64 {
        if f_hz.is_nan() || f_hz <= 0.0 {
            return 0.0;
        }
        match self {
            Spectrum::Smooth {
                phi0,
                reduced_cutoff,
                beta,
            } => {
                let q = force_scale(flow);
                let t_ref = flow.diameter_m / flow.velocity_m_per_s;
                let fr = f_hz * t_ref;
                q * q * t_ref * phi0 / (1.0 + (fr / reduced_cutoff).powf(*beta))
            }
            Spectrum::PiecewisePower {
                reduced_cutoff,
                phi01,
                beta1,
                phi02,
                beta2,
            } => {
                let q = force_scale(flow);
                let t_ref = flow.diameter_m / flow.velocity_m_per_s;
                let fr = f_hz * t_ref;
                let phi = if fr <= *reduced_cutoff {
                    phi01 * fr.powf(-beta1)
                } else {
                    phi02 * fr.powf(-beta2)
                };
                q * q * t_ref * phi
            }
            Spectrum::FlatBand {
                f_min_hz,
                f_max_hz,
                psd_n2_per_m2_per_hz,
            } => {
                if f_hz >= *f_min_hz && f_hz <= *f_max_hz {
                    *psd_n2_per_m2_per_hz
                } else {
                    0.0
                }
            }
            Spectrum::Tabulated {
                frequency_hz,
                psd_n2_per_m2_per_hz,
            } => tabulated_psd(frequency_hz, psd_n2_per_m2_per_hz, f_hz),
        }
    }

    /// Variance of the force per unit length ((N/m)^2) carried between 0 and
    /// `f_max_hz` (Hz): the integral of [`Spectrum::psd`] over `[0, f_max]`.
    /// The r.m.s. turbulence force is `sqrt(variance)`.
    ///
    /// Analytic for FlatBand, PiecewisePower and Tabulated; adaptive
    /// quadrature (relative accuracy ~1e-12) for Smooth. `f_max_hz` may be
    /// infinite; a divergent integral (PiecewisePower with `beta1 >= 1`, or
    /// Smooth with `beta <= 1` to infinity) gives `+inf`. 0 for
    /// `f_max_hz <= 0`.
    pub fn variance(&self, flow: &FlowConditions, f_max_hz: f64) -> f64 {
        if f_max_hz.is_nan() {
            return f64::NAN;
        }
        if f_max_hz <= 0.0 {
            return 0.0;
        }
        match self {
            Spectrum::Smooth {
                phi0,
                reduced_cutoff,
                beta,
            } => {
                let q = force_scale(flow);
                let x = f_max_hz * flow.diameter_m / flow.velocity_m_per_s / reduced_cutoff;
                q * q * phi0 * reduced_cutoff * smooth_reduced_integral(*beta, x)
            }
            Spectrum::PiecewisePower {
                reduced_cutoff,
                phi01,
                beta1,
                phi02,
                beta2,
            } => {
                let q = force_scale(flow);
                let xr = f_max_hz * flow.diameter_m / flow.velocity_m_per_s;
                let a = xr.min(*reduced_cutoff);
                let low = if a <= 0.0 || *phi01 == 0.0 {
                    0.0
                } else if *beta1 < 1.0 {
                    phi01 * a.powf(1.0 - beta1) / (1.0 - beta1)
                } else {
                    f64::INFINITY
                };
                let high = power_integral(*phi02, *beta2, *reduced_cutoff, xr);
                q * q * (low + high)
            }
            Spectrum::FlatBand {
                f_min_hz,
                f_max_hz: band_max,
                psd_n2_per_m2_per_hz,
            } => {
                let lo = f_min_hz.max(0.0);
                let hi = band_max.min(f_max_hz);
                if hi > lo {
                    psd_n2_per_m2_per_hz * (hi - lo)
                } else {
                    0.0
                }
            }
            Spectrum::Tabulated {
                frequency_hz,
                psd_n2_per_m2_per_hz,
            } => tabulated_variance(frequency_hz, psd_n2_per_m2_per_hz, f_max_hz),
        }
    }

    /// Whether the spectrum is normalised (scaled by the flow).
    fn is_normalised(&self) -> bool {
        matches!(self, Spectrum::Smooth { .. } | Spectrum::PiecewisePower { .. })
    }
}

/// Log-log interpolation in a table (see the module docs).
fn tabulated_psd(freq: &[f64], psd: &[f64], f: f64) -> f64 {
    let n = freq.len().min(psd.len());
    let freq = &freq[..n];
    if n == 0 {
        return 0.0;
    }
    let i = freq.partition_point(|&x| x < f);
    if i == n {
        return 0.0;
    }
    if freq[i] == f {
        return psd[i];
    }
    if i == 0 {
        return 0.0;
    }
    let (f0, f1, s0, s1) = (freq[i - 1], freq[i], psd[i - 1], psd[i]);
    if s0 > 0.0 && s1 > 0.0 {
        let slope = (s1 / s0).ln() / (f1 / f0).ln();
        s0 * (slope * (f / f0).ln()).exp()
    } else {
        s0 + (s1 - s0) * (f - f0) / (f1 - f0)
    }
}

/// Exact integral of the interpolated table over `[0, f_max]`.
fn tabulated_variance(freq: &[f64], psd: &[f64], f_max: f64) -> f64 {
    let n = freq.len().min(psd.len());
    let mut total = CompensatedSum::default();
    for i in 0..n.saturating_sub(1) {
        let (f0, f1, s0, s1) = (freq[i], freq[i + 1], psd[i], psd[i + 1]);
        if f_max <= f0 {
            break;
        }
        let fe = f1.min(f_max);
        if fe <= f0 {
            continue;
        }
        let part = if s0 > 0.0 && s1 > 0.0 {
            let slope = (s1 / s0).ln() / (f1 / f0).ln();
            s0 * f0 * unit_power_integral(slope, fe / f0)
        } else {
            let se = s0 + (s1 - s0) * (fe - f0) / (f1 - f0);
            0.5 * (s0 + se) * (fe - f0)
        };
        total.add(part);
    }
    total.value()
}

pub(super) fn check_flow(spectrum: &Spectrum, flow: &FlowConditions) -> Result<(), ExcitationError> {
    if !spectrum.is_normalised() {
        return Ok(());
    }
    let checks = [
        ("density (kg/m^3)", flow.density_kg_per_m3),
        ("velocity (m/s)", flow.velocity_m_per_s),
        ("diameter (m)", flow.diameter_m),
    ];
    for (quantity, value) in checks {
        if !(value.is_finite() && value > 0.0) {
            return Err(ExcitationError::InvalidFlow { quantity, value });
        }
    }
    Ok(())
}
