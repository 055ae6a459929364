//! Turbulence forcing: spectra, random-phase synthesis, Welch PSD, measured
//! force histories.
//!
//! # Spectra
//!
//! All spectra are one-sided power spectral densities of the force per unit
//! length, `S_F(f)` in (N/m)^2/Hz, with `f` in Hz (`S_F = 0` for `f <= 0`),
//! so that the variance of the force per unit length (N/m)^2 is
//! `sigma^2 = integral_0^inf S_F(f) df`.
//!
//! The normalised spectra ([`Spectrum::Smooth`], [`Spectrum::PiecewisePower`])
//! are scaled by the flow ([`FlowConditions`]: density `rho` in kg/m^3,
//! velocity `U` in m/s, diameter `D` in m):
//!
//! ```text
//! S_F(f) = (0.5 rho U^2 D)^2 (D/U) Phi(fR),        fR = f D / U
//! ```
//!
//! where `0.5 rho U^2 D` is a force per unit length (N/m) and `D/U` a time
//! (s), and `Phi` is dimensionless:
//!
//! - Smooth: `Phi(fR) = phi0 / (1 + (fR/fRc)^beta)`;
//! - PiecewisePower: `Phi(fR) = phi01 fR^-beta1` for `fR <= fRc`,
//!   `phi02 fR^-beta2` for `fR > fRc`.
//!
//! Since `dfR = (D/U) df`, the variance up to `f_max` is
//! `sigma^2 = (0.5 rho U^2 D)^2 integral_0^{f_max D/U} Phi(fR) dfR`.
//!
//! The dimensional spectra take no flow scaling:
//!
//! - FlatBand: `S_F = S0` for `f_min <= f <= f_max`, 0 elsewhere;
//! - Tabulated: linear interpolation of `ln S` against `ln f` between
//!   consecutive points (a power law on each interval), linear
//!   interpolation of `S` against `f` on an interval where one end value is
//!   0, exact table values at the table frequencies, and 0 outside
//!   `[f_first, f_last]`.
//!
//! [`Spectrum::variance`] integrates `S_F` from 0 to `f_max`: analytically for
//! FlatBand, PiecewisePower (including the integrable `fR^-beta1`
//! singularity at 0, `beta1 < 1`) and Tabulated (each log-log interval is a
//! power law), and by adaptive Simpson quadrature on dyadic (log-spaced)
//! panels for Smooth, whose `Phi` is written as
//! `phi0 fRc integral_0^X dt / (1 + t^beta)`, `t = fR/fRc`.
//!
//! # Synthesis
//!
//! A record of `N` samples at step `dt` (s), `t_n = n dt`, is synthesised as
//!
//! ```text
//! F(t_n) = sum_{k=1}^{K} A_k cos(2 pi f_k t_n + phi_k),
//! A_k = sqrt(2 S_F(f_k) df),   f_k = k df,   df = 1 / (N dt),
//! ```
//!
//! with `phi_k` uniform in `[0, 2 pi)`, and
//! `K = min(floor(f_max / df), (N - 1) / 2)`: the DC bin and (for even `N`)
//! the Nyquist bin are excluded. It is computed by one inverse real FFT
//! (`realfft`, whose inverse is unnormalised, `x_n = sum_k X_k e^{2 pi i k n
//! / N}` over the full Hermitian spectrum) with `X_k = (A_k / 2) e^{i phi_k}`.
//! The record has zero mean and, by Parseval, the exact variance
//! `sum_k A_k^2 / 2 = sum_k S_F(f_k) df` (the *target* variance), which is
//! checked at run time to a relative `1e-9`. As `df -> 0` the target tends to
//! [`Spectrum::variance`] up to `K df`.
//!
//! The phases come from `ChaCha20Rng::seed_from_u64(seed)` with
//! `set_stream(stream)`, one `f64` draw per bin in order `k = 1, 2, ..., K`
//! (also for bins where `S_F = 0`), so a record is bitwise reproducible across
//! platforms, and the phase of bin `k` depends only on `(seed, stream, k)`
//! (raising `f_max` adds components without changing the lower ones).
//! Different streams give independent records (e.g. lift and drag).
//!
//! # Spectral estimate
//!
//! [`welch_psd`] is Welch's one-sided PSD per Hz (Hann window, 50 % overlap,
//! segment mean removed), normalised by the window power so that
//! `sum_k P_k df_w` equals the (windowed) variance of the record, with
//! `df_w = 1 / (L dt)` for segment length `L`.
//!
//! # Measured histories
//!
//! [`interpolate_history`] and [`HistoryCursor`] interpolate a sampled time
//! history linearly, returning 0 outside its time range.
//!
//! [`Spectrum::Smooth`]: crate::case::Spectrum::Smooth
//! [`Spectrum::PiecewisePower`]: crate::case::Spectrum::PiecewisePower
//! [`Spectrum::variance`]: crate::case::Spectrum::variance
//! [`FlowConditions`]: crate::case::FlowConditions

mod history;
mod spectrum;
mod synthesis;
mod welch;

pub use history::{interpolate_history, HistoryCursor};
pub use realfft::RealFftPlanner;
pub use synthesis::{
    fast_fft_length, synthesise, synthesise_block, synthesise_planned, BlockLayout, BlockSample, SynthesisPlan,
    SynthesisedRecord, BLOCK_WORD_STRIDE, CROSSFADE_SAMPLES, PARSEVAL_REL_TOL, SYNTHESIS_BLOCK_SAMPLES,
};
pub use welch::{psd_peak_frequency, welch_psd, WelchAccumulator};

/// Errors of the forcing synthesis.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExcitationError {
    /// The record is too short (at least 4 samples are needed).
    #[error("turbulence record needs at least 4 samples, got n_samples = {n}")]
    TooFewSamples {
        /// Requested number of samples.
        n: usize,
    },
    /// The time step is not finite and positive.
    #[error("time step dt must be finite and > 0 s, got dt = {dt_s} s")]
    InvalidTimeStep {
        /// Requested time step (s).
        dt_s: f64,
    },
    /// The highest synthesised frequency is NaN or not positive.
    #[error("maximum synthesised frequency must be > 0 Hz, got {max_frequency_hz} Hz")]
    InvalidMaxFrequency {
        /// Requested maximum frequency (Hz).
        max_frequency_hz: f64,
    },
    /// No frequency bin lies in `(0, min(f_max, Nyquist))`: the record is too
    /// short for the requested maximum frequency.
    #[error(
        "no frequency bin to synthesise: maximum frequency {max_frequency_hz} Hz is below \
         the frequency step df = {df_hz} Hz (record too short)"
    )]
    NoFrequencyBins {
        /// Requested maximum frequency (Hz).
        max_frequency_hz: f64,
        /// Frequency step 1/(N dt) (Hz).
        df_hz: f64,
    },
    /// A flow quantity needed by a normalised spectrum is invalid.
    #[error("flow {quantity} must be finite and > 0 for a normalised spectrum, got {value}")]
    InvalidFlow {
        /// Which quantity ("density (kg/m^3)", "velocity (m/s)", "diameter (m)").
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// The spectrum evaluated to NaN or infinity.
    #[error("force PSD is not finite at f = {f_hz} Hz: S_F = {value} (N/m)^2/Hz")]
    NonFinitePsd {
        /// Frequency (Hz).
        f_hz: f64,
        /// PSD value ((N/m)^2/Hz).
        value: f64,
    },
    /// The spectrum evaluated to a negative value.
    #[error("force PSD is negative at f = {f_hz} Hz: S_F = {value} (N/m)^2/Hz")]
    NegativePsd {
        /// Frequency (Hz).
        f_hz: f64,
        /// PSD value ((N/m)^2/Hz).
        value: f64,
    },
    /// The synthesised record does not carry the target variance.
    #[error(
        "Parseval check failed: record variance {actual} (N/m)^2 differs from the \
         target variance {target} (N/m)^2 by more than a relative 1e-9"
    )]
    ParsevalCheckFailed {
        /// Target variance sum_k S(f_k) df ((N/m)^2).
        target: f64,
        /// Mean square of the record ((N/m)^2).
        actual: f64,
    },
    /// The FFT library reported an error.
    #[error("inverse FFT failed: {message}")]
    FftFailed {
        /// The library's message.
        message: String,
    },
}

/// Neumaier (compensated) summation accumulator.
#[derive(Default, Clone, Copy)]
struct CompensatedSum {
    sum: f64,
    comp: f64,
}

impl CompensatedSum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.comp += (self.sum - t) + x;
        } else {
            self.comp += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(self) -> f64 {
        self.sum + self.comp
    }
}

#[cfg(test)]
mod tests;
