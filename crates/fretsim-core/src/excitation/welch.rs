//! Welch's one-sided PSD estimate of a record, whole or accumulated
//! segment by segment, and the peak of a PSD (module docs of [`super`]).

use std::f64::consts::TAU;

use realfft::RealFftPlanner;

/// Welch estimate of the one-sided PSD per Hz of `x` (sampled at `dt_s`
/// seconds), in units of x^2/Hz: periodic Hann window, segments of
/// `segment_len` samples with 50 % overlap, mean removed from each segment,
/// normalised by the window power so that `sum psd * df` (df = 1 /
/// (segment_len dt)) equals the variance of the record (less the power
/// below about `1 / (segment_len dt)`, which the segment means remove).
///
/// Returns `(frequencies_hz, psd)`, both of length `segment_len / 2 + 1`,
/// frequencies `k df` from 0 to Nyquist. If `x` is shorter than
/// `segment_len`, one segment of `x.len()` samples is used; `segment_len` is
/// raised to 2 at least. Returns empty vectors for fewer than 2 samples or
/// a `dt_s` that is not finite and > 0.
pub fn welch_psd(x: &[f64], dt_s: f64, segment_len: usize) -> (Vec<f64>, Vec<f64>) {
    if x.len() < 2 || !(dt_s.is_finite() && dt_s > 0.0) {
        return (Vec::new(), Vec::new());
    }
    let l = segment_len.max(2).min(x.len());
    let step = (l / 2).max(1);
    let n_seg = (x.len() - l) / step + 1;
    let window: Vec<f64> = (0..l)
        .map(|i| 0.5 * (1.0 - (TAU * i as f64 / l as f64).cos()))
        .collect();
    let window_power: f64 = window.iter().map(|w| w * w).sum();

    let mut planner = RealFftPlanner::<f64>::new();
    let r2c = planner.plan_fft_forward(l);
    let mut input = r2c.make_input_vec();
    let mut output = r2c.make_output_vec();
    let mut scratch = r2c.make_scratch_vec();
    let mut acc = vec![0.0; output.len()];
    for s in 0..n_seg {
        let seg = &x[s * step..s * step + l];
        let mean = seg.iter().sum::<f64>() / l as f64;
        for ((inp, &v), &w) in input.iter_mut().zip(seg).zip(&window) {
            *inp = (v - mean) * w;
        }
        r2c.process_with_scratch(&mut input, &mut output, &mut scratch)
            .expect("buffer sizes come from the plan");
        for (a, c) in acc.iter_mut().zip(&output) {
            *a += c.norm_sqr();
        }
    }
    one_sided(&acc, l, dt_s, window_power, n_seg)
}

/// The one-sided PSD per Hz `(frequencies_hz, psd)` from the sums `acc`
/// of `|X_k|^2` over `n_seg` segments of `l` samples at `dt_s`, windowed
/// with power `window_power = sum w^2`: `P_k = c_k |X_k|^2 dt / (sum w^2)`
/// averaged, `c_k = 2` except at DC and Nyquist.
fn one_sided(acc: &[f64], l: usize, dt_s: f64, window_power: f64, n_seg: usize) -> (Vec<f64>, Vec<f64>) {
    let scale = dt_s / (window_power * n_seg as f64);
    let nyquist = if l.is_multiple_of(2) { Some(l / 2) } else { None };
    let psd: Vec<f64> = acc
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            let c = if k == 0 || Some(k) == nyquist { 1.0 } else { 2.0 };
            c * a * scale
        })
        .collect();
    let df = 1.0 / (l as f64 * dt_s);
    let freqs: Vec<f64> = (0..psd.len()).map(|k| k as f64 * df).collect();
    (freqs, psd)
}

/// [`welch_psd`] accumulated online, one sample at a time: the same
/// segments (the first `segment_len` samples, then every `segment_len / 2`
/// further samples), the same arithmetic in the same order, so the same
/// estimate to the bit, holding only one segment. The record length must
/// be known up front (it sets the segment length as in [`welch_psd`]:
/// `segment_len` limited to the record).
#[derive(Clone)]
pub struct WelchAccumulator {
    dt_s: f64,
    len: usize,
    l: usize,
    step: usize,
    /// Ring buffer of the last `l` samples.
    ring: Vec<f64>,
    seen: usize,
    n_seg: usize,
    window: Vec<f64>,
    acc: Vec<f64>,
    fft: Option<std::sync::Arc<dyn realfft::RealToComplex<f64>>>,
}

impl std::fmt::Debug for WelchAccumulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchAccumulator")
            .field("len", &self.len)
            .field("segment_len", &self.l)
            .field("seen", &self.seen)
            .field("segments", &self.n_seg)
            .finish_non_exhaustive()
    }
}

impl WelchAccumulator {
    /// For a record of `len` samples at `dt_s`, segments of `segment_len`.
    pub fn new(len: usize, dt_s: f64, segment_len: usize) -> Self {
        let valid = len >= 2 && dt_s.is_finite() && dt_s > 0.0;
        let l = if valid { segment_len.max(2).min(len) } else { 0 };
        let window: Vec<f64> = (0..l)
            .map(|i| 0.5 * (1.0 - (TAU * i as f64 / l as f64).cos()))
            .collect();
        let fft = valid.then(|| RealFftPlanner::<f64>::new().plan_fft_forward(l));
        WelchAccumulator {
            dt_s,
            len,
            l,
            step: (l / 2).max(1),
            ring: vec![0.0; l],
            seen: 0,
            n_seg: 0,
            window,
            acc: vec![0.0; if valid { l / 2 + 1 } else { 0 }],
            fft,
        }
    }

    /// Add the next sample (samples beyond the record length are ignored).
    pub fn push(&mut self, v: f64) {
        let Some(fft) = &self.fft else { return };
        if self.seen >= self.len {
            return;
        }
        let l = self.l;
        self.ring[self.seen % l] = v;
        self.seen += 1;
        if self.seen >= l && (self.seen - l).is_multiple_of(self.step) {
            // the segment of the last l samples, oldest first
            let start = self.seen % l;
            let (late, early) = self.ring.split_at(start);
            let mut input = fft.make_input_vec();
            for (dst, &src) in input.iter_mut().zip(early.iter().chain(late)) {
                *dst = src;
            }
            let mean = input.iter().sum::<f64>() / l as f64;
            for (inp, &w) in input.iter_mut().zip(&self.window) {
                *inp = (*inp - mean) * w;
            }
            let mut output = fft.make_output_vec();
            fft.process(&mut input, &mut output)
                .expect("buffer sizes come from the plan");
            for (a, c) in self.acc.iter_mut().zip(&output) {
                *a += c.norm_sqr();
            }
            self.n_seg += 1;
        }
    }

    /// The estimate, as [`welch_psd`] of the samples pushed:
    /// `(frequencies_hz, psd)`.
    pub fn finish(&self) -> (Vec<f64>, Vec<f64>) {
        if self.fft.is_none() || self.n_seg == 0 {
            return (Vec::new(), Vec::new());
        }
        let window_power: f64 = self.window.iter().map(|w| w * w).sum();
        one_sided(&self.acc, self.l, self.dt_s, window_power, self.n_seg)
    }
}

/// Frequency (Hz) of the largest PSD value among the frequencies in the
/// band `[f_lo_hz, f_hi_hz]` (inclusive); `None` if there is none (NaN
/// values are skipped). The first of equal maxima is returned.
pub fn psd_peak_frequency(freqs: &[f64], psd: &[f64], f_lo_hz: f64, f_hi_hz: f64) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for (&f, &p) in freqs.iter().zip(psd) {
        if !(f >= f_lo_hz && f <= f_hi_hz) || p.is_nan() {
            continue;
        }
        match best {
            Some((_, bp)) if bp >= p => {}
            _ => best = Some((f, p)),
        }
    }
    best.map(|(f, _)| f)
}
