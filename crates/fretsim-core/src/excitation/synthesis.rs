//! Random-phase synthesis of a force record from its spectrum by one
//! inverse real FFT, its run-time Parseval check, and the block layout of
//! long records (module docs of [`super`]).

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use super::spectrum::check_flow;
use super::{CompensatedSum, ExcitationError};
use crate::case::{FlowConditions, Spectrum};

/// Relative tolerance of the run-time Parseval check of [`synthesise`].
pub const PARSEVAL_REL_TOL: f64 = 1e-9;

/// A synthesised force-per-unit-length record.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisedRecord {
    /// Samples F(t_n), t_n = n dt_s (N/m).
    pub samples: Vec<f64>,
    /// Time step (s).
    pub dt_s: f64,
    /// Variance the record carries by construction, sum_k S(f_k) df
    /// ((N/m)^2).
    pub target_variance: f64,
    /// Mean square of the samples ((N/m)^2); the mean is zero by
    /// construction, so this is the record variance.
    pub record_variance: f64,
}

impl SynthesisedRecord {
    /// Duration N dt of the record (s).
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 * self.dt_s
    }

    /// Frequency step df = 1/(N dt) of the synthesis (Hz).
    pub fn frequency_step_hz(&self) -> f64 {
        1.0 / self.duration_s()
    }

    /// r.m.s. value of the record, sqrt(record_variance) (N/m).
    pub fn rms(&self) -> f64 {
        self.record_variance.sqrt()
    }
}

/// `sum x_i^2`: plain sums over blocks of 1024 values in four partial sums
/// (relative error below 1e-13), compensated over the blocks.
pub(super) fn sum_of_squares(x: &[f64]) -> f64 {
    let mut total = CompensatedSum::default();
    for block in x.chunks(1024) {
        let mut acc = [0.0f64; 4];
        let quads = block.chunks_exact(4);
        let rest = quads.remainder();
        for q in quads {
            for k in 0..4 {
                acc[k] += q[k] * q[k];
            }
        }
        let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for v in rest {
            s += v * v;
        }
        total.add(s);
    }
    total.value()
}

/// Synthesises a random-phase record of the force per unit length (N/m)
/// with the one-sided PSD `spectrum` (see the module docs for the formula).
///
/// - `n_samples`: record length N (>= 4); any length works (the FFT is of
///   length N exactly; lengths with large prime factors are slower, and odd
///   lengths use about twice the memory of even ones);
/// - `dt_s`: time step (s), finite and > 0;
/// - `max_frequency_hz`: highest synthesised frequency (Hz), > 0; capped at
///   the highest bin below Nyquist (`+inf` means "up to Nyquist"); a bin
///   within a relative 1e-12 of it is included;
/// - `seed`, `stream`: the ChaCha20 seed and stream of the phases.
///
/// The returned record carries exactly (relative 1e-9, checked)
/// `target_variance = sum_k S(f_k) df`.
pub fn synthesise(
    spectrum: &Spectrum,
    flow: &FlowConditions,
    n_samples: usize,
    dt_s: f64,
    max_frequency_hz: f64,
    seed: u64,
    stream: u64,
) -> Result<SynthesisedRecord, ExcitationError> {
    synthesise_block(
        &mut RealFftPlanner::new(),
        spectrum,
        flow,
        n_samples,
        dt_s,
        max_frequency_hz,
        seed,
        stream,
        0,
    )
}

/// Largest synthesis block (samples): a record whose FFT length
/// ([`fast_fft_length`] of its sample count) is at most this is synthesised
/// whole, as one block; a longer one in blocks of exactly this length
/// joined by crossfades ([`BlockLayout`]). `2^19 * 5`, a fast FFT length: 5 s
/// at 2 us (the benchmark cases) fit in one block, and a block holds 21 MB.
pub const SYNTHESIS_BLOCK_SAMPLES: usize = 2_621_440;

/// Crossfade between consecutive blocks (samples): an eighth of a block.
pub const CROSSFADE_SAMPLES: usize = SYNTHESIS_BLOCK_SAMPLES / 8;

/// Offset in the ChaCha20 word position between the phase draws of
/// consecutive blocks: block `j` draws from word `j * 2^40` of the record's
/// stream (a block draws at most its length in words, far below 2^40), so
/// block 0 draws exactly the phases of a whole-record synthesis.
pub const BLOCK_WORD_STRIDE: u128 = 1 << 40;

/// [`synthesise`] for block `block` of a blocked record, with the FFT plans
/// of `planner`, which keeps them (records of one length share the plan:
/// planning a long inverse FFT costs about as much as running it). The
/// phases are drawn from word position `block * BLOCK_WORD_STRIDE` of the
/// stream (block 0 is [`synthesise`] itself), so every block is an
/// independent random-phase record depending only on `(seed, stream,
/// block)`.
#[allow(clippy::too_many_arguments)]
pub fn synthesise_block(
    planner: &mut RealFftPlanner<f64>,
    spectrum: &Spectrum,
    flow: &FlowConditions,
    n_samples: usize,
    dt_s: f64,
    max_frequency_hz: f64,
    seed: u64,
    stream: u64,
    block: u64,
) -> Result<SynthesisedRecord, ExcitationError> {
    if n_samples < 4 {
        return Err(ExcitationError::TooFewSamples { n: n_samples });
    }
    let c2r = planner.plan_fft_inverse(n_samples);
    synthesise_planned(&*c2r, spectrum, flow, dt_s, max_frequency_hz, seed, stream, block)
}

/// The inverse real FFT plan of a synthesis block of `n_samples`, to share
/// between records ([`synthesise_planned`]).
pub type SynthesisPlan = std::sync::Arc<dyn realfft::ComplexToReal<f64>>;

/// [`synthesise_block`] with the inverse FFT plan `c2r` (of the record
/// length `c2r.len()`), which may be shared by several records and threads.
#[allow(clippy::too_many_arguments)]
pub fn synthesise_planned(
    c2r: &dyn realfft::ComplexToReal<f64>,
    spectrum: &Spectrum,
    flow: &FlowConditions,
    dt_s: f64,
    max_frequency_hz: f64,
    seed: u64,
    stream: u64,
    block: u64,
) -> Result<SynthesisedRecord, ExcitationError> {
    let n_samples = c2r.len();
    if n_samples < 4 {
        return Err(ExcitationError::TooFewSamples { n: n_samples });
    }
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(ExcitationError::InvalidTimeStep { dt_s });
    }
    if max_frequency_hz.is_nan() || max_frequency_hz <= 0.0 {
        return Err(ExcitationError::InvalidMaxFrequency { max_frequency_hz });
    }
    check_flow(spectrum, flow)?;
    let n = n_samples;
    let df = 1.0 / (n as f64 * dt_s);
    if !(df.is_finite() && df > 0.0) {
        return Err(ExcitationError::InvalidTimeStep { dt_s });
    }
    // Highest bin strictly below Nyquist, for even and odd N alike.
    let k_cap = (n - 1) / 2;
    let k_ratio = max_frequency_hz / df * (1.0 + 1e-12);
    let k_max = if k_ratio >= k_cap as f64 {
        k_cap
    } else {
        k_ratio.floor() as usize
    };
    if k_max == 0 {
        return Err(ExcitationError::NoFrequencyBins {
            max_frequency_hz,
            df_hz: df,
        });
    }

    let mut spec = c2r.make_input_vec();
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    if block > 0 {
        rng.set_word_pos(u128::from(block) * BLOCK_WORD_STRIDE);
    }
    let mut target = CompensatedSum::default();
    for (k, bin) in spec.iter_mut().enumerate().take(k_max + 1).skip(1) {
        let phase = TAU * rng.random::<f64>();
        let f_hz = k as f64 * df;
        let s = spectrum.psd(f_hz, flow);
        if !s.is_finite() {
            return Err(ExcitationError::NonFinitePsd { f_hz, value: s });
        }
        if s < 0.0 {
            return Err(ExcitationError::NegativePsd { f_hz, value: s });
        }
        // A_k^2 / 2 = S df; X_k = (A_k / 2) e^{i phi_k}.
        let power = s * df;
        target.add(power);
        let half_amp = 0.5 * (2.0 * power).sqrt();
        let (sin, cos) = phase.sin_cos();
        *bin = Complex::new(half_amp * cos, half_amp * sin);
    }
    let target_variance = target.value();

    let mut samples = c2r.make_output_vec();
    {
        let mut scratch = c2r.make_scratch_vec();
        c2r.process_with_scratch(&mut spec, &mut samples, &mut scratch)
            .map_err(|e| ExcitationError::FftFailed { message: e.to_string() })?;
    }
    drop(spec);

    let record_variance = sum_of_squares(&samples) / n as f64;
    let tol = PARSEVAL_REL_TOL * target_variance + f64::MIN_POSITIVE;
    let ok =
        target_variance.is_finite() && record_variance.is_finite() && (record_variance - target_variance).abs() <= tol;
    if !ok {
        return Err(ExcitationError::ParsevalCheckFailed {
            target: target_variance,
            actual: record_variance,
        });
    }
    Ok(SynthesisedRecord {
        samples,
        dt_s,
        target_variance,
        record_variance,
    })
}

/// How a record of `n` samples is assembled from synthesis blocks.
///
/// `n_blocks == 1`: one block of [`fast_fft_length`]`(n)` samples, of which
/// the first `n` are used (the whole-record synthesis). Otherwise blocks of
/// `block_len` samples, block `j` starting at sample `j * hop`, `hop =
/// block_len - crossfade`: sample `i` is block `j`'s sample `i - j hop`
/// alone, except in the `crossfade` samples where blocks `j - 1` and `j`
/// overlap, where it is `cos(theta) x_{j-1} + sin(theta) x_j` with `theta =
/// (pi / 2) (o + 1/2) / crossfade` rising over the overlap (`o` the offset
/// into block `j`). For independent blocks of variance `s^2`, the variance
/// is `(cos^2 + sin^2) s^2 = s^2` at every sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockLayout {
    /// Samples of the record.
    pub n: usize,
    /// Samples synthesised per block (an FFT length).
    pub block_len: usize,
    /// Start-to-start distance of consecutive blocks (samples).
    pub hop: usize,
    /// Overlap of consecutive blocks (samples).
    pub crossfade: usize,
    /// Number of blocks.
    pub n_blocks: usize,
}

/// Where a sample of a blocked record comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BlockSample {
    /// Block `block`, at offset `offset`, alone.
    Solo {
        /// Block index.
        block: usize,
        /// Offset into the block.
        offset: usize,
    },
    /// `w_prev` times block `block - 1` at `offset + hop`, plus `w_next`
    /// times block `block` at `offset`.
    Fade {
        /// Index of the later block.
        block: usize,
        /// Offset into the later block.
        offset: usize,
        /// Weight of the earlier block, `cos(theta)`.
        w_prev: f64,
        /// Weight of the later block, `sin(theta)`.
        w_next: f64,
    },
}

impl BlockLayout {
    /// The layout of a record of `n` samples with blocks of at most
    /// [`SYNTHESIS_BLOCK_SAMPLES`].
    pub fn new(n: usize) -> Self {
        Self::with_block(n, SYNTHESIS_BLOCK_SAMPLES, CROSSFADE_SAMPLES)
    }

    /// The layout with a given largest block and crossfade (`crossfade <
    /// block_len / 2`).
    pub fn with_block(n: usize, block_len: usize, crossfade: usize) -> Self {
        let whole = fast_fft_length(n);
        if whole <= block_len {
            return BlockLayout {
                n,
                block_len: whole,
                hop: whole,
                crossfade: 0,
                n_blocks: 1,
            };
        }
        let crossfade = crossfade.clamp(1, block_len / 2);
        let hop = block_len - crossfade;
        BlockLayout {
            n,
            block_len,
            hop,
            crossfade,
            n_blocks: (n - block_len).div_ceil(hop) + 1,
        }
    }

    /// Where sample `i` (`i < n`) comes from.
    #[inline]
    pub fn locate(&self, i: usize) -> BlockSample {
        let j = (i / self.hop).min(self.n_blocks - 1);
        let offset = i - j * self.hop;
        if j > 0 && offset < self.crossfade {
            let theta = std::f64::consts::FRAC_PI_2 * (offset as f64 + 0.5) / self.crossfade as f64;
            let (w_next, w_prev) = theta.sin_cos();
            BlockSample::Fade {
                block: j,
                offset,
                w_prev,
                w_next,
            }
        } else {
            BlockSample::Solo { block: j, offset }
        }
    }
}

/// The smallest even length `>= n` whose half has no prime factor above 7
/// (`2^a 3^b 5^c 7^d`, `a >= 1`), for which the FFT of [`synthesise`] is
/// fastest (a record length with a large prime factor, such as a step count
/// plus one, can be several times slower and use more memory). A caller
/// that needs `n` samples may synthesise `fast_fft_length(n)` samples and
/// use the first `n`: the record is a stationary random process, and its
/// Parseval check applies to the full synthesised length (the frequency
/// step is then `1 / (fast_fft_length(n) dt)`). Returns `n` itself when it is
/// already such a length, and 4 for `n <= 4`.
pub fn fast_fft_length(n: usize) -> usize {
    if n <= 4 {
        return 4;
    }
    let target = n as u128;
    let mut best = u128::MAX;
    let mut p7: u128 = 1;
    while p7 < 2 * target {
        let mut p5 = p7;
        while p5 < 2 * target {
            let mut p3 = p5;
            while p3 < 2 * target {
                // Smallest 2^a p3 >= n with a >= 1.
                let mut m = 2 * p3;
                while m < target {
                    m *= 2;
                }
                best = best.min(m);
                p3 *= 3;
            }
            p5 *= 5;
        }
        p7 *= 7;
    }
    usize::try_from(best).unwrap_or(n)
}
