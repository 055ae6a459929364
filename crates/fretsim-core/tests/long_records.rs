//! Forcing records longer than one synthesis block: assembled from
//! independent random-phase blocks joined by cos/sin crossfades, read step
//! by step. Block 0 is the whole-record synthesis to the bit, every block
//! is the synthesis of its own word position, the crossfade keeps the
//! variance, the Welch PSD of the record is the target spectrum, readers
//! on two threads see the same record, and the linear response to a
//! blocked record is the modal random-vibration result.

mod common;

use fretsim_core::canonical;
use fretsim_core::case::{Case, ForcingSource};
use fretsim_core::excitation::{self, BlockLayout, BlockSample, RealFftPlanner, SYNTHESIS_BLOCK_SAMPLES};
use fretsim_core::simulation;

const DT: f64 = 1e-4;

/// The cantilever with lift only, `duration_s` at `DT`.
fn long_case(duration_s: f64) -> Case {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 4, duration_s, 3);
    if let ForcingSource::Turbulence { drag, .. } = &mut case.excitation.source {
        *drag = None;
    }
    case.solver.dt_s = Some(DT);
    case
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn a_record_within_one_block_is_synthesised_whole() {
    // 5 s at 2 us, the benchmark cases: 2,500,001 samples, FFT length
    // 2,500,470, one block
    let l = BlockLayout::new(2_500_001);
    assert_eq!((l.n_blocks, l.block_len, l.crossfade), (1, 2_500_470, 0));
    assert_eq!(l.block_len, excitation::fast_fft_length(2_500_001));
    assert_eq!(BlockLayout::new(SYNTHESIS_BLOCK_SAMPLES).n_blocks, 1);
    // one sample more: two blocks of the full length, the second one
    // reaching past the end
    let l = BlockLayout::new(SYNTHESIS_BLOCK_SAMPLES + 1);
    assert_eq!(l.n_blocks, 2);
    assert_eq!(l.block_len, SYNTHESIS_BLOCK_SAMPLES);
    assert_eq!(l.hop + l.crossfade, l.block_len);
    // 1000 s at 24.7 us (the shipped cantilever): 16 blocks, the last
    // one covering the end
    let n = (1000.0f64 / 24.72e-6).round() as usize + 1;
    let l = BlockLayout::new(n);
    assert!((l.n_blocks - 1) * l.hop + l.block_len >= n);
    assert!((l.n_blocks - 2) * l.hop + l.block_len < n);
    assert_eq!(l.n_blocks, 18);
}

#[test]
fn crossfade_weights_are_complementary_and_continuous() {
    let l = BlockLayout::with_block(10_000, 1024, 128);
    assert_eq!((l.hop, l.crossfade), (896, 128));
    let mut last = (0usize, 1.0f64);
    for i in 0..l.n {
        match l.locate(i) {
            BlockSample::Solo { block, offset } => {
                assert!(offset < l.block_len);
                assert_eq!(i, block * l.hop + offset);
            }
            BlockSample::Fade {
                block,
                offset,
                w_prev,
                w_next,
            } => {
                assert_eq!(i, block * l.hop + offset);
                assert!(offset < l.crossfade && block >= 1);
                assert!((w_prev * w_prev + w_next * w_next - 1.0).abs() < 1e-15);
                // the earlier block's weight falls from 1 to 0 in steps of
                // at most pi / (2 * 128)
                if offset > 0 {
                    assert_eq!(last.0, block);
                    assert!(w_prev < last.1 && last.1 - w_prev < std::f64::consts::PI / 256.0);
                } else {
                    assert!(w_prev > 0.99);
                }
                last = (block, w_prev);
            }
        }
    }
}

#[test]
fn blocked_lift_record_is_made_of_the_block_syntheses() {
    // 400 s at 0.1 ms: 4,000,001 samples, two blocks
    let case = long_case(400.0);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.blocks(), 2);
    let layout = BlockLayout::new(prep.n_steps + 1);
    let sp = canonical::smooth_spectrum();
    let flow = case.excitation.flow;
    let mut planner = RealFftPlanner::new();
    let block = |planner: &mut RealFftPlanner<f64>, j: u64| {
        excitation::synthesise_block(
            planner,
            &sp,
            &flow,
            layout.block_len,
            DT,
            prep.max_frequency_hz,
            case.seed,
            1,
            j,
        )
        .unwrap()
    };
    let b0 = block(&mut planner, 0);
    let b1 = block(&mut planner, 1);
    // block 0 is the whole-record synthesis of its length
    let whole = excitation::synthesise(&sp, &flow, layout.block_len, DT, prep.max_frequency_hz, case.seed, 1).unwrap();
    assert!(whole
        .samples
        .iter()
        .zip(&b0.samples)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(b0.samples != b1.samples);
    let mut c = forcing.cursor();
    let (h, cf) = (layout.hop, layout.crossfade);
    for k in (0..h).step_by(997) {
        assert_eq!(c.loads(k)[0].to_bits(), b0.samples[k].to_bits(), "solo block 0 at {k}");
    }
    for o in (0..cf).step_by(101) {
        let th = std::f64::consts::FRAC_PI_2 * (o as f64 + 0.5) / cf as f64;
        let want = th.cos() * b0.samples[h + o] + th.sin() * b1.samples[o];
        assert_eq!(c.loads(h + o)[0].to_bits(), want.to_bits(), "fade at {o}");
    }
    for o in (cf..h).step_by(997) {
        assert_eq!(
            c.loads(h + o)[0].to_bits(),
            b1.samples[o].to_bits(),
            "solo block 1 at {o}"
        );
    }
    // a reader whose first step is inside the crossfade (block 0 never
    // read through it) fetches both blocks of the fade
    for o in [0, cf / 3, cf - 1] {
        let th = std::f64::consts::FRAC_PI_2 * (o as f64 + 0.5) / cf as f64;
        let want = th.cos() * b0.samples[h + o] + th.sin() * b1.samples[o];
        let got = forcing.cursor().loads(h + o)[0];
        assert_eq!(got.to_bits(), want.to_bits(), "cold start in the fade at {o}");
    }
    assert_eq!(c.loads(1000)[1], 0.0, "no drag spectrum");
    // each block carries the target variance by Parseval; the record, with
    // its blocks cut at the hop and the independent crossfaded pairs,
    // carries it within the sampling spread of its few lowest bins
    // (measured 9e-5; a linear crossfade, whose weights' squares sum to
    // 2/3 on average over the 8 % of the record it spans, would lose 2.7 %)
    let n = prep.n_steps + 1;
    let mut c = forcing.cursor();
    let ms = (0..n).map(|k| c.loads(k)[0].powi(2)).sum::<f64>() / n as f64;
    let target = forcing.f_tur_n_per_m.powi(2);
    eprintln!(
        "mean square {ms:.6e} against the target {target:.6e}: {:.2e}",
        rel(ms, target)
    );
    assert!(rel(b0.target_variance, target) < 1e-12);
    assert!(rel(ms, target) < 2e-3, "mean square {ms} vs target {target}");
    assert!(forcing.parseval_relative_error() < 1e-9);
}

#[test]
fn welch_psd_of_a_blocked_record_is_the_target_spectrum() {
    // the crossfades (an eighth of each block) leave the spectrum at the
    // Welch resolution of 0.6 Hz: octave bands within 5 % as for a whole
    // record (measured within 0.7 %)
    let case = long_case(400.0);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.blocks(), 2);
    let n = prep.n_steps + 1;
    let seg = 1 << 14;
    let mut welch = excitation::WelchAccumulator::new(n, DT, seg);
    let mut c = forcing.cursor();
    for k in 0..n {
        welch.push(c.loads(k)[0]);
    }
    let (f, p) = welch.finish();
    let sp = canonical::smooth_spectrum();
    let mut lo = 10.0;
    while lo < 0.5 * prep.max_frequency_hz {
        let hi = 2.0 * lo;
        let (mut est, mut tgt) = (0.0, 0.0);
        for (&fk, &pk) in f.iter().zip(&p) {
            if fk >= lo && fk < hi {
                est += pk;
                tgt += sp.psd(fk, &case.excitation.flow);
            }
        }
        eprintln!("band {lo}-{hi} Hz: Welch / target {:.4}", est / tgt);
        assert!(rel(est, tgt) < 0.05, "band {lo}-{hi} Hz: {est} vs {tgt}");
        lo = hi;
    }
}

#[test]
fn readers_on_two_threads_and_a_late_reader_see_the_same_record() {
    let case = long_case(400.0);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records_with(&case, &prep, 2).unwrap();
    let n = prep.n_steps + 1;
    let read = |from: usize| {
        let mut c = forcing.cursor();
        let mut h = 0u64;
        for k in from..n {
            h = h.rotate_left(7) ^ c.loads(k)[0].to_bits();
        }
        h
    };
    let (a, b) = std::thread::scope(|s| {
        let t = s.spawn(|| read(0));
        (read(0), t.join().unwrap())
    });
    assert_eq!(a, b);
    // and the single-threaded records, read from the middle of block 1
    let one = simulation::forcing_records(&case, &prep).unwrap();
    let mut c1 = one.cursor();
    let mut c2 = forcing.cursor();
    for k in (3_000_000..n).step_by(1013) {
        assert_eq!(c1.loads(k)[0].to_bits(), c2.loads(k)[0].to_bits());
    }
}

/// Three blocks, and a reader that stays in block 0 while another reads
/// the whole record: when it comes to block 1, the store holds block 0 (its
/// own) alive and block 2 as the newest; it gets block 1, synthesised
/// again to the same bits, and both read the same record.
#[test]
fn a_reader_held_in_the_first_of_three_blocks_reads_the_same_record() {
    // 600 s at 0.1 ms: 6,000,001 samples, three blocks
    let case = long_case(600.0);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.blocks(), 3);
    let n = prep.n_steps + 1;
    let layout = BlockLayout::new(n);
    let step = |h: u64, x: f64| h.rotate_left(7) ^ x.to_bits();
    let mut late = forcing.cursor();
    let mut h_late = 0u64;
    for k in 0..layout.hop / 2 {
        h_late = step(h_late, late.loads(k)[0]);
    }
    let mut ahead = forcing.cursor();
    let h_ahead = (0..n).fold(0u64, |h, k| step(h, ahead.loads(k)[0]));
    for k in layout.hop / 2..n {
        h_late = step(h_late, late.loads(k)[0]);
    }
    assert_eq!(h_late, h_ahead);
}

#[test]
fn linear_response_to_a_blocked_record_is_the_modal_random_vibration_result() {
    // the r.m.s. lift displacement at node 29 of the linear support-
    // inactive tube over 400 s of a two-block record (crossfade included)
    // against the modal frequency response integrated over the target PSD
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let mut case = long_case(400.0);
    case.solver.transient_s = 2.0;
    case.supports.push(canonical::support(
        node,
        canonical::flat_bar_pair(1.0),
        fretsim_core::case::ContactModel::Point,
    ));
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.blocks(), 2);
    let got = simulation::linear_run(&case, &prep, &forcing).std_displacement_m[0].y;
    let expected = common::modal_rms(&prep, node, &canonical::smooth_spectrum(), &case, 0.002);
    eprintln!(
        "r.m.s. lift displacement {got:.6e} m, modal {expected:.6e} m: {:.2e}",
        rel(got, expected)
    );
    // the record's own sampling spread: the response is narrow-band about
    // the first mode (half-power bandwidth 2 zeta f_1 = 0.56 Hz), so 400 s
    // holds about 220 independent cycles of its envelope: a few per cent
    // (measured 0.7 %)
    assert!(rel(got, expected) < 0.05, "{got} vs {expected}");
}
