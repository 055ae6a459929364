//! What the mutation run of `excitation/` left open, through the public
//! API, on the paper's air flow (rho = 1.18 kg/m^3, U = 8 m/s, D = 15.88
//! mm): the variances of the spectra against their closed-form integrals
//! (the two power laws of `PiecewisePower` to a finite and an infinite
//! upper frequency, the exponents 0, 1 and below 1 of either law; the
//! smooth spectrum with `beta = 0, 1/2, 1, 3, 4`, whose integrals
//! `int_0^X dt / (1 + t^beta)` are elementary; a table of `1 / f`
//! intervals and of zero ends), and the flow quantities a normalised
//! spectrum needs, each refused by name.

use std::f64::consts::PI;

use fretsim_core::case::{FlowConditions, Spectrum};
use fretsim_core::excitation::{self, ExcitationError, BLOCK_WORD_STRIDE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// The paper's air flow.
fn air() -> FlowConditions {
    FlowConditions {
        density_kg_per_m3: 1.18,
        velocity_m_per_s: 8.0,
        diameter_m: 0.01588,
    }
}

/// `(0.5 rho U^2 D)^2`, (N/m)^2.
fn q2(flow: &FlowConditions) -> f64 {
    let q = 0.5 * flow.density_kg_per_m3 * flow.velocity_m_per_s.powi(2) * flow.diameter_m;
    q * q
}

/// `D / U` (s).
fn t_ref(flow: &FlowConditions) -> f64 {
    flow.diameter_m / flow.velocity_m_per_s
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn piecewise(beta1: f64, beta2: f64) -> Spectrum {
    Spectrum::PiecewisePower {
        reduced_cutoff: 0.2,
        phi01: 5e-3,
        beta1,
        phi02: 4e-5,
        beta2,
    }
}

fn smooth(beta: f64) -> Spectrum {
    Spectrum::Smooth {
        phi0: 1.5e-3,
        reduced_cutoff: 0.1,
        beta,
    }
}

/// `int_a^b c x^-beta dx` written out (no cancellation issue at the
/// exponents used here, which stay away from 1 or are exactly 1).
fn power_law_integral(c: f64, beta: f64, a: f64, b: f64) -> f64 {
    if beta == 1.0 {
        c * (b / a).ln()
    } else {
        c * (b.powf(1.0 - beta) - a.powf(1.0 - beta)) / (1.0 - beta)
    }
}

// Round-off of the closed forms and of `powf` / `exp_m1`: a few 1e-16
// relative; 1e-13 leaves room for the sums of two terms.
const ANALYTIC_TOL: f64 = 1e-13;

#[test]
fn piecewise_variance_is_the_sum_of_its_two_power_laws() {
    let flow = air();
    let (fr_c, phi01, phi02) = (0.2, 5e-3, 4e-5);
    // f_max above the cut-off (fR = 0.8, 2.0) and below it (fR = 0.05):
    // the low law from 0 to min(fR, fRc), the high law from fRc to fR
    for (beta1, beta2) in [(0.5, 3.5), (0.0, 3.5), (0.3, 1.0), (0.5, 0.5), (0.5, 0.0)] {
        let s = piecewise(beta1, beta2);
        for fr in [0.05, 0.8, 2.0] {
            let f_max = fr / t_ref(&flow);
            let a = fr.min(fr_c);
            let low = phi01 * a.powf(1.0 - beta1) / (1.0 - beta1);
            let high = if fr > fr_c {
                power_law_integral(phi02, beta2, fr_c, fr)
            } else {
                0.0
            };
            let want = q2(&flow) * (low + high);
            let got = s.variance(&flow, f_max);
            assert!(
                rel(got, want) < ANALYTIC_TOL,
                "beta1 {beta1}, beta2 {beta2}, fR {fr}: {got} vs {want}"
            );
        }
    }
    // to infinity: finite only if beta2 > 1, the high law's tail
    // phi02 fRc^(1 - beta2) / (beta2 - 1)
    let s = piecewise(0.5, 3.5);
    let want = q2(&flow) * (phi01 * fr_c.powf(0.5) / 0.5 + phi02 * fr_c.powf(-2.5) / 2.5);
    let got = s.variance(&flow, f64::INFINITY);
    assert!(rel(got, want) < ANALYTIC_TOL, "{got} vs {want}");
    for beta2 in [1.0, 0.5, 0.0] {
        assert_eq!(
            piecewise(0.5, beta2).variance(&flow, f64::INFINITY),
            f64::INFINITY,
            "beta2 {beta2}"
        );
    }
    // beta1 >= 1 diverges at 0 whatever f_max
    assert_eq!(piecewise(1.0, 3.5).variance(&flow, 1.0), f64::INFINITY);
    assert_eq!(piecewise(1.5, 3.5).variance(&flow, 1.0), f64::INFINITY);
    // unless there is no low law (phi01 = 0): the high law alone
    for beta1 in [0.5, 1.0, 1.5] {
        let s = Spectrum::PiecewisePower {
            reduced_cutoff: fr_c,
            phi01: 0.0,
            beta1,
            phi02,
            beta2: 3.5,
        };
        assert_eq!(s.variance(&flow, 0.1 / t_ref(&flow)), 0.0, "beta1 {beta1}");
        let want = q2(&flow) * power_law_integral(phi02, 3.5, fr_c, 0.8);
        let got = s.variance(&flow, 0.8 / t_ref(&flow));
        assert!(rel(got, want) < ANALYTIC_TOL, "beta1 {beta1}: {got} vs {want}");
    }
}

#[test]
fn variance_is_zero_below_zero_frequency_and_nan_for_nan() {
    let flow = air();
    let spectra = [
        smooth(2.7),
        piecewise(0.5, 3.5),
        Spectrum::FlatBand {
            f_min_hz: 0.0,
            f_max_hz: 100.0,
            psd_n2_per_m2_per_hz: 0.25,
        },
        Spectrum::Tabulated {
            frequency_hz: vec![1.0, 10.0],
            psd_n2_per_m2_per_hz: vec![2.0, 2.0],
        },
    ];
    for s in &spectra {
        assert_eq!(s.variance(&flow, 0.0), 0.0, "{s:?}");
        assert_eq!(s.variance(&flow, -3.0), 0.0, "{s:?}");
        assert_eq!(s.variance(&flow, f64::NEG_INFINITY), 0.0, "{s:?}");
        assert!(s.variance(&flow, f64::NAN).is_nan(), "{s:?}");
        // and something positive just above 0 Hz for the ones that
        // start there (the table starts at 1 Hz)
        if !matches!(s, Spectrum::Tabulated { .. }) {
            assert!(s.variance(&flow, 1e-3) > 0.0, "{s:?}");
        }
    }
}

/// `int_0^X dt / (1 + t^4)`, the elementary antiderivative
/// `(1 / (4 sqrt 2)) [ln((X^2 + sqrt2 X + 1) / (X^2 - sqrt2 X + 1)) +
/// 2 atan(sqrt2 X + 1) + 2 atan(sqrt2 X - 1)]`, which is 0 at X = 0.
fn quartic_integral(x: f64) -> f64 {
    let r2 = 2f64.sqrt();
    let log = ((x * x + r2 * x + 1.0) / (x * x - r2 * x + 1.0)).ln();
    (log + 2.0 * (r2 * x + 1.0).atan() + 2.0 * (r2 * x - 1.0).atan()) / (4.0 * r2)
}

#[test]
fn smooth_variance_against_elementary_integrals() {
    // sigma^2 = q^2 phi0 fRc int_0^X dt / (1 + t^beta), X = f_max D / (U fRc)
    let flow = air();
    let (phi0, fr_c) = (1.5e-3, 0.1);
    let scale = q2(&flow) * phi0 * fr_c;
    let f_of = |x: f64| x * fr_c / t_ref(&flow);
    // the documented accuracy of the quadrature, ~1e-12 relative
    let tol = 2e-12;
    for x in [1e-4, 0.3, 1.0, 2.5, 40.0, 1e5] {
        let f_max = f_of(x);
        // beta = 0: the integrand is 1/2
        let got = smooth(0.0).variance(&flow, f_max);
        assert!(rel(got, scale * x / 2.0) < tol, "beta 0, X {x}: {got}");
        // beta = 1/2: with t = u^2, 2 (sqrt X - ln(1 + sqrt X)); the
        // integrand's slope is infinite at 0
        let u = x.sqrt();
        let want = scale * 2.0 * (u - u.ln_1p());
        let got = smooth(0.5).variance(&flow, f_max);
        assert!(rel(got, want) < tol, "beta 1/2, X {x}: {got} vs {want}");
        // beta = 1: ln(1 + X)
        let got = smooth(1.0).variance(&flow, f_max);
        assert!(rel(got, scale * x.ln_1p()) < tol, "beta 1, X {x}: {got}");
        // beta = 4
        let want = scale * quartic_integral(x);
        let got = smooth(4.0).variance(&flow, f_max);
        assert!(rel(got, want) < tol, "beta 4, X {x}: {got} vs {want}");
    }
    // to infinity: (pi / beta) / sin(pi / beta) for beta > 1, divergent
    // otherwise
    let want = scale * (PI / 3.0) / (PI / 3.0).sin();
    let got = smooth(3.0).variance(&flow, f64::INFINITY);
    assert!(rel(got, want) < 1e-15, "beta 3 to infinity: {got} vs {want}");
    assert!(rel(want, scale * 2.0 * PI / (3.0 * 3f64.sqrt())) < 1e-15);
    let want = scale * PI / (2.0 * 2f64.sqrt());
    let got = smooth(4.0).variance(&flow, f64::INFINITY);
    assert!(rel(got, want) < 1e-15, "beta 4 to infinity: {got} vs {want}");
    for beta in [1.0, 0.5, 0.0] {
        assert_eq!(
            smooth(beta).variance(&flow, f64::INFINITY),
            f64::INFINITY,
            "beta {beta}"
        );
    }
    // far beyond the roll-off (X = 1e14 and 1e20, f_max 5e14 and 5e20 Hz): the
    // integral to infinity less the tail, atan X = pi/2 - atan(1/X) for
    // beta = 2 and, for beta = 2.7, a tail X^-1.7 / 1.7 below 1e-20
    let b = 2.7;
    let to_inf = (PI / b) / (PI / b).sin();
    for x in [1e14, 1e20] {
        let got = smooth(2.0).variance(&flow, f_of(x));
        let want = scale * (PI / 2.0 - (1.0 / x).atan());
        assert!(rel(got, want) < tol, "beta 2, X {x}: {got} vs {want}");
        let got = smooth(b).variance(&flow, f_of(x));
        let want = scale * (to_inf - x.powf(1.0 - b) / (b - 1.0));
        assert!(rel(got, want) < tol, "beta 2.7, X {x}: {got} vs {want}");
    }
}

#[test]
fn tabulated_variance_of_inverse_frequency_and_zero_ends() {
    let flow = air();
    // S = 5 / f on [2, 50] (log-log slope exactly -1: the integral is
    // 5 ln(fe / 2)), then a linear fall to 0 at 70 Hz, 0 to 80 Hz and a
    // linear rise to 0.4 at 100 Hz
    let s50 = 5.0 / 50.0;
    let s = Spectrum::Tabulated {
        frequency_hz: vec![2.0, 10.0, 50.0, 70.0, 80.0, 100.0],
        psd_n2_per_m2_per_hz: vec![2.5, 0.5, s50, 0.0, 0.0, 0.4],
    };
    let tol = ANALYTIC_TOL;
    assert_eq!(s.variance(&flow, 1.0), 0.0);
    assert_eq!(s.variance(&flow, 2.0), 0.0);
    for fe in [3.0, 10.0, 31.0, 50.0] {
        let got = s.variance(&flow, fe);
        let want = 5.0 * (fe / 2.0f64).ln();
        assert!(rel(got, want) < tol, "to {fe} Hz: {got} vs {want}");
    }
    let inv = 5.0 * 25f64.ln();
    let fall = 0.5 * s50 * 20.0;
    let got = s.variance(&flow, 60.0);
    let want = inv + 0.5 * (s50 + 0.5 * s50) * 10.0;
    assert!(rel(got, want) < tol, "to 60 Hz: {got} vs {want}");
    assert!(rel(s.variance(&flow, 75.0), inv + fall) < tol);
    let got = s.variance(&flow, 90.0);
    let want = inv + fall + 0.5 * 0.2 * 10.0;
    assert!(rel(got, want) < tol, "to 90 Hz: {got} vs {want}");
    let full = inv + fall + 0.5 * 0.4 * 20.0;
    for fe in [100.0, 1e4, f64::INFINITY] {
        let got = s.variance(&flow, fe);
        assert!(rel(got, full) < tol, "to {fe} Hz: {got} vs {full}");
    }
    // the PSD: the table points, 5 / f between them, the linear pieces
    assert!(rel(s.psd(20.0, &flow), 0.25) < 1e-15);
    assert!(rel(s.psd(60.0, &flow), 0.5 * s50) < 1e-15);
    assert_eq!(s.psd(75.0, &flow), 0.0);
    assert!(rel(s.psd(95.0, &flow), 0.3) < 1e-15);
    assert_eq!(s.psd(100.0, &flow), 0.4);
    assert_eq!(s.psd(1.999, &flow), 0.0);
    assert_eq!(s.psd(100.001, &flow), 0.0);
}

#[test]
fn a_normalised_spectrum_names_the_flow_quantity_it_cannot_use() {
    let flow = air();
    type Field = fn(&mut FlowConditions) -> &mut f64;
    let cases: [(&str, Field); 3] = [
        ("density (kg/m^3)", |f| &mut f.density_kg_per_m3),
        ("velocity (m/s)", |f| &mut f.velocity_m_per_s),
        ("diameter (m)", |f| &mut f.diameter_m),
    ];
    for (name, field) in cases {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut f = flow;
            *field(&mut f) = bad;
            for s in [smooth(2.7), piecewise(0.5, 3.5)] {
                match excitation::synthesise(&s, &f, 64, 1e-3, 400.0, 1, 0) {
                    Err(ExcitationError::InvalidFlow { quantity, value }) => {
                        assert_eq!(quantity, name);
                        assert!(value.to_bits() == bad.to_bits(), "{name}: {value}");
                    }
                    other => panic!("{name} = {bad}: {other:?}"),
                }
            }
        }
    }
    // the dimensional spectra take no flow: a still, empty flow is fine
    let none = FlowConditions {
        density_kg_per_m3: 0.0,
        velocity_m_per_s: 0.0,
        diameter_m: f64::NAN,
    };
    let band = Spectrum::FlatBand {
        f_min_hz: 0.0,
        f_max_hz: 400.0,
        psd_n2_per_m2_per_hz: 0.25,
    };
    let rec = excitation::synthesise(&band, &none, 64, 1e-3, 400.0, 1, 0).unwrap();
    // bins 1..=25 of df = 15.625 Hz lie in the band: 25 * 0.25 * 15.625
    assert!(rel(rec.target_variance, 25.0 * 0.25 * 15.625) < 1e-14);
}

fn band(f_min_hz: f64, f_max_hz: f64, psd: f64) -> Spectrum {
    Spectrum::FlatBand {
        f_min_hz,
        f_max_hz,
        psd_n2_per_m2_per_hz: psd,
    }
}

#[test]
fn a_record_reports_its_duration_frequency_step_and_rms() {
    let flow = air();
    let (n, dt) = (1000usize, 2e-4);
    let rec = excitation::synthesise(&smooth(2.7), &flow, n, dt, 2000.0, 3, 1).unwrap();
    assert!(rel(rec.duration_s(), 0.2) < 1e-15, "{}", rec.duration_s());
    assert!(rel(rec.frequency_step_hz(), 5.0) < 1e-15, "{}", rec.frequency_step_hz());
    let mean_square = rec.samples.iter().map(|x| x * x).sum::<f64>() / n as f64;
    assert!(
        rel(rec.rms(), mean_square.sqrt()) < 1e-12,
        "{} vs {}",
        rec.rms(),
        mean_square.sqrt()
    );
    assert!(rel(rec.record_variance, mean_square) < 1e-12);
}

#[test]
fn a_band_with_no_bin_below_the_maximum_frequency_gives_a_silent_record() {
    // df = 15.625 Hz, f_max = 400 Hz: every bin (1..=25) is below the
    // band at 1-2 kHz. Target and record variance 0, no Parseval failure
    let rec = excitation::synthesise(&band(1000.0, 2000.0, 0.25), &air(), 64, 1e-3, 400.0, 1, 0).unwrap();
    assert_eq!(rec.target_variance, 0.0);
    assert_eq!(rec.record_variance, 0.0);
    assert!(rec.samples.iter().all(|&x| x == 0.0));
}

#[test]
fn a_record_whose_mean_square_overflows_is_refused() {
    // 25 bins of 1e305 (N/m)^2/Hz at df = 15.625 Hz: a target of 3.9e307
    // (N/m)^2, representable, but the sum of the 64 squares is 64 times
    // that, past f64::MAX: the record cannot be checked
    let rec = excitation::synthesise(&band(0.0, 400.0, 1e305), &air(), 64, 1e-3, 400.0, 1, 0);
    match rec {
        Err(ExcitationError::ParsevalCheckFailed { target, actual }) => {
            assert!(rel(target, 25.0 * 15.625 * 1e305) < 1e-14, "target {target}");
            assert!(!actual.is_finite(), "actual {actual}");
        }
        other => panic!("{other:?}"),
    }
    // a bin power past f64::MAX: the target itself is not finite
    let rec = excitation::synthesise(&band(0.0, 400.0, 1e308), &air(), 64, 1e-3, 400.0, 1, 0);
    match rec {
        Err(ExcitationError::ParsevalCheckFailed { target, .. }) => assert!(!target.is_finite(), "target {target}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_time_step_too_small_for_a_frequency_step_is_refused() {
    // dt = 1e-320 s is finite and positive, but 1 / (64 dt) overflows
    let dt: f64 = 1e-320;
    assert!(dt > 0.0 && (1.0 / (64.0 * dt)).is_infinite());
    match excitation::synthesise(&band(0.0, 400.0, 0.25), &air(), 64, dt, 400.0, 1, 0) {
        Err(ExcitationError::InvalidTimeStep { dt_s }) => assert_eq!(dt_s, dt),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_plan_shorter_than_four_samples_is_refused() {
    let mut planner = excitation::RealFftPlanner::<f64>::new();
    for n in [1usize, 2, 3] {
        let plan = planner.plan_fft_inverse(n);
        let r = excitation::synthesise_planned(&*plan, &band(0.0, 400.0, 0.25), &air(), 1e-3, 400.0, 1, 0, 0);
        assert_eq!(r, Err(ExcitationError::TooFewSamples { n }));
        let r = excitation::synthesise_block(&mut planner, &band(0.0, 400.0, 0.25), &air(), n, 1e-3, 400.0, 1, 0, 2);
        assert_eq!(r, Err(ExcitationError::TooFewSamples { n }));
    }
    // four samples: one bin (k = 1, the cap (4 - 1) / 2), 250 Hz at 1 ms
    let plan = planner.plan_fft_inverse(4);
    let r = excitation::synthesise_planned(&*plan, &band(0.0, 400.0, 0.25), &air(), 1e-3, 400.0, 1, 0, 0).unwrap();
    assert!(rel(r.target_variance, 0.25 * 250.0) < 1e-15);
    let r =
        excitation::synthesise_block(&mut planner, &band(0.0, 400.0, 0.25), &air(), 4, 1e-3, 400.0, 1, 0, 2).unwrap();
    assert!(rel(r.target_variance, 0.25 * 250.0) < 1e-15);
    let r = excitation::synthesise(&band(0.0, 400.0, 0.25), &air(), 4, 1e-3, 400.0, 1, 0).unwrap();
    assert!(rel(r.target_variance, 0.25 * 250.0) < 1e-15);
}

#[test]
fn later_blocks_are_independent_records_of_the_same_spectrum() {
    // block j draws its phases from word j 2^40 of the stream: blocks 1
    // and 2 differ from block 0 and from each other, each carries the
    // same target variance, and each is uncorrelated with the others
    // (|r| of independent records of 4096 samples of a 2 kHz band:
    // standard deviation about 1 / sqrt(2 B T) = 1 / sqrt(1640) = 0.025;
    // 0.15 is six of them)
    let flow = air();
    let s = band(10.0, 2000.0, 0.01);
    let mut planner = excitation::RealFftPlanner::<f64>::new();
    let blocks: Vec<_> = (0..3)
        .map(|j| excitation::synthesise_block(&mut planner, &s, &flow, 4096, 1e-4, 2500.0, 11, 0, j).unwrap())
        .collect();
    assert_eq!(
        blocks[0],
        excitation::synthesise(&s, &flow, 4096, 1e-4, 2500.0, 11, 0).unwrap()
    );
    for a in 0..3 {
        for b in a + 1..3 {
            let (x, y) = (&blocks[a].samples, &blocks[b].samples);
            let sxy: f64 = x.iter().zip(y).map(|(p, q)| p * q).sum();
            let sxx: f64 = x.iter().map(|p| p * p).sum();
            let syy: f64 = y.iter().map(|q| q * q).sum();
            let r = sxy / (sxx * syy).sqrt();
            assert!(r.abs() < 0.15, "blocks {a} and {b}: r = {r}");
            assert_eq!(blocks[a].target_variance, blocks[b].target_variance);
        }
    }
}

/// The periodic Hann window of `l` samples.
fn hann(l: usize) -> Vec<f64> {
    (0..l)
        .map(|i| 0.5 * (1.0 - (2.0 * PI * i as f64 / l as f64).cos()))
        .collect()
}

/// An arbitrary signal with a mean.
fn wobble(n: usize) -> Vec<f64> {
    (0..n).map(|i| ((i * i) as f64 * 0.37).sin() + 0.3).collect()
}

/// Windowed Parseval: `sum_k P_k df` of Welch's estimate is the mean over
/// its segments (starts `0, s, 2 s, ...`) of
/// `sum_n ((x_n - mean) w_n)^2 / sum_n w_n^2`, for even and odd `l`.
fn windowed_power(x: &[f64], l: usize, step: usize) -> (f64, usize) {
    let w = hann(l);
    let wp: f64 = w.iter().map(|v| v * v).sum();
    let starts: Vec<usize> = (0..).map(|s| s * step).take_while(|&s| s + l <= x.len()).collect();
    let mut total = 0.0;
    for &s in &starts {
        let seg = &x[s..s + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        total += seg.iter().zip(&w).map(|(v, w)| ((v - mean) * w).powi(2)).sum::<f64>() / wp;
    }
    (total / starts.len() as f64, starts.len())
}

#[test]
fn welch_of_an_odd_segment_doubles_its_last_bin() {
    // l odd: no Nyquist bin, the last bin (l - 1) / 2 has a mirror image
    // and is doubled like the others; Parseval of the windowed segments
    // holds only then (1e-12: round-off of sums of 63-255 terms)
    let dt = 1e-3;
    for (len, l) in [(63usize, 63usize), (4 * 63, 63), (4 * 64, 64), (255, 255)] {
        let x = wobble(len);
        let (f, p) = excitation::welch_psd(&x, dt, l);
        assert_eq!(f.len(), l / 2 + 1, "l = {l}");
        assert!(rel(f[1], 1.0 / (l as f64 * dt)) < 1e-15);
        let (want, n_seg) = windowed_power(&x, l, l / 2);
        assert_eq!(n_seg, (len - l) / (l / 2) + 1);
        let total: f64 = p.iter().sum::<f64>() * f[1];
        assert!(rel(total, want) < 1e-12, "len {len}, l {l}: {total} vs {want}");
        // the same online
        let mut acc = excitation::WelchAccumulator::new(len, dt, l);
        x.iter().for_each(|&v| acc.push(v));
        let (fo, po) = acc.finish();
        assert_eq!(fo, f);
        assert_eq!(po, p);
    }
}

#[test]
fn welch_refuses_what_it_cannot_estimate_and_raises_short_segments() {
    let x = wobble(100);
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let (f, p) = excitation::welch_psd(&x, dt, 16);
        assert!(f.is_empty() && p.is_empty(), "dt {dt}");
        let mut acc = excitation::WelchAccumulator::new(100, dt, 16);
        x.iter().for_each(|&v| acc.push(v));
        let (f, p) = acc.finish();
        assert!(f.is_empty() && p.is_empty(), "online, dt {dt}");
    }
    for len in [0usize, 1] {
        assert!(excitation::welch_psd(&x[..len], 1e-3, 16).0.is_empty());
        let mut acc = excitation::WelchAccumulator::new(len, 1e-3, 16);
        x.iter().for_each(|&v| acc.push(v));
        assert!(acc.finish().0.is_empty(), "online, len {len}");
    }
    // segments of 0 and 1 samples are raised to 2: DC and Nyquist only;
    // the window is (0, 1), so each segment is (0, (x_1 - x_0) / 2) after
    // the mean is removed, X_0 = -X_1 = (x_1 - x_0) / 2, and neither bin is
    // doubled: P_0 = P_1 = ((x_1 - x_0) / 2)^2 dt / (sum w^2 = 1),
    // averaged over the 99 segments of step 1
    let dt = 1e-3;
    let want: f64 = x.windows(2).map(|w| ((w[1] - w[0]) / 2.0).powi(2)).sum::<f64>() * dt / 99.0;
    for seg in [0usize, 1, 2] {
        let (f, p) = excitation::welch_psd(&x, dt, seg);
        assert_eq!(f, vec![0.0, 500.0], "segment {seg}");
        assert!(rel(p[0], want) < 1e-12, "segment {seg}: DC {} vs {want}", p[0]);
        assert!(rel(p[1], want) < 1e-12, "segment {seg}: {} vs {want}", p[1]);
        let mut acc = excitation::WelchAccumulator::new(100, dt, seg);
        x.iter().for_each(|&v| acc.push(v));
        assert_eq!(acc.finish(), (f, p), "online, segment {seg}");
    }
}

#[test]
fn two_samples_are_one_segment_of_dc_and_nyquist() {
    // x = (1, 4): after the mean, (-1.5, 1.5); the window (0, 1) leaves
    // (0, 1.5), X_0 = 1.5, X_1 = -1.5, neither doubled:
    // P_0 = P_1 = 1.5^2 dt / (sum w^2 = 1)
    let dt = 1e-3;
    let want = 1.5f64.powi(2) * dt;
    let (f, p) = excitation::welch_psd(&[1.0, 4.0], dt, 64);
    assert_eq!(f, vec![0.0, 500.0]);
    assert!(rel(p[0], want) < 1e-15 && rel(p[1], want) < 1e-15, "{p:?} vs {want}");
    let mut acc = excitation::WelchAccumulator::new(2, dt, 64);
    acc.push(1.0);
    acc.push(4.0);
    assert_eq!(acc.finish(), (f, p));
}

#[test]
fn samples_past_the_announced_length_start_no_segment() {
    // 95 samples in segments of 64 (step 32): one segment, [0, 64); a 96th
    // sample would end a second one, [32, 96), and must be ignored
    let x = wobble(96);
    let mut acc = excitation::WelchAccumulator::new(95, 1e-3, 64);
    x[..95].iter().for_each(|&v| acc.push(v));
    acc.push(1e9);
    let shown = format!("{acc:?}");
    assert!(shown.contains("seen: 95") && shown.contains("segments: 1"), "{shown}");
    assert_eq!(acc.finish(), excitation::welch_psd(&x[..95], 1e-3, 64));
    let (want, n_seg) = windowed_power(&x[..95], 64, 32);
    assert_eq!(n_seg, 1);
    let (f, p) = acc.finish();
    let total: f64 = p.iter().sum::<f64>() * f[1];
    assert!(rel(total, want) < 1e-12, "{total} vs {want}");
}

#[test]
fn the_online_estimate_waits_for_a_whole_segment_and_reports_its_progress() {
    let x = wobble(200);
    let mut acc = excitation::WelchAccumulator::new(200, 1e-3, 64);
    for &v in &x[..63] {
        acc.push(v);
    }
    // 63 of the 64 samples of the first segment: nothing to estimate yet
    assert!(acc.finish().0.is_empty());
    let shown = format!("{acc:?}");
    assert!(shown.contains("seen: 63") && shown.contains("segments: 0"), "{shown}");
    assert!(
        shown.contains("len: 200") && shown.contains("segment_len: 64"),
        "{shown}"
    );
    acc.push(x[63]);
    assert_eq!(acc.finish().0.len(), 33);
    // segments end at samples 64, 96, ..., 192: five of them
    for &v in &x[64..] {
        acc.push(v);
    }
    let shown = format!("{acc:?}");
    assert!(shown.contains("seen: 200") && shown.contains("segments: 5"), "{shown}");
    assert_eq!(acc.finish(), excitation::welch_psd(&x, 1e-3, 64));
}

#[test]
fn the_peak_is_the_first_largest_finite_value_in_the_closed_band() {
    let f = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0];
    let p = [9.0, 1.0, f64::NAN, 4.0, 4.0, 2.0];
    // NaN skipped, ties to the first, the band's ends included
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 5.0, 60.0), Some(30.0));
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 0.0, 60.0), Some(0.0));
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 40.0, 50.0), Some(40.0));
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 50.0, 50.0), Some(50.0));
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 10.0, 20.0), Some(10.0));
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 20.0, 20.0), None);
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 41.0, 49.0), None);
    // a NaN first does not hide what follows
    let p = [f64::NAN, 1.0, 3.0, 2.0, 0.0, 0.0];
    assert_eq!(excitation::psd_peak_frequency(&f, &p, 0.0, 60.0), Some(20.0));
}

#[test]
fn a_history_is_interpolated_on_the_common_length_and_zero_outside() {
    // a ramp v = 2 t + 1 on [0, 3] s
    let t = [0.0, 1.0, 2.0, 3.0];
    let v = [1.0, 3.0, 5.0, 7.0];
    let mut cur = excitation::HistoryCursor::new();
    for (q, want) in [(0.5, 2.0), (1.0, 3.0), (2.25, 5.5), (3.0, 7.0), (3.5, 0.0), (-0.5, 0.0)] {
        assert_eq!(excitation::interpolate_history(&t, &v, q), want, "t = {q}");
        assert_eq!(cur.value(&t, &v, q), want, "cursor, t = {q}");
    }
    assert_eq!(excitation::interpolate_history(&t, &v, f64::NAN), 0.0);
    assert_eq!(cur.value(&t, &v, f64::NAN), 0.0);
    // fewer values than times: the history ends at the last value's time
    for q in [2.5, 3.0] {
        assert_eq!(excitation::interpolate_history(&t, &v[..3], q), 0.0, "t = {q}");
        assert_eq!(cur.value(&t, &v[..3], q), 0.0, "t = {q}");
    }
    assert_eq!(excitation::interpolate_history(&t, &v[..3], 2.0), 5.0);
    assert_eq!(cur.value(&t, &v[..3], 2.0), 5.0);
    assert_eq!(excitation::interpolate_history(&t[..3], &v, 1.5), 4.0);
    assert_eq!(excitation::interpolate_history(&t[..3], &v, 2.5), 0.0);
    // one point: its value there, 0 elsewhere
    assert_eq!(excitation::interpolate_history(&[2.0], &[5.0], 2.0), 5.0);
    assert_eq!(excitation::interpolate_history(&[2.0], &[5.0], 2.1), 0.0);
    assert_eq!(cur.value(&[2.0], &[5.0], 1.9), 0.0);
    assert_eq!(cur.value(&[], &[], 0.0), 0.0);
}

#[test]
fn the_cursor_follows_jumps_back_and_forth_and_a_second_history() {
    // a ramp of 100 points, v = 2 t + 1; jumps of 40 intervals (past its
    // 16-step walk), back by 30, to the end, to the start
    let t: Vec<f64> = (0..100).map(|i| 0.1 * i as f64).collect();
    let v: Vec<f64> = t.iter().map(|x| 2.0 * x + 1.0).collect();
    let mut cur = excitation::HistoryCursor::new();
    for q in [0.05, 0.15, 4.03, 4.07, 1.02, 9.9, 9.85, 0.0, 0.33, 6.66, 6.61] {
        let got = cur.value(&t, &v, q);
        assert!((got - (2.0 * q + 1.0)).abs() < 1e-13, "t = {q}: {got}");
        assert_eq!(got.to_bits(), excitation::interpolate_history(&t, &v, q).to_bits());
    }
    // the same cursor, left near t = 6.6 s, on a history of 3 points
    let (t2, v2) = ([0.0, 1.0, 2.0], [0.0, -4.0, 4.0]);
    assert_eq!(cur.value(&t2, &v2, 0.5), -2.0);
    assert_eq!(cur.value(&t2, &v2, 1.75), 2.0);
    assert_eq!(cur.value(&t2, &v2, 2.0), 4.0);
    assert_eq!(cur.value(&t, &v, 9.9), v[99]);
}

#[test]
fn block_j_is_the_cosine_sum_of_the_phases_from_word_j_times_the_stride() {
    // the documented phase sequence: ChaCha20 of the seed, the stream, from
    // word j 2^40, one f64 draw per bin k = 1, 2, ..., K; the record
    // F(t_n) = sum_k sqrt(2 S(f_k) df) cos(2 pi f_k t_n + phi_k)
    let flow = air();
    let s = smooth(2.7);
    let (n, dt, f_max, seed, stream) = (96usize, 1e-3, 300.0, 42u64, 3u64);
    let df = 1.0 / (n as f64 * dt);
    let k_max = (f_max / df).floor() as usize; // 28
    let mut planner = excitation::RealFftPlanner::<f64>::new();
    for block in [0u64, 1, 2] {
        let rec = excitation::synthesise_block(&mut planner, &s, &flow, n, dt, f_max, seed, stream, block).unwrap();
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        rng.set_word_pos(u128::from(block) * BLOCK_WORD_STRIDE);
        let comps: Vec<(f64, f64, f64)> = (1..=k_max)
            .map(|k| {
                let phi = 2.0 * PI * rng.random::<f64>();
                let f = k as f64 * df;
                ((2.0 * s.psd(f, &flow) * df).sqrt(), f, phi)
            })
            .collect();
        let scale: f64 = comps.iter().map(|c| c.0).sum();
        let worst = rec
            .samples
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let t = i as f64 * dt;
                let direct: f64 = comps.iter().map(|&(a, f, p)| a * (2.0 * PI * f * t + p).cos()).sum();
                (x - direct).abs()
            })
            .fold(0.0, f64::max);
        // round-off of a 96-point FFT and of 28 cosines: 1e-12 of the
        // sum of the amplitudes
        assert!(worst < 1e-12 * scale, "block {block}: worst {worst}, scale {scale}");
    }
    assert_eq!(BLOCK_WORD_STRIDE, 1u128 << 40);
}
