//! Unit tests of the spectra, the synthesis, the Welch estimate and the
//! history interpolation.

use std::f64::consts::{PI, TAU};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use realfft::num_complex::Complex;

use super::spectrum::integrate_panels;
use super::synthesis::sum_of_squares;
use super::*;
use crate::case::{FlowConditions, Spectrum};

#[test]
fn blocked_sum_of_squares_matches_the_compensated_sum() {
    // 1e6 values spanning six decades, an awkward length
    let x: Vec<f64> = (0..1_000_003)
        .map(|i| {
            let t = i as f64;
            (t * 0.618).sin() * 10f64.powi((i % 7) - 3)
        })
        .collect();
    let mut exact = CompensatedSum::default();
    for v in &x {
        exact.add(v * v);
    }
    let (a, b) = (sum_of_squares(&x), exact.value());
    assert!((a - b).abs() <= 1e-13 * b, "{a} vs {b}");
    assert_eq!(sum_of_squares(&[]), 0.0);
    assert_eq!(sum_of_squares(&[3.0, 4.0]), 25.0);
}

/// The paper's air flow.
fn air() -> FlowConditions {
    FlowConditions {
        density_kg_per_m3: 1.18,
        velocity_m_per_s: 8.0,
        diameter_m: 0.01588,
    }
}

fn smooth_default() -> Spectrum {
    Spectrum::Smooth {
        phi0: 1.5e-3,
        reduced_cutoff: 0.1,
        beta: 2.7,
    }
}

fn piecewise_default() -> Spectrum {
    Spectrum::PiecewisePower {
        reduced_cutoff: 0.2,
        phi01: 5e-3,
        beta1: 0.5,
        phi02: 4e-5,
        beta2: 3.5,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn q2(flow: &FlowConditions) -> f64 {
    let q = 0.5 * flow.density_kg_per_m3 * flow.velocity_m_per_s.powi(2) * flow.diameter_m;
    q * q
}

#[test]
fn smooth_at_cutoff_is_half_of_plateau() {
    let flow = air();
    let s = smooth_default();
    let t_ref = flow.diameter_m / flow.velocity_m_per_s;
    let f_c = 0.1 / t_ref;
    let expect = q2(&flow) * t_ref * 1.5e-3 / 2.0;
    let got = s.psd(f_c, &flow);
    assert!(rel(got, expect) < 1e-12, "{got} vs {expect}");
    // Plateau at low frequency and the high-frequency asymptote.
    let low = s.psd(1e-6, &flow);
    assert!(rel(low, 2.0 * expect) < 1e-9);
    let f_hi = 100.0 * f_c;
    let hi = s.psd(f_hi, &flow);
    let asym = q2(&flow) * t_ref * 1.5e-3 * 100f64.powf(-2.7);
    assert!(rel(hi, asym) < 1e-5, "{hi} vs {asym}");
    assert_eq!(s.psd(0.0, &flow), 0.0);
    assert_eq!(s.psd(-5.0, &flow), 0.0);
    assert_eq!(s.psd(f64::NAN, &flow), 0.0);
}

#[test]
fn piecewise_values_and_continuity() {
    let flow = air();
    let s = piecewise_default();
    let t_ref = flow.diameter_m / flow.velocity_m_per_s;
    let scale = q2(&flow) * t_ref;
    // Below and above the cut-off.
    let fr_lo = 0.05;
    let got = s.psd(fr_lo / t_ref, &flow);
    assert!(rel(got, scale * 5e-3 * fr_lo.powf(-0.5)) < 1e-12);
    let fr_hi = 0.8;
    let got = s.psd(fr_hi / t_ref, &flow);
    assert!(rel(got, scale * 4e-5 * fr_hi.powf(-3.5)) < 1e-12);
    // The default coefficients make the two branches meet at fRc
    // (5e-3 0.2^-0.5 = 4e-5 0.2^-3.5 to 0.02 %).
    let f_c = 0.2 / t_ref;
    let below = s.psd(f_c * (1.0 - 1e-9), &flow);
    let above = s.psd(f_c * (1.0 + 1e-9), &flow);
    assert!(rel(below, above) < 5e-4, "{below} vs {above}");
    // fRc itself belongs to the lower branch.
    let at = s.psd(f_c, &flow);
    assert!(rel(at, scale * 5e-3 * 0.2f64.powf(-0.5)) < 1e-12);
}

#[test]
fn flat_band_zero_outside() {
    let flow = air();
    let s = Spectrum::FlatBand {
        f_min_hz: 10.0,
        f_max_hz: 200.0,
        psd_n2_per_m2_per_hz: 0.25,
    };
    assert_eq!(s.psd(9.999, &flow), 0.0);
    assert_eq!(s.psd(10.0, &flow), 0.25);
    assert_eq!(s.psd(100.0, &flow), 0.25);
    assert_eq!(s.psd(200.0, &flow), 0.25);
    assert_eq!(s.psd(200.001, &flow), 0.0);
}

#[test]
fn tabulated_interpolates_log_log() {
    let flow = air();
    // A power law S = 3 f^-1.7 sampled at irregular points.
    let law = |f: f64| 3.0 * f.powf(-1.7);
    let freqs = vec![1.0, 2.5, 7.0, 40.0, 300.0];
    let s = Spectrum::Tabulated {
        frequency_hz: freqs.clone(),
        psd_n2_per_m2_per_hz: freqs.iter().map(|&f| law(f)).collect(),
    };
    for &f in &freqs {
        assert_eq!(s.psd(f, &flow), law(f), "table point {f}");
    }
    let mut worst: f64 = 0.0;
    for i in 0..1000 {
        let f = 1.0 * (300f64).powf(i as f64 / 999.0);
        worst = worst.max(rel(s.psd(f, &flow), law(f)));
    }
    assert!(worst < 1e-12, "worst {worst}");
    assert_eq!(s.psd(0.999, &flow), 0.0);
    assert_eq!(s.psd(300.001, &flow), 0.0);
    // A zero end value: linear interpolation.
    let z = Spectrum::Tabulated {
        frequency_hz: vec![10.0, 20.0],
        psd_n2_per_m2_per_hz: vec![4.0, 0.0],
    };
    assert!(rel(z.psd(15.0, &flow), 2.0) < 1e-15);
    assert!(rel(z.psd(12.5, &flow), 3.0) < 1e-15);
}

#[test]
fn variance_flat_band_exact() {
    let flow = air();
    let s = Spectrum::FlatBand {
        f_min_hz: 10.0,
        f_max_hz: 200.0,
        psd_n2_per_m2_per_hz: 0.25,
    };
    assert_eq!(s.variance(&flow, 1000.0), 0.25 * 190.0);
    assert_eq!(s.variance(&flow, 110.0), 0.25 * 100.0);
    assert_eq!(s.variance(&flow, 5.0), 0.0);
}

#[test]
fn variance_smooth_closed_forms() {
    let flow = air();
    let t_ref = flow.diameter_m / flow.velocity_m_per_s;
    let (phi0, fr_c) = (1.5e-3, 0.1);
    // beta = 2: integral = q^2 phi0 fRc atan(X), X = f_max D / (U fRc).
    let s2 = Spectrum::Smooth {
        phi0,
        reduced_cutoff: fr_c,
        beta: 2.0,
    };
    for f_max in [5.0, 50.0, 2000.0, 1e6] {
        let x = f_max * t_ref / fr_c;
        let expect = q2(&flow) * phi0 * fr_c * x.atan();
        let got = s2.variance(&flow, f_max);
        assert!(rel(got, expect) < 1e-10, "f_max {f_max}: {got} vs {expect}");
    }
    let inf = q2(&flow) * phi0 * fr_c * PI / 2.0;
    assert!(rel(s2.variance(&flow, 1e9), inf) < 1e-6);
    assert!(rel(s2.variance(&flow, f64::INFINITY), inf) < 1e-14);
    // beta = 2.7 to X = 1e6 against (pi/beta)/sin(pi/beta) (the tail is
    // X^(1-beta)/(beta-1) ~ 4e-11).
    let s = smooth_default();
    let x = 1e6;
    let f_max = x * fr_c / t_ref;
    let b = 2.7;
    let expect = q2(&flow) * phi0 * fr_c * ((PI / b) / (PI / b).sin() - x.powf(1.0 - b) / (b - 1.0));
    let got = s.variance(&flow, f_max);
    assert!(rel(got, expect) < 1e-10, "{got} vs {expect}");
}

#[test]
fn variance_piecewise_matches_quadrature() {
    // Analytic formula against a numerical quadrature of psd() with the
    // substitution f = u^2 (removes the f^-0.5 singularity).
    let flow = air();
    let s = piecewise_default();
    for f_max in [20.0f64, 100.7, 500.0, 3000.0] {
        let g = |u: f64| 2.0 * u * s.psd(u * u, &flow);
        let u_max = f_max.sqrt();
        let u_c = (0.2 * flow.velocity_m_per_s / flow.diameter_m).sqrt();
        let mut edges = vec![0.0];
        for k in 1..64 {
            let e = u_max * k as f64 / 64.0;
            if (e - u_c).abs() > 1e-9 {
                edges.push(e);
            }
        }
        if u_c < u_max {
            edges.push(u_c);
        }
        edges.push(u_max);
        edges.sort_by(f64::total_cmp);
        let numeric = integrate_panels(&g, &edges, 1e-13);
        let got = s.variance(&flow, f_max);
        assert!(rel(got, numeric) < 1e-9, "f_max {f_max}: {got} vs {numeric}");
    }
    // beta1 >= 1 diverges.
    let div = Spectrum::PiecewisePower {
        reduced_cutoff: 0.2,
        phi01: 5e-3,
        beta1: 1.0,
        phi02: 4e-5,
        beta2: 3.5,
    };
    assert_eq!(div.variance(&flow, 100.0), f64::INFINITY);
}

#[test]
fn variance_tabulated_exact() {
    let flow = air();
    // S = 3 f^-1.7 on [1, 300] and a linear (zero-end) segment to 320.
    let s = Spectrum::Tabulated {
        frequency_hz: vec![1.0, 7.0, 300.0, 320.0],
        psd_n2_per_m2_per_hz: vec![3.0, 3.0 * 7f64.powf(-1.7), 3.0 * 300f64.powf(-1.7), 0.0],
    };
    let law_int = |a: f64, b: f64| 3.0 * (b.powf(-0.7) - a.powf(-0.7)) / -0.7;
    let s300 = 3.0 * 300f64.powf(-1.7);
    assert!(rel(s.variance(&flow, 100.0), law_int(1.0, 100.0)) < 1e-13);
    let full = law_int(1.0, 300.0) + 0.5 * s300 * 20.0;
    assert!(rel(s.variance(&flow, 1000.0), full) < 1e-13);
    let part = law_int(1.0, 300.0) + 0.5 * (s300 + 0.5 * s300) * 10.0;
    assert!(rel(s.variance(&flow, 310.0), part) < 1e-13);
}

#[test]
fn synthesis_matches_direct_cosine_sum() {
    // Small record: the FFT result equals the explicit sum of cosines
    // with the documented phase sequence.
    let flow = air();
    let s = smooth_default();
    let (n, dt) = (96usize, 1e-3);
    let (seed, stream) = (42u64, 3u64);
    let rec = synthesise(&s, &flow, n, dt, 300.0, seed, stream).unwrap();
    let df = 1.0 / (n as f64 * dt);
    let k_max = (300.0 / df).floor() as usize; // 28
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    let comps: Vec<(f64, f64, f64)> = (1..=k_max)
        .map(|k| {
            let phi = TAU * rng.random::<f64>();
            let f = k as f64 * df;
            ((2.0 * s.psd(f, &flow) * df).sqrt(), f, phi)
        })
        .collect();
    let amp_max = comps.iter().map(|c| c.0).sum::<f64>();
    let mut worst: f64 = 0.0;
    for (i, &x) in rec.samples.iter().enumerate() {
        let t = i as f64 * dt;
        let direct: f64 = comps.iter().map(|&(a, f, p)| a * (TAU * f * t + p).cos()).sum();
        worst = worst.max((x - direct).abs());
    }
    assert!(worst < 1e-12 * amp_max, "worst {worst}, scale {amp_max}");
    let mean: f64 = rec.samples.iter().sum::<f64>() / n as f64;
    assert!(mean.abs() < 1e-12 * amp_max);
}

#[test]
fn synthesis_parseval_and_target() {
    let flow = air();
    // Fine df: 2^20 samples at 1e-4 s -> df = 9.5e-3 Hz.
    let (n, dt, f_max) = (1usize << 20, 1e-4, 2000.0);
    for s in [smooth_default(), piecewise_default()] {
        let rec = synthesise(&s, &flow, n, dt, f_max, 7, 0).unwrap();
        let parseval = rel(rec.record_variance, rec.target_variance);
        assert!(parseval < 1e-9, "Parseval {parseval}");
        let direct: f64 = rec.samples.iter().map(|x| x * x).sum::<f64>() / n as f64;
        assert!(rel(direct, rec.target_variance) < 1e-9);
        let v = s.variance(&flow, f_max);
        let e = rel(rec.target_variance, v);
        assert!(e < 0.01, "{s:?}: target {} vs variance {v}: {e}", rec.target_variance);
    }
}

#[test]
fn synthesis_reproducible_and_streams_independent() {
    let flow = air();
    let s = Spectrum::FlatBand {
        f_min_hz: 10.0,
        f_max_hz: 2000.0,
        psd_n2_per_m2_per_hz: 0.01,
    };
    let n = 1usize << 18;
    let a = synthesise(&s, &flow, n, 1e-4, 2500.0, 11, 0).unwrap();
    let b = synthesise(&s, &flow, n, 1e-4, 2500.0, 11, 0).unwrap();
    assert!(a
        .samples
        .iter()
        .zip(&b.samples)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = synthesise(&s, &flow, n, 1e-4, 2500.0, 11, 1).unwrap();
    assert!(a.samples != c.samples);
    let sxy: f64 = a.samples.iter().zip(&c.samples).map(|(x, y)| x * y).sum();
    let sxx: f64 = a.samples.iter().map(|x| x * x).sum();
    let syy: f64 = c.samples.iter().map(|y| y * y).sum();
    let corr = sxy / (sxx * syy).sqrt();
    assert!(corr.abs() < 0.02, "corr {corr}");
    // Same target variance for both streams (same amplitudes).
    assert!(rel(a.target_variance, c.target_variance) < 1e-15);
    // A different seed differs too.
    let d = synthesise(&s, &flow, n, 1e-4, 2500.0, 12, 0).unwrap();
    assert!(a.samples != d.samples);
}

#[test]
fn welch_recovers_target_psd_in_octave_bands() {
    let flow = air();
    let s = smooth_default();
    let (n, dt) = (1usize << 21, 1e-4);
    let rec = synthesise(&s, &flow, n, dt, 2000.0, 2024, 0).unwrap();
    let (freqs, psd) = welch_psd(&rec.samples, dt, 1 << 14);
    assert_eq!(freqs.len(), (1 << 13) + 1);
    let mut lo = 20.0;
    while lo < 1280.0 {
        let hi = 2.0 * lo;
        let (mut est, mut tgt) = (0.0, 0.0);
        for (&f, &p) in freqs.iter().zip(&psd) {
            if f >= lo && f < hi {
                est += p;
                tgt += s.psd(f, &flow);
            }
        }
        let e = rel(est, tgt);
        assert!(e < 0.05, "band {lo}-{hi} Hz: error {e}");
        lo = hi;
    }
    let df = freqs[1];
    let integral: f64 = psd.iter().sum::<f64>() * df;
    let mean = rec.samples.iter().sum::<f64>() / n as f64;
    let var = rec.samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!(rel(integral, var) < 0.02, "{integral} vs {var}");
}

#[test]
fn welch_sine_power_and_peak() {
    let (a, f0, dt) = (3.0, 50.0, 1e-3);
    let x: Vec<f64> = (0..1 << 16)
        .map(|i| a * (TAU * f0 * i as f64 * dt + 0.3).sin())
        .collect();
    let (freqs, psd) = welch_psd(&x, dt, 4096);
    let total: f64 = psd.iter().sum::<f64>() * freqs[1];
    assert!(rel(total, a * a / 2.0) < 0.01, "total {total}");
    let peak = psd_peak_frequency(&freqs, &psd, 1.0, f64::INFINITY).unwrap();
    assert!((peak - f0).abs() <= freqs[1], "peak {peak}");
    assert_eq!(psd_peak_frequency(&freqs, &psd, 1e9, f64::INFINITY), None);
    // a band that leaves out the sine: the largest leakage value inside
    let above = psd_peak_frequency(&freqs, &psd, 60.0, 400.0).unwrap();
    assert!((60.0..=400.0).contains(&above), "band peak {above}");
    assert_eq!(psd_peak_frequency(&freqs, &psd, 49.0, 51.0), Some(peak));
    // Short input: one segment of the whole record.
    let (f2, p2) = welch_psd(&x[..1000], dt, 4096);
    assert_eq!(f2.len(), 501);
    assert_eq!(p2.len(), 501);
    assert!(welch_psd(&x[..1], dt, 16).0.is_empty());
}

#[test]
fn welch_dc_and_nyquist_bins_are_not_doubled() {
    // One Hann segment of l = 64 samples. The one-sided PSD doubles
    // every bin but DC and Nyquist, which have no mirror image; with
    // the right weights the PSD integrates to the windowed mean square
    // (Parseval), whatever the signal. Hand values of the periodic Hann
    // window: sum w = l/2, sum w^2 = 3 l/8.
    let (l, dt, a) = (64usize, 1e-3, 2.0);
    let wp = 3.0 * l as f64 / 8.0;
    // a tone at Nyquist, a (-1)^n: X_{l/2} = a sum w = a l/2, so
    // P_{l/2} = (a l/2)^2 dt / wp, and the whole PSD integrates to a^2
    let x: Vec<f64> = (0..l).map(|n| if n % 2 == 0 { a } else { -a }).collect();
    let (f, p) = welch_psd(&x, dt, l);
    assert_eq!(f.len(), l / 2 + 1);
    assert!((f[l / 2] - 0.5 / dt).abs() < 1e-9, "last bin at Nyquist");
    let want = (a * l as f64 / 2.0).powi(2) * dt / wp;
    assert!(rel(p[l / 2], want) < 1e-12, "Nyquist bin {} vs {want}", p[l / 2]);
    let total: f64 = p.iter().sum::<f64>() * f[1];
    assert!(rel(total, a * a) < 1e-12, "Nyquist tone power {total} vs {}", a * a);
    // a cosine on bin 1, a cos(2 pi n / l): zero mean, but the window
    // leaks it into DC: X_0 = sum a cos w = -a l/4, P_0 = (a l/4)^2 dt/wp
    let x: Vec<f64> = (0..l).map(|n| a * (TAU * n as f64 / l as f64).cos()).collect();
    let (f, p) = welch_psd(&x, dt, l);
    let want = (a * l as f64 / 4.0).powi(2) * dt / wp;
    assert!(rel(p[0], want) < 1e-12, "DC bin {} vs {want}", p[0]);
    // its windowed bins 0, 1, 2 are -a l/4, a l/4, -a l/8, so it
    // integrates to (l^2/16 + 2 l^2/16 + 2 l^2/64) a^2 / (l wp) = 7/12 a^2
    let total: f64 = p.iter().sum::<f64>() * f[1];
    assert!(rel(total, 7.0 / 12.0 * a * a) < 1e-12, "bin-1 cosine power {total}");
    // Parseval of the windowed segment for an arbitrary signal (and
    // averaged over overlapping segments): sum P df = mean over the
    // segments of sum ((x - mean) w)^2 / sum w^2
    let x: Vec<f64> = (0..4 * l).map(|n| ((n * n) as f64 * 0.37).sin() + 0.3).collect();
    let (f, p) = welch_psd(&x, dt, l);
    let w: Vec<f64> = (0..l)
        .map(|i| 0.5 * (1.0 - (TAU * i as f64 / l as f64).cos()))
        .collect();
    let starts: Vec<usize> = (0..).map(|s| s * l / 2).take_while(|&s| s + l <= x.len()).collect();
    assert_eq!(starts.len(), 7);
    let mut want = 0.0;
    for &s in &starts {
        let seg = &x[s..s + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        want += seg.iter().zip(&w).map(|(v, w)| ((v - mean) * w).powi(2)).sum::<f64>() / wp;
    }
    want /= starts.len() as f64;
    let total: f64 = p.iter().sum::<f64>() * f[1];
    assert!(rel(total, want) < 1e-12, "windowed power {total} vs {want}");
}

#[test]
fn online_welch_is_the_batch_estimate_to_the_bit() {
    // an arbitrary signal with a mean; record lengths that end on a
    // segment boundary, between two, shorter than one segment, and
    // too short for any
    let x: Vec<f64> = (0..20_000).map(|n| ((n * n) as f64 * 0.37).sin() + 0.3).collect();
    for (len, seg) in [(16_384, 1024), (20_000, 1024), (700, 1024), (1500, 64), (1, 16)] {
        let (fb, pb) = welch_psd(&x[..len], 1e-3, seg);
        let mut w = WelchAccumulator::new(len, 1e-3, seg);
        for &v in &x[..len] {
            w.push(v);
        }
        // samples past the announced length are ignored
        w.push(1e9);
        let (fo, po) = w.finish();
        assert_eq!(fo.len(), fb.len(), "{len}/{seg}");
        assert!(
            fo.iter().zip(&fb).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{len}/{seg}"
        );
        assert!(
            po.iter().zip(&pb).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{len}/{seg}"
        );
    }
}

#[test]
fn large_prime_length_passes_parseval() {
    let flow = air();
    let n = 1_000_003; // prime
    let rec = synthesise(&smooth_default(), &flow, n, 1e-4, 2000.0, 5, 2).unwrap();
    assert_eq!(rec.samples.len(), n);
    assert!(rel(rec.record_variance, rec.target_variance) < 1e-9);
    // Odd length to Nyquist: the top bin (N-1)/2 is included.
    let small = synthesise(&smooth_default(), &flow, 7, 1e-3, f64::INFINITY, 5, 2).unwrap();
    let df = 1.0 / (7.0 * 1e-3);
    let expect: f64 = (1..=3).map(|k| smooth_default().psd(k as f64 * df, &flow) * df).sum();
    assert!(rel(small.target_variance, expect) < 1e-14);
}

#[test]
fn dc_and_nyquist_excluded_and_bin_selection() {
    let flow = air();
    let s = smooth_default();
    let (n, dt) = (8usize, 1e-3);
    let df = 1.0 / (n as f64 * dt);
    let sum_to = |k_max: usize| -> f64 { (1..=k_max).map(|k| s.psd(k as f64 * df, &flow) * df).sum() };
    // Even N to Nyquist: bins 1..=3 (the Nyquist bin 4 is excluded).
    let r = synthesise(&s, &flow, n, dt, f64::INFINITY, 9, 0).unwrap();
    assert!(rel(r.target_variance, sum_to(3)) < 1e-14);
    let r = synthesise(&s, &flow, n, dt, 1e6, 9, 0).unwrap();
    assert!(rel(r.target_variance, sum_to(3)) < 1e-14);
    // A maximum frequency exactly on a bin includes it.
    let r = synthesise(&s, &flow, n, dt, 2.0 * df, 9, 0).unwrap();
    assert!(rel(r.target_variance, sum_to(2)) < 1e-14);
    let r = synthesise(&s, &flow, n, dt, 2.0 * df * (1.0 - 1e-9), 9, 0).unwrap();
    assert!(rel(r.target_variance, sum_to(1)) < 1e-14);
    // Raising f_max keeps the lower components' phases: the low-pass of
    // the wider record equals the narrower record.
    let big = 1usize << 12;
    let narrow = synthesise(&s, &flow, big, dt, 100.0, 9, 4).unwrap();
    let wide = synthesise(&s, &flow, big, dt, 400.0, 9, 4).unwrap();
    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(big);
    let mut x = wide.samples.clone();
    let mut spec = r2c.make_output_vec();
    r2c.process(&mut x, &mut spec).unwrap();
    let k_cut = (100.0 / (1.0 / (big as f64 * dt))) as usize;
    spec.iter_mut()
        .skip(k_cut + 1)
        .for_each(|c| *c = Complex::new(0.0, 0.0));
    let c2r = planner.plan_fft_inverse(big);
    let mut low = vec![0.0; big];
    c2r.process(&mut spec, &mut low).unwrap();
    let scale = narrow.rms();
    let worst = low
        .iter()
        .zip(&narrow.samples)
        .map(|(a, b)| (a / big as f64 - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12 * scale, "worst {worst}");
}

#[test]
fn fast_lengths() {
    let smooth_even = |m: usize| {
        if !m.is_multiple_of(2) {
            return false;
        }
        let mut r = m / 2;
        for p in [2, 3, 5, 7] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        r == 1
    };
    for n in [5usize, 17, 1000, 1023, 2_500_000, 2_500_001, 1_000_003, 123_456_789] {
        let m = fast_fft_length(n);
        assert!(m >= n && smooth_even(m), "{n} -> {m}");
        assert!(((n..m).all(|k| !smooth_even(k))), "{n} -> {m} not the smallest");
    }
    assert_eq!(fast_fft_length(2_500_000), 2_500_000);
    assert_eq!(fast_fft_length(1 << 20), 1 << 20);
    assert_eq!(fast_fft_length(3), 4);
}

#[test]
fn errors() {
    let flow = air();
    let s = smooth_default();
    assert!(matches!(
        synthesise(&s, &flow, 3, 1e-3, 100.0, 0, 0),
        Err(ExcitationError::TooFewSamples { n: 3 })
    ));
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            synthesise(&s, &flow, 64, dt, 100.0, 0, 0),
            Err(ExcitationError::InvalidTimeStep { .. })
        ));
    }
    assert!(matches!(
        synthesise(&s, &flow, 64, 1e-3, 0.0, 0, 0),
        Err(ExcitationError::InvalidMaxFrequency { .. })
    ));
    assert!(matches!(
        synthesise(&s, &flow, 64, 1e-3, 10.0, 0, 0),
        Err(ExcitationError::NoFrequencyBins { .. })
    ));
    let nan = Spectrum::FlatBand {
        f_min_hz: 0.0,
        f_max_hz: 100.0,
        psd_n2_per_m2_per_hz: f64::NAN,
    };
    match synthesise(&nan, &flow, 64, 1e-3, 100.0, 0, 0) {
        Err(ExcitationError::NonFinitePsd { f_hz, value }) => {
            assert!(rel(f_hz, 1.0 / 0.064) < 1e-12);
            assert!(value.is_nan());
        }
        other => panic!("{other:?}"),
    }
    let neg = Spectrum::Tabulated {
        frequency_hz: vec![1.0, 100.0],
        psd_n2_per_m2_per_hz: vec![-1.0, -1.0],
    };
    assert!(matches!(
        synthesise(&neg, &flow, 64, 1e-3, 100.0, 0, 0),
        Err(ExcitationError::NegativePsd { .. })
    ));
    let still = FlowConditions {
        velocity_m_per_s: 0.0,
        ..flow
    };
    assert!(matches!(
        synthesise(&s, &still, 64, 1e-3, 100.0, 0, 0),
        Err(ExcitationError::InvalidFlow { .. })
    ));
    let msg = ExcitationError::InvalidTimeStep { dt_s: -1.0 }.to_string();
    assert!(msg.contains("time step"), "{msg}");
}

#[test]
fn history_interpolation_and_cursor() {
    let t = [0.0, 0.5, 1.0, 2.0, 4.0];
    let v = [1.0, 3.0, -1.0, 0.0, 8.0];
    assert_eq!(interpolate_history(&t, &v, -0.1), 0.0);
    assert_eq!(interpolate_history(&t, &v, 4.1), 0.0);
    assert_eq!(interpolate_history(&t, &v, 0.0), 1.0);
    assert_eq!(interpolate_history(&t, &v, 4.0), 8.0);
    assert_eq!(interpolate_history(&t, &v, 1.0), -1.0);
    assert!((interpolate_history(&t, &v, 0.25) - 2.0).abs() < 1e-15);
    assert!((interpolate_history(&t, &v, 3.0) - 4.0).abs() < 1e-15);
    assert_eq!(interpolate_history(&[], &[], 0.0), 0.0);
    // Cursor agrees bitwise, increasing then arbitrary times.
    let tt: Vec<f64> = (0..5000)
        .map(|i| i as f64 * 0.01 + (i as f64 * 0.37).sin() * 1e-3)
        .collect();
    let vv: Vec<f64> = tt.iter().map(|x| (3.0 * x).cos()).collect();
    let mut cur = HistoryCursor::new();
    for i in 0..60_000 {
        let q = -0.5 + i as f64 * 0.001;
        let a = cur.value(&tt, &vv, q);
        assert_eq!(a.to_bits(), interpolate_history(&tt, &vv, q).to_bits(), "t = {q}");
    }
    let mut rng = ChaCha20Rng::seed_from_u64(1);
    for _ in 0..10_000 {
        let q = -1.0 + 52.0 * rng.random::<f64>();
        let a = cur.value(&tt, &vv, q);
        assert_eq!(a.to_bits(), interpolate_history(&tt, &vv, q).to_bits(), "t = {q}");
    }
    assert_eq!(cur.value(&tt, &vv, tt[4999]), vv[4999]);
    assert_eq!(HistoryCursor::new().value(&[2.0], &[5.0], 2.0), 5.0);
}

// What the mutation run of `excitation/` left open that only the private
// quadrature reaches (see docs/testing.md).

/// `integrate_panels` meets the relative tolerance it is given, on
/// integrands whose integrals are known: `sqrt x` and its mirror image
/// `sqrt(1 - x)` on [0, 1] (2/3; the slope is infinite at an end, so the
/// recursion goes deepest along that end, to its depth limit), `sin` on
/// [0, pi] (2), `1 / (1 + x^2)` on panels
/// [0, 1, 3, 10] (atan 10), `x^-1/2` from 1e-8 in dyadic panels
/// (2 (1 - 1e-4)). A loose tolerance must still be met: the tolerance of
/// each panel is scaled by a rough estimate of the whole integral.
/// Measured: errors 0.001-0.08 of the tolerance from 1e-5 down; at 1e-3
/// the error of `sqrt` is 1.7 times the tolerance (the Richardson estimate
/// of a panel at the singular slope is too optimistic), so the test starts
/// at 1e-5 (the variance uses 1e-13).
#[test]
fn panel_quadrature_meets_its_relative_tolerance() {
    let dyadic: Vec<f64> = std::iter::once(1e-8)
        .chain((0..27).map(|k| 1e-8 * 2f64.powi(k + 1)).take_while(|&e| e < 1.0))
        .chain(std::iter::once(1.0))
        .collect();
    type Integrand<'a> = &'a dyn Fn(f64) -> f64;
    let cases: [(Integrand, Vec<f64>, f64); 5] = [
        (&|x: f64| x.sqrt(), vec![0.0, 1.0], 2.0 / 3.0),
        (&|x: f64| (1.0 - x).sqrt(), vec![0.0, 1.0], 2.0 / 3.0),
        (&|x: f64| x.sin(), vec![0.0, PI], 2.0),
        (&|x: f64| 1.0 / (1.0 + x * x), vec![0.0, 1.0, 3.0, 10.0], 10f64.atan()),
        (&|x: f64| 1.0 / x.sqrt(), dyadic, 2.0 * (1.0 - 1e-4)),
    ];
    // and the same scaled by 1e-200 and 1e200: the tolerance is relative
    for (g, edges, exact) in &cases {
        for scale in [1e-200, 1.0, 1e200] {
            let h = |x: f64| scale * g(x);
            for rel_tol in [1e-5, 1e-7, 1e-9, 1e-11, 1e-13] {
                let got = integrate_panels(&h, edges, rel_tol);
                let e = rel(got, scale * exact);
                assert!(
                    e <= rel_tol,
                    "edges {edges:?}, scale {scale}, tol {rel_tol}: {got} vs {} ({e})",
                    scale * exact
                );
            }
        }
    }
    // an empty or one-edge list is no interval; reversed panels are skipped
    assert_eq!(integrate_panels(&|x: f64| x, &[], 1e-9), 0.0);
    assert_eq!(integrate_panels(&|x: f64| x, &[1.0], 1e-9), 0.0);
    let got = integrate_panels(&|x: f64| x, &[0.0, 2.0, 1.0, 3.0], 1e-12);
    assert!(rel(got, 2.0 + 4.0) < 1e-14, "{got}");
}
